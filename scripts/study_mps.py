#!/usr/bin/python3
"""The stabilised-MPS study, written to docs/validation/mps.md with its figures (`make study-mps`):

1. every kernel x source term on the 2D dam break (1 s) and on the resting column (10 s: stability);
2. convergence: the dam break at l0, l0/2 and l0/4 for the case as shipped and for hyperbolic + Eq. 11;
3. the pressure solve: Jacobi against incomplete Cholesky at two tolerances, with the time shares;
4. the 3D dam break for the same two variants.

The findings (docs/validation/mps-findings.md, written by hand from these runs) are included at the top.

usage: scripts/study_mps.py [--quick] [--report-only]
  --quick: short runs, a smoke test of the script (about a minute); --report-only: rebuild the page
  from the runs already in out/study_mps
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


FINDINGS = os.path.join(ROOT, "docs", "validation", "mps-findings.md")
SPACINGS = [0.008, 0.004, 0.002]
# (label, kernel, source, relaxation): the case as shipped, and the stabilised MPS of the paper
CORNERS = [("standard, Eq. 10 x 0.2", "standard", "standard", 0.2),
           ("hyperbolic, Eq. 11", "hyperbolic", "kondo-koshizuka", 1.0)]
# This study compares the paper's schemes (kernel x source) as the paper defines them: the keys the
# defaults changed in issue 12 are set back to Eq. 8, p = 0 on the surface, r_e = 2.1 l0 for the
# number density, no compressibility and (2D) 0.5 l0 against walls (the ringflow defaults and the steps
# towards them are studied in scripts/study_mps_column.py). An `extra` key given later wins.
PAPER_KEYS = [a for k in ["mps.gradient=minimum", "mps.surface_pressure=zero", "mps.radius_density=2.1",
                          "mps.compressibility=0", "mps.surface_count_threshold=0"] for a in ("--set", k)]
PAPER_KEYS_2D = ["--set", "mps.wall_collision_distance=0.5"]  # 3D keeps its 0.8 l0
RHO_G_H = 1000.0 * 9.8 * 0.4
COLUMN_PE = 0.5 * 1000.0 * 9.8 * 0.4 * 0.4 * 0.2  # [J/m]: the column's potential energy about its floor


def run(case, kernel, source, relax, out, extra, report_only=False):
    if report_only:
        return json.load(open(os.path.join(out, "summary.json")))
    cmd = [BINARY, "run", os.path.join(ROOT, "cases", case), "--out", out, "--quiet", "--threads", "2",
           "--set", f"mps.kernel={kernel}", "--set", f"mps.source={source}",
           "--set", f"mps.source_relaxation={relax}"] + PAPER_KEYS + (PAPER_KEYS_2D if "_2d" in case else []) + extra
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


def column_stats(out, end_time):
    """Drift and agitation of the resting column, from its time series (probe y = 0.02 m)."""
    t, p = series(out, "pressure:y0.02")
    _, ke = series(out, "kinetic_energy")
    _, umax = series(out, "max_speed")
    exact = 1000.0 * 9.8 * (0.4 - 0.02)
    start = min(1.0, 0.2 * end_time)  # past the start-up transient
    mid = 0.5 * (start + end_time)
    first = (t >= start) & (t < mid)
    second = t >= mid
    last = t >= end_time - 1.0
    if not first.any() or not second.any():
        return {}
    return {"early": (p[first].mean() - exact) / RHO_G_H, "late": (p[second].mean() - exact) / RHO_G_H,
            "umax": umax[last].max(), "ke": ke[last].mean() / COLUMN_PE}


# The two surge-front definitions of summary.json (docs/output.md): the leading particle + l0/2
# (martin_moyce_*) and the third-largest x (martin_moyce_third_*, how the peer codes were scored).
FRONTS = ["martin_moyce", "martin_moyce_third"]
FRONT_HEADER = "front RMS (max) | shifted RMS (max) | third-x RMS (max) | third-x shifted RMS (max)"
FRONT_RULE = "---|---|---|---"


def fmt_pct(v, prefix="martin_moyce", shift=False):
    if prefix + "_rms" not in v:
        return "-"
    suffix = "_shift_0.175" if shift else ""
    return f"{100 * v[prefix + '_rms' + suffix]:.1f} % ({100 * v[prefix + '_max' + suffix]:.1f} %)"


def front_cell(v, prefix="martin_moyce"):
    points = v.get(prefix + "_points", 0)
    if not points:
        return "-"
    return fmt_pct(v, prefix) + ("" if points == 14 else f", {points} pts")


def front_cells(v):
    """The four front-error cells of FRONT_HEADER: each definition raw and shifted."""
    return " | ".join(f"{front_cell(v, prefix)} | {fmt_pct(v, prefix, True)}" for prefix in FRONTS)


def share(summary, key):
    t = summary["timing"]
    return 100.0 * t[key] / t["time_loop_s"] if t["time_loop_s"] > 0 else float("nan")


def page_header(title, target, script, out, findings, quick, report_only, started):
    """The top of a study page: title, how and when it was generated, and the hand-written findings."""
    lines = [f"# {title}", "",
             f"Generated by `make {target}` (`scripts/{script}`" + (" --quick" if quick else "") + ") on "
             + time.strftime("%Y-%m-%d") + (f" (the page rebuilt with --report-only from the runs in "
                                             f"{os.path.relpath(out, ROOT)})" if report_only
                                             else f" in {(time.time() - started) / 60:.0f} min")
             + " on this 2-core machine (2 threads); every figure below comes from these runs. Wall times depend "
             "on what else the machine was doing: compare within a table.", ""]
    if os.path.exists(findings):
        lines += open(findings).read().rstrip().split("\n") + [""]
    return lines


def load_martin_moyce():
    rows = [l.strip().split(",") for l in open(os.path.join(ROOT, "cases", "data",
            "martin_moyce_1952_surge_front_2d_n2-2_a2.25in_table.csv")) if not l.startswith("#")][1:]
    return np.array(rows, float)


def plot_fronts(ax, mm, runs, title):
    """Z against T for runs = [(label, output folder, summary)], with Martin & Moyce's points."""
    scale = np.sqrt(2 * 9.8 / 0.2)
    ax.plot(mm[:, 0], mm[:, 1], "ko", label="Martin & Moyce 1952")
    for label, out, summary in runs:
        t, front = series(out, "surge_front")
        ax.plot(t * scale, front / 0.2, lw=1.2, label=f"{label} ({status_text(summary)})")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("T = t sqrt(2g/L)")
    ax.set_xlim(0, 3.5)
    ax.set_ylim(1, 4.2)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")


def main(argv):
    quick = "--quick" in argv
    report_only = "--report-only" in argv
    os.makedirs(OUT, exist_ok=True)
    os.makedirs(FIG, exist_ok=True)
    started = time.time()
    dam_extra = ["--set", "simulation.end_time=0.4"] if quick else []
    column_end = 0.5 if quick else 10.0
    hydro_extra = ["--set", f"simulation.end_time={column_end}", "--set", "simulation.output_interval=0.5"]
    results = []
    for label, source, relax in SOURCES:
        for kernel in KERNELS:
            if kernel == "kondo" and source == "kondo-koshizuka":
                continue  # refused by the scene since issue 12 (unstable; docs/theory.md, "Stability")
            tag = f"{kernel}_{source}_{relax}"
            dam = run("dam_break_2d.toml", kernel, source, relax, os.path.join(OUT, "dam_" + tag), dam_extra, report_only)
            hydro = run("hydrostatic_2d.toml", kernel, source, relax, os.path.join(OUT, "hydro_" + tag), hydro_extra,
                        report_only)
            results.append((label, source, relax, kernel, tag, dam, hydro))
            print(f"{label:14s} {kernel:10s} dam {status_text(dam):22s} column {status_text(hydro)}", flush=True)

    # --- 2. Convergence: the dam break at three resolutions.
    spacings = SPACINGS[:2] if quick else SPACINGS
    convergence = []
    for label, kernel, source, relax in CORNERS:
        for l0 in spacings:
            out = os.path.join(OUT, f"conv_{kernel}_{source}_{l0}")
            extra = ["--set", f"simulation.spacing={l0}", "--set", "simulation.output_interval=0.1"]
            if l0 < 0.003 and not quick:  # the comparison ends at T = 3.11 (t = 0.314 s): 0.4 s is enough
                extra += ["--set", "simulation.end_time=0.4"]
            if quick:
                extra += ["--set", "simulation.end_time=0.3"]
            summary = run("dam_break_2d.toml", kernel, source, relax, out, extra, report_only)
            convergence.append((label, l0, out, summary))
            print(f"convergence {label:24s} l0 = {l0}: {status_text(summary)}", flush=True)

    # --- 3. The pressure solve: preconditioner x tolerance on the case as shipped.
    solver_runs = []
    for pc in ["jacobi", "incomplete-cholesky"]:
        for tol in [1e-5, 1e-8]:
            out = os.path.join(OUT, f"solver_{pc}_{tol}")
            extra = ["--set", f"mps.preconditioner={pc}", "--set", f"mps.solver_tolerance={tol}"] + dam_extra
            summary = run("dam_break_2d.toml", "standard", "standard", 0.2, out, extra, report_only)
            solver_runs.append((pc, tol, summary))
            print(f"solver {pc:20s} tol {tol:g}: {summary['wall_time_s']:.2f} s", flush=True)

    # --- 4. 3D.
    runs_3d = []
    for label, kernel, source, relax in CORNERS:
        out = os.path.join(OUT, f"dam3d_{kernel}_{source}")
        extra = ["--set", "simulation.end_time=0.05"] if quick else ["--set", "simulation.output_interval=0.05"]
        summary = run("dam_break_3d.toml", kernel, source, relax, out, extra, report_only)
        runs_3d.append((label, out, summary))
        print(f"3D {label:24s}: {status_text(summary)}, {summary['wall_time_s']:.0f} s", flush=True)

    # --- Figures.
    mm = load_martin_moyce()
    fig, axes = plt.subplots(1, len(SOURCES), figsize=(5 * len(SOURCES), 4.2), sharey=True)
    for ax, (label, source, relax) in zip(axes, SOURCES):
        runs = [(kernel, os.path.join(OUT, "dam_" + tag), dam) for (lab, src, rel, kernel, tag, dam, hydro) in results
                if (src, rel) == (source, relax)]
        plot_fronts(ax, mm, runs, f"source {label}")
    axes[0].set_ylabel("Z = z/L")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, "mps_fronts.png"), dpi=110)
    plt.close(fig)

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
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for (lab, src, rel, kernel, tag, dam, hydro) in results:
        if (kernel, src, rel) not in [("standard", "standard", 0.2), ("hyperbolic", "kondo-koshizuka", 1.0),
                                      ("cubic", "kondo-koshizuka", 1.0), ("log", "standard", 1.0)]:
            continue
        out = os.path.join(OUT, "hydro_" + tag)
        t, p = series(out, "pressure:y0.02")
        _, ke = series(out, "kinetic_energy")
        axes[0].plot(t, p / RHO_G_H, lw=0.5, label=f"{kernel}, {lab}")
        axes[1].semilogy(t, np.maximum(ke / COLUMN_PE, 1e-12), lw=0.8, label=f"{kernel}, {lab}")
    axes[0].axhline((0.4 - 0.02) / 0.4, color="k", ls="--", label="rho g (H - y)")
    axes[0].set_xlabel("t [s]")
    axes[0].set_ylabel("p / (rho g H) at y = 0.02 m")
    axes[1].set_xlabel("t [s]")
    axes[1].set_ylabel("kinetic / potential energy")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, "mps_column.png"), dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(1, len(CORNERS) + 1, figsize=(5 * (len(CORNERS) + 1), 4.2), sharey=True)
    for ax, (label, kernel, source, relax) in zip(axes, CORNERS):
        runs = [(f"l0 = {l0 * 1000:g} mm", out, s) for (lab, l0, out, s) in convergence if lab == label]
        plot_fronts(ax, mm, runs, f"2D, {label}")
    plot_fronts(axes[-1], mm, runs_3d, "3D (l0 = 8 mm, 12 l0 deep)")
    axes[0].set_ylabel("Z = z/L")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, "mps_convergence_3d.png"), dpi=110)
    plt.close(fig)

    # --- The page.
    lines = page_header("Stabilised MPS: kernels x source terms", "study-mps", "study_mps.py", OUT, FINDINGS, quick,
                        report_only, started)
    lines += ["## 1. Kernels x source terms", "",
              "Dam break: `cases/dam_break_2d.toml` (l0 = 0.008 m, 1,250 fluid particles), front error against "
              "Martin & Moyce (T with Z < 3.9), raw and with the +0.175 shift, for the two front definitions "
              "(the leading particle + l0/2, and the third-largest x by which the peer codes were scored; "
              "docs/output.md); pressure noise of the "
              "`left_wall_bottom` probe (RMS about a 0.05 s moving average over the second half, / rho g H). "
              f"Resting column: `cases/hydrostatic_2d.toml` (25 x 50 particles, H = 0.4 m) run for {column_end:g} s, "
              "probe at y = 0.02 m: mean error against rho g (H - y) over the second half and its noise, both / "
              "rho g H; drift: the mean error over [1, (1 + end)/2) and over the rest; agitation: the largest "
              "particle speed over the last second and the kinetic energy there / the column's potential "
              "energy (0.5 rho g H^2 W). The standard source is run as printed (relaxation 1) and with the 0.2 "
              "relaxation of the dam-break case. A front error over fewer than the 14 tabulated points comes "
              "from a run that stopped early.", "",
              f"| source | kernel | dam break | {FRONT_HEADER} | wall noise | wall time [s] | "
              "particle-steps/s | CG its | column | mean error | noise | drift (early -> late) | u_max [m/s] | KE/PE |",
              f"|---|---|---|{FRONT_RULE}|---|---|---|---|---|---|---|---|---|---|"]
    for (label, src, rel, kernel, tag, dam, hydro) in results:
        v = dam.get("validation", {})
        wall_noise = v.get("pressure:left_wall_bottom", {}).get("noise")
        hv = hydro.get("validation", {}).get("pressure:y0.02", {})
        cs = column_stats(os.path.join(OUT, "hydro_" + tag), column_end) if hydro["status"] == "ok" else {}
        drift = f"{cs['early']:+.3f} -> {cs['late']:+.3f}" if cs else "-"
        lines.append(
            f"| {label} | {kernel} | {status_text(dam)} | {front_cells(v)} | "
            f"{'-' if wall_noise is None else f'{wall_noise:.3f}'} | {dam['wall_time_s']:.1f} | "
            f"{dam['particle_steps_per_s']:.3g} | {dam['pressure_solver']['mean_iterations']:.0f} | "
            f"{status_text(hydro)} | {hv.get('mean_error', float('nan')):+.3f} | {hv.get('noise', float('nan')):.3f} | "
            f"{drift} | {cs.get('umax', float('nan')):.2f} | {cs.get('ke', float('nan')):.1e} |")
    lines += ["", "Fronts (Fig. 9 of the paper):", "", "![fronts](figures/mps_fronts.png)", "",
              f"Particles at t = {t_snap} s coloured by pressure (Fig. 7/8):", "",
              "![snapshots](figures/mps_snapshots.png)", "",
              "The resting column: probe pressure and kinetic energy over the whole run:", "",
              "![column](figures/mps_column.png)", ""]

    lines += ["## 2. Convergence (2D dam break at l0, l0/2, l0/4)", "",
              f"| variant | l0 [m] | particles (fluid / wall / dummy) | status | steps | {FRONT_HEADER} | "
              "wall time [s] | CG its |", f"|---|---|---|---|---|{FRONT_RULE}|---|---|"]
    for (label, l0, out, s) in convergence:
        n = s["particles"]
        lines.append(f"| {label} | {l0} | {n['fluid']:,} / {n['wall']:,} / {n['dummy']:,} | {status_text(s)} | "
                     f"{s['steps']:,} | {front_cells(s.get('validation', {}))} | {s['wall_time_s']:.1f} | "
                     f"{s['pressure_solver']['mean_iterations']:.0f} |")
    lines += ["", "![convergence and 3D](figures/mps_convergence_3d.png)", ""]

    lines += ["## 3. The pressure solve (2D dam break as shipped: standard kernel, Eq. 10 x 0.2)", "",
              "| preconditioner | tolerance | wall time [s] | steps | CG its (mean / max) | solve share | "
              "assembly share | neighbour share | front RMS | third-x RMS |", "|---|---|---|---|---|---|---|---|---|---|"]
    for pc, tol, s in solver_runs:
        ps = s["pressure_solver"]
        lines.append(f"| {pc} | {tol:g} | {s['wall_time_s']:.2f} | {s['steps']:,} | {ps['mean_iterations']:.1f} / "
                     f"{ps['max_iterations']} | {share(s, 'solve_s'):.0f} % | {share(s, 'assembly_s'):.0f} % | "
                     f"{share(s, 'neighbors_s'):.0f} % | {front_cell(s.get('validation', {}))} | "
                     f"{front_cell(s.get('validation', {}), 'martin_moyce_third')} |")
    lines += ["", "One run each, one after the other; this machine's speed drifts by 10-25 % between periods.", ""]

    lines += ["## 4. 3D dam break (`cases/dam_break_3d.toml`)", "",
              "| variant | particles (fluid / wall / dummy) | status | steps | wall time [s] | particle-steps/s | "
              f"{FRONT_HEADER} | lost | solve / neighbour share | CG its |",
              f"|---|---|---|---|---|---|{FRONT_RULE}|---|---|---|"]
    for label, out, s in runs_3d:
        n = s["particles"]
        lines.append(f"| {label} | {n['fluid']:,} / {n['wall']:,} / {n['dummy']:,} | {status_text(s)} | "
                     f"{s['steps']:,} | {s['wall_time_s']:.0f} | {s['particle_steps_per_s']:.3g} | "
                     f"{front_cells(s.get('validation', {}))} | "
                     f"{s['lost_particles']} | {share(s, 'solve_s'):.0f} % / {share(s, 'neighbors_s'):.0f} % | "
                     f"{s['pressure_solver']['mean_iterations']:.0f} |")
    lines += [""]
    with open(DOC, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
