"""Global sensitivity studies (reduced_model/studies/sensitivity.py): the Saltelli design and
Sobol' indices against the Ishigami function's closed form, the bookkeeping of blocks, choice
inputs, and a small study end to end through the command line."""

import csv
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml

from reduced_model.cli import main
from reduced_model.io.case import CaseError
from reduced_model.studies import sensitivity
from reduced_model.studies.sweep import load_sweep

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "cases" / "paper" / "baseline.yaml"

#: The Ishigami function, a = 7, b = 0.1, on [-pi, pi]^3 (Ishigami & Homma 1990; the indices
#: in closed form in Saltelli et al., Global Sensitivity Analysis: The Primer, 2008, sec. 4.5).
ISHIGAMI_S1 = np.array([0.3139, 0.4424, 0.0])
ISHIGAMI_ST = np.array([0.5576, 0.4424, 0.2437])


def _ishigami(unit):
    x = -np.pi + 2 * np.pi * unit
    return np.sin(x[:, 0]) + 7 * np.sin(x[:, 1]) ** 2 + 0.1 * x[:, 2] ** 4 * np.sin(x[:, 0])


def _ishigami_plan(n, failed=()):
    keys = ["x1", "x2", "x3"]
    unit = sensitivity.saltelli_unit_sample(keys, n, seed=5, source="test")
    y = _ishigami(unit)
    rows = [{"status": "failed" if i in failed else "ok", "classification": "normal",
             "volume_ratio": "" if i in failed else repr(float(v)),
             "first_closure_s": "", "negative_effort_dependence": "0"}
            for i, v in enumerate(y)]
    cases = [SimpleNamespace(get=lambda key: 0.25)] * len(rows)
    plan = SimpleNamespace(keys=keys, cases=cases, definition={"sample": {"seed": 5}})
    return plan, rows


def test_ishigami_indices_are_its_closed_form():
    plan, rows = _ishigami_plan(4096)
    answer = sensitivity.analyse(plan, rows)["volume_ratio"]
    # within the bootstrap's 95 % interval, widened by half for the interval's own error
    for name, exact in (("S1", ISHIGAMI_S1), ("ST", ISHIGAMI_ST)):
        np.testing.assert_array_less(np.abs(answer[name] - exact),
                                     1.5 * answer[f"{name}_conf"] + 1e-3, err_msg=name)
    assert answer["blocks"] == 4096 and answer["dropped"] == 0


def test_a_failed_run_leaves_its_block_out():
    plan, rows = _ishigami_plan(1024, failed={7, 5 * 100 + 2})
    answer = sensitivity.analyse(plan, rows)["volume_ratio"]
    assert (answer["blocks"], answer["dropped"]) == (1022, 2)
    assert np.all(np.isfinite(answer["ST"]))
    np.testing.assert_array_less(np.abs(answer["ST"] - ISHIGAMI_ST),
                                 1.5 * answer["ST_conf"] + 1e-3)


def test_an_output_without_variance_has_no_indices():
    plan, rows = _ishigami_plan(64)
    answer = sensitivity.analyse(plan, rows)
    assert answer["negative_effort_dependence"]["variance"] == 0.0
    assert np.all(np.isnan(answer["negative_effort_dependence"]["ST"]))
    # never closed: the run's duration, the censored time, for every run
    assert answer["first_closure_s"]["variance"] == 0.0


def _study_file(tmp_path, n=4, ranges=None, method="saltelli"):
    study = {"name": "tiny", "base": str(BASELINE), "set": {"drive.duration_s": 0.004},
             "sample": {"method": method, "n": n, "seed": 2, "ranges": ranges or {
                 "velum.youngs_modulus_pa": {"low": 5.0e3, "high": 5.0e4, "scale": "log"},
                 "velum.other_faces_pressure": {"choices": ["upstream", "downstream"]}}}}
    path = tmp_path / "study.yaml"
    path.write_text(yaml.safe_dump(study, sort_keys=False))
    return path


def test_the_saltelli_design_needs_a_power_of_two(tmp_path):
    with pytest.raises(CaseError, match=r"key 'sample.n': 6 is not allowed for method "
                                        r"saltelli; allowed: a power of two"):
        load_sweep(_study_file(tmp_path, n=6))


@pytest.mark.parametrize("choices", [["upstream"], ["a", "a"], [True, False], "upstream"])
def test_bad_choices_are_refused(tmp_path, choices):
    path = _study_file(tmp_path, ranges={"velum.other_faces_pressure": {"choices": choices}})
    with pytest.raises(CaseError, match=r"sample.ranges.velum.other_faces_pressure'.choices"):
        load_sweep(path)


def test_a_choice_input_takes_each_choice_equally(tmp_path):
    plan = load_sweep(_study_file(tmp_path, n=64))
    assert len(plan.cases) == 64 * (2 + 2)
    column = plan.keys.index("velum.other_faces_pressure")
    values = [c[column] for c in plan.combinations]
    shares = {v: values.count(v) / len(values) for v in set(values)}
    assert set(shares) == {"upstream", "downstream"}
    # a scrambled Sobol' sequence's balance: 64 points split 32/32 in each column
    assert shares["upstream"] == pytest.approx(0.5, abs=0.05)
    assert {c.get("velum.other_faces_pressure") for c in plan.cases} == {"upstream",
                                                                         "downstream"}


def test_a_small_study_end_to_end(tmp_path, capsys):
    path = _study_file(tmp_path)
    out = tmp_path / "out"
    assert main(["sensitivity", str(path), "--out", str(out), "--quiet", "--jobs", "2"]) == 0
    for name in ("indices.csv", "sensitivity.json", "sensitivity_indices.png",
                 "classification_share.png", "summary.json", "plan.json"):
        assert (out / name).exists(), name
    rows = list(csv.DictReader(open(out / "indices.csv")))
    assert {r["output"] for r in rows} == set(sensitivity.OUTPUTS)
    assert {r["input"] for r in rows} == {"velum.youngs_modulus_pa",
                                          "velum.other_faces_pressure"}
    summary = json.loads((out / "sensitivity.json").read_text())
    assert summary["n_base"] == 4 and summary["runs"] == 16
    assert "decided by" in capsys.readouterr().out
    # the same command resumes: nothing to run again
    assert main(["sensitivity", str(path), "--out", str(out), "--quiet"]) == 0
    assert "16 of 16 runs already done" in capsys.readouterr().err


def test_the_command_refuses_a_study_without_saltelli(tmp_path, capsys):
    path = _study_file(tmp_path, method="latin_hypercube")
    assert main(["sensitivity", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "key 'sample.method' must be saltelli" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_the_paper_study_states_a_source_for_every_range(tmp_path):
    """cases/paper/sensitivity.yaml: at least eight inputs, each with a comment above it."""
    path = ROOT / "cases" / "paper" / "sensitivity.yaml"
    study = yaml.safe_load(path.read_text())
    assert study["sample"]["n"] >= 256  # its intervals measured at 256 (docs: Sensitivity)
    study["base"], study["sample"]["n"] = str(BASELINE), 2  # its keys, two samples: fast
    small = tmp_path / "sensitivity.yaml"
    small.write_text(yaml.safe_dump(study, sort_keys=False))
    plan = load_sweep(small)
    assert len(plan.keys) >= 8 and sensitivity.is_sensitivity(plan)
    lines = path.read_text().splitlines()
    for key in plan.keys:
        at = next(i for i, line in enumerate(lines) if line.strip().startswith(f"{key}:"))
        assert lines[at - 1].strip().startswith("#"), key


def test_the_share_along_an_input_weighs_each_level_of_a_choice_alike():
    """Post-stratified shares: a bin holding 3 runs of one level (all hits) and 1 of the
    other (a miss) has the share (1 + 0) / 2, not 3 / 4."""
    hits = np.array([True, True, True, False])
    strata = np.array(["upstream", "upstream", "upstream", "downstream"])
    assert sensitivity._stratified_share(hits, strata) == 0.5
    assert sensitivity._stratified_share(np.array([], bool), np.array([])) == 0.0
