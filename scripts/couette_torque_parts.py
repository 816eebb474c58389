#!/usr/bin/python3
"""The viscous torque on the Taylor-Couette rotor split into its two terms (docs/bodies.md: Loads), from the
last frame of a run of cases/taylor_couette_2d.toml (MPS, standard weight):

  f_j = a (u_i - u'_j)        the reaction of the fluid's pair term (u'_j: the no-slip wall velocity), and
      + a (u_j - u_b(x_i))    the rigid grad(u)^T term,   a = m nu (2d / (lambda n0)) w_ij,

each with the lever at the body particle x_j and at the pair's midpoint, against their continuum values
2 pi mu (A R1^2 - B) and -2 mu pi R1^2 omega1. With --analytic the fluid's velocity is replaced by A r + B / r
(the operator's own error, without the flow's). The pressure and collision loads are left out (zero here).

usage: scripts/couette_torque_parts.py OUT_DIR [--analytic]
"""
import sys

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, __import__("os").path.dirname(__import__("os").path.abspath(__file__)))
from study_bodies import body, scene  # noqa: E402

import h5py  # noqa: E402


def main(argv):
    out = argv[1]
    sc = scene(out)
    l0, d = sc["simulation"]["spacing"], 2
    rho, nu = sc["fluid"]["density"], sc["fluid"]["kinematic_viscosity"]
    rotor = body(sc, "rotor")
    R1, w1, R2 = rotor["radius"], rotor["motion"]["omega"], sc["wall"][0]["radius"]
    A = -w1 * R1 ** 2 / (R2 ** 2 - R1 ** 2)
    B = w1 * R1 ** 2 * R2 ** 2 / (R2 ** 2 - R1 ** 2)
    mu = rho * nu
    re = sc["mps"]["radius_laplacian"] * l0

    def weight(r):  # Eq. (7), the standard weight
        return np.where(r < re, re / np.maximum(r, 1e-30) - 1.0, 0.0)

    k = np.arange(-int(np.ceil(re / l0)), int(np.ceil(re / l0)) + 1) * l0
    lat = np.hypot(*np.meshgrid(k, k)).ravel()
    lat = lat[(lat > 0) & (lat < re)]
    n0 = weight(lat).sum()
    lam = (weight(lat) * lat ** 2).sum() / n0
    coef = rho * l0 ** d * nu * 2 * d / (lam * n0)

    with h5py.File(f"{out}/particles.h5", "r") as f:
        g = f["frames"][sorted(f["frames"].keys())[-1]]
        pos, vel, kind, owner = g["position"][:, :2], g["velocity"][:, :2].copy(), g["kind"][:], g["body"][:]
    fluid = kind == 0
    r = np.hypot(pos[:, 0], pos[:, 1])
    if "--analytic" in argv:
        ut = A * r + B / r
        vel[fluid] = (ut[:, None] * np.stack([-pos[:, 1], pos[:, 0]], -1) / r[:, None])[fluid]

    def rigid(x):  # u_b(x) of the rotor (about the origin)
        return w1 * np.stack([-x[..., 1], x[..., 0]], -1)

    tree = cKDTree(pos)
    ghost = vel.copy()  # u'_j (docs/bodies.md: Loads): relative to the rotor's rigid motion, 0 on the fixed wall
    for j in np.nonzero(~fluid)[0]:
        nb = [i for i in tree.query_ball_point(pos[j], re) if fluid[i]]
        if nb:
            w = weight(np.linalg.norm(pos[nb] - pos[j], axis=1))
            rel = vel[nb] - (rigid(pos[nb]) if owner[j] >= 0 else 0.0)
            ghost[j] = vel[j] - (w[:, None] * rel).sum(0) / w.sum()
    exact = {"reaction": 2 * np.pi * mu * (A * R1 ** 2 - B), "grad(u)^T": -2 * mu * np.pi * R1 ** 2 * w1}
    print(f"{out}: l0 = {l0 * 1000:g} mm" + (", analytic velocity" if "--analytic" in argv else ""))
    for lever in ("x_j", "midpoint"):
        parts = {"reaction": 0.0, "grad(u)^T": 0.0}
        for i in np.nonzero(fluid)[0]:
            for j in tree.query_ball_point(pos[i], re):
                if owner[j] < 0:
                    continue
                a = coef * weight(np.linalg.norm(pos[j] - pos[i]))
                x = pos[j] if lever == "x_j" else 0.5 * (pos[i] + pos[j])
                for name, fj in (("reaction", a * (vel[i] - ghost[j])), ("grad(u)^T", a * (vel[j] - rigid(pos[i])))):
                    parts[name] += x[0] * fj[1] - x[1] * fj[0]
        total = sum(parts.values())
        print(f"  lever {lever:8s}: " + ", ".join(f"{n} {v:.5f} ({v / exact[n] - 1:+.1%})" for n, v in parts.items())
              + f"; total {total:.5f} ({total / (-4 * np.pi * mu * B) - 1:+.2%} of -4 pi mu B)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
