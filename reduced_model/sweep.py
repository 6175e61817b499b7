"""Parameter sweeps: a grid of case overrides, run in parallel, tabulated and plotted.

A sweep file (YAML)::

    name: stiffness_sweep
    base: baseline.yaml              # a case file, relative to the sweep file
    vary:                            # dotted case keys and their values; several keys = a grid
      velum.youngs_modulus_pa: [1.0e4, 3.0e4, 1.0e5]
    set: {drive.duration_s: 0.25}    # optional overrides common to all runs
"""

from __future__ import annotations

import csv
import itertools
import json
import multiprocessing
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reduced_model.case import Case, CaseError, load_case, read_mapping_file
from reduced_model.output import staged_directory, timeseries_rows
from reduced_model.runner import run_case

SWEEP_KEYS = {"name", "base", "vary", "set"}


@dataclass
class SweepPlan:
    name: str
    keys: list[str]
    combinations: list[tuple]
    cases: list[Case]


def load_sweep(path: Path) -> SweepPlan:
    """Read and check a sweep file; every combination's case is validated before any run."""
    path = Path(path)
    source = str(path)
    raw = read_mapping_file(path, "sweep file", f"with keys {sorted(SWEEP_KEYS)}")
    unknown = set(raw) - SWEEP_KEYS
    if unknown:
        raise CaseError(f"{source}: unknown key(s) {sorted(unknown)}; known: {sorted(SWEEP_KEYS)}")
    if "base" not in raw or "vary" not in raw:
        raise CaseError(f"{source}: keys 'base' (a case file) and 'vary' are required")
    base = Path(raw["base"])
    if not base.is_absolute():
        base = path.parent / base
    vary = raw["vary"]
    if not isinstance(vary, dict) or not vary or not all(
            isinstance(v, list) and v for v in vary.values()):
        raise CaseError(f"{source}: key 'vary' must map case keys to non-empty lists of values")
    fixed = raw.get("set") or {}
    if not isinstance(fixed, dict):
        raise CaseError(f"{source}: key 'set' must map case keys to values")
    keys = list(vary)
    combinations = list(itertools.product(*(vary[k] for k in keys)))
    common = [f"{k}={json.dumps(v)}" for k, v in fixed.items()]
    cases = []
    for combo in combinations:
        overrides = common + [f"{k}={json.dumps(v)}" for k, v in zip(keys, combo)]
        try:
            cases.append(load_case(base, overrides=overrides))
        except CaseError as exc:
            values = ", ".join(f"{k}={v!r}" for k, v in zip(keys, combo))
            raise CaseError(f"{source}: the combination {values} (of 'vary', with 'set') is "
                            f"refused: {exc}") from None
    return SweepPlan(name=str(raw.get("name", path.stem)), keys=keys,
                     combinations=combinations, cases=cases)


def _run_one(args):
    index, case = args
    try:
        result = run_case(case)
    except Exception as exc:  # a failed run is reported in its row, never dropped
        return index, None, f"{type(exc).__name__}: {exc}"
    series = {k: [row[k] for row in timeseries_rows(result)]
              for k in ("t_s", "dp_pa", "flow_m3s", "rigid_flow_m3s", "min_gap_m")}
    return index, {"measures": result.measures, "classification": result.classification,
                   "wall_time_s": result.run.wall_time_s, "series": series}, None


def run_sweep(plan: SweepPlan, out: Path, jobs: int = 1, progress: bool = True) -> list[dict]:
    """Run every combination (``jobs`` processes), write sweep.csv, per-run series and plots."""
    from tqdm import tqdm

    results: dict[int, tuple] = {}
    work = list(enumerate(plan.cases))
    bar = tqdm(total=len(work), desc=plan.name, unit="run", disable=not progress)
    if jobs > 1:
        with multiprocessing.get_context("fork").Pool(jobs) as pool:
            for index, payload, error in pool.imap_unordered(_run_one, work):
                results[index] = (payload, error)
                bar.update()
    else:
        for item in work:
            index, payload, error = _run_one(item)
            results[index] = (payload, error)
            bar.update()
    bar.close()
    rows = []
    with staged_directory(out) as stage:
        (stage / "runs").mkdir()
        for index, combo in enumerate(plan.combinations):
            payload, error = results[index]
            row = {k: v for k, v in zip(plan.keys, combo)}
            if payload is None:
                row.update({"status": "failed", "error": error})
            else:
                row.update({"status": "ok", "classification": payload["classification"],
                            **{k: v for k, v in payload["measures"].items()},
                            "wall_time_s": payload["wall_time_s"]})
                with open(stage / "runs" / f"run_{index:03d}.csv", "w", newline="") as handle:
                    writer = csv.writer(handle)
                    series = payload["series"]
                    writer.writerow(list(series))
                    writer.writerows(zip(*series.values()))
            rows.append(row)
        fields = list(dict.fromkeys(k for row in rows for k in row))
        with open(stage / "sweep.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=fields)
            writer.writeheader()
            writer.writerows(rows)
        _plot(plan, results, stage)
    return rows


def _label(plan, combo):
    return ", ".join(f"{k.split('.')[-1]}={v:g}" if isinstance(v, (int, float)) else f"{k}={v}"
                     for k, v in zip(plan.keys, combo))


def _plot(plan: SweepPlan, results, stage: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    colours = plt.cm.plasma(np.linspace(0, 0.9, max(len(plan.combinations), 2)))
    for colour, (index, combo) in zip(colours, enumerate(plan.combinations)):
        payload, _ = results[index]
        if payload is None:
            continue
        s = payload["series"]
        q = np.array(s["flow_m3s"]) * 1e3
        a1.plot(s["t_s"], q, color=colour,
                label=f"{_label(plan, combo)} ({payload['classification']})")
        a2.plot(s["dp_pa"], q, color=colour)
    first = next((p for p, _ in results.values() if p is not None), None)
    if first is not None:
        s = first["series"]
        a1.plot(s["t_s"], np.array(s["rigid_flow_m3s"]) * 1e3, "k:", label="rigid channel")
    a1.set_xlabel("t (s)")
    a1.set_ylabel("flow Φ (L/s)")
    a1.legend(fontsize=7)
    a2.set_xlabel("Δp (Pa)")
    a2.set_ylabel("Φ (L/s)")
    fig.suptitle(plan.name)
    fig.tight_layout()
    fig.savefig(stage / "flow.png", dpi=130)
    plt.close(fig)
    if len(plan.keys) == 1:
        x = [c[0] for c in plan.combinations]
        ok = [i for i in range(len(x)) if results[i][0] is not None]
        fig, ax = plt.subplots(figsize=(5.5, 4))
        ax.semilogx([x[i] for i in ok],
                    [results[i][0]["measures"]["flow_ratio"] or 0 for i in ok], "o-",
                    label="peak flow / rigid peak flow")
        ax.semilogx([x[i] for i in ok],
                    [results[i][0]["measures"]["negative_effort_dependence"] or 0 for i in ok],
                    "s-", label="negative effort dependence")
        ax.set_xlabel(plan.keys[0])
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(stage / "measures.png", dpi=130)
        plt.close(fig)
