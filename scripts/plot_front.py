#!/usr/bin/python3
"""Plots the surge front of one or more runs against Martin & Moyce (1952) and the standard MPS
calculation of Koshizuka & Oka (1996), in Z = z/L against T = t sqrt(2g/L).

usage: scripts/plot_front.py OUT.png RUN_DIR[=LABEL] [RUN_DIR[=LABEL] ...]
"""
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
DATA = os.path.join(HERE, "..", "cases", "data")


def load_reference(name):
    rows = [l.strip().split(",") for l in open(os.path.join(DATA, name)) if not l.startswith("#")][1:]
    return np.array(rows, float)


def load_run(run_dir):
    with open(os.path.join(run_dir, "timeseries.csv")) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(os.path.join(run_dir, "timeseries.csv"), delimiter=",", skiprows=1, ndmin=2)
    summary = json.load(open(os.path.join(run_dir, "summary.json")))
    return data[:, header.index("time")], data[:, header.index("surge_front")], summary


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    out = argv[1]
    mm = load_reference("martin_moyce_1952_surge_front_2d_n2-2_a2.25in_table.csv")
    ko = load_reference("koshizuka_oka_1996_surge_front_mps_calc_pysph.csv")
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.plot(mm[:, 0], mm[:, 1], "ko", label="Martin & Moyce 1952 (experiment)")
    ax.plot(ko[:, 0], ko[:, 1], "k--", lw=1, label="Koshizuka & Oka 1996 (standard MPS)")
    L, g = 0.2, 9.8
    for spec in argv[2:]:
        run_dir, _, label = spec.partition("=")
        t, front, s = load_run(run_dir)
        v = s.get("validation", {})
        label = label or os.path.basename(run_dir.rstrip("/"))
        if v:
            label += f" (RMS {100 * v['martin_moyce_rms']:.1f} %)"
        ax.plot(t * np.sqrt(2 * g / L), front / L, lw=1.5, label=label)
    ax.set_xlabel("T = t sqrt(2g/L)")
    ax.set_ylabel("Z = z/L")
    ax.set_xlim(0, 3.5)
    ax.set_ylim(1, 4.2)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
