#!/usr/bin/python3
"""The SPH study, written to docs/validation/sph.md with its figures (`make study-sph`):

1. every kernel on the 2D dam break (cases/dam_break_2d_sph.toml), plus the symplectic integrator,
   the paper's artificial viscosity 0.3 and Molteni's density diffusion as variations;
2. speed on the configuration of the DualSPHysics reference run (Wendland, h = sqrt(2) l0, Verlet,
   CFL 0.2, c0 = 39.6 m/s, dynamic boundaries, Fourtakas diffusion 0.1, alpha = 0.01): median of 3;
3. the 3D dam break (cases/dam_break_3d_sph.toml).

usage: scripts/study_sph.py [--quick] [--report-only]
"""
import json
import os
import statistics
import subprocess
import sys
import time

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from study_mps import (BINARY, FIG, FRONT_HEADER, FRONT_RULE, FRONTS, ROOT, load_martin_moyce, page_header,  # noqa: E402
                       plot_fronts, series, status_text)

OUT = os.path.join(ROOT, "out", "study_sph")
DOC = os.path.join(ROOT, "docs", "validation", "sph.md")
FINDINGS = os.path.join(ROOT, "docs", "validation", "sph-findings.md")
KERNELS = ["gaussian", "cubic-spline", "quintic-spline", "wendland-c2", "hyperbolic"]
# (kernel, label, overrides): the case with one thing changed
VARIANTS = [("wendland-c2", "symplectic", ["sph.integrator=symplectic"]),
            ("wendland-c2", "alpha = 0.3 (the paper)", ["sph.artificial_viscosity=0.3"]),
            ("wendland-c2", "Molteni diffusion", ["sph.density_diffusion_term=molteni"]),
            ("wendland-c2", "no density diffusion", ["sph.density_diffusion=0"]),
            ("hyperbolic", "symplectic", ["sph.kernel=hyperbolic", "sph.integrator=symplectic"])]
DUALSPHYSICS = ["sph.sound_speed=39.6"]  # the case as shipped already has the other settings


def run(case, out, overrides, report_only=False):
    if not report_only:
        cmd = [BINARY, "run", os.path.join(ROOT, "cases", case), "--out", out, "--quiet", "--threads", "2"]
        for o in overrides:
            cmd += ["--set", o]
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return json.load(open(os.path.join(out, "summary.json")))


def front(v, shift=False, prefix="martin_moyce"):
    if prefix + "_rms" not in v:
        return "-"
    sfx = "_shift_0.175" if shift else ""
    pts = v.get(prefix + "_points", 0)
    return (f"{100 * v[prefix + '_rms' + sfx]:.1f} % ({100 * v[prefix + '_max' + sfx]:.1f} %)"
            + ("" if shift or pts == 14 else f", {pts} pts"))


def fronts(v):
    """The four front-error cells of FRONT_HEADER: each definition (docs/output.md) raw and shifted."""
    return " | ".join(f"{front(v, False, prefix)} | {front(v, True, prefix)}" for prefix in FRONTS)


def ns_per_pair(s, dim):
    """Interaction time per fluid particle and neighbour within 2h = 2.83 l0, per core (Verlet runs)."""
    t = s["timing"]
    neighbours = (np.pi * 2.8284 ** 2) if dim == 2 else (4 / 3 * np.pi * 2.8284 ** 3)  # lattice estimate
    pairs = s["steps"] * s["particles"]["fluid"] * neighbours  # Verlet: one interaction pass a step
    return 2 * t["interaction_s"] / pairs * 1e9 if pairs else float("nan")


def main(argv):
    quick = "--quick" in argv
    report_only = "--report-only" in argv
    os.makedirs(OUT, exist_ok=True)
    os.makedirs(FIG, exist_ok=True)
    started = time.time()
    short = ["simulation.end_time=0.2"] if quick else []
    rows = []
    for kernel in KERNELS:
        out = os.path.join(OUT, f"dam_{kernel}")
        s = run("dam_break_2d_sph.toml", out, [f"sph.kernel={kernel}"] + short, report_only)
        rows.append((kernel, "case as shipped", out, s))
        print(f"{kernel:16s} {status_text(s)}", flush=True)
    for kernel, label, overrides in VARIANTS:
        out = os.path.join(OUT, f"dam_{kernel.split('-')[0]}_" + label.split()[0].lower())
        s = run("dam_break_2d_sph.toml", out, overrides + short, report_only)
        rows.append((kernel, label, out, s))
        print(f"{kernel} {label:24s} {status_text(s)}", flush=True)

    speed = []
    for k in range(1 if quick else 3):
        out = os.path.join(OUT, f"speed_{k}")
        speed.append(run("dam_break_2d_sph.toml", out, DUALSPHYSICS + short, report_only))
    print(f"speed: {[round(s['wall_time_s'], 2) for s in speed]}", flush=True)

    out3 = os.path.join(OUT, "dam3d_wendland")
    s3 = run("dam_break_3d_sph.toml", out3, ["simulation.end_time=0.02"] if quick else [], report_only)
    print(f"3D: {status_text(s3)}, {s3['wall_time_s']:.0f} s", flush=True)

    # --- Figures.
    mm = load_martin_moyce()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    plot_fronts(axes[0], mm, [(k, out, s) for k, label, out, s in rows if label == "case as shipped"],
                "kernels (Verlet, alpha 0.01)")
    plot_fronts(axes[1], mm, [(label if label != "case as shipped" else "wendland-c2", out, s)
                              for k, label, out, s in rows if k == "wendland-c2"] + [("3D wendland-c2", out3, s3)],
                "Wendland C2: variations and 3D")
    axes[0].set_ylabel("Z = z/L")
    fig.tight_layout()
    fig.savefig(os.path.join(FIG, "sph_fronts.png"), dpi=110)
    plt.close(fig)

    t_snap = 0.2 if quick else 0.6
    kernel_rows = [r for r in rows if r[1] == "case as shipped"]
    fig, axes = plt.subplots(1, len(kernel_rows), figsize=(3.2 * len(kernel_rows), 2.6), squeeze=False)
    for ax, (kernel, label, out, s) in zip(axes[0], kernel_rows):
        with h5py.File(os.path.join(out, "particles.h5"), "r") as f:
            keys = sorted(f["frames"].keys())
            times = np.array([f["frames"][k].attrs["time"] for k in keys])
            g = f["frames"][keys[int(np.argmin(abs(times - t_snap)))]]
            pos, vel, kind, ft = g["position"][:], g["velocity"][:], g["kind"][:], g.attrs["time"]
        fl = kind == 0
        ax.scatter(pos[~fl, 0], pos[~fl, 1], s=0.2, c="0.6")
        sc = ax.scatter(pos[fl, 0], pos[fl, 1], s=0.6, c=np.linalg.norm(vel[fl], axis=1), cmap="viridis", vmin=0, vmax=3)
        ax.set_title(f"{kernel}, t = {ft:.2f} s", fontsize=8)
        ax.set_xlim(-0.04, 0.84)
        ax.set_ylim(-0.04, 0.5)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=5)
    fig.colorbar(sc, ax=list(axes[0]), shrink=0.8, label="|u| [m/s]")
    fig.savefig(os.path.join(FIG, "sph_snapshots.png"), dpi=110, bbox_inches="tight")
    plt.close(fig)

    # --- The page.
    lines = page_header("SPH: kernels and options on the dam break", "study-sph", "study_sph.py", OUT, FINDINGS, quick,
                        report_only, started)
    p = rows[0][3]["particles"]
    lines += ["## 1. Kernels and options (2D)", "",
              f"`cases/dam_break_2d_sph.toml`: {p['fluid']:,} fluid, {p['wall']:,} wall, {p['dummy']:,} dummy particles, "
              "l0 = 0.008 m, h = sqrt(2) l0, c0 = 10 sqrt(2 g H) = 27.9 m/s, Verlet, CFL 0.2, alpha = 0.01, Fourtakas "
              "diffusion 0.1, 1 s. The quintic spline and the Gaussian reach 3h, so their scenes get one dummy "
              "layer more. Front error against Martin & Moyce (T with Z < 3.9), raw and with the +0.175 shift, "
              "for the leading particle + l0/2 and for the third-largest x (docs/output.md); "
              "wall noise: the `left_wall_bottom` probe's RMS about a 0.05 s moving average over the second half, "
              "/ rho g H.", "",
              f"| kernel | variant | particles (wall + dummy) | status | steps | {FRONT_HEADER} | "
              "wall noise | wall time [s] | particle-steps/s |", f"|---|---|---|---|---|{FRONT_RULE}|---|---|---|"]
    for kernel, label, out, s in rows:
        v = s.get("validation", {})
        noise = v.get("pressure:left_wall_bottom", {}).get("noise")
        b = s["particles"]["wall"] + s["particles"]["dummy"]
        lines.append(f"| {kernel} | {label} | {b:,} | {status_text(s)} | {s['steps']:,} | {fronts(v)} | "
                     f"{'-' if noise is None else f'{noise:.3f}'} | {s['wall_time_s']:.1f} | "
                     f"{s['particle_steps_per_s']:.3g} |")
    lines += ["", "![fronts](figures/sph_fronts.png)", "",
              f"Particles at t = {t_snap} s coloured by speed (Fig. 5/6 of the paper):", "",
              "![snapshots](figures/sph_snapshots.png)", ""]
    walls = [s["wall_time_s"] for s in speed]
    sp = speed[0]
    t = sp["timing"]
    lines += ["## 2. Speed against the DualSPHysics reference run", "",
              "The brief's reference: DualSPHysics 5.4 (CPU, 2 threads) on this case took 9.4-10.7 s for 1.0 s "
              "(18,472 steps, about 4.5 million particle-steps/s), front error 8.2 % RMS raw, 3.2 % shifted "
              "(third-largest x). "
              "ringflow on the same configuration (`--set sph.sound_speed=39.6`; everything else is the case as "
              "shipped):", "",
              f"| runs | median wall time [s] (min-max) | steps | particle-steps/s | {FRONT_HEADER} | "
              "neighbours / interaction / integration [s] | per particle-neighbour interaction and core |",
              f"|---|---|---|---|{FRONT_RULE}|---|---|",
              f"| {len(speed)} | {statistics.median(walls):.2f} ({min(walls):.2f}-{max(walls):.2f}) | {sp['steps']:,} | "
              f"{statistics.median([s['particle_steps_per_s'] for s in speed]):.3g} | {fronts(sp.get('validation', {}))} | "
              f"{t['neighbors_s']:.2f} / {t['interaction_s']:.2f} / "
              f"{sum(t.get(k, 0.0) for k in ('predictor_s', 'corrector_s', 'verlet_s')):.2f} | {ns_per_pair(sp, 2):.1f} ns |", "",
              "The last column divides the interaction time (x 2 cores) by steps x fluid particles x the "
              "lattice neighbour count within 2h (25.1): the cost of one particle-neighbour interaction (each "
              "pair is computed once and serves both particles); the fluid-boundary pairs are not counted.", ""]
    n3 = s3["particles"]
    lines += ["## 3. 3D dam break (`cases/dam_break_3d_sph.toml`)", "",
              f"| particles (fluid / wall / dummy) | status | steps | wall time [s] | particle-steps/s | {FRONT_HEADER} | "
              "lost |", f"|---|---|---|---|---|{FRONT_RULE}|---|",
              f"| {n3['fluid']:,} / {n3['wall']:,} / {n3['dummy']:,} | {status_text(s3)} | {s3['steps']:,} | "
              f"{s3['wall_time_s']:.0f} | {s3['particle_steps_per_s']:.3g} | {fronts(s3.get('validation', {}))} | "
              f"{s3['lost_particles']} |", ""]
    with open(DOC, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
