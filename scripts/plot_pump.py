#!/usr/bin/python3
"""Pictures of a 2D pump run from its output folder (docs/pump.md).

Usage: /usr/bin/python3 scripts/plot_pump.py OUT [--label NAME] [--times 0.015,0.4] [--gif FILE]
(a 3D run is drawn by its layer of particles just above the mid-plane, 0 < z <= l0)
                                             [--prefix docs/figures/pump_2d] [--centred]
Writes PREFIX_frames.png (the cut coloured by pressure at the given times), PREFIX_measures.png
(the ring measures of timeseries.csv over time), PREFIX_by_angle.png (the summary's inner radius,
blade-tip immersion and gas-cell volume by angle) and, with --gif, an animation of every frame.
--centred adds PREFIX_profile.png: the fluid's pressure against rho omega^2 (r^2 - r_i^2) / 2
(r_i from summary.json, or --ri R).
Reads particles.h5, timeseries.csv and summary.json only (numpy, h5py, matplotlib).
"""
import argparse
import json
import math
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402


def frames_of(h5):
    return [(h5["frames"][n].attrs["time"], h5["frames"][n]) for n in sorted(h5["frames"])]


def nearest(frames, t):
    return min(frames, key=lambda f: abs(f[0] - t))


def draw(ax, g, l0, vmax, title):
    kind = g["kind"][:]
    pos = g["position"][:]
    z = pos[:, 2]
    # 3D: the layer of particles just above the mid-plane, 0 < z <= l0 (2D: all).
    keep = (z > 0.0) & (z <= l0 * (1 + 1e-9)) if np.any(z != 0.0) else np.ones(len(z), bool)
    kind = kind[keep]
    x = pos[keep, 0] * 1e3
    y = pos[keep, 1] * 1e3
    p = g["pressure"][:][keep] * 1e-3
    body = g["body"][:][keep]
    # Marker area [pt^2] for a particle of diameter l0 on these axes (132 mm across).
    bbox = ax.get_window_extent().transformed(ax.figure.dpi_scale_trans.inverted())
    size = (l0 * 1e3 * bbox.width * 72.0 / 132.0) ** 2
    solid = kind != 0
    ax.scatter(x[solid & (body < 0)], y[solid & (body < 0)], s=size, c="0.55", marker="s", lw=0)
    ax.scatter(x[solid & (body >= 0)], y[solid & (body >= 0)], s=size, c="0.25", marker="s", lw=0)
    fl = kind == 0
    sc = ax.scatter(x[fl], y[fl], s=size, c=p[fl], cmap="viridis", vmin=0.0, vmax=vmax, lw=0)
    ax.set_aspect("equal")
    ax.set_xlim(-66, 66)
    ax.set_ylim(-66, 66)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("x [mm]")
    return sc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--label", default="MPS")
    ap.add_argument("--times", default="0.015,0.4")
    ap.add_argument("--prefix", default="docs/figures/pump_2d")
    ap.add_argument("--gif")
    ap.add_argument("--centred", action="store_true")
    ap.add_argument("--ri", type=float, help="the solid-body inner radius [m] (default: summary.json's)")
    a = ap.parse_args()
    h5 = h5py.File(os.path.join(a.out, "particles.h5"), "r")
    l0 = float(h5.attrs["spacing"])
    frames = frames_of(h5)
    summary = json.load(open(os.path.join(a.out, "summary.json")))
    ring = summary.get("validation", {}).get("water_ring:ring", {})
    times = [float(t) for t in a.times.split(",")]
    pmax = max(float(np.percentile(nearest(frames, t)[1]["pressure"][:], 99.5)) for t in times) * 1e-3

    fig, axes = plt.subplots(1, len(times), figsize=(4.2 * len(times), 4.4), constrained_layout=True)
    for ax, t in zip(np.atleast_1d(axes), times):
        tf, g = nearest(frames, t)
        sc = draw(ax, g, l0, pmax, f"{a.label}, t = {tf * 1e3:.0f} ms")
    np.atleast_1d(axes)[0].set_ylabel("y [mm]")
    fig.colorbar(sc, ax=axes, label="pressure [kPa]", shrink=0.8)
    fig.savefig(a.prefix + "_frames.png", dpi=130)
    plt.close(fig)

    d = np.genfromtxt(os.path.join(a.out, "timeseries.csv"), delimiter=",", names=True, deletechars="")
    t = d["time"]
    fig, ax = plt.subplots(2, 2, figsize=(9, 6), sharex=True, constrained_layout=True)
    ax[0, 0].plot(t, d["ring_fraction:ring"], lw=0.8)
    if ring.get("formed_fraction"):
        ax[0, 0].axhline(ring["formed_fraction"], color="0.5", ls="--", lw=0.8)
    ax[0, 0].set_ylabel("ring_fraction")
    ax[0, 1].plot(t, d["ring_inner_radius:ring"] * 1e3, lw=0.8, label="mean inner radius")
    ax[0, 1].plot(t, d["ring_offset:ring"] * 1e3, lw=0.8, label="offset of the fitted circle")
    ax[0, 1].set_ylabel("[mm]")
    ax[0, 1].legend(fontsize=8)
    if "cell_volume_min:ring" in d.dtype.names:
        ax[1, 0].plot(t, d["cell_volume_min:ring"] * 1e6, lw=0.6, label="smallest gas cell")
        ax[1, 0].plot(t, d["cell_volume_max:ring"] * 1e6, lw=0.6, label="largest gas cell")
        ax[1, 0].set_ylabel("gas cell [mm$^2$ per mm of depth]" if summary["dimension"] == 2 else "gas cell [cm$^3$]")
        ax[1, 0].legend(fontsize=8)
    ax[1, 1].plot(t, d["torque_z:impeller"], lw=0.4)
    ax[1, 1].set_ylabel("impeller torque [N m/m]" if summary["dimension"] == 2 else "impeller torque [N m]")
    for x in ax[1]:
        x.set_xlabel("t [s]")
    fig.suptitle(f"{summary['case']}: ring measures", fontsize=10)
    fig.savefig(a.prefix + "_measures.png", dpi=110)
    plt.close(fig)

    if ring.get("bin_angle_deg"):
        ang = np.array(ring["bin_angle_deg"], dtype=float)
        fig, ax = plt.subplots(1, 3, figsize=(11, 3.3), constrained_layout=True)
        ax[0].plot(ang, np.array(ring["inner_radius_by_angle"], dtype=float) * 1e3, "o-", ms=3)
        ax[0].axhline(ring["uniform_inner_radius"] * 1e3, color="0.5", ls="--", lw=0.8, label="uniform ring")
        ax[0].set_ylabel("inner radius [mm]")
        ax[0].legend(fontsize=8)
        if ring.get("tip_immersion_by_angle"):
            ax[1].plot(ang, np.array(ring["tip_immersion_by_angle"], dtype=float) * 1e3, "o-", ms=3)
            ax[1].axhline(0.0, color="0.5", lw=0.8)
            ax[1].set_ylabel("blade-tip immersion [mm]")
            ax[2].plot(ang, np.array(ring["cell_volume_by_angle"], dtype=float) * 1e6, "o-", ms=3)
            ax[2].set_ylabel("gas cell [mm$^2$ per mm]" if summary["dimension"] == 2 else "gas cell [cm$^3$]")
        for x in ax:
            x.set_xlabel("angle about the casing axis [deg]")
            x.set_xticks(range(0, 361, 90))
        fig.suptitle(f"{summary['case']}: averaged from t = {ring['average_from']:.3g} s", fontsize=10)
        fig.savefig(a.prefix + "_by_angle.png", dpi=110)
        plt.close(fig)

    if a.centred:
        w = ring["rev_per_s"] * 2 * math.pi
        r_i = a.ri or ring.get("solid_body_inner_radius")
        R = ring["uniform_inner_radius"] + ring["uniform_thickness"]
        g = frames[-1][1]
        fl = g["kind"][:] == 0
        r = np.hypot(g["position"][fl, 0], g["position"][fl, 1])
        p = g["pressure"][fl]
        fig, ax = plt.subplots(figsize=(5.5, 3.8), constrained_layout=True)
        ax.plot(r * 1e3, p * 1e-3, ".", ms=1.5, label="fluid particles, last frame")
        if r_i:
            rr = np.linspace(r_i, R, 100)
            ax.plot(rr * 1e3, 0.5 * 1000 * w * w * (rr * rr - r_i * r_i) * 1e-3, "k-", lw=1, label=f"solid body, r_i = {r_i * 1e3:.2f} mm")
        ax.set_xlabel("r [mm]")
        ax.set_ylabel("pressure [kPa]")
        ax.legend(fontsize=8)
        fig.savefig(a.prefix + "_profile.png", dpi=120)
        plt.close(fig)

    if a.gif:
        fig, ax = plt.subplots(figsize=(4.2, 4.4), constrained_layout=True)
        step = max(1, len(frames) // 60)
        chosen = frames[::step]

        def update(k):
            ax.clear()
            tf, g = chosen[k]
            draw(ax, g, l0, pmax, f"{a.label}, t = {tf * 1e3:.0f} ms")

        anim = animation.FuncAnimation(fig, update, frames=len(chosen))
        anim.save(a.gif, writer=animation.PillowWriter(fps=8), dpi=60)
        plt.close(fig)


if __name__ == "__main__":
    main()
