#!/usr/bin/python3
"""The pump design studies on the 2D cut (`make study-pump`), with `ringflow sweep`:

1. blade count 6, 8, 10, 12, 16;
2. eccentricity 0, 3, 6, 9 mm (9 mm leaves the 3 mm = 2 l0 tip gap the pump issue requires);
3. speed 600 ... 3000 rpm at l0 = 1.5 and 1.25 mm (one grid sweep): torque against rpm, exponent;
4. spacing 1.5, 1.25, 1.0 mm at 2400 rpm (the 2400 rpm points of 3, and a sweep at 1.0 mm).

Every sweep is resumable: run the command again and only the unfinished points run. The page
section between the study-pump markers in docs/pump.md and the figures docs/figures/pump_study_*.png
are rebuilt from the sweeps' sweep.csv files.

usage: scripts/study_pump.py [--report-only] [--out DIR] [--jobs N]
  --report-only: rebuild the section and figures from the sweeps in DIR (default out/study_pump)
  --jobs: points at once (default 2, one thread each on a 2-core machine)
"""
import csv
import math
import os
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
BINARY = os.path.join(ROOT, "build", "ringflow")
CASE = os.path.join(ROOT, "cases", "liquid_ring_pump_2d.toml")
DOC = os.path.join(ROOT, "docs", "pump.md")
FIG = os.path.join(ROOT, "docs", "figures")
BEGIN, END = "<!-- study-pump:begin (scripts/study_pump.py writes this section) -->", "<!-- study-pump:end -->"
OUT = sys.argv[sys.argv.index("--out") + 1] if "--out" in sys.argv else os.path.join(ROOT, "out", "study_pump")
JOBS = sys.argv[sys.argv.index("--jobs") + 1] if "--jobs" in sys.argv else "2"

SWEEPS = [
    ("blades", ["--vary", "pump.blades=[6, 8, 10, 12, 16]"]),
    ("eccentricity", ["--vary", "pump.eccentricity=[0.0, 0.003, 0.006, 0.009]"]),
    ("speed", ["--vary", "simulation.spacing=[0.0015, 0.00125]", "--vary", "pump.rpm=[600, 1200, 1800, 2400, 3000]"]),
    ("spacing_fine", ["--vary", "simulation.spacing=[0.001]"]),
]


def run_sweeps():
    for name, vary in SWEEPS:
        command = [BINARY, "sweep", CASE, *vary, "--jobs", JOBS, "--out", os.path.join(OUT, name)]
        print("+", " ".join(command), flush=True)
        code = subprocess.call(command)
        if code not in (0, 4):
            sys.exit(f"study-pump: the {name} sweep ended with exit {code}; run the command again to resume")


def read(name):
    path = os.path.join(OUT, name, "sweep.csv")
    if not os.path.exists(path):
        print(f"study-pump: {path} is missing: that study has not finished; its section stays empty")
        return []
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k, v in list(r.items()):
            try:
                r[k] = float(v)
            except (TypeError, ValueError):
                pass
    return rows


def fmt(v, scale=1.0, digits=3):
    return "–" if not isinstance(v, float) else f"{v * scale:.{digits}g}"


def fit_exponent(xs, ys):
    lx = [math.log(x) for x in xs]
    ly = [math.log(abs(y)) for y in ys]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    slope = sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
    return slope, math.exp(my - slope * mx)


MEASURES = [("ring_fraction", "ring fraction", 1.0), ("ring_offset", "ring offset [mm]", 1e3),
            ("cell_volume_range", "gas-cell range [mm²]", 1e6),
            ("torque", "torque [N m/m]", 1.0), ("power", "power [W/m]", 1.0)]


def table(rows, key, key_label, key_scale=1.0, blades=None):
    """One row per point. The swept gas per revolution is the cell range times the blade count (each
    cell grows from its smallest to its largest once a turn): the pump's displacement per metre."""
    head = (f"| {key_label} | status | ring fraction | inner radius [mm] | offset [mm] | smallest / largest cell [mm²] "
            "| cell range [mm²] | swept per rev [mm²] | torque [N m/m] | power [W/m] | power number | steps | wall [s] |")
    lines = [head, "|" + "|".join(["---"] * (head.count("|") - 1)) + "|"]
    for r in rows:
        n = r[key] if blades is None else blades
        swept = r["cell_volume_range"] * n if isinstance(r["cell_volume_range"], float) else None
        lines.append(f"| {fmt(r[key], key_scale, 4)} | {r['status']} | {fmt(r['ring_fraction'])} | "
                     f"{fmt(r['ring_inner_radius'], 1e3, 4)} | {fmt(r['ring_offset'], 1e3)} | "
                     f"{fmt(r['cell_volume_min'], 1e6)} / {fmt(r['cell_volume_max'], 1e6)} | "
                     f"{fmt(r['cell_volume_range'], 1e6)} | {fmt(swept, 1e6, 4)} | {fmt(r['torque'])} | "
                     f"{fmt(r['power'], 1, 4)} | {fmt(r['power_number'])} | {fmt(r['steps'], 1, 6)} | "
                     f"{fmt(r['wall_time_s'], 1, 4)} |")
    return lines


def figure(rows, key, xlabel, file, xscale=1.0, title="", blades=None):
    ok = [r for r in rows if r["status"] == "ok"]
    for r in ok:  # the swept gas per revolution, as in the tables
        n = r[key] if blades is None else blades
        r["swept"] = r["cell_volume_range"] * n if isinstance(r["cell_volume_range"], float) else None
    measures = MEASURES[:3] + [("swept", "swept per revolution [mm²]", 1e6)] + MEASURES[3:]
    fig, axes = plt.subplots(1, len(measures), figsize=(18, 3.0))
    for ax, (col, label, scale) in zip(axes, measures):
        xs = [r[key] * xscale for r in ok if isinstance(r[col], float)]
        ys = [r[col] * scale for r in ok if isinstance(r[col], float)]
        ax.plot(xs, ys, "o-")
        ax.set_xlabel(xlabel)
        ax.set_title(label, fontsize=9)
        ax.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, file), dpi=100)
    plt.close(fig)


def speed_figure(speed, file):
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    fits = {}
    for l0, style in ((0.0015, "o-"), (0.00125, "s--")):
        pts = sorted((r["pump.rpm"], r["torque"], r["reynolds"]) for r in speed
                     if r["status"] == "ok" and abs(r["simulation.spacing"] - l0) < 1e-9)
        if len(pts) < 2:
            continue
        slope, c = fit_exponent([p[0] for p in pts], [p[1] for p in pts])
        fits[l0] = (slope, pts)
        a.loglog([p[0] for p in pts], [abs(p[1]) for p in pts], style, label=f"l0 = {l0 * 1e3:g} mm: |T| ∝ rpm^{slope:.2f}")
        a.loglog([p[0] for p in pts], [c * p[0] ** slope for p in pts], ":", color="0.5")
        b.semilogx([p[2] for p in pts], [abs(p[1]) / (p[0] / 60) ** 2 for p in pts], style, label=f"l0 = {l0 * 1e3:g} mm")
    rpm = [600, 3000]
    ref = fits.get(0.0015)
    if ref:
        t0 = abs(ref[1][0][1])
        a.loglog(rpm, [t0 * (x / rpm[0]) ** 2 for x in rpm], "k-", lw=0.6, label="∝ rpm² (form drag)")
        a.loglog(rpm, [t0 * (x / rpm[0]) for x in rpm], "k--", lw=0.6, label="∝ rpm (laminar friction)")
    a.set_xlabel("impeller speed [rpm]")
    a.set_ylabel("|torque| [N m/m]")
    a.legend(fontsize=8)
    a.grid(True, which="both", alpha=0.3)
    b.set_xlabel("Reynolds number n D² / ν")
    b.set_ylabel("|torque| / n² [N m s²/m]")
    b.grid(True, which="both", alpha=0.3)
    b.legend(fontsize=8)
    b.set_title("constant when torque ∝ rpm²", fontsize=9)
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, file), dpi=100)
    plt.close(fig)
    return fits


def report():
    blades, ecc, speed = read("blades"), read("eccentricity"), read("speed")
    fine = read("spacing_fine")
    spacing = sorted([r for r in speed if r["pump.rpm"] == 2400.0] + fine, key=lambda r: -r["simulation.spacing"])
    figure(blades, "pump.blades", "blades", "pump_study_blades.png", title="2D cut, 2400 rpm: blade count")
    figure(ecc, "pump.eccentricity", "eccentricity [mm]", "pump_study_eccentricity.png", 1e3,
           "2D cut, 2400 rpm: eccentricity (tip gap 12 mm - e)", blades=12)
    figure(spacing, "simulation.spacing", "l0 [mm]", "pump_study_spacing.png", 1e3, "2D cut, 2400 rpm: spacing",
           blades=12)
    fits = speed_figure(speed, "pump_study_speed.png")

    def wall(rows):
        return sum(r["wall_time_s"] for r in rows if isinstance(r["wall_time_s"], float))

    out = [BEGIN, "", "Generated by `make study-pump` (`scripts/study_pump.py`) on " + time.strftime("%Y-%m-%d") +
           f" from the sweeps in `{os.path.relpath(OUT, ROOT) if OUT.startswith(ROOT) else OUT}`; the 2D cut "
           "(`cases/liquid_ring_pump_2d.toml`, 0.4 s) at every point, the measures averaged over the last quarter "
           "(0.3–0.4 s, 4 revolutions at 2400 rpm). Gas cells are areas per metre of depth [mm²].", "",
           "### Blade count", "", "![blade count](figures/pump_study_blades.png)", ""]
    out += table(blades, "pump.blades", "blades")
    out += ["", f"Points' wall time in all: {wall(blades) / 60:.0f} min (one thread per point).", "",
            "### Eccentricity", "", "![eccentricity](figures/pump_study_eccentricity.png)", ""]
    out += table(ecc, "pump.eccentricity", "eccentricity [mm]", 1e3, blades=12)
    out += ["", f"Points' wall time in all: {wall(ecc) / 60:.0f} min.", "", "### Speed", "",
            "![speed](figures/pump_study_speed.png)", ""]
    head = "| l0 [mm] | rpm | status | torque [N m/m] | power [W/m] | power number | Reynolds | ring fraction | steps | wall [s] |"
    out += [head, "|" + "|".join(["---"] * (head.count("|") - 1)) + "|"]
    for r in sorted(speed, key=lambda r: (-r["simulation.spacing"], r["pump.rpm"])):
        out.append(f"| {fmt(r['simulation.spacing'], 1e3)} | {fmt(r['pump.rpm'], 1, 4)} | {r['status']} | "
                   f"{fmt(r['torque'])} | {fmt(r['power'], 1, 4)} | {fmt(r['power_number'])} | {fmt(r['reynolds'])} | "
                   f"{fmt(r['ring_fraction'])} | {fmt(r['steps'], 1, 6)} | {fmt(r['wall_time_s'], 1, 4)} |")
    out += [""]
    for l0, (slope, pts) in sorted(fits.items(), reverse=True):
        out.append(f"- l0 = {l0 * 1e3:g} mm: |torque| ∝ rpm^{slope:.2f} (least squares on log axes, "
                   f"{pts[0][0]:g}–{pts[-1][0]:g} rpm).")
    out += ["", f"Points' wall time in all: {wall(speed) / 60:.0f} min.", "", "### Spacing", "",
            "![spacing](figures/pump_study_spacing.png)", ""]
    out += table(spacing, "simulation.spacing", "l0 [mm]", 1e3, blades=12)
    out += ["", "Change of each measure from one spacing to the next (1.5 → 1.25 mm, 1.25 → 1.0 mm):", ""]
    head = "| measure | 1.5 → 1.25 mm | 1.25 → 1.0 mm |"
    out += [head, "|---|---|---|"]
    if len(spacing) == 3:
        for col, label, scale in [("ring_fraction", "ring fraction", 1.0), ("ring_inner_radius", "inner radius", 1.0),
                                  ("ring_offset", "offset", 1.0), ("cell_volume_min", "smallest cell", 1.0),
                                  ("cell_volume_max", "largest cell", 1.0), ("cell_volume_range", "cell range", 1.0),
                                  ("torque", "torque magnitude", 1.0), ("power_number", "power number", 1.0)]:
            v = [abs(r[col]) if isinstance(r[col], float) else r[col] for r in spacing]
            if all(isinstance(x, float) and x != 0 for x in v):
                out.append(f"| {label} | {100 * (v[1] - v[0]) / abs(v[0]):+.1f} % | {100 * (v[2] - v[1]) / abs(v[1]):+.1f} % |")
    out += ["", f"Points' wall time in all: {wall(fine) / 60:.0f} min for 1.0 mm (the others are in the speed sweep).",
            "", END]
    text = open(DOC).read()
    if BEGIN in text:
        text = text[:text.index(BEGIN)] + "\n".join(out) + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n## Design studies\n\n" + "\n".join(out) + "\n"
    open(DOC, "w").write(text)
    print("study-pump: wrote", DOC, "and docs/figures/pump_study_{blades,eccentricity,speed,spacing}.png")


if __name__ == "__main__":
    if "--report-only" not in sys.argv:
        run_sweeps()
    report()
