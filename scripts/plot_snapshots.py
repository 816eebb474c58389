#!/usr/bin/python3
"""Particle snapshots of a 2D run coloured by pressure (the paper's Fig. 7/8 style).

usage: scripts/plot_snapshots.py RUN_DIR OUT.png [T1 T2 ...]   (default times 0.2 0.4 0.6 0.8 s)
"""
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    run_dir, out = argv[1], argv[2]
    times = [float(t) for t in argv[3:]] or [0.2, 0.4, 0.6, 0.8]
    f = h5py.File(os.path.join(run_dir, "particles.h5"), "r")
    frames = f["frames"]
    keys = sorted(frames.keys())
    frame_times = np.array([frames[k].attrs["time"] for k in keys])
    fig, axes = plt.subplots(1, len(times), figsize=(3.2 * len(times), 3.6), squeeze=False)
    vmax = 1000 * 9.8 * 0.4
    for ax, t in zip(axes[0], times):
        k = keys[int(np.argmin(abs(frame_times - t)))]
        g = frames[k]
        pos, p, kind = g["position"][:], g["pressure"][:], g["kind"][:]
        solid = kind != 0
        ax.scatter(pos[solid, 0], pos[solid, 1], s=0.3, c="0.6")
        sc = ax.scatter(pos[~solid, 0], pos[~solid, 1], s=0.8, c=p[~solid], cmap="jet", vmin=0, vmax=vmax)
        ax.set_title(f"t = {g.attrs['time']:.3f} s", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-0.04, 0.84)
        ax.set_ylim(-0.04, 0.6)
        ax.tick_params(labelsize=7)
    fig.colorbar(sc, ax=axes[0].tolist(), shrink=0.8, label="pressure [Pa]")
    fig.savefig(out, dpi=120, bbox_inches="tight")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
