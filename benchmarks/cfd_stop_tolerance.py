"""What the steady runs' stopping rule costs and buys: each channel run at level small twice, with
the configured `solver.stop_tolerance` and with FACTOR times it (default 10), on 2 ranks.

    .venv/bin/python benchmarks/cfd_stop_tolerance.py [--factor F] [CHANNEL ...]

A steady run stops once its free output (the flow rate at a given pressure drop, or the inlet
pressure at a given flow) stays within stop_tolerance of its running average and the U, k and
omega residuals are below a tenth of the verdict's bounds (pipeline/foam/case.py). Prints, per
channel and tolerance: status, iterations, solver time, and the looser run's change of flow
rate, pressure drop (relative) and first separation point (the larger change of the two
walls', in minimum gaps) against the configured one: the iterative error a looser rule would
add, to set beside the grid uncertainty (docs/theory/cfd.md, grid convergence). Default channels:
cosine_bump_re2000, cosine_bump_re100 and, when present, the baseline's shapes.
"""

from __future__ import annotations

import argparse
import copy
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cfd_steady_small import ROOT, run  # noqa: E402

from channel_format import load_channel  # noqa: E402
from pipeline.channels import channel_path  # noqa: E402
from pipeline.params import channel_mesh_config  # noqa: E402
from pipeline.settings import load_config  # noqa: E402


def separation_change_gaps(run: dict, base: dict, gap_m: float) -> float | None:
    """Largest change of a wall's first separation point between two runs, in minimum gaps
    (None if neither wall separates in both)."""
    changes = [abs(run["walls"][w]["separation_m"][0] - base["walls"][w]["separation_m"][0])
               for w in ("lower", "upper")
               if run["walls"][w]["separation_m"] and base["walls"][w]["separation_m"]]
    return max(changes) / gap_m if changes else None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--factor", type=float, default=10.0)
    parser.add_argument("channels", nargs="*")
    args = parser.parse_args()
    config = load_config()
    looser = copy.deepcopy(config)
    looser["solver"]["stop_tolerance"] = args.factor * config["solver"]["stop_tolerance"]
    names = args.channels or ["cosine_bump_re2000", "cosine_bump_re100"] + sorted(
        p.stem for p in (ROOT / "results" / "channels").glob("baseline_t*.yaml"))
    print(f"{'channel':22s} {'stop_tolerance':>14s} status        iterations  solve_s "
          f"{'d_flow':>9s} {'d_dp':>9s} {'d_sep_gaps':>10s}")
    for name in names:
        channel_file = channel_path(name, ROOT)
        gap = load_channel(channel_file).min_gap_m
        summaries = []
        for settings in (config, looser):
            settings = {**settings, "mesh": channel_mesh_config(config, name)}  # as the rule
            with tempfile.TemporaryDirectory() as tmp:
                summaries.append(run(channel_file, 2, Path(tmp), settings))
        base = summaries[0]
        for settings, s in zip((config, looser), summaries):
            changes = ""
            if s is not base:
                d_sep = separation_change_gaps(s, base, gap)
                d_sep = f"{d_sep:10.4f}" if d_sep is not None else f"{'-':>10s}"
                changes = (f"{s['flow_rate_m3s'] / base['flow_rate_m3s'] - 1:+9.1e} "
                           f"{s['pressure_drop_pa'] / base['pressure_drop_pa'] - 1:+9.1e} "
                           f"{d_sep}")
            print(f"{name:22s} {settings['solver']['stop_tolerance']:14.1e} "
                  f"{s['status']:13s} {s['iterations']:10d} {s['wall_time_s']:8.1f} {changes}",
                  flush=True)


if __name__ == "__main__":
    main()
