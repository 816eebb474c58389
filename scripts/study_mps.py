#!/usr/bin/python3
"""The stabilised-MPS study: every kernel x source term on the 2D dam break and the resting
column, written to docs/validation/mps.md with its figures (`make study-mps`).

usage: scripts/study_mps.py [--quick] [--report-only]
  --quick: shorter runs, for a smoke test; --report-only: rebuild the page from the runs in out/study_mps
"""
import json
import os
import subprocess
import sys
import time

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
BINARY = os.path.join(ROOT, "build", "ringflow")
OUT = os.path.join(ROOT, "out", "study_mps")
DOC = os.path.join(ROOT, "docs", "validation", "mps.md")
FIG = os.path.join(ROOT, "docs", "validation", "figures")

KERNELS = ["standard", "log", "hyperbolic", "cubic", "kondo"]
# (label, source, relaxation)
SOURCES = [("Eq. 10", "standard", 1.0), ("Eq. 10 x 0.2", "standard", 0.2), ("Eq. 11 (KK)", "kondo-koshizuka", 1.0)]


def run(case, kernel, source, relax, out, extra, report_only=False):
    if report_only:
        return json.load(open(os.path.join(out, "summary.json")))
    cmd = [BINARY, "run", os.path.join(ROOT, "cases", case), "--out", out, "--quiet", "--threads", "2",
           "--set", f"mps.kernel={kernel}", "--set", f"mps.source={source}",
           "--set", f"mps.source_relaxation={relax}"] + extra
    t0 = time.time()
    subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    summary = json.load(open(os.path.join(out, "summary.json")))
    summary["_elapsed"] = time.time() - t0
    return summary


def series(out, column):
    path = os.path.join(out, "timeseries.csv")
    header = open(path).readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return data[:, header.index("time")], data[:, header.index(column)]


def status_text(s):
    if s["status"] == "ok":
        return "ok"
    return f"{s['status']} at t = {s['simulated_time']:.3f} s"


def main(argv):
    quick = "--quick" in argv
    report_only = "--report-only" in argv
    os.makedirs(OUT, exist_ok=True)
    os.makedirs(FIG, exist_ok=True)
    dam_extra = ["--set", "simulation.end_time=0.4"] if quick else []
    hydro_extra = ["--set", "simulation.end_time=0.5"] if quick else []
    results = []
    for label, source, relax in SOURCES:
        for kernel in KERNELS:
            tag = f"{kernel}_{source}_{relax}"
            dam = run("dam_break_2d.toml", kernel, source, relax, os.path.join(OUT, "dam_" + tag), dam_extra, report_only)
            hydro = run("hydrostatic_2d.toml", kernel, source, relax, os.path.join(OUT, "hydro_" + tag), hydro_extra,
                        report_only)
            results.append((label, source, relax, kernel, tag, dam, hydro))
            print(f"{label:14s} {kernel:10s} dam {status_text(dam):22s} hydro {status_text(hydro)}", flush=True)

    # --- Figures: fronts (one panel per source), snapshots at t = 0.6 s.
    mm = [l.strip().split(",") for l in open(os.path.join(ROOT, "cases", "data",
          "martin_moyce_1952_surge_front_2d_n2-2_a2.25in_table.csv")) if not l.startswith("#")][1:]
    mm = np.array(mm, float)
    fig, axes = plt.subplots(1, len(SOURCES), figsize=(5 * len(SOURCES), 4.2), sharey=True)
    scale = np.sqrt(2 * 9.8 / 0.2)
    for ax, (label, source, relax) in zip(axes, SOURCES):
        ax.plot(mm[:, 0], mm[:, 1], "ko", label="Martin & Moyce 1952")
        for (lab, src, rel, kernel, tag, dam, hydro) in results:
            if (src, rel) != (source, relax):
                continue
            t, front = series(os.path.join(OUT, "dam_" + tag), "surge_front")
            ax.plot(t * scale, front / 0.2, lw=1.2, label=f"{kernel} ({status_text(dam)})")
        ax.set_title(f"source {label}")
        ax.set_xlabel("T = t sqrt(2g/L)")
        ax.set_xlim(0, 3.5)
        ax.set_ylim(1, 4.2)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_ylabel("Z = z/L")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, "mps_fronts.png"), dpi=110)

    t_snap = 0.2 if quick else 0.6
    fig, axes = plt.subplots(len(SOURCES), len(KERNELS), figsize=(3.0 * len(KERNELS), 2.4 * len(SOURCES)),
                             squeeze=False)
    for (lab, src, rel, kernel, tag, dam, hydro) in results:
        r = [i for i, s in enumerate(SOURCES) if (s[1], s[2]) == (src, rel)][0]
        c = KERNELS.index(kernel)
        ax = axes[r][c]
        with h5py.File(os.path.join(OUT, "dam_" + tag, "particles.h5"), "r") as f:
            keys = sorted(f["frames"].keys())
            times = np.array([f["frames"][k].attrs["time"] for k in keys])
            g = f["frames"][keys[int(np.argmin(abs(times - t_snap)))]]
            pos, p, kind = g["position"][:], g["pressure"][:], g["kind"][:]
            ft = g.attrs["time"]
        fl = kind == 0
        ax.scatter(pos[~fl, 0], pos[~fl, 1], s=0.2, c="0.6")
        sc = ax.scatter(pos[fl, 0], pos[fl, 1], s=0.5, c=p[fl], cmap="jet", vmin=0, vmax=4000)
        ax.set_title(f"{kernel}, {lab}, t = {ft:.2f} s", fontsize=7)
        ax.set_xlim(-0.04, 0.84)
        ax.set_ylim(-0.04, 0.5)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=5)
    fig.colorbar(sc, ax=[a for row in axes for a in row], shrink=0.6, label="pressure [Pa]")
    fig.savefig(os.path.join(FIG, "mps_snapshots.png"), dpi=110, bbox_inches="tight")

    # --- The page.
    lines = ["# Stabilised MPS: kernels x source terms", "",
             "Generated by `make study-mps` (`scripts/study_mps.py`" + (" --quick" if quick else "") + ") on "
             + time.strftime("%Y-%m-%d") + "; every figure below comes from these runs.", "",
             "Dam break: `cases/dam_break_2d.toml` (l0 = 0.008 m, 1,250 fluid particles), front error against "
             "Martin & Moyce (T with Z < 3.9), raw and with the +0.175 shift; pressure noise of the "
             "`left_wall_bottom` probe (RMS about a 0.05 s moving average over the second half, / rho g H). "
             "Resting column: `cases/hydrostatic_2d.toml` (25 x 50 particles, H = 0.4 m), probe at y = 0.02 m: "
             "mean error against rho g (H - y) and noise, both / rho g H. The standard source is run as printed "
             "(relaxation 1) and with the 0.2 relaxation of the dam-break case. A front error over fewer than "
             "the 14 tabulated points comes from a run that stopped early.", "",
             "| source | kernel | dam break | front RMS (max) | shifted RMS (max) | wall noise | wall time [s] | "
             "particle-steps/s | CG its | column | mean error | noise |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for (label, src, rel, kernel, tag, dam, hydro) in results:
        v = dam.get("validation", {})
        # A run that stopped early is compared only at the points it reached: say how many.
        points = v.get("martin_moyce_points", 0)
        front = (f"{100 * v['martin_moyce_rms']:.1f} % ({100 * v['martin_moyce_max']:.1f} %)"
                 + ("" if points == 14 else f", {points} pts") if points else "-")
        shifted = (f"{100 * v['martin_moyce_rms_shift_0.175']:.1f} % ({100 * v['martin_moyce_max_shift_0.175']:.1f} %)"
                   if "martin_moyce_rms" in v else "-")
        wall_noise = v.get("pressure:left_wall_bottom", {}).get("noise")
        hv = hydro.get("validation", {}).get("pressure:y0.02", {})
        lines.append(
            f"| {label} | {kernel} | {status_text(dam)} | {front} | {shifted} | "
            f"{'-' if wall_noise is None else f'{wall_noise:.3f}'} | {dam['wall_time_s']:.1f} | "
            f"{dam['particle_steps_per_s']:.3g} | {dam['pressure_solver']['mean_iterations']:.0f} | "
            f"{status_text(hydro)} | {hv.get('mean_error', float('nan')):+.3f} | {hv.get('noise', float('nan')):.3f} |")
    lines += ["", "Fronts (Fig. 9 of the paper):", "", "![fronts](figures/mps_fronts.png)", "",
              f"Particles at t = {t_snap} s coloured by pressure (Fig. 7/8):", "",
              "![snapshots](figures/mps_snapshots.png)", ""]
    with open(DOC, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
