#!/usr/bin/python3
"""The resting column and the MPS defaults (issue 12), written to docs/validation/mps-column.md with
the figure docs/validation/figures/mps_column.png (`make study-mps` runs it after study_mps.py).

A ladder of variants from the paper's standard MPS to ringflow's defaults, one change at a time,
each on the resting column (cases/hydrostatic_2d.toml run for 10 s; the resting_column probe's
fluctuation, mean error, energy ratio, drift and interior surface flags over t > 1 s) and on the
2D dam break (cases/dam_break_2d.toml, 1 s; both front definitions against Martin & Moyce), then
the defaults and the standard baseline at l0 = 4 mm, and the stability of the defaults on dam
breaks of three aspect ratios run to 2 s past the impact.

usage: scripts/study_mps_column.py [--quick] [--report-only] [--resume] [--threads N]
  --quick: 1.5 s columns and only the first ladder steps (a smoke test); --report-only: rebuild the
  page from the runs already in out/study_mps_column; --resume: keep the runs already there that
  were made with the same overrides
"""
import json
import os
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from study_mps import series  # noqa: E402  (a column of a run's timeseries.csv)

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
BINARY = os.path.join(ROOT, "build", "ringflow")
OUT = os.path.join(ROOT, "out", "study_mps_column")
DOC = os.path.join(ROOT, "docs", "validation", "mps-column.md")
FIG = os.path.join(ROOT, "docs", "validation", "figures", "mps_column.png")
COLUMN_PE = 0.5 * 1000.0 * 9.8 * 0.4 * 0.4 * 0.2  # [J/m]: 1/2 rho g H^2 W

# The paper's standard MPS: every key that the defaults changed, set back (cases/dam_break_2d_standard.toml).
PAPER = ["mps.kernel=standard", "mps.source=standard", "mps.source_relaxation=0.2", "mps.radius_density=2.1",
         "mps.gradient=minimum", "mps.surface_pressure=zero", "mps.compressibility=0", "mps.wall_collision_distance=0.5",
         "mps.surface_count_threshold=0"]
STABILISED = ["mps.kernel=hyperbolic", "mps.source=kondo-koshizuka"]


def variant(base, *changes):
    """base with the keys of `changes` replaced."""
    keys = {c.split("=")[0] for c in changes}
    return [b for b in base if b.split("=")[0] not in keys] + list(changes)


# (tag, label, overrides): each step changes one thing from the step before.
LADDER = [
    ("standard", "standard MPS (standard kernel, Eq. 10 x 0.2; the paper's baseline)", PAPER),
    ("paper", "the paper's stabilised MPS (hyperbolic kernel, Eq. 11)", variant(PAPER, *STABILISED)),
    ("r31", "+ number-density radius 3.1 l0", variant(PAPER, *STABILISED, "mps.radius_density=3.1")),
    ("compr", "+ compressibility 4.5e-10 1/Pa",
     variant(PAPER, *STABILISED, "mps.radius_density=3.1", "mps.compressibility=4.5e-10")),
    ("corr", "+ corrected gradient (corrected-minimum)",
     variant(PAPER, *STABILISED, "mps.radius_density=3.1", "mps.compressibility=4.5e-10", "mps.gradient=corrected-minimum")),
    ("wall07", "+ wall collision 0.7 l0",
     variant(PAPER, *STABILISED, "mps.radius_density=3.1", "mps.compressibility=4.5e-10", "mps.gradient=corrected-minimum",
             "mps.wall_collision_distance=-1")),
    ("extrap", "+ extrapolated surface pressure",
     variant(PAPER, *STABILISED, "mps.radius_density=3.1", "mps.compressibility=4.5e-10", "mps.gradient=corrected-minimum",
             "mps.wall_collision_distance=-1", "mps.surface_pressure=extrapolated")),
    ("default", "+ neighbour-count surface criterion 0.85 = **ringflow's defaults**", []),
]
# Alternatives at the defaults' other settings. (The kondo kernel with Eq. 11 is refused by the
# scene since issue 12; its runs before the refusal are in docs/validation/mps-column-findings.md.)
OTHERS = [
    ("default_standard", "defaults with the standard kernel and Eq. 10 x 0.2 (the claim's partner)",
     ["mps.kernel=standard", "mps.source=standard", "mps.source_relaxation=0.2"]),
    ("default_consistent", "defaults with gradient = corrected (p_hat = p_i)", ["mps.gradient=corrected"]),
]
FINE = [("default_4mm", "ringflow's defaults, l0 = 4 mm", ["simulation.spacing=0.004"]),
        ("standard_4mm", "standard MPS, l0 = 4 mm", PAPER + ["simulation.spacing=0.004"])]
# Dam breaks of other aspect ratios (width : height) in tanks 4 and 8 column widths long, with the
# defaults, to 2 s past the impact on the far wall (front speed about 2 sqrt(g H)).
ASPECTS = [("1:2", 0.2, 0.4), ("1:1", 0.2, 0.2), ("2:1", 0.4, 0.2)]


def run(case, out, overrides, threads, report_only, resume=False):
    done = os.path.join(out, "summary.json")
    if report_only or (resume and os.path.exists(done) and os.path.exists(os.path.join(out, "overrides.json"))
                       and json.load(open(os.path.join(out, "overrides.json"))) == overrides):
        return json.load(open(done))
    cmd = [BINARY, "run", case, "--out", out, "--quiet", "--threads", str(threads)]
    for o in overrides:
        cmd += ["--set", o]
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if not os.path.exists(done):  # refused by the scene (exit 2): nothing was written
        os.makedirs(out, exist_ok=True)
        message = (r.stderr.strip().splitlines() or ["no output"])[0]
        s = {"status": "refused", "message": message, "simulated_time": 0.0, "wall_time_s": 0.0, "lost_particles": 0}
        with open(done, "w") as f:
            json.dump(s, f)
    s = json.load(open(done))
    with open(os.path.join(out, "overrides.json"), "w") as f:
        json.dump(overrides, f)
    return s


def aspect_scene(path, name, width, height, tank, end_time):
    with open(path, "w") as f:
        f.write(f"""[simulation]
name = "{name}"
method = "mps"
dimension = 2
spacing = 0.008
end_time = {end_time}
output_interval = 0.05
[fluid]
[mps]
solver_tolerance = 1.0e-5
[[fluid_region]]
min = [0.0, 0.0]
max = [{width}, {height}]
[[wall]]
shape = "tank"
min = [0.0, 0.0]
max = [{tank}, 1.0]
""")


def status(s):
    if s["status"] == "refused":
        return "refused by the scene"
    return "ok" if s["status"] == "ok" else f"{s['status']} at t = {s['simulated_time']:.2f} s"


def column_cells(s):
    v = s.get("validation", {}).get("resting_column:column")
    if s["status"] != "ok" or not v:
        return f"{status(s)} | - | - | - | -"
    return (f"{v['interior_surface_flags']} ({v['interior_surface_flags_max']}) | {v['fluctuation']:.4f} | "
            f"{100 * v['mean_error']:.2f} % | {v['energy_ratio']:.2e} | {100 * v['drift']:+.3f} %")


def front_cells(s):
    v = s.get("validation", {})
    def pct(key):
        return f"{100 * v[key]:.1f}" if key in v else "-"
    head = "" if s["status"] == "ok" else f"({status(s)}) "
    return (head + f"{pct('martin_moyce_rms')} / {pct('martin_moyce_rms_shift_0.175')} | "
            f"{pct('martin_moyce_third_rms')} / {pct('martin_moyce_third_rms_shift_0.175')}")


def main(argv):
    quick = "--quick" in argv
    report_only = "--report-only" in argv
    resume = "--resume" in argv
    threads = int(argv[argv.index("--threads") + 1]) if "--threads" in argv else 2
    os.makedirs(OUT, exist_ok=True)
    started = time.time()
    column_end = 1.5 if quick else 10.0
    hydro = os.path.join(ROOT, "cases", "hydrostatic_2d.toml")
    dam = os.path.join(ROOT, "cases", "dam_break_2d.toml")
    rows = []
    variants = LADDER[:2] if quick else LADDER + OTHERS + FINE
    for tag, label, overrides in variants:
        col = run(hydro, os.path.join(OUT, "column_" + tag), overrides + [f"simulation.end_time={column_end}"],
                  threads, report_only, resume)
        db = run(dam, os.path.join(OUT, "dam_" + tag), overrides, threads, report_only, resume)
        rows.append((tag, label, col, db))
        print(f"{tag:20s} column {status(col):24s} dam {status(db)}", flush=True)
    aspects = []
    for name, width, height in ([] if quick else ASPECTS):
        for lengths in (4, 8):
            tank = lengths * width
            end = round((tank - width) / (2.0 * (9.8 * height) ** 0.5) + 2.0, 1)
            tag = f"aspect_{name.replace(':', 'to')}_{lengths}w"
            scene = os.path.join(OUT, tag + ".toml")
            if not report_only:
                aspect_scene(scene, tag, width, height, tank, end)
            s = run(scene, os.path.join(OUT, tag), [], threads, report_only, resume)
            aspects.append((name, lengths, tank, end, s))
            print(f"{tag:20s} {status(s)}", flush=True)

    # --- The figure: the probe near the floor (the baseline and the paper's scheme, then the
    # defaults on their own scale) and the energy ratio of all three.
    names = {"standard": "standard MPS", "paper": "the paper's stabilised MPS", "default": "ringflow's defaults"}
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    exact = (0.4 - 0.02) / 0.4
    for k, tag in enumerate(["standard", "paper", "default"]):
        out = os.path.join(OUT, "column_" + tag)
        if not os.path.exists(os.path.join(out, "timeseries.csv")):
            continue
        t, p = series(out, "pressure:y0.02")
        ax = axes[1] if tag == "default" else axes[0]
        ax.plot(t, p / (1000 * 9.8 * 0.4), lw=0.5, color=f"C{k}", label=names[tag], zorder=3 - k)
        t, ke = series(out, "kinetic_energy")
        axes[2].semilogy(t, np.maximum(ke / COLUMN_PE, 1e-9), lw=0.6, color=f"C{k}", label=names[tag])
    for ax in axes[:2]:
        ax.axhline(exact, color="k", ls="--", lw=0.8, label="rho g (H - y)", zorder=5)
        ax.set_ylabel("p / rho g H at y = 0.02 m")
        ax.legend(fontsize=8, loc="upper right")
    axes[1].set_ylim(exact - 0.06, exact + 0.06)
    axes[0].set_title("Resting column (0.2 x 0.4 m, l0 = 8 mm): the probe near the floor and the kinetic energy")
    axes[2].set_ylabel("kinetic / potential energy")
    axes[2].set_xlabel("t [s]")
    axes[2].legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(FIG, dpi=110)
    plt.close(fig)

    # --- The page.
    lines = ["# The resting column and the MPS defaults (issue 12)", "",
             "Generated by `make study-mps` (`scripts/study_mps_column.py`" + (" --quick" if quick else "") + ") on "
             + time.strftime("%Y-%m-%d")
             + ("" if report_only else f" in {(time.time() - started) / 60:.0f} min")
             + f" on this 2-core machine ({threads} threads); wall times depend on what else ran: compare within "
             "a table.", ""]
    findings = os.path.join(ROOT, "docs", "validation", "mps-column-findings.md")
    if os.path.exists(findings):
        lines += open(findings).read().rstrip().split("\n") + [""]
    lines += ["## The ladder: from standard MPS to the defaults", "",
              f"Column: `cases/hydrostatic_2d.toml` (25 x 50 particles, l0 = 8 mm, H = 0.4 m) for {column_end:g} s, the "
              "`resting_column` probe over t > 1 s (docs/output.md): interior surface flags (deeper than 3 l0; "
              "total over the samples, most at once), fluctuation / rho g H, mean error, energy ratio, drift. "
              "Dam break: `cases/dam_break_2d.toml` (1 s) with the same overrides: front RMS error against Martin & "
              "Moyce raw / +0.175 shifted, by the leading particle + l0/2 and by the third-largest x.", "",
              "| variant | column flags | fluctuation | mean error | energy ratio | drift | front raw / shifted | "
              "third-x raw / shifted | column wall [s] | dam wall [s] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for tag, label, col, db in rows:
        lines.append(f"| {label} | {column_cells(col)} | {front_cells(db)} | {col['wall_time_s']:.0f} | "
                     f"{db['wall_time_s']:.1f} |")
    lines += ["", "Overrides of each row (`--set`):", ""]
    for tag, label, overrides in variants:
        lines.append(f"- `{tag}`: " + (" ".join(f"`{o}`" for o in overrides) if overrides else "(none)"))
    lines += ["", "![resting column](figures/mps_column.png)", "",
              "The probe at y = 0.02 m (kernel-weighted over its neighbours, every step) for the baseline and the "
              "paper's scheme (top) and for the defaults (middle, on a scale 50 times finer), and the kinetic over the "
              "potential energy of the column (bottom).", ""]
    if aspects:
        lines += ["## Stability of the defaults: dam breaks of other aspect ratios", "",
                  "Columns of width : height in tanks 4 and 8 column widths long (1 m walls, l0 = 8 mm), run with the "
                  "defaults to about 2 s past the impact on the far wall.", "",
                  "| width : height | tank [m] | end [s] | status | lost | max speed [m/s] | wall [s] |",
                  "|---|---|---|---|---|---|---|"]
        for name, lengths, tank, end, s in aspects:
            _, u = series(os.path.join(OUT, f"aspect_{name.replace(':', 'to')}_{lengths}w"), "max_speed")
            lines.append(f"| {name} | {tank:g} ({lengths} widths) | {end:g} | {status(s)} | {s['lost_particles']} | "
                         f"{u.max():.2f} | {s['wall_time_s']:.0f} |")
        lines.append("")
    with open(DOC, "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
