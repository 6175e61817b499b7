"""The verification gate: reduced-vs-CFD errors of a CI set of channels against tolerances, per
flow model.

``cases/tolerances.yaml`` names the channels and the level and, per flow model, two kinds of
bound on the absolute value of the error metrics of :mod:`pipeline.compare`:

- ``claims``: metric -> bound on every channel of the set, a statement about the model's
  physics in the set's regime (written in the file's comments);
- ``locks``: channel -> metric -> bound, regression locks (the error measured when the file
  was written plus a margin), which claim nothing.

The gate fails when a CFD run of the set did not converge or when any error passes its bound.
The errors are recomputed from each run's summary and wall data with the reduced model as
``reduced-model run`` uses it (reduced_model.production_flow_options, read at call time) with
only the flow model's name changed, so a change of a production default is judged too; the
same CFD answers judge a variant (``separation_ratio``, ``upstream_area_term``, ...: the broken
models of the gate's tests).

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
from pipeline.channels import REDUCED_SHAPE_PREFIX, channel_path, result_dir
from pipeline.compare import FLOW_MODELS, compare
from pipeline.post import read_wall_csv
from pipeline.response import STATES_FILE, read_state
from reduced_model import production_flow_options

#: The project's folder: the working directory the workflow runs in.
ROOT = Path(".")
TOLERANCES = Path("cases") / "tolerances.yaml"
#: The reduced solver's velum states of the shapes it made (pipeline.response).
STATES = Path("results") / "reduced" / "baseline" / STATES_FILE
RESPONSE_METRICS = ("velum_response_error", "face_displacement_rms_error")
METRICS = ("flow_rate_error", "separation_error_gaps", "pressure_rms_error",
           "pressure_max_error", "velum_force_error", *RESPONSE_METRICS)


def load_tolerances(path: Path = TOLERANCES) -> dict:
    raw = read_mapping_file(Path(path), "tolerance file",
                            "with keys level, margin, channels, models")
    for model, entry in (raw.get("models") or {}).items():
        if model not in FLOW_MODELS:
            raise ValueError(f"{path}: models: unknown flow model {model!r}; known: "
                             f"{', '.join(FLOW_MODELS)}")
        limits = [entry.get("claims") or {}] + list((entry.get("locks") or {}).values())
        for metrics in limits:
            unknown = set(metrics) - set(METRICS)
            if unknown:
                raise ValueError(f"{path}: models.{model}: unknown metric(s) "
                                 f"{sorted(unknown)}; known: {', '.join(METRICS)}")
        unknown = set(entry.get("locks") or {}) - set(raw["channels"])
        if unknown:
            raise ValueError(f"{path}: models.{model}.locks: channel(s) {sorted(unknown)} are "
                             "not in 'channels'")
    return raw


def errors(name: str, level: str, root: Path = ROOT, **variant) -> dict:
    """The comparison row of one channel's CFD result against the reduced model ``variant``
    (options of pipeline.compare.reduced_answer, ``model`` among them)."""
    folder = result_dir(name, level, root)
    summary = json.loads((folder / "summary.json").read_text())
    channel = load_channel(channel_path(name, root))
    profiles = read_wall_csv(folder / "walls.csv") or None
    velum = read_state(Path(root) / STATES, name)
    return compare(channel, summary, profiles, velum=velum, **variant)


def bounds(tolerances: dict, model: str, name: str) -> dict:
    """metric -> (bound, kind) of ``model`` on channel ``name``: the tighter of its claim and
    its lock."""
    entry = (tolerances.get("models") or {}).get(model) or {}
    out = {m: (float(v), "claim") for m, v in (entry.get("claims") or {}).items()}
    for metric, value in ((entry.get("locks") or {}).get(name) or {}).items():
        if metric not in out or float(value) < out[metric][0]:
            out[metric] = (float(value), "lock")
    return out


def check(tolerances: dict, root: Path = ROOT, model: str | None = None, **variant) -> list[str]:
    """Failures (empty when the gate passes) of the flow model ``model`` (the production one
    when None), or of its variant ``variant``, against that model's bounds."""
    model = model or production_flow_options()["model"]
    if model not in (tolerances.get("models") or {}):
        return [f"flow model {model!r} has no entry under 'models' in the tolerance file"]
    level = tolerances["level"]
    failures = []
    for name in tolerances["channels"]:
        row = errors(name, level, root, model=model, **variant)
        if not row.get("converged"):
            failures.append(f"{name}/{level}: the CFD run did not converge ({row.get('status')})")
            continue
        for metric, (limit, kind) in bounds(tolerances, model, name).items():
            if metric in RESPONSE_METRICS and not name.startswith(REDUCED_SHAPE_PREFIX):
                continue  # no velum behind this channel
            value = row.get(metric)
            if value is None:
                failures.append(f"{model} {name}/{level}: {metric} could not be measured "
                                f"({row.get('flow_model_note') or 'no value'})")
            elif abs(value) > limit:
                failures.append(f"{model} {name}/{level}: |{metric}| = {abs(value):.4f} > "
                                f"{limit} ({kind})")
    return failures


def propose(tolerances: dict, root: Path = ROOT) -> str:
    """Lock lines of every flow model: measured |error| + margin, rounded up to 0.001 (a
    claim the measured error already passes is left out of the locks)."""
    level, margin = tolerances["level"], float(tolerances["margin"])
    lines = ["models:"]
    for model in FLOW_MODELS:
        lines += [f"  {model}:", "    locks:"]
        for name in tolerances["channels"]:
            row = errors(name, level, root, model=model)
            lines.append(f"      {name}:")
            for metric in METRICS:
                value = row.get(metric)
                if value is None:
                    continue
                limit = np.ceil((abs(value) + margin) * 1000) / 1000
                lines.append(f"        {metric}: {limit:.3f}  # measured {value:+.4f}, "
                             f"+ {margin}")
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
    failures = [f for model in tolerances["models"] for f in check(tolerances, model=model)]
    for failure in failures:
        print(f"FAIL {failure}")
    print("gate: " + ("passed" if not failures else f"{len(failures)} failure(s)"))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
