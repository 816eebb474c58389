#!/usr/bin/python3
"""The pump's analytic check (docs/pump.md, "Centred impeller") from a run's output.

Usage: scripts/pump_centred_check.py OUT [--from T]

OUT is the output directory of cases/liquid_ring_pump_centred_2d.toml (either method). With the
impeller centred and the casing turning with it, the ring turns as a solid body after the spin-up:
its inner free surface at r_i with pi (R^2 - r_i^2) = A (the water's area plus the blades' area
between r_i and R; summary.json -> water_ring -> solid_body_inner_radius) and the pressure
p(r) = rho omega^2 (r^2 - r_i^2) / 2. Printed, against the issue's targets:
  - r_i measured as the median over 36 angular bins of the innermost fluid particle, less l0/2
    (the last frame), against the analytic r_i (2 %);
  - each pressure probe's mean from T (default: the probes' own settle time, the run's
    summary) against p at the probe's radius (3 %);
  - its noise: the RMS about a centred moving average over one blade-passing period, divided by
    rho omega^2 (R^2 - r_i^2) / 2 (5 %).
Reads particles.h5 (its frames and the resolved scene it stores), timeseries.csv and summary.json
only (numpy, h5py)."""
import argparse
import csv
import json
import math
import os
import sys
import tomllib

import h5py
import numpy as np


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--from", dest="start", type=float, default=None, help="statistics from this time [s]")
    a = ap.parse_args()
    summary = json.load(open(os.path.join(a.out, "summary.json")))
    ring = summary["validation"]["water_ring:ring"]
    r_i = ring["solid_body_inner_radius"]
    R = ring["uniform_inner_radius"] + ring["uniform_thickness"]
    omega = 2.0 * math.pi * ring["rev_per_s"]
    with h5py.File(os.path.join(a.out, "particles.h5"), "r") as h5:
        scene = tomllib.loads(bytes(h5.attrs["scene"]).decode() if not isinstance(h5.attrs["scene"], str) else h5.attrs["scene"])
        l0 = float(h5.attrs["spacing"])
        last = h5["frames"][sorted(h5["frames"])[-1]]
        pos = last["position"][:]
        fluid = last["kind"][:] == 0
        x, y = pos[fluid, 0], pos[fluid, 1]
    rho = scene["fluid"]["density"]
    window = 1.0 / (ring["rev_per_s"] * scene["pump"]["blades"])  # one blade passing [s]
    probes = {q["name"]: q["position"] for q in scene.get("probe", []) if q.get("type") == "pressure"}
    r = np.hypot(x, y)
    bins = np.minimum(35, ((np.arctan2(y, x) + math.pi) / (2 * math.pi) * 36).astype(int))
    innermost = np.full(36, R)
    np.minimum.at(innermost, bins, r)
    r_measured = float(np.sort(innermost)[18]) - 0.5 * l0  # the median of 36 (the 19th), as the test
    print(f"{summary['case']} ({summary['method']}, l0 = {l0 * 1e3:g} mm, {summary['steps']} steps, status {summary['status']})")
    print(f"r_i: measured {r_measured * 1e3:.2f} mm, analytic {r_i * 1e3:.2f} mm ({100 * (r_measured / r_i - 1):+.2f} %; target 2 %)")

    with open(os.path.join(a.out, "timeseries.csv")) as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    t = data[:, head.index("time")]
    scale = 0.5 * rho * omega**2 * (R * R - r_i * r_i)
    for name, (px, py, *_) in probes.items():
        column = "pressure:" + name
        start = a.start
        if start is None:  # the probe's settle time: the first sample its statistics counted
            n = summary["validation"][column]["samples"]
            start = t[-n]
        keep = t >= start - 1e-12
        tt, pp = t[keep], data[keep, head.index(column)]
        lo = np.searchsorted(tt, tt - 0.5 * window, side="left")
        hi = np.searchsorted(tt, tt + 0.5 * window, side="right")
        c = np.concatenate([[0.0], np.cumsum(pp)])
        avg = (c[hi] - c[lo]) / (hi - lo)
        noise = math.sqrt(np.mean((pp - avg) ** 2))
        rp = math.hypot(px, py)
        expected = 0.5 * rho * omega**2 * (rp * rp - r_i * r_i)
        mean = float(pp.mean())
        print(f"{column} (r = {rp * 1e3:.2f} mm, from t = {start:.3f} s): {mean * 1e-3:.2f} kPa, solid body "
              f"{expected * 1e-3:.2f} kPa ({100 * (mean / expected - 1):+.2f} %; target 3 %); noise "
              f"{100 * noise / scale:.2f} % of {scale * 1e-3:.1f} kPa (target 5 %)")


if __name__ == "__main__":
    sys.exit(main())
