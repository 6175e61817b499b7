"""What the steady runs' under-relaxation costs and what changing it moves: each channel run at
level small with the production relaxation factors (system/fvSolution: U 0.7, k and omega
0.7, p 0.5) and with the given ones, to the pipeline's own verdict (runTimeControl's stop, the
judge's continuation).

    .venv/bin/python benchmarks/cfd_relaxation.py [--u 0.8] [--turbulence 0.8] [--p 0.6]
                                                  [--ranks 1] [CHANNEL ...]

Prints, per channel and factors: status, iterations, solver time, and the changed run's flow
rate and pressure drop against the production one (relative): OpenFOAM's steady answer depends
on the momentum relaxation through the face fluxes' interpolation, so this is the answer's own
dependence on a solver setting, to set beside the grid uncertainty (docs/theory/cfd.md,
grid convergence).
Default channels: the 15 s bar's cosine_bump_re2000 and, when present, the
baseline's shapes. A lever for the bar only if it moves the answers less than the level-to-level
differences the grid study resolves; adopting it reruns every reference and the calibration.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cfd_steady_small import ROOT, default_channels, relative_changes, run  # noqa: E402

from pipeline.channels import channel_path  # noqa: E402
from pipeline.params import channel_mesh_config  # noqa: E402
from pipeline.settings import load_config  # noqa: E402

#: The lines of the fvSolution template's relaxationFactors block, each with its value.
FACTOR_LINES = {"u": r'(\n\s+U\s+)([0-9.]+)(;)', "turbulence": r'(\n\s+"\.\*"\s+)([0-9.]+)(;)',
                "p": r'(\n\s+p\s+)([0-9.]+)(;)'}


def set_relaxation(fv_solution: Path, factors: dict) -> dict:
    """Rewrite the case's relaxation factors (a key left out: kept); returns the ones it now
    has."""
    text = fv_solution.read_text()
    head, block = text.split("relaxationFactors", 1) if "relaxationFactors" in text else (
        text, "")
    found = {}
    for key, pattern in FACTOR_LINES.items():
        match = re.search(pattern, block)
        if match is None:
            raise SystemExit(f"{fv_solution}: no relaxation factor line for {key} "
                             "(the fvSolution template changed; update FACTOR_LINES)")
        value = factors.get(key)
        if value is not None:
            block = block[:match.start(2)] + f"{value:g}" + block[match.end(2):]
        found[key] = float(value if value is not None else match.group(2))
    fv_solution.write_text(head + "relaxationFactors" + block)
    return found


def run_with(channel_file: Path, ranks: int, work: Path, config: dict, factors: dict) -> dict:
    used = {}
    summary = run(channel_file, ranks, work, config, prepare=lambda case: used.update(
        set_relaxation(case / "system" / "fvSolution", factors)))
    summary["relaxation"] = used
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--u", type=float, default=0.8)
    parser.add_argument("--turbulence", type=float, default=0.8)
    parser.add_argument("--p", type=float, default=0.6)
    parser.add_argument("--ranks", type=int, default=1)
    parser.add_argument("channels", nargs="*")
    args = parser.parse_args()
    for key in ("u", "turbulence", "p"):
        if not 0 < getattr(args, key) <= 1:
            parser.error(f"--{key} must be in (0, 1], got {getattr(args, key)}")
    config = load_config()
    names = args.channels or default_channels()
    changed = {"u": args.u, "turbulence": args.turbulence, "p": args.p}
    print(f"{'channel':22s} {'U/k,w/p':>13s} status        iterations  solve_s "
          f"{'d_flow':>9s} {'d_dp':>9s}")
    for name in names:
        channel_file = channel_path(name, ROOT)
        settings = {**config, "mesh": channel_mesh_config(config, name)}  # as the mesh rule
        summaries = []
        for factors in ({}, changed):
            with tempfile.TemporaryDirectory() as tmp:
                summaries.append(run_with(channel_file, args.ranks, Path(tmp), settings, factors))
        base = summaries[0]
        for s in summaries:
            f = s["relaxation"]
            changes = "" if s is base else relative_changes(s, base)
            print(f"{name:22s} {f['u']:g}/{f['turbulence']:g}/{f['p']:g}".ljust(36)
                  + f" {s['status']:13s} {s['iterations']:10d} {s['wall_time_s']:8.1f} "
                  + changes, flush=True)


if __name__ == "__main__":
    main()
