"""Sampled studies (reduced_model.studies.sweep): the samplers, resuming, chunks, pictures, and the
refusal of bad sampling ranges."""

import csv
import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml

from reduced_model.io.case import CaseError
from reduced_model.cli import main
from reduced_model.studies.sweep import chunk_runs, load_sweep

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "cases" / "paper" / "baseline.yaml"
#: Short, coarse runs: a study's bookkeeping, not its physics.
QUICK = {"drive.duration_s": 0.02, "velum.mesh_size_m": 0.002}


def study_file(tmp_path, sample, name="s.yaml", **extra):
    path = tmp_path / name
    path.write_text(yaml.safe_dump({"name": "s", "base": str(BASELINE), "sample": sample,
                                    "set": QUICK, **extra}, sort_keys=False))
    return path


RANGES = {"velum.youngs_modulus_pa": {"low": 3e4, "high": 1e6, "scale": "log"},
          "drive.pmax_pa": {"low": 100.0, "high": 1000.0}}


@pytest.mark.parametrize("method", ["random", "latin_hypercube", "sobol"])
def test_samples_stay_in_their_ranges_and_repeat_with_the_seed(tmp_path, method):
    path = study_file(tmp_path, {"method": method, "n": 16, "seed": 5, "ranges": RANGES})
    plan, again = load_sweep(path), load_sweep(path)
    assert plan.keys == list(RANGES)
    values = np.array(plan.combinations)
    assert values.shape == (16, 2) and plan.combinations == again.combinations
    assert np.all((values[:, 0] >= 3e4) & (values[:, 0] <= 1e6))
    assert np.all((values[:, 1] >= 100) & (values[:, 1] <= 1000))
    assert plan.cases[3].get("velum.youngs_modulus_pa") == values[3, 0]


def test_latin_hypercube_fills_each_stratum_once_in_log_scale(tmp_path):
    # McKay, Beckman & Conover (1979): each of the n equal strata of every coordinate holds
    # exactly one sample; a log range is stratified in log E.
    n = 20
    plan = load_sweep(study_file(tmp_path, {"method": "latin_hypercube", "n": n, "seed": 1,
                                            "ranges": RANGES}))
    assert plan.keys == list(RANGES)
    values = np.array(plan.combinations)
    log_unit = (np.log(values[:, 0]) - np.log(3e4)) / (np.log(1e6) - np.log(3e4))
    linear_unit = (values[:, 1] - 100) / 900
    for unit in (log_unit, linear_unit):
        assert sorted(np.floor(unit * n).astype(int)) == list(range(n))


BAD = [
    ({"method": "sobol", "n": 8, "ranges": {"drive.pmax_pa": {"low": 900.0, "high": 100.0}}},
     "sample.ranges.drive.pmax_pa", "below high"),
    ({"method": "sobol", "n": 8, "ranges": {"drive.pmax_pa": {"low": 100.0, "high": 100.0}}},
     "sample.ranges.drive.pmax_pa", "below high"),
    ({"n": 8, "ranges": {"drive.pmax_pa": {"low": -10.0, "high": 100.0, "scale": "log"}}},
     "sample.ranges.drive.pmax_pa", "above 0"),
    ({"n": 0, "ranges": RANGES}, "sample.n", "[1, "),
    ({"n": -3, "ranges": RANGES}, "sample.n", "[1, "),
    ({"n": 8, "ranges": {"velum.stiffness": {"low": 1.0, "high": 2.0}}}, "velum.stiffness",
     "unknown key"),
    ({"n": 8, "ranges": RANGES, "size": 3}, "'sample'", "unknown key"),
    ({"method": "grid", "n": 8, "ranges": RANGES}, "sample.method", "latin_hypercube"),
    ({"n": 8, "ranges": {"velum.poisson_ratio": {"low": 0.3, "high": 0.6}}},
     "velum.poisson_ratio", "[0, 0.5)"),
]


@pytest.mark.parametrize("sample, key, allowed", BAD)
def test_a_bad_sampling_block_is_refused_naming_the_key_and_writes_nothing(
        tmp_path, capsys, sample, key, allowed):
    path = study_file(tmp_path, sample)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"error: {path}") and key in error and allowed in error, error
    assert not out.exists()


def test_jobs_below_one_are_refused(tmp_path, capsys):
    path = study_file(tmp_path, {"n": 2, "ranges": RANGES})
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--jobs", "0"]) == 2
    assert "--jobs" in capsys.readouterr().err and not (tmp_path / "o").exists()


def rows_of(table):
    with open(table) as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study")
    path = study_file(tmp, {"method": "sobol", "n": 6, "seed": 2, "ranges": RANGES})
    out = tmp / "out"
    assert main(["sweep", str(path), "--out", str(out), "--jobs", "2", "--quiet"]) == 0
    return path, out


def test_a_study_writes_its_table_pictures_and_summary(study):
    _, out = study
    rows = rows_of(out / "sweep.csv")
    assert [int(r["run"]) for r in rows] == list(range(6))
    assert all(r["status"] == "ok" and r["classification"] for r in rows)
    for picture in ("classification_maps.png", "volume_ratio.png", "flow.png"):
        assert (out / picture).stat().st_size > 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] == 6 and sum(summary["classification"].values()) == 6


def test_a_rerun_skips_the_runs_already_in_the_table(study, tmp_path):
    path, out = study
    # A study killed after three runs, in the middle of writing the fourth row.
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "plan.json").write_text((out / "plan.json").read_text())
    lines = (out / "sweep.csv").read_text().splitlines(keepends=True)
    (partial / "sweep.csv").write_text("".join(lines[:4]) + lines[4][:17])
    (partial / "runs").mkdir()
    marker = {}
    for i in range(3):
        series = partial / "runs" / f"run_{i:04d}.csv"
        series.write_text((out / "runs" / series.name).read_text())
        os.utime(series, (1, 1))
        marker[i] = series.stat().st_mtime
    assert main(["sweep", str(path), "--out", str(partial), "--quiet"]) == 0
    rows = rows_of(partial / "sweep.csv")
    assert [int(r["run"]) for r in rows] == list(range(6))
    kept = rows_of(out / "sweep.csv")
    for i in range(3):  # untouched: neither rerun nor rewritten
        assert rows[i] == kept[i]
        assert (partial / "runs" / f"run_{i:04d}.csv").stat().st_mtime == marker[i]
    assert (partial / "summary.json").exists()


def test_another_plan_in_the_same_folder_is_refused(study, tmp_path, capsys):
    path, out = study
    other = study_file(tmp_path, {"method": "sobol", "n": 6, "seed": 3, "ranges": RANGES})
    assert main(["sweep", str(other), "--out", str(out), "--quiet"]) == 2
    assert "another plan" in capsys.readouterr().err


def test_chunks_merge_into_the_same_study(study, tmp_path):
    path, out = study
    chunks = [tmp_path / f"c{k}" for k in range(3)]
    for k, chunk in enumerate(chunks):
        assert main(["sweep", str(path), "--out", str(chunk), "--chunk", f"{k}/3",
                     "--quiet"]) == 0
        assert not (chunk / "summary.json").exists()
    merged = tmp_path / "merged"
    assert main(["sweep", str(path), "--out", str(merged), "--merge", *map(str, chunks)]) == 0
    drop = {"wall_time_s"}
    strip = [{k: v for k, v in r.items() if k not in drop} for r in rows_of(merged / "sweep.csv")]
    assert strip == [{k: v for k, v in r.items() if k not in drop}
                     for r in rows_of(out / "sweep.csv")]
    assert chunk_runs(1000, 0, 8) == list(range(0, 125))
    with pytest.raises(CaseError):
        chunk_runs(10, 3, 3)


def test_the_shipped_study_is_a_thousand_valid_runs():
    plan = load_sweep(ROOT / "cases" / "paper" / "study_1000.yaml")
    assert len(plan.cases) == 1000 and plan.sampled
    assert set(plan.keys) == {"velum.youngs_modulus_pa", "airway.min_gap_m", "drive.pmax_pa",
                              "velum.poisson_ratio"}


def test_a_grid_over_a_named_key_draws_its_names(tmp_path):
    """A grid over flow.model (names, not numbers) and E: the pictures put each model at its
    own tick, named, and E on a log axis (a regression: the names were read as NaN and the
    maps' layout failed, so `reduced-model sweep cases/paper/flow_model_sweep.yaml` ended with
    a traceback after its runs)."""
    import matplotlib

    matplotlib.use("Agg")
    from reduced_model.studies import sweep

    plan = load_sweep(ROOT / "cases" / "paper" / "flow_model_sweep.yaml")
    verdicts = ["apnea", "hypopnea", "flow-limited", "normal"]
    rows = [{"run": i, "status": "ok", "classification": verdicts[i % 4],
             "volume_ratio": 0.1 * (1 + i % 6), "flow_ratio": 0.5,
             "negative_effort_dependence": 0.0, **{k: str(v) for k, v in zip(plan.keys, case)}}
            for i, case in enumerate(plan.combinations)]
    from figure_checks import capture_figures

    with capture_figures() as figures:
        sweep._plot(plan, rows, tmp_path)
    for picture in ("classification_maps.png", "volume_ratio.png"):
        assert (tmp_path / picture).stat().st_size > 0
    names = ["paper", "consistent", "viscous", "boundary_layer", "calibrated",
             "interactive_boundary_layer"]
    # each model at its own tick, named, in the sweep's order; E's values as numbers, sorted
    pair = figures["classification_maps.png"].axes[0]
    ticks = {"x": [t.get_text() for t in pair.get_xticklabels()],
             "y": [t.get_text() for t in pair.get_yticklabels()]}
    model_axis = "x" if plan.keys.index("flow.model") == 0 else "y"
    assert ticks[model_axis] == names
    other = ticks["y" if model_axis == "x" else "x"]
    assert [float(t) for t in other] == sorted(float(t) for t in other)
    assert float(other[0]) == 1e4


def _worker_that_gets_sigterm():
    import signal
    import time

    from reduced_model.processes import pool_worker, terminate_as_interrupt

    terminate_as_interrupt()  # what a worker forked from the command line inherits
    pool_worker()
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)


def test_a_sweep_worker_ends_at_sigterm_without_raising():
    """A pool ends its workers with SIGTERM: they must die of it, not raise (an exception in
    a worker waiting on the pool's queue held its lock and hung the pool's join)."""
    import multiprocessing
    import signal

    process = multiprocessing.get_context("fork").Process(target=_worker_that_gets_sigterm)
    process.start()
    process.join(20)
    assert process.exitcode == -signal.SIGTERM


def test_a_sampled_study_of_new_velums_stores_no_reductions(tmp_path, monkeypatch):
    """Every run of a sampled study over a body key is a velum of its own: its reduction
    would never be met again, and storing it would evict one that would."""
    from reduced_model.dynamics.reduction_cache import CACHE_ENVIRONMENT
    from reduced_model.studies.sweep import _run_one, makes_own_velums

    def small(name):  # the shipped study's keys, two samples (the same keys, fast)
        study = yaml.safe_load((ROOT / "cases" / "paper" / name).read_text())
        study["base"] = str(BASELINE)
        study["sample"]["n"] = 2
        path = tmp_path / name
        path.write_text(yaml.safe_dump(study, sort_keys=False))
        return load_sweep(path)

    assert makes_own_velums(small("study_1000.yaml"))
    assert makes_own_velums(small("sensitivity.yaml"))
    assert not makes_own_velums(load_sweep(ROOT / "cases" / "paper" / "stiffness_sweep.yaml"))
    drive_only = tmp_path / "drive.yaml"
    drive_only.write_text(yaml.safe_dump({"base": str(BASELINE), "sample": {
        "n": 2, "ranges": {"drive.pmax_pa": {"low": 100.0, "high": 900.0},
                           "velum.other_faces_pressure": {"choices": ["upstream",
                                                                      "downstream"]}}}}))
    assert not makes_own_velums(load_sweep(drive_only))
    store = tmp_path / "store"
    monkeypatch.setenv(CACHE_ENVIRONMENT, str(store))
    case = load_sweep(drive_only).cases[0]
    case.config["drive"]["duration_s"] = 0.002
    for keep in ("off", "memory"):
        _run_one((0, case, keep))
        assert not store.exists() or not any(store.iterdir())
        assert os.environ[CACHE_ENVIRONMENT] == str(store)
    _run_one((0, case, "store"))
    assert any(store.iterdir())
    from reduced_model.dynamics import reduction_cache  # a store the user switched off stays off

    monkeypatch.setattr(reduction_cache, "_memory", type(reduction_cache._memory)())
    monkeypatch.setenv(CACHE_ENVIRONMENT, "off")
    _run_one((0, case, "memory"))
    assert not reduction_cache._memory and os.environ[CACHE_ENVIRONMENT] == "off"


def test_a_saltelli_design_runs_each_base_sample_s_velum_once(tmp_path, monkeypatch):
    """In Saltelli's design a base sample's row A and its rows AB_i that change only a flow
    or drive input build the same velum, at each choice of the other faces' pressure: they
    run as one group in one worker, and the group meshes, assembles and reduces it once (the
    memory store), every other velum its own (its two choices a group of two)."""
    from reduced_model.dynamics import reduction_cache
    from reduced_model.studies.sweep import _run_group, velum_groups

    study = yaml.safe_load((ROOT / "cases" / "paper" / "sensitivity.yaml").read_text())
    study["base"] = str(BASELINE)
    study["sample"]["n"] = 2
    study["set"] = QUICK
    path = tmp_path / "sensitivity.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    plan = load_sweep(path)
    groups = velum_groups(plan, list(range(len(plan.cases))))
    ranged = [k for k in plan.keys if k != "velum.other_faces_pressure"]
    body_free = [k for k in ranged if not (k.startswith("velum.") or k == "airway.min_gap_m")]
    points = len(ranged) + 2  # A, AB_1 ... AB_d, B (no second order), each at both choices
    assert sorted(len(g) for g in groups) == sorted(
        [2 * (1 + len(body_free))] * 2 + [2] * (2 * points - 2 * (1 + len(body_free))))
    assert [i for g in groups for i in g] != list(range(len(plan.cases)))  # regrouped
    assert sorted(i for g in groups for i in g) == list(range(len(plan.cases)))

    from reduced_model.dynamics import coupling

    computed, meshed = [], []
    original, operator = reduction_cache.craig_bampton, coupling.VelumOperator
    monkeypatch.setattr(reduction_cache, "craig_bampton",
                        lambda *a, **k: computed.append(1) or original(*a, **k))
    monkeypatch.setattr(coupling, "VelumOperator",
                        lambda *a, **k: meshed.append(1) or operator(*a, **k))
    monkeypatch.setattr(reduction_cache, "_memory", type(reduction_cache._memory)())
    monkeypatch.setattr(reduction_cache, "_built", type(reduction_cache._built)())
    monkeypatch.setenv(reduction_cache.CACHE_ENVIRONMENT, str(tmp_path / "store"))
    group = max(groups, key=len)
    results = _run_group([(i, plan.cases[i], "memory") for i in group[:2]])
    assert [error for _, _, error in results] == [None, None]
    assert len(computed) == 1 and len(meshed) == 1
    assert not (tmp_path / "store").exists()


def test_a_study_s_series_are_the_timeseries_columns_it_keeps(monkeypatch):
    # the sweep reads its few columns (SERIES) alone: the same values as the whole rows',
    # the run's state (the tip) never read for them
    from reduced_model.io.case import load_case
    from reduced_model.io.output import timeseries_rows
    from reduced_model.runner import run_case
    from reduced_model.studies.sweep import SERIES

    result = run_case(load_case(BASELINE, overrides=[f"{k}={v}" for k, v in QUICK.items()]))
    rows = timeseries_rows(result)
    assert len(rows) == len(result.run.records) > 2
    record_type = type(result.run.records[0])

    def unread(*_):
        raise AssertionError("the tip was read")

    monkeypatch.setattr(record_type, "dofs_at", unread)
    assert timeseries_rows(result, SERIES) == [{k: row[k] for k in SERIES} for row in rows]
    with pytest.raises(AssertionError, match="the tip was read"):
        timeseries_rows(result, ["t_s", "tip_uy_m"])
