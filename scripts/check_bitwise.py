#!/usr/bin/python3
"""Checks that two ringflow builds give the same results on every case in cases/.

Usage: scripts/check_bitwise.py REFERENCE_BINARY NEW_BINARY [--threads N] [--cases GLOB]
                                [--steps-time T2D T3D] [--keep DIR]

Each case runs with both binaries for a short simulated time (the 2D cases to T2D, default 0.1 s,
the 3D ones to T3D, default 0.01 s, frames every 1/5 of it) and every dataset of every frame of
particles.h5 must be bit-identical. The body loads of timeseries.csv are compared too: bit-identical
as well, or, with --loads-rtol, within that relative tolerance (what a scheme that sums in another
order can promise; --loads-only leaves the particles out). Exit 0 when all agree, 1 otherwise; a table of the cases is printed.
"""
import argparse
import glob
import os
import subprocess
import sys
import tempfile

import h5py
import numpy as np


def run(binary, case, out, threads, end_time):
    cmd = [binary, "run", case, "--out", out, "--threads", str(threads), "--quiet",
           "--set", f"simulation.end_time={end_time}",
           "--set", f"simulation.output_interval={end_time / 5}"]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {r.returncode}: {r.stderr.strip()}")


def frames(path):
    """Every dataset of the file, by its path (the frames and anything else stored)."""
    out = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, np.array(obj)) if isinstance(obj, h5py.Dataset) else None)
    return out


def load_columns(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    keep = [i for i, c in enumerate(header) if c.split(":")[0] in ("force_x", "force_y", "force_z", "torque_x",
                                                                   "torque_y", "torque_z", "power", "omega", "angle")]
    return [header[i] for i in keep], data[:, keep]


def compare(a_dir, b_dir, loads_rtol, loads_only=False):
    fa, fb = frames(os.path.join(a_dir, "particles.h5")), frames(os.path.join(b_dir, "particles.h5"))
    if loads_only:
        fa, fb = {}, {}
    if sorted(fa) != sorted(fb):
        return f"datasets differ: {sorted(set(fa) ^ set(fb))[:6]}"
    for k in sorted(fa):
        x, y = fa[k], fb[k]
        if x.shape != y.shape:
            return f"{k}: shapes {x.shape} vs {y.shape}"
        if x.tobytes() != y.tobytes():
            diff = np.max(np.abs(x.astype(float) - y.astype(float))) if x.dtype.kind in "fiu" else "?"
            return f"{k}: not bit-identical (max difference {diff})"
    names, la = load_columns(os.path.join(a_dir, "timeseries.csv"))
    _, lb = load_columns(os.path.join(b_dir, "timeseries.csv"))
    if names:
        if la.shape != lb.shape:
            return f"timeseries load columns: shapes {la.shape} vs {lb.shape}"
        rows = min(len(la), 101)  # the first 100 steps (row 0 is t = 0)
        if loads_rtol > 0:
            scale = np.maximum(np.max(np.abs(la[:rows]), axis=0), 1e-300)
            worst = np.max(np.abs(la[:rows] - lb[:rows]) / scale)
            if worst > loads_rtol:
                return f"body loads differ by {worst:.3g} (relative) over the first {rows - 1} steps"
        elif la.tobytes() != lb.tobytes():
            return "body loads are not bit-identical"
    return ""


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("reference")
    ap.add_argument("new")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--cases", default="cases/*.toml")
    ap.add_argument("--time-2d", type=float, default=0.1)
    ap.add_argument("--time-3d", type=float, default=0.01)
    ap.add_argument("--loads-rtol", type=float, default=0.0)
    ap.add_argument("--loads-only", action="store_true",
                    help="compare the body loads alone (a case whose loads feed back into the motion, run "
                         "against a build that sums them in another order)")
    ap.add_argument("--skip", action="append", default=[], help="case file names to leave out")
    ap.add_argument("--keep", help="folder to keep the outputs in")
    args = ap.parse_args()

    root = args.keep or tempfile.mkdtemp(prefix="ringflow-bitwise-")
    failures = 0
    for case in sorted(glob.glob(args.cases)):
        name = os.path.splitext(os.path.basename(case))[0]
        if os.path.basename(case) in args.skip:
            continue
        with open(case) as f:
            three_d = "dimension = 3" in f.read()
        end_time = args.time_3d if three_d else args.time_2d
        a, b = os.path.join(root, name, "reference"), os.path.join(root, name, "new")
        try:
            run(args.reference, case, a, args.threads, end_time)
            run(args.new, case, b, args.threads, end_time)
            problem = compare(a, b, args.loads_rtol, args.loads_only)
        except RuntimeError as e:
            problem = str(e)
        print(f"{name:28s} t = {end_time:<6g} threads {args.threads}: {'identical' if not problem else 'DIFFERS: ' + problem}")
        failures += bool(problem)
    print(f"{failures} case(s) differ" if failures else "all cases identical")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
