#!/usr/bin/python3
"""Prints a short result of a finished run from its summary.json (used by `make run`)."""
import json
import os
import sys


FRONTS = [("martin_moyce", "leading particle + l0/2"),
          ("martin_moyce_third", "third-largest x (as the peer codes were scored)")]


def main(out_dir: str) -> int:
    path = os.path.join(out_dir, "summary.json")
    if not os.path.exists(path):
        print(f"no summary at {path}")
        return 1
    with open(path) as f:
        s = json.load(f)
    p = s["particles"]
    print("\n== ringflow result ==")
    print(f"case {s['case']} ({s['method']}, {s['dimension']}D, kernel {s['kernel']}): status {s['status']}")
    print(f"particles: {p['fluid']} fluid, {p['wall']} wall, {p['dummy']} dummy; lost over the top: {s['lost_particles']}")
    print(f"steps {s['steps']}, simulated {s['simulated_time']:.3f} s, wall {s['wall_time_s']:.2f} s, "
          f"{s['particle_steps_per_s']:.3g} particle-steps/s")
    v = s.get("validation") or {}
    # The two front definitions of docs/output.md, each raw and with the customary +0.175 shift in T.
    for prefix, label in FRONTS:
        if prefix + "_rms" not in v:
            continue
        if v[prefix + "_rms"] is None:  # the run ended before the front met the table
            print(f"Martin & Moyce front error, {label}: no comparison (no table point within the simulated time)")
            continue
        print(f"Martin & Moyce front error, {label}: RMS {100 * v[prefix + '_rms']:.1f} % "
              f"(max {100 * v[prefix + '_max']:.1f} %) over {v[prefix + '_points']} points; "
              f"+0.175 shift in T: RMS {100 * v[prefix + '_rms_shift_0.175']:.1f} % "
              f"(max {100 * v[prefix + '_max_shift_0.175']:.1f} %)")
    if "partial" in v:
        print(f"note: {v['partial']}")
    print(f"results: {out_dir}/ particles.h5 particles.xdmf (ParaView) timeseries.csv summary.json")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "out/dam_break_2d"))
