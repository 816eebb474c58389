#!/usr/bin/python3
"""The rigid-body verification study, written to docs/validation/bodies.md with its figures
(`make study-bodies`). All cases are 2D MPS, closed, without gravity:

1. solid-body rotation (cases/solid_body_rotation_2d.toml): u_theta = omega r, p = rho omega^2 r^2 / 2 + c;
2. Taylor-Couette (cases/taylor_couette_2d.toml): the profile A r + B / r and the torque -4 pi mu B on the
   rotor; ring against lattice walls, and a resolution series (l0 = 3, 2, 1.5 mm) with each wall velocity of
   the viscous term ([mps] wall_velocity: the case's "no-slip" and the default "body");
3. the free rotor (cases/free_rotor_2d.toml): I d(omega)/dt against the fluid's torque, spin-up to the drum;
4. the eccentric rotor (cases/eccentric_rotor_2d.toml): shaft power against dissipation + dKE/dt.

The findings (docs/validation/bodies-findings.md, written by hand from these runs) are included at the top.

usage: scripts/study_bodies.py [--quick] [--report-only] [--threads N]
  --quick: short runs, a smoke test of the script; --report-only: rebuild the page from the runs
  already in out/study_bodies; --threads: OpenMP threads per run (default 2)
"""
import json
import os
import shlex
import subprocess
import sys
import time
import tomllib

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from study_mps import BINARY, FIG, ROOT, page_header  # noqa: E402

OUT = os.path.join(ROOT, "out", "study_bodies")
DOC = os.path.join(ROOT, "docs", "validation", "bodies.md")
FINDINGS = os.path.join(ROOT, "docs", "validation", "bodies-findings.md")
LATTICE = ['wall[0].placement="lattice"', 'body[0].placement="lattice"']
COUETTE_SPACINGS = [0.003, 0.002, 0.0015]  # 0.002: the case as shipped
WALL_VELOCITIES = ["no-slip", "body"]  # the case's choice, then the default of [mps] for comparison
THREADS = int(sys.argv[sys.argv.index("--threads") + 1]) if "--threads" in sys.argv else 2
WINDOW_START = 0.5  # [s]: the eccentric rotor's power balance runs from here to the end
# (key, case, overrides, label); the end time of the --quick smoke test
RUNS = [("solid", "solid_body_rotation_2d.toml", [], "solid-body rotation")]
RUNS += [(f"couette_rings_{l0 * 1000:g}mm" + ("" if wall == WALL_VELOCITIES[0] else f"_{wall}"),
          "taylor_couette_2d.toml",
          ([] if l0 == 0.002 else [f"simulation.spacing={l0}"])
          + ([] if wall == WALL_VELOCITIES[0] else [f'mps.wall_velocity="{wall}"']),
          f"Couette, rings, {wall} wall, l0 = {l0 * 1000:g} mm")
         for wall in WALL_VELOCITIES for l0 in COUETTE_SPACINGS]
RUNS += [("couette_lattice_2mm", "taylor_couette_2d.toml", LATTICE, "Couette, lattice walls, l0 = 2 mm"),
         ("free_rotor", "free_rotor_2d.toml", [], "free rotor"),
         ("eccentric", "eccentric_rotor_2d.toml", [], "eccentric rotor")]
QUICK_END = {"solid_body_rotation_2d.toml": 0.2, "taylor_couette_2d.toml": 0.2, "free_rotor_2d.toml": 0.4,
             "eccentric_rotor_2d.toml": 0.7}


# --- Running and reading.

def command(case, out, overrides):
    cmd = [os.path.relpath(BINARY, ROOT), "run", f"cases/{case}", "--out", os.path.relpath(out, ROOT), "--quiet",
           "--threads", str(THREADS)]
    for o in overrides:
        cmd += ["--set", o]
    return cmd


def run(case, out, overrides, report_only):
    """The run's summary; {'status': 'missing'} when it wrote none."""
    if not report_only:
        subprocess.run(command(case, out, overrides), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    path = os.path.join(out, "summary.json")
    if not os.path.exists(path):
        return {"status": "missing", "message": "no summary.json"}
    return json.load(open(path))


def status_text(s):
    if s["status"] == "ok":
        return "ok"
    if "simulated_time" in s:
        return f"{s['status']} at t = {s['simulated_time']:.3f} s"
    return s["status"]


def table(out):
    """timeseries.csv as {column: array}."""
    path = os.path.join(out, "timeseries.csv")
    header = open(path).readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, k] for k, name in enumerate(header)}


def scene(out):
    with h5py.File(os.path.join(out, "particles.h5"), "r") as f:
        text = f.attrs["scene"]
    return tomllib.loads(text if isinstance(text, str) else text.decode())


def body(sc, name):
    return next(b for b in sc["body"] if b["name"] == name)


def frames(out, last_only=False):
    """[(time, fluid positions, fluid velocities, fluid pressures)] of the frames (or of the last one)."""
    result = []
    with h5py.File(os.path.join(out, "particles.h5"), "r") as f:
        keys = sorted(f["frames"].keys())
        for k in keys[-1:] if last_only else keys:
            g = f["frames"][k]
            fl = g["kind"][:] == 0
            result.append((g.attrs["time"], g["position"][:][fl], g["velocity"][:][fl], g["pressure"][:][fl]))
    return result


def polar(pos, vel, center=(0.0, 0.0)):
    """r and u_theta = (-y v_x + x v_y) / r about center, without the particles on the axis."""
    x, y = pos[:, 0] - center[0], pos[:, 1] - center[1]
    r = np.hypot(x, y)
    keep = r > 1e-12
    return r[keep], (-y[keep] * vel[keep, 0] + x[keep] * vel[keep, 1]) / r[keep], keep


def window_mean(t, x, t0):
    """Time mean of a sampled series over [t0, end] (trapezoidal rule over the samples)."""
    m = t >= t0
    if m.sum() < 2:
        return float("nan")
    return np.trapz(x[m], t[m]) / (t[m][-1] - t[m][0])


def ok(s):
    return s["status"] == "ok"


# --- The cases' measures (None where the run failed).

def solid_measures(out, s):
    if not ok(s):
        return None
    sc = scene(out)
    drum = sc["body"][0]
    R, omega = drum["radius"], drum["motion"]["omega"]
    rho = sc["fluid"]["density"]
    history = []
    for t, pos, vel, p in frames(out):
        r, ut, _ = polar(pos, vel)
        history.append((t, np.sqrt(np.mean((ut - omega * r) ** 2)) / (omega * R)))
    t, pos, vel, p = frames(out, True)[0]
    r, ut, keep = polar(pos, vel)
    p = p[keep]
    exact_p = 0.5 * rho * omega ** 2 * r ** 2
    d = p - exact_p
    shift = d.mean()
    return {"R": R, "omega": omega, "rho": rho, "nu": sc["fluid"]["kinematic_viscosity"], "t": t, "r": r, "ut": ut,
            "p": p - shift, "u_err": np.sqrt(np.mean((ut - omega * r) ** 2)) / (omega * R),
            "p_err": np.sqrt(np.mean((d - shift) ** 2)) / (0.5 * rho * omega ** 2 * R ** 2),
            "history": np.array(history)}


def couette_measures(out, s):
    """Also of a run that went unstable: its last good frame, and the torque over the last quarter of the
    samples before the failure (the page marks it)."""
    if s["status"] not in ("ok", "unstable"):
        return None
    sc = scene(out)
    rotor = body(sc, "rotor")
    R1, w1, R2 = rotor["radius"], rotor["motion"]["omega"], sc["wall"][0]["radius"]
    rho, nu = sc["fluid"]["density"], sc["fluid"]["kinematic_viscosity"]
    A = -w1 * R1 ** 2 / (R2 ** 2 - R1 ** 2)
    B = w1 * R1 ** 2 * R2 ** 2 / (R2 ** 2 - R1 ** 2)
    t, pos, vel, _ = frames(out, True)[0]
    r, ut, _ = polar(pos, vel)
    ts = table(out)
    end = ts["time"][-1]
    torque = window_mean(ts["time"], ts["torque_z:rotor"], 0.75 * end)
    exact = -4.0 * np.pi * rho * nu * B
    l0 = sc["simulation"]["spacing"]
    # The power balance over the same window: shaft power against dissipation + dKE/dt (MPS only).
    m = ts["time"] > 0.75 * end
    start = np.nonzero(~m)[0][-1]
    span = ts["dt"][m].sum()
    shaft = np.sum(ts["power:rotor"][m] * ts["dt"][m]) / span
    diss = np.sum(ts["viscous_dissipation"][m] * ts["dt"][m]) / span if "viscous_dissipation" in ts else np.nan
    dke = (ts["kinetic_energy"][-1] - ts["kinetic_energy"][start]) / (end - ts["time"][start])
    edges = np.arange(R1, R2 + 0.5 * l0, l0)
    idx = np.digitize(r, edges) - 1
    centres, means = [], []
    for k in range(len(edges) - 1):
        m = idx == k
        if m.any():
            centres.append(r[m].mean())
            means.append(ut[m].mean())
    return {"R1": R1, "R2": R2, "omega": w1, "rho": rho, "nu": nu, "A": A, "B": B, "l0": l0, "t": t,
            "profile_err": np.sqrt(np.mean((ut - (A * r + B / r)) ** 2)) / (w1 * R1), "torque": torque,
            "torque_exact": exact, "torque_err": torque / exact - 1.0, "window": (0.75 * end, end),
            "wall": sc["mps"].get("wall_velocity", "body"), "balance": shaft / (diss + dke),
            "bins": (np.array(centres), np.array(means)), "history": (ts["time"], ts["torque_z:rotor"])}


def free_rotor_measures(out, s):
    if not ok(s):
        return None
    sc = scene(out)
    inertia = body(sc, "rotor")["motion"]["inertia"]
    ts = table(out)
    t, dt, w_rotor, w_drum, torque = ts["time"], ts["dt"], ts["omega:rotor"], ts["omega:drum"], ts["torque_z:rotor"]
    momentum = inertia * (w_rotor - w_rotor[0])
    impulse = np.cumsum(torque * dt)  # each step's torque over its own dt
    scale = np.max(np.abs(momentum))
    return {"inertia": inertia, "t": t, "w_rotor": w_rotor, "w_drum": w_drum, "momentum": momentum, "impulse": impulse,
            "max_rel": np.max(np.abs(momentum - impulse)) / scale if scale > 0 else float("nan"),
            "final_rel": (momentum[-1] - impulse[-1]) / momentum[-1] if momentum[-1] != 0 else float("nan"),
            "ratio": w_rotor[-1] / w_drum[-1] if w_drum[-1] != 0 else float("nan"), "end": t[-1]}


def eccentric_measures(out, s):
    if not ok(s):
        return None
    ts = table(out)
    t, dt, ke = ts["time"], ts["dt"], ts["kinetic_energy"]
    end = t[-1]
    if end <= WINDOW_START:
        return None
    m = t > WINDOW_START  # the steps that end inside the window
    start = np.nonzero(~m)[0][-1]  # the last row at or before its start
    t0 = t[start]
    span = dt[m].sum()

    def mean(column):
        return float(np.sum(ts[column][m] * dt[m]) / span)

    shaft, diss = mean("power:rotor"), mean("viscous_dissipation")
    pp, cp = mean("pressure_power"), mean("collision_power")
    dke = (ke[-1] - ke[start]) / (end - t0)
    return {"window": (t0, end), "shaft": shaft, "dissipation": diss, "dke": dke, "pressure": pp, "collision": cp,
            "ratio": shaft / (diss + dke), "budget": (shaft + pp + cp) / (diss + dke), "ts": ts}


# --- Figures (only the runs that completed).

def smooth(x, n):
    if n <= 1 or len(x) < n:
        return x
    k = np.ones(n)
    return np.convolve(x, k, mode="same") / np.convolve(np.ones(len(x)), k, mode="same")  # shorter at the ends


def figure_solid(m, path):
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    rr = np.linspace(0, m["R"], 100)
    ax = axes[0]
    ax.scatter(m["r"], m["ut"], s=2, c="C0", label="fluid particles")
    ax.plot(rr, m["omega"] * rr, "k-", lw=1, label="omega r")
    ax.set_xlabel("r [m]")
    ax.set_ylabel("u_theta [m/s]")
    ax.set_title(f"u_theta at t = {m['t']:.2f} s", fontsize=9)
    ax = axes[1]
    ax.scatter(m["r"], m["p"], s=2, c="C1", label="p - mean(p - rho omega^2 r^2/2)")
    ax.plot(rr, 0.5 * m["rho"] * m["omega"] ** 2 * rr ** 2, "k-", lw=1, label="rho omega^2 r^2 / 2")
    ax.set_xlabel("r [m]")
    ax.set_ylabel("p [Pa]")
    ax.set_title(f"pressure at t = {m['t']:.2f} s", fontsize=9)
    ax = axes[2]
    h = m["history"]
    ax.semilogy(h[:, 0], np.maximum(h[:, 1], 1e-6), "o-", ms=3)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("RMS(u_theta - omega r) / (omega R)")
    ax.set_title("spin-up (frames)", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_couette(rows, path):
    """rows: [(label, measures)] of the completed Couette runs."""
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    ref = next((m for label, m in rows if "(" not in label), rows[0][1])  # a completed run if any
    rr = np.linspace(ref["R1"], ref["R2"], 200)
    ax = axes[0]
    ax.plot(rr, ref["A"] * rr + ref["B"] / rr, "k-", lw=1.2, label="A r + B / r")
    for k, (label, m) in enumerate(rows):
        c, u = m["bins"]
        ax.plot(c, u, "o--" if "lattice" in label else ("o:" if "body wall" in label else "o-"), ms=3, lw=0.8,
                color=f"C{k}", label=label)
    ax.set_xlabel("r [m]")
    ax.set_ylabel("binned mean u_theta [m/s]")
    ax.set_title("profile in the last frame (bins of l0)", fontsize=9)
    ax = axes[1]
    for k, (label, m) in enumerate(rows):
        t, q = m["history"]
        dt = np.median(np.diff(t)) if len(t) > 1 else 1.0
        ax.plot(t, smooth(q, max(1, int(round(0.02 / dt)))), lw=1.6 if "2 mm" in label else 0.8,
                ls="--" if "lattice" in label else (":" if "body wall" in label else "-"), color=f"C{k}", label=label)
    ax.axhline(ref["torque_exact"], color="k", lw=1.2, label="-4 pi mu B")
    w0, w1 = ref["window"]
    ax.axvspan(w0, w1, color="0.9", zorder=0)
    lo = ref["torque_exact"]
    ax.set_ylim(2.0 * lo, -0.5 * lo)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("torque_z:rotor [N m / m] (0.02 s moving mean)")
    ax.set_title("torque on the rotor (grey: the averaging window)", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_free_rotor(m, path):
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.0))
    ax = axes[0]
    ax.plot(m["t"], m["w_drum"], label="omega:drum")
    ax.plot(m["t"], m["w_rotor"], label="omega:rotor")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("omega [rad/s]")
    ax.set_title("angular velocities", fontsize=9)
    ax = axes[1]
    ax.plot(m["t"], m["momentum"], label="I (omega(t) - omega(0))")
    ax.plot(m["t"], m["impulse"], "--", label="sum of torque_z:rotor x dt")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[N m s / m]")
    twin = ax.twinx()
    twin.plot(m["t"], m["momentum"] - m["impulse"], color="C2", lw=0.8)
    twin.set_ylabel("difference (green) [N m s / m]", color="C2")
    twin.tick_params(axis="y", colors="C2")
    ax.set_title("angular momentum against the torque's impulse", fontsize=9)
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figure_eccentric(m, path):
    ts = m["ts"]
    t, dt = ts["time"], ts["dt"]
    n = max(1, int(round(0.02 / np.median(dt[dt > 0]))))
    fig, ax = plt.subplots(figsize=(9, 4.2))
    for k, (column, label) in enumerate([("power:rotor", "shaft power (power:rotor)"),
                                         ("viscous_dissipation", "viscous dissipation"),
                                         ("pressure_power", "pressure_power"),
                                         ("collision_power", "collision_power")]):
        ax.plot(t, ts[column], color=f"C{k}", lw=0.3, alpha=0.3)
        ax.plot(t, smooth(ts[column], n), color=f"C{k}", lw=1.3, label=label)
    ax.axvspan(*m["window"], color="0.93", zorder=0)
    settled = t >= 0.25 * m["window"][0]  # the y range without the start-up spikes
    vals = np.concatenate([smooth(ts[c], n)[settled] for c in ["power:rotor", "viscous_dissipation",
                                                                  "pressure_power", "collision_power"]])
    span = vals.max() - vals.min()
    ax.set_ylim(vals.min() - 0.3 * span, vals.max() + 0.3 * span)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("power [W/m]")
    ax.set_title("eccentric rotor: every step (faint) and a 0.02 s moving mean; grey: the balance window", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# --- The page.

def pct(x, signed=False):
    if x is None or not np.isfinite(x):
        return "-"
    return f"{100 * x:+.2f} %" if signed else f"{100 * x:.2f} %"


def main(argv):
    quick = "--quick" in argv
    report_only = "--report-only" in argv
    os.makedirs(OUT, exist_ok=True)
    os.makedirs(FIG, exist_ok=True)
    started = time.time()
    runs = {}
    for key, case, overrides, label in RUNS:
        out = os.path.join(OUT, key)
        extra = [f"simulation.end_time={QUICK_END[case]}"] if quick else []
        t0 = time.time()
        s = run(case, out, overrides + extra, report_only)
        runs[key] = {"case": case, "overrides": overrides + extra, "label": label, "out": out, "summary": s}
        wall = s.get("wall_time_s")
        print(f"{label:36s} {status_text(s):24s} "
              + (f"{wall:.1f} s" if wall is not None else f"({time.time() - t0:.1f} s elapsed)"), flush=True)

    def measures(key, fn):
        try:
            return fn(runs[key]["out"], runs[key]["summary"])
        except (OSError, KeyError, ValueError, IndexError, StopIteration) as e:  # a run that left broken output
            print(f"{key}: cannot evaluate ({e!r})", flush=True)
            return None

    solid = measures("solid", solid_measures)
    couette_keys = [k for k, c, o, l in RUNS if c == "taylor_couette_2d.toml"]
    couette = {k: measures(k, couette_measures) for k in couette_keys}
    free = measures("free_rotor", free_rotor_measures)
    ecc = measures("eccentric", eccentric_measures)

    figures = {}
    if solid:
        figures["solid"] = "bodies_solid_rotation.png"
        figure_solid(solid, os.path.join(FIG, figures["solid"]))
    def clabel(k):
        s = runs[k]["summary"]
        return runs[k]["label"].replace("Couette, ", "") + ("" if ok(s) else f" ({status_text(s)})")

    crow = [(clabel(k), couette[k]) for k in couette_keys if couette[k]]
    if crow:
        figures["couette"] = "bodies_couette.png"
        figure_couette(crow, os.path.join(FIG, figures["couette"]))
    if free:
        figures["free"] = "bodies_free_rotor.png"
        figure_free_rotor(free, os.path.join(FIG, figures["free"]))
    if ecc:
        figures["ecc"] = "bodies_eccentric_power.png"
        figure_eccentric(ecc, os.path.join(FIG, figures["ecc"]))

    def fig_line(name, alt):
        if name in figures:
            return [f"![{alt}](figures/{figures[name]})", ""]
        return [f"(No figure: the run did not complete.)", ""]

    # --- The page.
    lines = page_header("Rigid bodies: verification cases", "study-bodies", "study_bodies.py", OUT, FINDINGS, quick,
                        report_only, started)
    lines[2] = lines[2].replace("(2 threads)", f"({THREADS} thread{'s' if THREADS > 1 else ''} per run)")
    lines += ["All four cases are 2D MPS runs in closed domains without gravity (compressibility 1e-7 1/Pa on the "
              "diagonal, the Kondo-Koshizuka source, ring placement unless noted; the case files' header comments "
              "give the reasons). What each one verifies:", "",
              "1. **Solid-body rotation** (`cases/solid_body_rotation_2d.toml`): a drum of radius R turned at omega "
              "by its wall (a rotating container body) spins the fluid up to u_theta = omega r, "
              "p(r) = rho omega^2 r^2 / 2 + const. Measured in the last frame: RMS(u_theta - omega r) / (omega R) "
              "with u_theta = (-y v_x + x v_y) / r, and RMS(p - rho omega^2 r^2 / 2 - mean) / (rho omega^2 R^2 / 2).",
              "2. **Taylor-Couette** (`cases/taylor_couette_2d.toml`): a rotor R1 at omega1 inside a fixed wall R2; "
              "u_theta(r) = A r + B / r with A = -omega1 R1^2 / (R2^2 - R1^2), B = omega1 R1^2 R2^2 / (R2^2 - R1^2), "
              "and the torque on the rotor -4 pi mu B per metre of depth (mu = rho nu). Measured: "
              "RMS(u_theta - A r - B / r) / (omega1 R1) over the fluid in the last frame, and the time mean of "
              "`torque_z:rotor` over the last quarter of the run against -4 pi mu B. Ring against lattice "
              "placement of the wall and rotor particles, and l0 = 3, 2, 1.5 mm with rings, with the no-slip wall "
              "velocity of Adami, Hu & Adams (2012) in the viscous term (`[mps] wall_velocity = \"no-slip\"`, the "
              "case's choice) and with the wall particles' own velocity (`\"body\"`, the default; docs/bodies.md: "
              "Loads).",
              "3. **Free rotor** (`cases/free_rotor_2d.toml`): the two-way coupling. A rotor of inertia I, free to "
              "turn, is driven by the fluid inside a drum spun up to its rate; I (omega(t) - omega(0)) must equal "
              "the impulse of the measured torque, sum of `torque_z:rotor` x `dt` over the steps (the largest "
              "difference over the run is given relative to the largest |I (omega - omega(0))|), and the rotor "
              "must reach the drum's rate.",
              "4. **Eccentric rotor** (`cases/eccentric_rotor_2d.toml`): the load exchange. Over the window "
              f"[{WINDOW_START:g} s, end] the shaft power (`power:rotor`, dt-weighted mean over the steps) against "
              "the viscous dissipation (`viscous_dissipation`, same mean) plus dKE/dt (`kinetic_energy` at the "
              "window's ends); the pressure correction's and the collision model's changes of the fluid's kinetic "
              "energy (`pressure_power`, `collision_power`) close the discrete budget "
              "(shaft + pressure_power + collision_power) / (dissipation + dKE/dt).", ""]

    lines += ["## Runs", "",
              "| run | status | particles (fluid / wall / dummy) | steps | wall time [s] | penetration corrections |",
              "|---|---|---|---|---|---|"]
    for key, case, overrides, label in RUNS:
        s = runs[key]["summary"]
        p = s.get("particles")
        lines.append(f"| {label} | {status_text(s)} | "
                     + (f"{p['fluid']:,} / {p['wall']:,} / {p['dummy']:,}" if p else "-") + " | "
                     + (f"{s['steps']:,}" if "steps" in s else "-") + " | "
                     + (f"{s['wall_time_s']:.1f}" if "wall_time_s" in s else "-") + " | "
                     + str(s.get("penetration_corrections", "-")) + " |")
    lines += ["", "Wall and dummy counts include the bodies' particles.", ""]

    lines += ["## Results", "", "| case | measure | result |", "|---|---|---|"]
    if solid:
        lines += [f"| solid-body rotation | RMS(u_theta - omega r) / (omega R), t = {solid['t']:.2f} s | "
                  f"{pct(solid['u_err'])} |",
                  f"| solid-body rotation | RMS(p - rho omega^2 r^2 / 2 - mean) / (rho omega^2 R^2 / 2) | "
                  f"{pct(solid['p_err'])} |"]
    else:
        lines.append(f"| solid-body rotation | - | {status_text(runs['solid']['summary'])} |")
    for k in couette_keys:
        m, lab = couette[k], clabel(k)
        if m:
            lines += [f"| Taylor-Couette, {lab} | profile RMS / (omega1 R1) | {pct(m['profile_err'])} |",
                      f"| Taylor-Couette, {lab} | torque {m['torque']:.5f} N m/m against {m['torque_exact']:.5f} | "
                      f"{pct(m['torque_err'], True)} |"]
        else:
            lines.append(f"| Taylor-Couette, {lab} | - | {status_text(runs[k]['summary'])} |")
    if free:
        lines += [f"| free rotor | max abs(I delta omega - impulse) / max abs(I delta omega) | {pct(free['max_rel'])} |",
                  f"| free rotor | (I delta omega - impulse) / (I delta omega) at t = {free['end']:.2f} s | "
                  f"{free['final_rel']:+.2e} |",
                  f"| free rotor | omega:rotor / omega:drum at t = {free['end']:.2f} s | {free['ratio']:.4f} |"]
    else:
        lines.append(f"| free rotor | - | {status_text(runs['free_rotor']['summary'])} |")
    if ecc:
        lines += [f"| eccentric rotor | shaft / (dissipation + dKE/dt) | {ecc['ratio']:.4f} |",
                  f"| eccentric rotor | (shaft + pressure_power + collision_power) / (dissipation + dKE/dt) | "
                  f"{ecc['budget']:.4f} |"]
    else:
        lines.append(f"| eccentric rotor | - | {status_text(runs['eccentric']['summary'])} |")
    lines.append("")

    lines += ["## 1. Solid-body rotation", ""]
    if solid:
        lines += [f"R = {solid['R']:g} m, omega = {solid['omega']:.4f} rad/s, nu = {solid['nu']:g} m^2/s, "
                  f"rho = {solid['rho']:g} kg/m^3 (from the run's resolved scene). Left: u_theta of every fluid "
                  "particle in the last frame; middle: its pressure less the mean of p - rho omega^2 r^2 / 2; "
                  "right: the velocity error in every frame (the spin-up).", ""]
    lines += fig_line("solid", "solid-body rotation")

    lines += ["## 2. Taylor-Couette", ""]
    ref = next((couette[k] for k in couette_keys if couette[k] and ok(runs[k]["summary"])), None)
    if ref:
        lines += [f"R1 = {ref['R1']:g} m, omega1 = {ref['omega']:g} rad/s, R2 = {ref['R2']:g} m, nu = {ref['nu']:g} "
                  f"m^2/s, rho = {ref['rho']:g} kg/m^3: A = {ref['A']:.4f} 1/s, B = {ref['B']:.4e} m^2/s, "
                  f"-4 pi mu B = {ref['torque_exact']:.5f} N m per metre of depth. The torque is the time mean "
                  f"over [{ref['window'][0]:.2f}, {ref['window'][1]:.2f}] s, the last quarter of the run; its error is "
                  "T / T_exact - 1 (negative: smaller in magnitude). A run that went "
                  "unstable is measured up to its failure (marked).", ""]
    lines += ["| placement | wall velocity | l0 [mm] | fluid particles | steps | wall time [s] | "
              "profile RMS / (omega1 R1) | torque [N m/m] | torque error | shaft / (diss. + dKE/dt) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for k in couette_keys:
        m, s = couette[k], runs[k]["summary"]
        placement = "lattice" if "lattice" in k else "rings"
        if m and not ok(s):
            placement += f" ({status_text(s)}; the last good frame, the torque over [{m['window'][0]:.2f}, {m['window'][1]:.2f}] s)"
        if m:
            lines.append(f"| {placement} | {m['wall']} | {m['l0'] * 1000:g} | {s['particles']['fluid']:,} | "
                         f"{s['steps']:,} | {s['wall_time_s']:.1f} | {pct(m['profile_err'])} | {m['torque']:.5f} | "
                         f"{pct(m['torque_err'], True)} | {m['balance']:.4f} |")
        else:
            l0 = next((float(o.split("=")[1]) for o in runs[k]["overrides"] if o.startswith("simulation.spacing=")), None)
            lines.append(f"| {placement} | - | {'-' if l0 is None else f'{l0 * 1000:g}'} | - | - | - | "
                         f"{status_text(s)} | - | - | - |")
    lines += [""]
    # Observed orders of convergence between successive spacings, p = ln(e1 / e2) / ln(h1 / h2).
    for wall in WALL_VELOCITIES:
        series_ = [couette[k] for k in couette_keys if couette[k] and "lattice" not in k and ok(runs[k]["summary"])
                   and couette[k]["wall"] == wall]
        if len(series_) < 2:
            continue
        def orders(key):
            return ", ".join(f"{np.log(abs(a[key]) / abs(b[key])) / np.log(a['l0'] / b['l0']):.2f} "
                             f"({a['l0'] * 1000:g} -> {b['l0'] * 1000:g} mm)" for a, b in zip(series_, series_[1:]))
        lines.append(f"- Observed order, {wall} wall: torque error {orders('torque_err')}; "
                     f"profile error {orders('profile_err')}.")
    lines += ["", "Left: u_theta binned by r (bins one l0 wide) in the last frame; right: the torque on the rotor "
              "(a 0.02 s moving mean of the samples), with the analytic value. Dotted: the body wall velocity.", ""]
    lines += fig_line("couette", "Taylor-Couette")

    lines += ["## 3. Free rotor", ""]
    if free:
        lines += [f"I = {free['inertia']:g} kg m^2 per metre of depth. Final rates at t = {free['end']:.2f} s: drum "
                  f"{free['w_drum'][-1]:.4f} rad/s, rotor {free['w_rotor'][-1]:.4f} rad/s (ratio "
                  f"{free['ratio']:.4f}). I (omega(t) - omega(0)) = {free['momentum'][-1]:.5f} N m s/m at the end, "
                  f"the torque's impulse {free['impulse'][-1]:.5f}; the largest difference over the run is "
                  f"{pct(free['max_rel'])} of the largest |I (omega - omega(0))|.", ""]
    lines += fig_line("free", "free rotor")

    lines += ["## 4. Eccentric rotor: power balance", ""]
    if ecc:
        w0, w1 = ecc["window"]
        lines += [f"Window [{w0:.4f}, {w1:.4f}] s, dt-weighted means over its steps [W/m]:", "",
                  "| shaft power | viscous dissipation | dKE/dt | pressure_power | collision_power | "
                  "shaft / (diss. + dKE/dt) | (shaft + pressure + collision) / (diss. + dKE/dt) |",
                  "|---|---|---|---|---|---|---|",
                  f"| {ecc['shaft']:.5f} | {ecc['dissipation']:.5f} | {ecc['dke']:.2e} | {ecc['pressure']:.5f} | "
                  f"{ecc['collision']:.5f} | {ecc['ratio']:.4f} | {ecc['budget']:.4f} |", ""]
    lines += fig_line("ecc", "eccentric rotor powers")

    lines += ["## Commands", "", "The whole study, then the page alone from the existing runs:", "", "```",
              "make study-bodies", "/usr/bin/python3 scripts/study_bodies.py --report-only", "```", "",
              "The runs (from the repository root):", "", "```"]
    for key, case, overrides, label in RUNS:
        lines.append(" ".join(shlex.quote(c) for c in command(case, runs[key]["out"], runs[key]["overrides"])))
    lines += ["```", ""]
    with open(DOC, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
