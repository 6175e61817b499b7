"""The paper's figures and the assumptions table (verification/paper_figures.py), on short,
coarse runs and a small assumptions grid: the bookkeeping and the drawing, not the physics
(docs/theory/model.md has the full runs)."""

import csv

import pytest
import yaml

from verification.paper_figures import OURS, SWEEPS, paper_step

#: 30 ms on a 2 mm mesh: two of Figure 4's panels, every sweep run well under a second.
QUICK = ["drive.duration_s=0.03", "velum.mesh_size_m=0.002"]


@pytest.mark.slow  # a long solve: make test runs it, make check does not
def test_the_paper_step_draws_both_figures_and_tabulates_every_assumption(tmp_path):
    grid = yaml.safe_load(SWEEPS["assumptions_sweep"].read_text())
    grid["base"] = str((SWEEPS["assumptions_sweep"].parent / grid["base"]).resolve())
    grid["vary"] = {"velum.load_past_separation": [True, False],
                    "velum.geometry.throat_fraction": [0.3, 0.6]}
    small = tmp_path / "assumptions.yaml"
    small.write_text(yaml.safe_dump(grid))
    models = yaml.safe_load(SWEEPS["flow_model_sweep"].read_text())
    models["base"] = str((SWEEPS["flow_model_sweep"].parent / models["base"]).resolve())
    models["vary"] = {"flow.model": ["paper", "viscous"],
                      "velum.youngs_modulus_pa": [1.0e4, 3.0e6]}
    few_models = tmp_path / "flow_models.yaml"
    few_models.write_text(yaml.safe_dump(models))
    out = tmp_path / "paper"
    paper_step(out, jobs=2, base_overrides=QUICK,
               sweeps={"assumptions_sweep": small, "flow_model_sweep": few_models})
    for name in ("figure4.png", "figure5.png"):
        assert (out / name).stat().st_size > 10_000
    with open(out / "figure4.csv") as handle:
        assert {float(r["t_s"]) for r in csv.DictReader(handle)} == {0.0, 0.025}
    with open(out / "assumptions.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 4
    text = (out / "assumptions.md").read_text()
    combinations = text.split("## Every combination")[1]
    assert combinations.count("\n| ") == len(rows) + 1  # the header and one line per run
    # the production defaults' verdict, and only it, in bold
    assert text.count("**") == 2
    assert sum(all(r.get(k, v) == v for k, v in OURS.items()) for r in rows) == 1
    # one line per stiffness, one column per model, each cell the run's own verdict
    table = (out / "flow_models.md").read_text()
    assert "| E (kPa) | `paper` | `viscous` |" in table
    with open(out / "flow_models.csv") as handle:
        runs = list(csv.DictReader(handle))
    for run in runs:
        line = next(ln for ln in table.splitlines()
                    if ln.startswith(f"| {float(run['velum.youngs_modulus_pa']) / 1e3:g} |"))
        column = 1 + ["paper", "viscous"].index(run["flow.model"])
        assert line.split(" | ")[column].startswith(run["classification"])


def test_the_materials_step_tabulates_both_materials_and_draws_them(tmp_path):
    """verification/materials.py on the baseline and a two-value gap sweep, short and coarse:
    one table line per run pair, both materials in each, the snapshots drawn."""
    from verification.materials import CASES, materials_step

    sweep = tmp_path / "gaps.yaml"
    base = (CASES / "baseline.yaml").resolve()
    sweep.write_text(yaml.safe_dump({"name": "gaps", "base": str(base),
                                     "vary": {"airway.min_gap_m": [0.005, 0.01]}}))
    out = tmp_path / "materials"
    rows = materials_step(out, jobs=2, base_overrides=QUICK,
                          studies=(("baseline", None, None),
                                   ("gaps", sweep, "airway.min_gap_m")))
    assert len(rows) == 6 and {r["material"] for r in rows} == {"linear", "neo_hookean"}
    assert all(r["status"] == "completed" for r in rows)
    nonlinear = [r for r in rows if r["material"] == "neo_hookean"]
    assert all(float(r["newton_iterations_per_step"]) >= 1 for r in nonlinear)
    text = (out / "comparison.md").read_text()
    assert text.count("\n| ") == 3 + 1  # the header and one line per (study, value)
    assert (out / "snapshots.png").stat().st_size > 10_000
    with open(out / "comparison.csv") as handle:
        assert len(list(csv.DictReader(handle))) == 6


def test_the_assumptions_table_says_what_each_verdict_needs():
    from verification.paper_figures import shared_by, verdicts_by_value

    keys = ["velum.other_faces_pressure", "velum.geometry.throat_fraction"]
    rows = [{"velum.other_faces_pressure": p, "velum.geometry.throat_fraction": t,
             "classification": c} for p, t, c in (
                 ("upstream", "0.3", "hypopnea"), ("upstream", "0.3", "hypopnea"),
                 ("upstream", "0.6", "apnea"), ("downstream", "0.3", "normal"),
                 ("downstream", "0.6", "normal"))]
    assert shared_by(rows, keys, "hypopnea") == {"velum.other_faces_pressure": "upstream",
                                                 "velum.geometry.throat_fraction": "0.3"}
    assert shared_by(rows, keys, "normal") == {"velum.other_faces_pressure": "downstream"}
    assert shared_by(rows, keys, "flow-limited") == {}
    table = verdicts_by_value(rows, keys)
    assert "| other_faces_pressure | upstream (ours) | 1 | 2 | 0 | 0 |" in table
    assert "| throat_fraction | 0.6 (ours) | 1 | 0 | 0 | 1 |" in table
