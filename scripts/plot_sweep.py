#!/usr/bin/python3
"""Plots of a ringflow sweep (called by `ringflow sweep` at its end): one PNG per varied key,
DIR/plot_<key>.png, the sweep's measures against that key, one line per combination of the other
keys. A speed key (ending in rpm) is drawn on log axes with the fitted torque exponent.

usage: plot_sweep.py SWEEP_DIR
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

# Measures drawn when a point has them (column, axis label, scale to the unit shown).
MEASURES = [
    ("ring_fraction", "ring fraction", 1.0),
    ("ring_offset", "ring offset [mm]", 1e3),
    ("cell_volume_range", "gas-cell range [mm² or cm³]", None),
    ("torque", "torque [N m(/m)]", 1.0),
    ("power", "power [W(/m)]", 1.0),
    ("power_number", "power number", 1.0),
    ("front_third_rms_shifted", "front RMS error (shifted)", 1.0),
    ("front_rms", "front RMS error (raw)", 1.0),
    ("wall_time_s", "wall time [s]", 1.0),
]

META = {"point", "status", "exit_code", "message", "folder"}


def number(text):
    try:
        v = float(text)
        return v if math.isfinite(v) else None
    except (TypeError, ValueError):
        return None


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = sys.argv[1]
    with open(os.path.join(folder, "sweep.csv"), newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
        columns = reader.fieldnames
    varied = columns[1:columns.index("status")]
    for key in varied:
        others = [k for k in varied if k != key]
        measures = [m for m in MEASURES if any(number(r.get(m[0])) is not None for r in rows)]
        if not measures:
            continue
        log_axes = key.endswith("rpm")
        # A key with words for values (a kernel, a method) is drawn at evenly spaced positions.
        categories = sorted({r[key] for r in rows}, key=lambda v: [r[key] for r in rows].index(v))
        categorical = any(number(v) is None for v in categories)
        position = (lambda v: float(categories.index(v))) if categorical else number
        fig, axes = plt.subplots(len(measures), 1, figsize=(6.4, 2.2 * len(measures)), sharex=True, squeeze=False)
        groups = {}
        for r in rows:
            groups.setdefault(tuple(r[k] for k in others), []).append(r)
        for ax, (column, label, scale) in zip(axes[:, 0], measures):
            if scale is None:  # gas-cell volumes: mm² per metre in 2D, cm³ in 3D
                scale = 1e6
            for group, members in groups.items():
                pts = [(position(r[key]), number(r[column])) for r in members if r["status"] == "ok"]
                pts = sorted((x, y * scale) for x, y in pts if x is not None and y is not None)
                failed = [position(r[key]) for r in members if r["status"] != "ok" and position(r[key]) is not None]
                name = ", ".join(f"{k}={v}" for k, v in zip(others, group)) or None
                if column == "torque" and log_axes and len(pts) >= 2 and all(y != 0 and x > 0 for x, y in pts):
                    xs = [math.log(x) for x, _ in pts]
                    ys = [math.log(abs(y)) for _, y in pts]
                    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
                    slope = sum((a - mx) * (b - my) for a, b in zip(xs, ys)) / sum((a - mx) ** 2 for a in xs)
                    name = (name + ": " if name else "") + f"|torque| ∝ rpm^{slope:.2f}"
                    pts = [(x, abs(y)) for x, y in pts]
                if pts:
                    ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=name)
                for x in failed:
                    ax.axvline(x, color="r", lw=0.8, ls=":")
            ax.set_ylabel(label if not (column == "torque" and log_axes) else "|torque|")
            if categorical:
                ax.set_xticks(range(len(categories)), categories)
            elif log_axes:
                ax.set_xscale("log")
                if column in ("torque", "power"):
                    ax.set_yscale("log")
            ax.grid(True, alpha=0.3)
            if any(ax.get_legend_handles_labels()[1]):
                ax.legend(fontsize=7)
        axes[-1, 0].set_xlabel(key + ("  (red dotted: failed points)" if any(r["status"] != "ok" for r in rows) else ""))
        fig.suptitle(f"{os.path.basename(os.path.normpath(folder))}: against {key}", fontsize=10)
        fig.tight_layout()
        safe = "".join(c if c.isalnum() or c in "._-" else "_" for c in key)
        out = os.path.join(folder, f"plot_{safe}.png")
        fig.savefig(out, dpi=110)
        plt.close(fig)
        print(out)


if __name__ == "__main__":
    main()
