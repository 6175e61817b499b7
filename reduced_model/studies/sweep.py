"""Parameter sweeps and sampled studies: case overrides run in parallel, tabulated, plotted,
resumable.

A sweep file (YAML) grids values, or samples ranges::

    name: stiffness_sweep
    base: baseline.yaml              # a case file, relative to the sweep file
    vary:                            # dotted case keys and their values; several keys = a grid
      velum.youngs_modulus_pa: [1.0e4, 3.0e4, 1.0e5]
    set: {drive.duration_s: 0.25}    # optional overrides common to all runs

    name: study
    base: baseline.yaml
    sample:                          # instead of vary
      method: latin_hypercube        # random, latin_hypercube or sobol (scipy.stats.qmc),
      n: 1000                        # or saltelli (below)
      seed: 1
      ranges:
        velum.youngs_modulus_pa: {low: 3.0e3, high: 1.0e5, scale: log}
        drive.pmax_pa: {low: 200.0, high: 2000.0}          # scale: linear by default
        velum.other_faces_pressure: {choices: [upstream, downstream]}   # equally likely

``method: saltelli`` is a global sensitivity study (reduced_model.studies.sensitivity): the
Saltelli design of SALib for Sobol' first-order and total indices over the ranged inputs, n
base samples (a power of two) and n (d + 2) runs for d of them, each run at every combination
of the choice inputs' values (K of them: n (d + 2) K runs), the choices equally likely. In
the other methods a choice input is a uniform variable cut into equal parts, one for each
choice.

Results go to OUT/sweep.csv (a row per run, written as each run ends, in the order they end)
and OUT/runs/run_NNNN.csv; OUT/plan.json holds what was asked (with the fingerprint of the
model's code). Running the same command again skips the runs already in sweep.csv; a
different plan or code in the same OUT is refused. OUT/summary.json, the sorted sweep.csv and
the pictures are written once every run has ended: a study without summary.json is partial.
"""

from __future__ import annotations

import copy
import csv
import hashlib
from importlib import resources
import itertools
import json
import multiprocessing
import os
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from reduced_model.io.case import Case, CaseError, load_case, read_mapping_file
from reduced_model.flow.base import FlowModelRangeWarning
from reduced_model.studies import sensitivity
from reduced_model.studies.metrics import verdict_counts
from reduced_model.io.output import (mark_result_folder, max_face_displacement_m, run_warnings,
                                  timeseries_rows, validity_reasons)
from reduced_model.processes import pool_worker
from reduced_model.runner import run_case
from reduced_model.studies.sweep_plots import MAX_DRAWN_SERIES

SWEEP_KEYS = {"name", "base", "vary", "sample", "set"}
SAMPLE_KEYS = {"method", "n", "seed", "ranges"}
RANGE_KEYS = {"low", "high", "scale"}
CHOICE_KEYS = {"choices"}
METHODS = ("random", "latin_hypercube", "sobol", "saltelli")
SCALES = ("linear", "log")
#: Largest sampled study one file may ask for (each run writes its series: ~30 kB).
MAX_SAMPLES = 1_000_000
#: The measures of a run, in the order of sweep.csv's columns.
MEASURES = ("peak_flow_m3s", "rigid_peak_flow_m3s", "flow_ratio", "volume_ratio",
            "negative_effort_dependence", "closure_fraction", "first_closure_s",
            "inspired_volume_m3", "rigid_inspired_volume_m3")
SERIES = ("t_s", "dp_pa", "flow_m3s", "rigid_flow_m3s", "min_gap_m")
#: Between a run's warnings in sweep.csv's ``warnings`` column.
WARNING_SEPARATOR = " | "


@dataclass
class SweepPlan:
    name: str
    keys: list[str]
    combinations: list[tuple]
    cases: list[Case]
    scales: dict[str, str] = field(default_factory=dict)
    sampled: bool = False
    definition: dict = field(default_factory=dict)

    @property
    def columns(self) -> list[str]:
        return ["run", *self.keys, "status", "validity", "classification", *MEASURES,
                "wall_time_s", "warnings", "error"]


def code_fingerprint() -> str:
    """sha256 of the package's Python sources and data files: what a resumed study must
    share with the runs it keeps."""
    root = Path(str(resources.files("reduced_model")))
    digest = hashlib.sha256()
    for path in sorted(p for p in root.rglob("*") if p.suffix in (".py", ".yaml")
                       and "__pycache__" not in p.parts):
        digest.update(str(path.relative_to(root)).encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _sample(raw_sample, source: str) -> tuple[list[str], list[tuple], dict[str, str], dict]:
    """Keys, sampled combinations, scales and the normalized definition of a 'sample' block."""
    where = f"{source}: key 'sample'"
    if not isinstance(raw_sample, dict):
        raise CaseError(f"{where} must be a mapping with keys {sorted(SAMPLE_KEYS)}")
    unknown = set(raw_sample) - SAMPLE_KEYS
    if unknown:
        raise CaseError(f"{where}: unknown key(s) {sorted(unknown)}; known: {sorted(SAMPLE_KEYS)}")
    method = raw_sample.get("method", "latin_hypercube")
    if method not in METHODS:
        raise CaseError(f"{source}: key 'sample.method': {method!r} is not allowed; allowed: "
                        f"one of {', '.join(METHODS)}")
    n = raw_sample.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_SAMPLES:
        raise CaseError(f"{source}: key 'sample.n': {n!r} is not allowed; allowed: an integer "
                        f"in [1, {MAX_SAMPLES:,}]")
    seed = raw_sample.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise CaseError(f"{source}: key 'sample.seed': {seed!r} is not allowed; allowed: an "
                        "integer >= 0")
    ranges = raw_sample.get("ranges")
    if not isinstance(ranges, dict) or not ranges:
        raise CaseError(f"{source}: key 'sample.ranges' must map case keys to "
                        "{low, high, scale}")
    keys, lows, highs, scales, choices = [], [], [], {}, {}
    for key, spec in ranges.items():
        at = f"{source}: key 'sample.ranges.{key}'"
        if isinstance(spec, dict) and set(spec) == CHOICE_KEYS:
            options = spec["choices"]
            if not isinstance(options, list) or len(options) < 2 or len(set(map(str, options))) \
                    != len(options) or not all(isinstance(o, (str, int, float)) and
                                               not isinstance(o, bool) for o in options):
                raise CaseError(f"{at}.choices: {options!r} is not allowed; allowed: a list of "
                                "two or more distinct strings or numbers")
            keys.append(str(key))
            lows.append(0.0)
            highs.append(1.0)
            scales[str(key)] = "choice"
            choices[str(key)] = list(options)
            continue
        if not isinstance(spec, dict) or set(spec) - RANGE_KEYS or not {"low", "high"} <= set(spec):
            raise CaseError(f"{at} must be a mapping with low, high and optionally scale "
                            f"({' or '.join(SCALES)}), or with choices only")
        low, high, scale = spec["low"], spec["high"], spec.get("scale", "linear")
        for name, value in (("low", low), ("high", high)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or \
                    not np.isfinite(value):
                raise CaseError(f"{at}.{name}: {value!r} is not a finite number")
        if scale not in SCALES:
            raise CaseError(f"{at}.scale: {scale!r} is not allowed; allowed: one of "
                            f"{', '.join(SCALES)}")
        if not low < high:
            raise CaseError(f"{at}: low {low!r} must be below high {high!r}")
        if scale == "log" and low <= 0:
            raise CaseError(f"{at}: a log range must stay above 0 (got low {low!r}); "
                            "allowed: 0 < low < high, or scale: linear")
        keys.append(str(key))
        lows.append(float(low))
        highs.append(float(high))
        scales[str(key)] = scale
    from scipy.stats import qmc

    d = len(keys)
    if method == "saltelli":
        return _saltelli(keys, lows, highs, scales, choices, n, seed, source)
    if method == "random":
        unit = np.random.default_rng(seed).random((n, d))
    elif method == "latin_hypercube":
        unit = qmc.LatinHypercube(d=d, seed=seed).random(n)
    else:
        sobol = qmc.Sobol(d=d, scramble=True, seed=seed)
        m = int(np.ceil(np.log2(n)))
        unit = sobol.random_base2(m)[:n]  # the first n of a balanced 2^m sequence
    columns = []
    for j, key in enumerate(keys):
        if scales[key] == "choice":
            options = choices[key]
            index = np.minimum((unit[:, j] * len(options)).astype(int), len(options) - 1)
            columns.append([options[i] for i in index])
        else:
            columns.append(_scaled(unit[:, j], lows[j], highs[j], scales[key]))
    combinations = [tuple(v if key in choices else float(v) for v, key in zip(row, keys))
                    for row in zip(*columns)]
    return keys, combinations, scales, _definition(method, n, seed, keys, lows, highs, scales,
                                                   choices)


def _definition(method, n, seed, keys, lows, highs, scales, choices) -> dict:
    return {"method": method, "n": n, "seed": seed,
            "ranges": {k: ({"choices": choices[k]} if k in choices else
                           {"low": lo, "high": hi, "scale": scales[k]})
                       for k, lo, hi in zip(keys, lows, highs)}}


def _scaled(unit: np.ndarray, low: float, high: float, scale: str) -> list[float]:
    if scale == "log":
        return np.exp(np.log(low) + unit * (np.log(high) - np.log(low))).tolist()
    return (low + unit * (high - low)).tolist()


def _saltelli(keys, lows, highs, scales, choices, n, seed, source):
    """The Saltelli design (:func:`.sensitivity.saltelli_unit_sample`) of the ranged inputs,
    each of its rows run at every combination of the choice inputs' values
    (:func:`.sensitivity.choice_grid`, the last choice varying fastest): n (d + 2) K runs for
    d ranged inputs and K combinations, in blocks of (d + 2) K per base sample."""
    ranged = [k for k in keys if k not in choices]
    if not ranged:
        raise CaseError(f"{source}: key 'sample.ranges': method saltelli needs at least one "
                        "input with a range (low, high); the choice inputs alone are a grid "
                        "(key 'vary')")
    unit = sensitivity.saltelli_unit_sample(ranged, n, seed, source)
    columns = {k: _scaled(unit[:, j], lows[keys.index(k)], highs[keys.index(k)], scales[k])
               for j, k in enumerate(ranged)}
    grid = sensitivity.choice_grid([choices[k] for k in keys if k in choices])
    if len(unit) * len(grid) > MAX_SAMPLES:
        raise CaseError(f"{source}: key 'sample.n': {n} base samples make "
                        f"{len(unit) * len(grid):,} runs; allowed: at most {MAX_SAMPLES:,}")
    combinations = []
    for row in range(len(unit)):
        for combo in grid:
            values = iter(combo)
            combinations.append(tuple(next(values) if k in choices else columns[k][row]
                                      for k in keys))
    return keys, combinations, scales, _definition("saltelli", n, seed, keys, lows, highs,
                                                   scales, choices)


def load_sweep(path: Path, overrides=()) -> SweepPlan:
    """Read and check a sweep file; every run's case is validated before any run.
    ``overrides`` ('key=value') apply to every run after the file's own ``set``."""
    path = Path(path)
    source = str(path)
    raw = read_mapping_file(path, "sweep file", f"with keys {sorted(SWEEP_KEYS)}")
    unknown = set(raw) - SWEEP_KEYS
    if unknown:
        raise CaseError(f"{source}: unknown key(s) {sorted(unknown)}; known: {sorted(SWEEP_KEYS)}")
    if "base" not in raw or ("vary" in raw) == ("sample" in raw):
        raise CaseError(f"{source}: key 'base' (a case file) and one of 'vary' (a grid) or "
                        "'sample' (sampled ranges) are required")
    base = Path(raw["base"])
    if not base.is_absolute():
        base = path.parent / base
    fixed = raw.get("set") or {}
    if not isinstance(fixed, dict):
        raise CaseError(f"{source}: key 'set' must map case keys to values")
    if "vary" in raw:
        vary = raw["vary"]
        if not isinstance(vary, dict) or not vary or not all(
                isinstance(v, list) and v for v in vary.values()):
            raise CaseError(f"{source}: key 'vary' must map case keys to non-empty lists of "
                            "values")
        keys = list(vary)
        combinations = list(itertools.product(*(vary[k] for k in keys)))
        scales = {k: ("log" if _spans_decades(vary[k]) else "linear") for k in keys}
        definition = {"vary": vary}
    else:
        keys, combinations, scales, definition = _sample(raw["sample"], source)
        definition = {"sample": definition}
    common = [f"{k}={json.dumps(v)}" for k, v in fixed.items()] + list(overrides)
    cases = []
    base_raw = read_mapping_file(base, "case file", "of sections (velum, airway, ...)") \
        if base.is_file() else None
    for combo in combinations:
        run_overrides = common + [f"{k}={json.dumps(v)}" for k, v in zip(keys, combo)]
        try:
            cases.append(load_case(base, overrides=run_overrides,
                                   raw=None if base_raw is None else copy.deepcopy(base_raw)))
        except CaseError as exc:
            values = ", ".join(f"{k}={v!r}" for k, v in zip(keys, combo))
            block = "vary" if "vary" in raw else "sample"
            raise CaseError(f"{source}: the combination {values} (of '{block}', with 'set') is "
                            f"refused: {exc}") from None
    base_text = base.read_bytes()
    definition.update({"name": str(raw.get("name", path.stem)), "base": str(base.resolve()),
                       "base_sha256": hashlib.sha256(base_text).hexdigest(), "set": fixed,
                       "overrides": list(overrides)})
    return SweepPlan(name=str(raw.get("name", path.stem)), keys=keys,
                     combinations=combinations, cases=cases, scales=scales,
                     sampled="sample" in raw, definition=definition)


def _spans_decades(values) -> bool:
    numbers = [v for v in values if isinstance(v, (int, float)) and not isinstance(v, bool)]
    return len(numbers) == len(values) and min(numbers) > 0 and max(numbers) / min(numbers) > 20


#: Case keys that do not change the body: a sampled study over any other velum (or ring)
#: key, or the gap the outline is shifted to, makes a new velum every run.
BODY_FREE_KEYS = ("velum.other_faces_pressure", "velum.load_past_separation")


def _body_key(key: str) -> bool:
    return (key.startswith(("velum.", "ring.")) and key not in BODY_FREE_KEYS) \
        or key == "airway.min_gap_m"


def makes_own_velums(plan: SweepPlan) -> bool:
    """Whether the runs of ``plan`` build velums no later study meets: a sampled study over a
    body's key. Its runs then store no reduction on disk (reduced_model.dynamics
    .reduction_cache): each would write 8 MB and evict an entry that would be met again.
    They keep them in memory instead, for the runs of the same velum (:func:`velum_groups`)."""
    return plan.sampled and any(_body_key(k) for k in plan.keys)


def velum_groups(plan: SweepPlan, runs: list[int]) -> list[list[int]]:
    """The run numbers ``runs`` in groups of the runs whose body keys take the same values
    (the same velum: a Saltelli design's base sample and its rows that change only the flow
    or the drive), in the order of each group's first run. A group runs in one worker, one
    run after the other, so that its velum is meshed, assembled and reduced once (the memory
    store)."""
    columns = [j for j, k in enumerate(plan.keys) if _body_key(k)]
    groups: dict[tuple, list[int]] = {}
    for run in runs:
        values = plan.combinations[run]
        groups.setdefault(tuple(repr(values[j]) for j in columns), []).append(run)
    return list(groups.values())


def _worker() -> None:
    """A sweep's pool worker: :func:`~reduced_model.processes.pool_worker`, one BLAS thread
    (:func:`~reduced_model.dynamics.coupling.limit_process_threads`)."""
    from reduced_model.dynamics.coupling import limit_process_threads

    pool_worker()
    limit_process_threads()


def _run_group(items):
    return [_run_one(item) for item in items]


def _run_one(args):
    """Run (index, case, keep): ``keep`` says where the run keeps its reduction, ``store``
    (the store on disk, as the user set it), ``memory`` (this process's memory: a run of a
    velum group, :func:`velum_groups`) or ``off`` (a velum no other run meets); a store the
    user switched off stays off."""
    index, case, keep = args
    from reduced_model.dynamics.reduction_cache import CACHE_ENVIRONMENT, MEMORY, switched_off

    chosen = os.environ.get(CACHE_ENVIRONMENT)
    if keep == "off" or (keep == "memory" and switched_off()):
        os.environ[CACHE_ENVIRONMENT] = "off"
    elif keep == "memory":
        os.environ[CACHE_ENVIRONMENT] = MEMORY
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FlowModelRangeWarning)  # in the row's warnings
            result = run_case(case)
    except Exception as exc:  # a failed run is reported in its row, never dropped
        return index, None, f"{type(exc).__name__}: {exc}"
    finally:
        if chosen is None:
            os.environ.pop(CACHE_ENVIRONMENT, None)
        else:
            os.environ[CACHE_ENVIRONMENT] = chosen
    rows = timeseries_rows(result, SERIES)
    series = {k: [row[k] for row in rows] for k in SERIES}
    travel_m = max_face_displacement_m(result)
    return index, {"measures": result.measures, "classification": result.classification,
                   "wall_time_s": result.run.wall_time_s, "series": series,
                   "warnings": WARNING_SEPARATOR.join(run_warnings(result, travel_m)),
                   "validity": WARNING_SEPARATOR.join(validity_reasons(result, travel_m))
                   or "within"}, None


def _row(plan: SweepPlan, index: int, payload, error) -> dict:
    row = {"run": index, **dict(zip(plan.keys, plan.combinations[index]))}
    if payload is None:
        row.update({"status": "failed", "error": error})
    else:
        row.update({"status": "ok", "classification": payload["classification"],
                    **{k: payload["measures"].get(k) for k in MEASURES},
                    "wall_time_s": payload["wall_time_s"], "warnings": payload["warnings"],
                    "validity": payload["validity"]})
    return {k: ("" if row.get(k) is None else row.get(k)) for k in plan.columns}


def _plan_document(plan: SweepPlan) -> dict:
    return {**plan.definition, "keys": plan.keys, "runs": len(plan.combinations),
            "code_sha256": code_fingerprint()}


def _without_code(document: dict) -> dict:
    return {k: v for k, v in document.items() if k != "code_sha256"}


def _read_done(plan: SweepPlan, table: Path) -> dict[int, dict]:
    """Rows of an earlier, interrupted run of the same plan: complete lines only, and only
    those whose values are the plan's own for their run number."""
    done: dict[int, dict] = {}
    if not table.exists():
        return done
    text = table.read_text()
    if text and not text.endswith("\n"):  # a hard kill in the middle of a line
        text = text[: text.rfind("\n") + 1]
        table.write_text(text)
    for row in csv.DictReader(text.splitlines()):
        try:
            index = int(row["run"])
            values = [float(row[k]) if isinstance(v, (int, float)) else row[k]
                      for k, v in zip(plan.keys, plan.combinations[index])]
        except (KeyError, ValueError, IndexError, TypeError):
            continue
        expected = plan.combinations[index]
        same = all(np.isclose(a, b, rtol=1e-12, atol=0) if isinstance(b, (int, float))
                   else str(a) == str(b) for a, b in zip(values, expected))
        if same and row.get("status") in ("ok", "failed"):
            done[index] = row
    return done


def _write_series(folder: Path, index: int, series: dict) -> None:
    path = folder / f"run_{index:04d}.csv"
    tmp = path.with_suffix(".csv.partial")
    with open(tmp, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(list(series))
        writer.writerows(zip(*series.values()))
    os.replace(tmp, path)


def read_series(path: Path) -> dict[str, np.ndarray]:
    """A run's series as written by the sweep (runs/run_NNNN.csv): column -> values."""
    with open(path) as handle:
        return {name: np.array([float(v) for v in values])
                for name, *values in zip(*csv.reader(handle))}


def run_sweep(plan: SweepPlan, out: Path, jobs: int = 1, progress: bool = True,
              runs: list[int] | None = None) -> list[dict]:
    """Run the plan's runs (all, or those numbered ``runs``) with ``jobs`` processes into
    ``out``, skipping those already there; then sort sweep.csv, draw, write summary.json."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mark_result_folder(out)
    plan_file = out / "plan.json"
    document = _plan_document(plan)
    if plan_file.exists():
        try:
            earlier = json.loads(plan_file.read_text())
        except (OSError, ValueError):
            earlier = None
        if earlier != json.loads(json.dumps(document)):
            same_plan = earlier is not None and _without_code(earlier) == _without_code(
                json.loads(json.dumps(document)))
            what = "another version of the model's code" if same_plan else "another plan"
            raise CaseError(f"--out {out}: holds a study made with {what} ({plan_file}); "
                            "rerun with --fresh to start over, or choose another --out")
    else:
        plan_file.write_text(json.dumps(document, indent=1))
    (out / "summary.json").unlink(missing_ok=True)
    table = out / "sweep.csv"
    done = _read_done(plan, table)
    wanted = range(len(plan.cases)) if runs is None else runs
    todo = [i for i in wanted if i not in done]
    if makes_own_velums(plan):
        groups = [[(i, plan.cases[i], "memory" if len(group) > 1 else "off") for i in group]
                  for group in velum_groups(plan, todo)]
    else:
        groups = [[(i, plan.cases[i], "store")] for i in todo]
    skipped = len(wanted) - len(todo)
    if skipped:
        print(f"{table}: {skipped} of {len(wanted)} runs already done, skipped; running the "
              f"other {len(todo)} (--fresh starts over)", file=sys.stderr)
    (out / "runs").mkdir(exist_ok=True)
    new_file = not table.exists() or table.stat().st_size == 0
    with open(table, "a", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=plan.columns)
        if new_file:
            writer.writeheader()
        bar = tqdm(total=len(wanted), initial=len(wanted) - len(todo), desc=plan.name,
                   unit="run", disable=not progress)

        def finished(index, payload, error):
            if payload is not None:
                _write_series(out / "runs", index, payload["series"])
            row = _row(plan, index, payload, error)
            writer.writerow(row)
            handle.flush()
            done[index] = {k: str(v) for k, v in row.items()}
            bar.update()

        if jobs > 1 and len(groups) > 1:
            with multiprocessing.get_context("fork").Pool(jobs, initializer=_worker) \
                    as pool:
                for results in pool.imap_unordered(_run_group, groups, chunksize=1):
                    for item in results:
                        finished(*item)
        else:
            for results in map(_run_group, groups):
                for item in results:
                    finished(*item)
        bar.close()
    rows = [done[i] for i in sorted(done)]
    if runs is None:
        finish(plan, out, rows)
    return [done[i] for i in wanted]


def finish(plan: SweepPlan, out: Path, rows: list[dict]) -> None:
    """Sorted sweep.csv, pictures, then summary.json (the mark of a complete study)."""
    tmp = out / "sweep.csv.partial"
    with open(tmp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=plan.columns)
        writer.writeheader()
        writer.writerows(rows)
    os.replace(tmp, out / "sweep.csv")
    _plot(plan, rows, out)
    if sensitivity.is_sensitivity(plan):
        sensitivity.write(plan, rows, out)
    counts = verdict_counts(r.get("classification") for r in rows)
    summary = {"name": plan.name, "runs": len(plan.combinations), "completed": len(rows),
               "failed": sum(r["status"] != "ok" for r in rows), "classification": counts,
               "wall_time_s_total": float(sum(float(r["wall_time_s"] or 0) for r in rows))}
    (out / "summary.json").write_text(json.dumps(summary, indent=2))


def merge(plan: SweepPlan, chunk_dirs: list[Path], out: Path) -> None:
    """One study from the chunks that ran its runs apart (Snakemake jobs): their rows and
    series into ``out``, then :func:`finish`."""
    import shutil

    out = Path(out)
    (out / "runs").mkdir(parents=True, exist_ok=True)
    mark_result_folder(out)
    done: dict[int, dict] = {}
    for chunk in chunk_dirs:
        chunk = Path(chunk)
        for index, row in _read_done(plan, chunk / "sweep.csv").items():
            done[index] = row
            series = chunk / "runs" / f"run_{index:04d}.csv"
            if series.exists():
                shutil.copyfile(series, out / "runs" / series.name)
    missing = sorted(set(range(len(plan.cases))) - set(done))
    if missing:
        raise CaseError(f"{plan.name}: {len(missing)} run(s) missing from the chunks, first "
                        f"{missing[0]}")
    (out / "plan.json").write_text(json.dumps(_plan_document(plan), indent=1))
    finish(plan, out, [done[i] for i in sorted(done)])


def base_case(path: Path) -> Path:
    """The case file a sweep file builds on (an input of the rules that run it)."""
    path = Path(path)
    raw = read_mapping_file(path, "sweep file", f"with keys {sorted(SWEEP_KEYS)}")
    base = Path(raw.get("base", ""))
    return base if base.is_absolute() else path.parent / base


def run_chunk(sweep_file: Path, chunk: int, chunks: int, out: Path) -> None:
    """Slice ``chunk`` of ``chunks`` of a sweep into a fresh folder (a Snakemake job)."""
    import shutil

    plan = load_sweep(sweep_file)
    shutil.rmtree(out, ignore_errors=True)
    run_sweep(plan, out, runs=chunk_runs(len(plan.cases), chunk, chunks), progress=False)


def merge_chunks(sweep_file: Path, chunk_dirs: list[Path], out: Path) -> None:
    merge(load_sweep(sweep_file), chunk_dirs, out)


def chunk_runs(n_runs: int, chunk: int, chunks: int) -> list[int]:
    """The run numbers of chunk ``chunk`` (0-based) of ``chunks``: contiguous slices."""
    if not (chunks >= 1 and 0 <= chunk < chunks):
        raise CaseError(f"--chunk {chunk}/{chunks}: allowed 0 <= K < N")
    edges = np.linspace(0, n_runs, chunks + 1).round().astype(int)
    return list(range(edges[chunk], edges[chunk + 1]))


def _plot(plan: SweepPlan, rows: list[dict], out: Path) -> None:
    """The sweep's pictures (reduced_model.studies.sweep_plots)."""
    from reduced_model.studies import sweep_plots

    verdict = [r["classification"] if r["status"] == "ok" else "failed" for r in rows]
    if len(rows) <= MAX_DRAWN_SERIES:
        series = {}
        for row in rows:
            path = out / "runs" / f"run_{int(row['run']):04d}.csv"
            if row["status"] == "ok" and path.exists():
                series[int(row["run"])] = read_series(path)
        sweep_plots.flow_figure(plan, rows, series, out / "flow.png")
    if len(plan.keys) == 1 and not plan.sampled:
        sweep_plots.measures_figure(plan, rows, out / "measures.png")
    if len(plan.keys) >= 2:
        sweep_plots.classification_figure(plan, rows, verdict, out / "classification_maps.png")
    if plan.sampled or len(plan.keys) >= 2:
        sweep_plots.volume_ratio_figure(plan, rows, verdict, out / "volume_ratio.png")
