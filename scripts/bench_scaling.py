#!/usr/bin/python3
"""make bench-scaling: wall time per step against particle count and threads (docs/benchmarks.md).

The 2D dam break (default MPS and the tuned SPH case) at l0 = 16, 8, 4 and 2 mm, and the 3D dam
break (its MPS and SPH cases) at l0 = 32, 16 and 8 mm, each at 1 and 2 threads (`--threads`,
fixed), run for the first part of the collapse (0.05 s in 2D, 0.02 s in 3D) with no frames in
between. The time per step is the time loop's (summary.json `timing.time_loop_s` / `steps`): the
setup and the output are not in it. The memory per particle is the slope of the peak resident
memory (`peak_memory_bytes`) against the particle count between a case's smallest and largest
run (the executable and its libraries are the intercept). Every point is kept in
bench/results/scaling/ (resumable: a finished point is not run again; --repeat K runs K rounds,
the threads alternating within each, and the table keeps each point's median); it writes
bench/results/scaling.csv, docs/figures/bench_scaling.png and the section of docs/benchmarks.md
between the bench-scaling markers.

Usage: scripts/bench_scaling.py [--out DIR] [--repeat K] [--report-only]
"""
import argparse
import json
import math
import statistics
import subprocess
import sys
from pathlib import Path

from bench_common import machine_stamp, write_csv

ROOT = Path(__file__).resolve().parent.parent
CASES = [  # (label, case, dimension, spacings [m], end time [s], extra --set)
    ("2D MPS", "cases/dam_break_2d.toml", 2, [0.016, 0.008, 0.004, 0.002], 0.05, []),
    ("2D SPH", "cases/dam_break_2d_sph.toml", 2, [0.016, 0.008, 0.004, 0.002], 0.05, []),
    ("3D MPS", "cases/dam_break_3d.toml", 3, [0.032, 0.016, 0.008], 0.02, []),
    ("3D SPH", "cases/dam_break_3d_sph.toml", 3, [0.032, 0.016, 0.008], 0.02, []),
]
THREADS = [1, 2]
BEGIN, END = "<!-- bench-scaling:begin (scripts/bench_scaling.py writes this section) -->", "<!-- bench-scaling:end -->"


def slug(label):
    return label.lower().replace(" ", "_")


def point_dir(out, label, spacing, threads, round_):
    return out / slug(label) / f"l0={spacing:g}_threads={threads}_round={round_}"


def run_points(out, binary, repeat):
    for round_ in range(repeat):
        for label, case, _, spacings, end, extra in CASES:
            for s in spacings:
                # The two thread counts back to back: a drift of the machine's load hits both.
                for t in (THREADS if round_ % 2 == 0 else THREADS[::-1]):
                    folder = point_dir(out, label, s, t, round_)
                    if (folder / "summary.json").exists():
                        continue
                    cmd = [str(binary), "run", str(ROOT / case), "--out", str(folder), "--threads", str(t), "--quiet",
                           "--checkpoint-interval", "0", "--set", f"simulation.spacing={s:g}",
                           "--set", f"simulation.end_time={end:g}", "--set", "simulation.output_interval=0"]
                    for e in extra:
                        cmd += ["--set", e]
                    print(f"bench-scaling: round {round_ + 1}/{repeat}, {label}, l0 = {1e3 * s:g} mm, {t} thread(s)",
                          flush=True)
                    folder.mkdir(parents=True, exist_ok=True)
                    (folder / "measured.txt").write_text(machine_stamp() + "\n")  # this build, now
                    code = subprocess.call(cmd)
                    if code != 0:
                        sys.exit(f"bench-scaling: {label} at l0 = {s:g} m, {t} thread(s) failed (exit {code})")


def rows_from(out):
    rows = []
    for label, case, dim, spacings, end, _ in CASES:
        for s in spacings:
            for t in THREADS:
                per_step, memory, summaries = [], [], []
                round_ = 0
                while (point_dir(out, label, s, t, round_) / "summary.json").exists():
                    j = json.loads((point_dir(out, label, s, t, round_) / "summary.json").read_text())
                    if j["status"] == "ok" and j["steps"] > 0:
                        per_step.append(j["timing"]["time_loop_s"] / j["steps"])
                        memory.append(j.get("peak_memory_bytes"))
                        summaries.append(j)
                    round_ += 1
                if not summaries:
                    continue
                j = summaries[0]
                p = j["particles"]
                n = p["fluid"] + p["wall"] + p["dummy"]
                ms = 1e3 * statistics.median(per_step)
                rows.append({
                    "case": label, "scene": case, "dimension": dim, "spacing_m": s, "threads": t,
                    "particles": n, "fluid": p["fluid"], "steps": j["steps"], "runs": len(per_step),
                    "ms_per_step": ms, "ms_per_step_min": 1e3 * min(per_step), "ms_per_step_max": 1e3 * max(per_step),
                    "ns_per_particle_step": 1e6 * ms / n, "ns_per_fluid_particle_step": 1e6 * ms / p["fluid"],
                    "cg_iterations": j.get("pressure_solver", {}).get("mean_iterations"),
                    "peak_memory_mb": statistics.median(m for m in memory if m) / 1e6 if any(memory) else None,
                })
    return rows


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(7.0, 4.8))
    colours = {"2D MPS": "tab:blue", "2D SPH": "tab:orange", "3D MPS": "tab:green", "3D SPH": "tab:red"}
    for label, *_ in CASES:
        for t in THREADS:
            pts = sorted((r["particles"], r["ms_per_step"]) for r in rows if r["case"] == label and r["threads"] == t)
            if not pts:
                continue
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], "-o" if t == 1 else "--s", color=colours[label],
                      label=f"{label}, {t} thread{'s' if t > 1 else ''}", markersize=4)
    xs = [r["particles"] for r in rows]
    if xs:
        lo, hi = min(xs), max(xs)
        ref = min(r["ms_per_step"] / r["particles"] for r in rows)
        ax.loglog([lo, hi], [ref * lo, ref * hi], ":", color="grey", label="time ∝ particles")
    ax.set_xlabel("particles (fluid + wall + dummy)")
    ax.set_ylabel("wall time per step [ms]")
    ax.set_title("Time per step against size and threads (dam break, 2-core machine)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def memory_per_particle(rows, label):
    pts = sorted((r["particles"], r["peak_memory_mb"]) for r in rows
                 if r["case"] == label and r["threads"] == 1 and r["peak_memory_mb"])
    if len(pts) < 2 or pts[-1][0] == pts[0][0]:
        return None
    (n0, m0), (n1, m1) = pts[0], pts[-1]
    return 1e6 * (m1 - m0) / (n1 - n0)


def section(rows, stamp):
    lines = [BEGIN, "", stamp, "",
             "| case | l0 [mm] | particles (fluid) | ms per step, 1 thread | ms per step, 2 threads | speed-up | "
             "ns per particle-step / per fluid particle-step (1 thread) | CG iterations per step | peak memory [MB] |",
             "|---|---|---|---|---|---|---|---|---|"]
    for label, _, _, spacings, _, _ in CASES:
        for s in spacings:
            one = next((r for r in rows if r["case"] == label and r["spacing_m"] == s and r["threads"] == 1), None)
            two = next((r for r in rows if r["case"] == label and r["spacing_m"] == s and r["threads"] == 2), None)
            if not one or not two:
                continue

            def timed(r):
                if r["runs"] > 1:
                    return f"{r['ms_per_step']:.3g} ({r['ms_per_step_min']:.3g}–{r['ms_per_step_max']:.3g})"
                return f"{r['ms_per_step']:.3g}"
            cg = f"{one['cg_iterations']:.0f}" if one["cg_iterations"] is not None else "–"
            lines.append(f"| {label} | {1e3 * s:g} | {one['particles']:,} ({one['fluid']:,}) | {timed(one)} | {timed(two)} | "
                         f"{one['ms_per_step'] / two['ms_per_step']:.2f}x | {one['ns_per_particle_step']:.0f} / "
                         f"{one['ns_per_fluid_particle_step']:.0f} | {cg} | {one['peak_memory_mb']:.0f} |")
    lines += ["", "![time per step against particles](figures/bench_scaling.png)", ""]
    lines.append("Growth of the time per step with size (1 thread, smallest to largest run) and the memory per "
                 "particle (slope of the peak memory, 1 thread):")
    lines.append("")
    for label, *_ in CASES:
        pts = sorted((r["particles"], r["ms_per_step"]) for r in rows if r["case"] == label and r["threads"] == 1)
        if len(pts) < 2:
            continue
        exponent = math.log(pts[-1][1] / pts[0][1]) / math.log(pts[-1][0] / pts[0][0])
        mem = memory_per_particle(rows, label)
        lines.append(f"- {label}: {pts[0][0]:,} → {pts[-1][0]:,} particles ({pts[-1][0] / pts[0][0]:.0f}x), time per step "
                     f"x{pts[-1][1] / pts[0][1]:.0f} (∝ N^{exponent:.2f})" +
                     (f"; {mem:.0f} bytes per particle" if mem is not None else ""))
    lines += ["", END]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "scaling"))
    ap.add_argument("--binary", default=str(ROOT / "build" / "ringflow"))
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--report-only", action="store_true")
    a = ap.parse_args()
    out = Path(a.out)
    if not a.report_only:
        run_points(out, Path(a.binary), a.repeat)
    rows = rows_from(out)
    if not rows:
        sys.exit(f"bench-scaling: no finished point under {out}")
    write_csv(rows, ROOT / "bench" / "results" / "scaling.csv")
    plot(rows, ROOT / "docs" / "figures" / "bench_scaling.png")
    stamps = sorted({(p.read_text().strip() if p.exists() else "earlier, commit not recorded")
                     for p in (d / "measured.txt" for d in out.glob("*/l0=*"))})
    stamp = (f"Measured {'; '.join(stamps)}, `--threads` fixed; the time per step is the time loop's over the run (0.05 s in 2D, 0.02 s in 3D), "
             f"the median of the rounds with its range.")
    doc = ROOT / "docs" / "benchmarks.md"
    text = doc.read_text()
    block = section(rows, stamp)
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + block + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    doc.write_text(text)
    print(f"bench-scaling: {len(rows)} points; bench/results/scaling.csv, docs/figures/bench_scaling.png, docs/benchmarks.md")


if __name__ == "__main__":
    main()
