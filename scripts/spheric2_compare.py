#!/usr/bin/python3
"""SPHERIC Test 2 (docs/validation/spheric2.md): a run of cases/dam_break_3d_obstacle.toml against
Kleefsman et al.'s measurements.

Usage: /usr/bin/python3 scripts/spheric2_compare.py OUT [--label NAME] [--figure FILE]
Reads OUT/timeseries.csv (or its .partial while the run goes on) and the two CSVs in cases/data/.
Prints, for P1-P8, the time the pressure first passes 500 Pa and the peak of the pressure averaged
over a centred 5 ms window (its time), both for the run and for the experiment; and for H1-H4 the
RMS and largest difference of the water height over the run's time span, by the water-fraction
gauges (H1-H4) and, where the run has them, the top-particle gauges (H1_top-H4_top). With --figure
it draws P1, P3, P5 and H1-H3 against the experiment.
"""
import argparse
import os

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def read_csv(path):
    names = None
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            if names is None:
                names = [c.strip() for c in line.split(",")]
                continue
            cells = line.split(",")
            if len(cells) == len(names):  # a .partial file may end in the middle of a row
                rows.append([float(c) for c in cells])
    return names, np.array(rows)


def averaged(t, p, window=0.005):
    """Centred moving average over `window` seconds (the run's steps are uneven)."""
    c = np.concatenate([[0.0], np.cumsum(p[:-1] * np.diff(t))])  # integral of p, left rule
    lo = np.interp(t - window / 2, t, c)
    hi = np.interp(t + window / 2, t, c)
    width = np.minimum(t + window / 2, t[-1]) - np.maximum(t - window / 2, t[0])
    return np.where(width > 0, (hi - lo) / np.maximum(width, 1e-12), p)


def first_above(t, p, level=500.0):
    i = np.argmax(p > level)
    return t[i] if p[i] > level else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--label", default="ringflow")
    ap.add_argument("--figure")
    a = ap.parse_args()
    path = os.path.join(a.out, "timeseries.csv")
    if not os.path.exists(path):
        path += ".partial"
    names, run = read_csv(path)
    col = {n: k for k, n in enumerate(names)}
    t = run[:, col["time"]]
    pn, pexp = read_csv(os.path.join(ROOT, "cases/data/kleefsman_2005_spheric2_pressure.csv"))
    hn, hexp = read_csv(os.path.join(ROOT, "cases/data/kleefsman_2005_spheric2_water_height.csv"))
    te = pexp[:, 0]
    print(f"{a.label}: {path}, t = 0 .. {t[-1]:.3f} s, {len(t)} rows")
    print("sensor  first > 500 Pa: run / exp [s]   5 ms-averaged peak: run / exp [Pa] at [s]")
    for k in range(1, 9):
        name = f"P{k}"
        p = run[:, col[f"pressure:{name}"]]
        pe = pexp[:, pn.index(name)]
        m = te <= t[-1]
        ar, ae = averaged(t, p), averaged(te[m], pe[m])
        ir, ie = int(np.argmax(ar)), int(np.argmax(ae))
        print(f"  {name}    {first_above(t, p):7.3f} / {first_above(te, pe):7.3f}"
              f"        {ar[ir]:8.0f} at {t[ir]:.3f} / {ae[ie]:8.0f} at {te[ie]:.3f}")
    print("gauge   RMS / largest difference of the water height over the run [m]: water fraction; top particle")
    for k in range(1, 5):
        name = f"H{k}"
        he = np.interp(t, hexp[:, 0], hexp[:, hn.index(name)])
        cells = []
        for column in (f"water_height:{name}", f"water_height:{name}_top"):
            if column in col:
                d = run[:, col[column]] - he
                cells.append(f"{np.sqrt(np.mean(d * d)):.4f} / {np.max(np.abs(d)):.4f}")
        print(f"  {name}    " + ";  ".join(cells))
    if a.figure:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(2, 3, figsize=(12, 6), constrained_layout=True)
        for axis, name in zip(ax[0], ["P1", "P3", "P5"]):
            m = te <= max(t[-1], 1.0)
            axis.plot(te[m], pexp[m, pn.index(name)], color="0.5", lw=0.8, label="experiment")
            axis.plot(t, run[:, col[f"pressure:{name}"]], lw=0.5, label=a.label)
            axis.plot(t, averaged(t, run[:, col[f"pressure:{name}"]]), lw=0.8, label=a.label + ", 5 ms mean")
            axis.set_title(name, fontsize=9)
            axis.set_ylabel("pressure [Pa]")
            axis.set_xlim(0.3, min(1.0, t[-1]))
            axis.legend(fontsize=7)
        for axis, name in zip(ax[1], ["H1", "H2", "H3"]):
            axis.plot(hexp[:, 0], hexp[:, hn.index(name)], color="0.5", lw=0.8, label="experiment")
            axis.plot(t, run[:, col[f"water_height:{name}"]], lw=0.8, label=a.label + ", water fraction")
            if f"water_height:{name}_top" in col:
                axis.plot(t, run[:, col[f"water_height:{name}_top"]], lw=0.5, ls=":", label=a.label + ", top particle")
            axis.set_title(name, fontsize=9)
            axis.set_xlim(0, t[-1])
            axis.set_ylabel("water height [m]")
            axis.set_xlabel("t [s]")
            axis.legend(fontsize=7)
        fig.savefig(a.figure, dpi=110)


if __name__ == "__main__":
    main()
