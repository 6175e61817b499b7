"""The verification gate: reduced-vs-CFD errors of a CI set of channels against tolerances.

``cases/tolerances.yaml`` names the channels, the level and, per channel, the largest allowed
absolute value of each error metric of :mod:`pipeline.compare`. The gate fails when a CFD run of
the set did not converge or when any error passes its tolerance. The errors are recomputed from
each run's summary and wall data with the production reduced model as ``reduced-model run``
uses it (reduced_model.production_flow_options, read at call time), so a change of a production
default is judged too; the same CFD answers can judge a variant (``separation_ratio``,
``upstream_area_term``: the broken models of the gate's tests).

    python -m pipeline.gate             # check the current results (after snakemake)
    python -m pipeline.gate --propose   # measured errors + margin, to review into the file
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from channel_format import load_channel, read_mapping_file
from pipeline.channels import channel_path, result_dir
from pipeline.compare import compare
from pipeline.post import read_wall_csv

ROOT = Path(__file__).resolve().parents[1]
TOLERANCES = ROOT / "cases" / "tolerances.yaml"
METRICS = ("flow_rate_error", "separation_error_gaps", "pressure_rms_error",
           "pressure_max_error", "velum_force_error")


def load_tolerances(path: Path = TOLERANCES) -> dict:
    raw = read_mapping_file(Path(path), "tolerance file", "with keys level, margin, channels")
    for name, metrics in raw.get("channels", {}).items():
        unknown = set(metrics) - set(METRICS)
        if unknown:
            raise ValueError(f"{path}: channel {name}: unknown metric(s) {sorted(unknown)}; "
                             f"known: {', '.join(METRICS)}")
    return raw


def errors(name: str, level: str, root: Path = ROOT, **model) -> dict:
    """The comparison row of one channel's CFD result against the reduced model ``model``."""
    folder = result_dir(name, level, root)
    summary = json.loads((folder / "summary.json").read_text())
    channel = load_channel(channel_path(name, root))
    profiles = read_wall_csv(folder / "walls.csv") or None
    return compare(channel, summary, profiles, **model)


def check(tolerances: dict, root: Path = ROOT, **model) -> list[str]:
    """Failures (empty when the gate passes) of the reduced model ``model``."""
    level = tolerances["level"]
    failures = []
    for name, limits in tolerances["channels"].items():
        row = errors(name, level, root, **model)
        if not row.get("converged"):
            failures.append(f"{name}/{level}: the CFD run did not converge ({row.get('status')})")
            continue
        for metric, limit in limits.items():
            value = row.get(metric)
            if value is None:
                failures.append(f"{name}/{level}: {metric} could not be measured")
            elif abs(value) > limit:
                failures.append(f"{name}/{level}: |{metric}| = {abs(value):.4f} > {limit}")
    return failures


def propose(tolerances: dict, root: Path = ROOT) -> str:
    """Tolerance lines: measured |error| + margin, rounded up to 0.001."""
    level, margin = tolerances["level"], float(tolerances["margin"])
    lines = ["channels:"]
    for name in tolerances["channels"]:
        row = errors(name, level, root)
        lines.append(f"  {name}:")
        for metric in METRICS:
            value = row.get(metric)
            if value is None:
                continue
            limit = np.ceil((abs(value) + margin) * 1000) / 1000
            lines.append(f"    {metric}: {limit:.3f}  # measured {value:+.4f}, + {margin}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="reduced-vs-CFD tolerance gate")
    parser.add_argument("--tolerances", type=Path, default=TOLERANCES)
    parser.add_argument("--propose", action="store_true")
    args = parser.parse_args(argv)
    tolerances = load_tolerances(args.tolerances)
    if args.propose:
        print(propose(tolerances))
        return 0
    failures = check(tolerances)
    for failure in failures:
        print(f"FAIL {failure}")
    print("gate: " + ("passed" if not failures else f"{len(failures)} failure(s)"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
