#!/usr/bin/python3
"""make bench-accuracy: run time against error on the dam break (docs/benchmarks.md).

For each method (the paper's standard MPS, ringflow's default MPS, the tuned SPH case) the 2D dam
break runs to t = 0.35 s at l0 = 16, 8, 4 and 2 mm, and the 3D dam break (its standard-MPS and
SPH cases) at l0 = 16 and 8 mm, through `ringflow sweep` (one point at a time on every core, so
that wall times are comparable). Resumable: a point whose folder holds a summary.json, or whose
row is in the stored bench/results/accuracy.csv, is not run again (delete the row or the file to
rerun it). From the points it writes bench/results/accuracy.csv, the log-log plot
docs/figures/bench_accuracy_pareto.png (front error against wall time, one line per method) and
the section of docs/benchmarks.md between the bench-accuracy markers.

Usage: scripts/bench_accuracy.py [--out DIR] [--report-only]
"""
import argparse
import csv
import json
import subprocess
import sys
from pathlib import Path

from bench_common import machine_stamp, write_csv

ROOT = Path(__file__).resolve().parent.parent
SPACINGS_2D = [0.016, 0.008, 0.004, 0.002]
SPACINGS_3D = [0.016, 0.008]
METHODS = [  # (label, case, spacings [m])
    ("standard MPS", "cases/dam_break_2d_standard.toml", SPACINGS_2D),
    ("default MPS", "cases/dam_break_2d.toml", SPACINGS_2D),
    ("SPH", "cases/dam_break_2d_sph.toml", SPACINGS_2D),
    ("3D standard MPS", "cases/dam_break_3d.toml", SPACINGS_3D),
    ("3D SPH", "cases/dam_break_3d_sph.toml", SPACINGS_3D),
]
END_TIME = 0.35
BEGIN, END = "<!-- bench-accuracy:begin (scripts/bench_accuracy.py writes this section) -->", "<!-- bench-accuracy:end -->"


def slug(label):
    return label.lower().replace(" ", "_")


def run_sweeps(out, binary, stored):
    for label, case, spacings in METHODS:
        spacings = [s for s in spacings if (label, s) not in stored]
        if not spacings:
            continue
        values = "[" + ", ".join(f"{s:g}" for s in spacings) + "]"
        cmd = [str(binary), "sweep", str(ROOT / case), "--vary", f"simulation.spacing={values}",
               "--set", f"simulation.end_time={END_TIME}", "--set", "simulation.output_interval=0.05",
               "--jobs", "1", "--no-plots", "--quiet", "--out", str(out / slug(label))]
        print("bench-accuracy:", label, flush=True)
        # The points of this sweep are measured now, by this build: their stamp (docs/benchmarks.md).
        (out / slug(label)).mkdir(parents=True, exist_ok=True)
        for s in spacings:
            (out / slug(label) / f"measured_{s:g}.txt").write_text(machine_stamp() + "\n")
        code = subprocess.call(cmd)
        if code not in (0, 4):
            sys.exit(f"bench-accuracy: the sweep for {label} failed (exit {code})")


def stored_rows(path):
    """The rows of an earlier accuracy.csv by (method, spacing): the stored results stand for runs
    whose folders are gone (the folders are not kept in the repository)."""
    if not path.exists():
        return {}
    numbers = ("spacing_m", "wall_time_s", "particle_steps_per_s", "front_rms", "front_max", "front_rms_shifted",
               "front_max_shifted", "front_third_rms_shifted", "pressure_noise")
    out = {}
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            for k in numbers:
                r[k] = float(r[k]) if r.get(k) not in (None, "") else None
            for k in ("particles", "fluid", "steps", "threads"):
                r[k] = int(r[k]) if r.get(k) not in (None, "") else None
            out[(r["method"], r["spacing_m"])] = r
    return out


def rows_from(out, stored):
    rows = []
    for label, case, spacings in METHODS:
        for s in spacings:
            folder = out / slug(label) / f"simulation.spacing={s:g}"
            summary = folder / "summary.json"
            if not summary.exists():
                if (label, s) in stored:
                    rows.append(stored[(label, s)])
                continue
            j = json.loads(summary.read_text())
            v = j.get("validation", {})
            p = j["particles"]
            noise = v.get("pressure:left_wall_bottom", {}).get("noise")
            stamp = out / slug(label) / f"measured_{s:g}.txt"
            rows.append({
                "measured": stamp.read_text().strip() if stamp.exists() else stored.get((label, s), {}).get("measured", ""),
                "method": label, "case": case, "kernel": j["kernel"], "spacing_m": s,
                "particles": p["fluid"] + p["wall"] + p["dummy"], "fluid": p["fluid"], "steps": j["steps"],
                "status": j["status"], "wall_time_s": j["wall_time_s"], "particle_steps_per_s": j["particle_steps_per_s"],
                "threads": j.get("threads", {}).get("most"),
                "front_rms": v.get("martin_moyce_rms"), "front_max": v.get("martin_moyce_max"),
                "front_rms_shifted": v.get("martin_moyce_rms_shift_0.175"),
                "front_max_shifted": v.get("martin_moyce_max_shift_0.175"),
                "front_third_rms_shifted": v.get("martin_moyce_third_rms_shift_0.175"),
                "pressure_noise": noise,
            })
    return rows


def plot(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, key, title in ((axes[0], "front_rms", "raw"), (axes[1], "front_rms_shifted", "shifted +0.175")):
        for label, _, _ in METHODS:
            pts = sorted((r["wall_time_s"], r[key], r["spacing_m"]) for r in rows
                         if r["method"] == label and r[key] is not None and r["status"] == "ok")
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [100 * p[1] for p in pts], "o-", label=label)
            for t, e, s in pts:
                ax.annotate(f"{1000 * s:g} mm", (t, 100 * e), textcoords="offset points", xytext=(4, 4), fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time to t = 0.35 s [s]")
        ax.set_ylabel("surge-front RMS error [%]")
        ax.set_title(f"Dam break vs Martin & Moyce ({title})")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)


def fastest_for(rows, key, target):
    """The method and spacing that reach an error <= target in the least wall time."""
    ok = [r for r in rows if r["status"] == "ok" and r[key] is not None and r[key] <= target]
    return min(ok, key=lambda r: r["wall_time_s"]) if ok else None


def pct(x):
    return "" if x is None else f"{100 * x:.1f}"


def section(rows):
    stamps = []
    for r in rows:
        if (r.get("measured") or "earlier, commit not recorded") not in stamps:
            stamps.append(r.get("measured") or "earlier, commit not recorded")
    lines = [BEGIN, "", f"Measured {'; '.join(stamps)} (each row's in bench/results/accuracy.csv). Every run to t = 0.35 s with all cores (`--jobs 1`); the",
             "front error is over the table's points up to t ≈ 0.31 s (docs/validation.md: the definitions),",
             "the pressure noise is the RMS of the left wall's bottom probe about its moving average, / ρgH.", "",
             "| method | kernel | l0 [mm] | particles | steps | wall [s] | particle-steps/s | front RMS / max [%] | shifted RMS / max [%] | pressure noise |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        status = "" if r["status"] == "ok" else f" ({r['status']})"
        lines.append(f"| {r['method']}{status} | {r['kernel']} | {1000 * r['spacing_m']:g} | {r['particles']:,} | {r['steps']:,} | "
                     f"{r['wall_time_s']:.1f} | {r['particle_steps_per_s']:.3g} | {pct(r['front_rms'])} / {pct(r['front_max'])} | "
                     f"{pct(r['front_rms_shifted'])} / {pct(r['front_max_shifted'])} | "
                     f"{'' if r['pressure_noise'] is None else format(r['pressure_noise'], '.3f')} |")
    lines += ["", "![front error against wall time](figures/bench_accuracy_pareto.png)", "",
              "Which method gives a given error fastest (the Pareto front of the plot):", ""]
    for key, name in (("front_rms", "raw"), ("front_rms_shifted", "shifted")):
        for target in (0.15, 0.10, 0.05, 0.03):
            best = fastest_for(rows, key, target)
            if best:
                lines.append(f"- {name} front RMS ≤ {100 * target:g} %: {best['method']} at l0 = {1000 * best['spacing_m']:g} mm, "
                             f"{best['wall_time_s']:.1f} s ({pct(best[key])} %)")
            else:
                lines.append(f"- {name} front RMS ≤ {100 * target:g} %: no run reaches it")
    for target in (0.10, 0.05, 0.03):
        best = fastest_for(rows, "pressure_noise", target)
        lines.append(f"- wall-pressure noise ≤ {target:g}: " + (f"{best['method']} at l0 = {1000 * best['spacing_m']:g} mm, "
                     f"{best['wall_time_s']:.1f} s ({best['pressure_noise']:.3f})" if best else "no run reaches it"))
    lines += pump_section(pump_rows())
    lines += ["", END]
    return "\n".join(lines)


PUMP_CSV = ROOT / "bench" / "results" / "pump_spacing.csv"
PUMP_STUDY = ROOT / "out" / "study_pump"
PUMP_FIELDS = ["spacing_m", "particles", "status", "steps", "wall_time_s", "ring_fraction", "ring_inner_radius_m",
               "ring_offset_m", "cell_volume_min_m2", "cell_volume_max_m2", "torque_nm_per_m", "power_number", "source"]


def pump_rows():
    """The pump's spacing study at 2400 rpm (make study-pump: the speed sweep's 1.5 and 1.25 mm points
    and the 1.0 mm sweep). From the study's sweep.csv files when they are here (then they replace
    the stored bench/results/pump_spacing.csv), else from the stored file."""
    found = []
    for name, source in (("speed", "make study-pump: speed sweep at 2400 rpm"), ("spacing_fine", "make study-pump: spacing_fine sweep")):
        path = PUMP_STUDY / name / "sweep.csv"
        if not path.exists():
            continue
        with open(path, newline="") as f:
            for r in csv.DictReader(f):
                if "pump.rpm" in r and float(r["pump.rpm"]) != 2400.0:
                    continue
                found.append({"spacing_m": float(r["simulation.spacing"]), "particles": r.get("particles", ""),
                              "status": r["status"], "steps": r["steps"], "wall_time_s": r["wall_time_s"],
                              "ring_fraction": r["ring_fraction"], "ring_inner_radius_m": r["ring_inner_radius"],
                              "ring_offset_m": r["ring_offset"], "cell_volume_min_m2": r["cell_volume_min"],
                              "cell_volume_max_m2": r["cell_volume_max"], "torque_nm_per_m": r["torque"],
                              "power_number": r["power_number"], "source": source})
    if len(found) >= 3:
        found.sort(key=lambda r: -r["spacing_m"])
        with open(PUMP_CSV, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=PUMP_FIELDS)
            w.writeheader()
            w.writerows(found)
    if not PUMP_CSV.exists():
        return []
    with open(PUMP_CSV, newline="") as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in PUMP_FIELDS:
            if k not in ("status", "source") and r.get(k) not in (None, ""):
                r[k] = float(r[k])
    return sorted(rows, key=lambda r: -r["spacing_m"])


def pump_section(rows):
    """The ring measures at three spacings, and each one's difference from the finest run (the
    pump has no experiment to compare with: the finest spacing stands for the converged value)."""
    if len(rows) < 2:
        return ["", "The pump's spacing study is not here: `make study-pump` runs it (docs/pump.md)."]
    finest = rows[-1]
    lines = ["", "The pump's ring measures at three spacings (the 2D cut, `cases/liquid_ring_pump_2d.toml`, 2400 rpm, "
             "to 0.4 s, the measures averaged over 0.3–0.4 s; from the spacing study of `make study-pump`, "
             "`bench/results/pump_spacing.csv`, docs/pump.md). The study ran three to five points at once on the "
             "2 cores, so each wall time is 2–3x that of a point alone. In brackets, the difference from the finest "
             "run (l0 = 1.0 mm):", "",
             "| l0 [mm] | particles | steps | wall [s] | ring fraction | inner radius [mm] | largest cell [mm²] | "
             "smallest cell [mm²] | torque [N m/m] |", "|---|---|---|---|---|---|---|---|---|"]

    def cell(r, key, scale, digits):
        v = r[key] * scale
        if r is finest:
            return f"{v:.{digits}f}"
        return f"{v:.{digits}f} ({100 * (r[key] - finest[key]) / abs(finest[key]):+.1f} %)"
    for r in rows:
        lines.append(f"| {1e3 * r['spacing_m']:g} | {int(r['particles']):,} | {int(r['steps']):,} | {r['wall_time_s']:.0f} | "
                     f"{cell(r, 'ring_fraction', 1, 3)} | {cell(r, 'ring_inner_radius_m', 1e3, 2)} | "
                     f"{cell(r, 'cell_volume_max_m2', 1e6, 0)} | {cell(r, 'cell_volume_min_m2', 1e6, 1)} | "
                     f"{cell(r, 'torque_nm_per_m', 1, 2)} |")
    return lines


def write_page(text):
    page = ROOT / "docs" / "benchmarks.md"
    old = page.read_text()
    if BEGIN in old and END in old:
        new = old[:old.index(BEGIN)] + text + old[old.index(END) + len(END):]
    else:
        new = old.rstrip() + "\n\n## Run time against error (`make bench-accuracy`)\n\n" + text + "\n"
    page.write_text(new)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "accuracy"))
    ap.add_argument("--report-only", action="store_true")
    ap.add_argument("--binary", default=str(ROOT / "build" / "ringflow"))
    a = ap.parse_args()
    out = Path(a.out)
    stored = stored_rows(ROOT / "bench" / "results" / "accuracy.csv")
    if not a.report_only:
        run_sweeps(out, a.binary, stored)
    rows = rows_from(out, stored)
    if not rows:
        sys.exit("bench-accuracy: no finished runs in " + str(out))
    write_csv(rows, ROOT / "bench" / "results" / "accuracy.csv")
    plot(rows, ROOT / "docs" / "figures" / "bench_accuracy_pareto.png")
    write_page(section(rows))
    print("bench-accuracy: bench/results/accuracy.csv, docs/figures/bench_accuracy_pareto.png, docs/benchmarks.md")


if __name__ == "__main__":
    main()
