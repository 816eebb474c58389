#!/usr/bin/env python3
"""Writes the small test meshes of meshes/test/ (used by tests/test_geometry*.cpp).

Usage: /usr/bin/python3 scripts/make_test_meshes.py [OUT_DIR]   (default: meshes/test)

Shapes (metres), their centres off the lattice so that no lattice point lies on a face:
  sphere  icosphere (subdivision 3, 1280 triangles), radius 0.05 at (0.0013, -0.0007, 0.0011)
  box     axis-aligned, min (-0.0303, -0.0201, -0.0252), max (0.0297, 0.0199, 0.0248)
  cylinder radius 0.03, z in [-0.04, 0.04], 96 facets, axis through (0.0011, 0.0009)
  torus   major radius 0.04, minor 0.015, 96 x 48 facets, about z through (0.0007, -0.0011, 0.0013)
Vertex coordinates are rounded to multiples of 2^-16 m, exactly representable in float32 and
printed exactly, so the ASCII STL, binary STL and OBJ of a shape hold bit-identical vertices.
Broken inputs: empty.stl, garbage.stl, garbage.obj, truncated_binary.stl, truncated_ascii.stl,
degenerate_only.stl, sphere_degenerate.stl (the sphere plus 7 degenerate triangles),
open_box.stl (the box without its +x face: 4 hole edges).
"""
import os
import struct
import sys

import numpy as np

Q = 2.0 ** -16


def quantise(v):
    return np.round(np.asarray(v, dtype=np.float64) / Q) * Q


def icosphere(level, radius, centre):
    t = (1.0 + 5 ** 0.5) / 2.0
    v = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
         (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    f = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
         (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
         (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [np.array(p, dtype=float) / np.linalg.norm(p) for p in v]
    for _ in range(level):
        cache = {}
        nf = []

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = verts[a] + verts[b]
                verts.append(m / np.linalg.norm(m))
                cache[key] = len(verts) - 1
            return cache[key]

        for a, b, c in f:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            nf += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        f = nf
    return quantise(np.array(verts) * radius + centre), np.array(f)


def box(mn, mx):
    mn, mx = np.array(mn), np.array(mx)
    v = np.array([[mx[0] if i & 1 else mn[0], mx[1] if i & 2 else mn[1], mx[2] if i & 4 else mn[2]] for i in range(8)])
    # outward faces (counter-clockwise seen from outside)
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    f = []
    for a, b, c, d in quads:
        f += [(a, b, c), (a, c, d)]
    return quantise(v), np.array(f)


def cylinder(radius, z0, z1, n, cx, cy):
    v = [(cx, cy, z0), (cx, cy, z1)]
    for k in range(n):
        th = 2 * np.pi * k / n
        v.append((cx + radius * np.cos(th), cy + radius * np.sin(th), z0))
        v.append((cx + radius * np.cos(th), cy + radius * np.sin(th), z1))
    f = []
    for k in range(n):
        a0, a1 = 2 + 2 * k, 3 + 2 * k
        b0, b1 = 2 + 2 * ((k + 1) % n), 3 + 2 * ((k + 1) % n)
        f += [(0, b0, a0), (1, a1, b1), (a0, b0, b1), (a0, b1, a1)]
    return quantise(np.array(v)), np.array(f)


def torus(R, r, nu, nv, centre):
    v = []
    for i in range(nu):
        u = 2 * np.pi * i / nu
        for j in range(nv):
            w = 2 * np.pi * j / nv
            v.append(((R + r * np.cos(w)) * np.cos(u), (R + r * np.cos(w)) * np.sin(u), r * np.sin(w)))
    f = []
    for i in range(nu):
        for j in range(nv):
            a = i * nv + j
            b = ((i + 1) % nu) * nv + j
            c = ((i + 1) % nu) * nv + (j + 1) % nv
            d = i * nv + (j + 1) % nv
            f += [(a, b, c), (a, c, d)]
    return quantise(np.array(v) + centre), np.array(f)


def normal(v, t):
    n = np.cross(v[t[1]] - v[t[0]], v[t[2]] - v[t[0]])
    ln = np.linalg.norm(n)
    return n / ln if ln > 0 else n


def fmt(x):
    return repr(float(np.float32(x)))


def write_stl_ascii(path, v, f, name="test"):
    with open(path, "w") as out:
        out.write(f"solid {name}\n")
        for t in f:
            n = normal(v, t)
            out.write(f"  facet normal {fmt(n[0])} {fmt(n[1])} {fmt(n[2])}\n    outer loop\n")
            for i in t:
                out.write(f"      vertex {fmt(v[i][0])} {fmt(v[i][1])} {fmt(v[i][2])}\n")
            out.write("    endloop\n  endfacet\n")
        out.write(f"endsolid {name}\n")


def stl_binary_bytes(v, f):
    data = bytearray(b"binary STL written by scripts/make_test_meshes.py".ljust(80, b" "))
    data += struct.pack("<I", len(f))
    for t in f:
        data += struct.pack("<3f", *normal(v, t))
        for i in t:
            data += struct.pack("<3f", *v[i])
        data += struct.pack("<H", 0)
    return bytes(data)


def write_obj(path, v, f):
    with open(path, "w") as out:
        out.write("# written by scripts/make_test_meshes.py\n")
        for p in v:
            out.write(f"v {fmt(p[0])} {fmt(p[1])} {fmt(p[2])}\n")
        for t in f:
            out.write(f"f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n")


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "meshes", "test")
    os.makedirs(out, exist_ok=True)
    shapes = {
        "sphere": icosphere(3, 0.05, np.array([0.0013, -0.0007, 0.0011])),
        "box": box([-0.0303, -0.0201, -0.0252], [0.0297, 0.0199, 0.0248]),
        "cylinder": cylinder(0.03, -0.04, 0.04, 96, 0.0011, 0.0009),
        "torus": torus(0.04, 0.015, 96, 48, np.array([0.0007, -0.0011, 0.0013])),
    }
    for name, (v, f) in shapes.items():
        with open(os.path.join(out, f"{name}.stl"), "wb") as fh:
            fh.write(stl_binary_bytes(v, f))
    v, f = shapes["sphere"]
    write_stl_ascii(os.path.join(out, "sphere_ascii.stl"), v, f, "sphere")
    write_obj(os.path.join(out, "sphere.obj"), v, f)
    with open(os.path.join(out, "sphere_mm.stl"), "wb") as fh:
        fh.write(stl_binary_bytes(v * 1000.0, f))

    # Broken inputs.
    open(os.path.join(out, "empty.stl"), "wb").close()
    with open(os.path.join(out, "garbage.stl"), "wb") as fh:
        fh.write(b"this is not a mesh file at all, just some text\n" * 3)
    with open(os.path.join(out, "garbage.obj"), "w") as fh:
        fh.write("this is not an OBJ file\nf 1 2 x\n")
    data = stl_binary_bytes(v, f)
    with open(os.path.join(out, "truncated_binary.stl"), "wb") as fh:
        fh.write(data[: 84 + 50 * 100 + 17])
    write_stl_ascii(os.path.join(out, "truncated_ascii.stl"), v, f, "sphere")
    with open(os.path.join(out, "truncated_ascii.stl"), "r+") as fh:
        text = fh.read()
        fh.seek(0)
        fh.write(text[: len(text) // 2])
        fh.truncate()
    dv = np.array([[0.0, 0.0, 0.0], [0.01, 0.0, 0.0], [0.02, 0.0, 0.0]])
    with open(os.path.join(out, "degenerate_only.stl"), "wb") as fh:
        fh.write(stl_binary_bytes(dv, np.array([(0, 0, 1), (0, 1, 2), (1, 1, 1)])))
    # Degenerate triangles inside the sphere: repeated vertices and collinear ones on its edges.
    deg = [(f[k][0], f[k][0], f[k][1]) for k in range(4)] + [(f[k][1], f[k][2], f[k][2]) for k in range(4, 7)]
    with open(os.path.join(out, "sphere_degenerate.stl"), "wb") as fh:
        fh.write(stl_binary_bytes(v, np.concatenate([f, np.array(deg)])))
    bv, bf = shapes["box"]
    keep = [t for t in bf if not all(bv[i][0] > 0.02 for i in t)]  # drop the +x face
    with open(os.path.join(out, "open_box.stl"), "wb") as fh:
        fh.write(stl_binary_bytes(bv, np.array(keep)))


if __name__ == "__main__":
    main()
