"""The verification gate (pytest -m tolerances): the pipeline runs the CI set of
cases/tolerances.yaml at its level, and the reduced model must stay within every tolerance;
broken reduced models must not."""

import json
import shutil
import subprocess
import sys

import pytest

from pipeline.channels import channel_path, result_dir
from pipeline.gate import ROOT, check, load_tolerances

pytestmark = [pytest.mark.tolerances,
              pytest.mark.skipif(shutil.which("simpleFoam") is None,
                                 reason="OpenFOAM is installed by make test; run through it")]


@pytest.fixture(scope="module")
def tolerances():
    tol = load_tolerances()
    targets = [str(result_dir(name, tol["level"]) / "summary.json")
               for name in tol["channels"]]
    proc = subprocess.run([sys.executable, "-m", "snakemake", *targets, "--cores", "2",
                           "--quiet", "all"], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return tol


def test_the_reduced_model_passes_the_gate(tolerances):
    assert check(tolerances) == []


@pytest.mark.parametrize("broken", [{"separation_ratio": 1.0}, {"separation_ratio": 1.5},
                                    {"upstream_area_term": False}],
                         ids=["separation_at_1.0_A0", "separation_at_1.5_A0", "no_1/A1^2_term"])
def test_a_broken_reduced_model_fails_the_gate(tolerances, broken):
    failures = check(tolerances, **broken)
    assert failures, f"the gate let {broken} through"


def test_a_changed_production_default_fails_the_gate(tolerances, monkeypatch):
    """The gate judges the model users run: change the production default of the separation
    ratio (the case defaults every run starts from) to 1.5 and the gate must fail."""
    from reduced_model.case import DEFAULTS

    assert check(tolerances) == []
    monkeypatch.setitem(DEFAULTS["flow"], "separation_ratio", 1.5)
    failures = check(tolerances)
    assert failures, "the gate did not notice a changed production default"


def test_an_unconverged_cfd_run_fails_the_gate(tolerances, tmp_path):
    """Copy one result, mark its run unconverged: the gate must refuse it."""
    name = next(iter(tolerances["channels"]))
    level = tolerances["level"]
    copy_dir = result_dir(name, level, tmp_path)
    shutil.copytree(result_dir(name, level, ROOT), copy_dir,
                    ignore=shutil.ignore_patterns("case", "*.msh"))
    summary = json.loads((copy_dir / "summary.json").read_text())
    summary["converged"] = False
    summary["status"] = "not_converged"
    (copy_dir / "summary.json").write_text(json.dumps(summary))
    channel_copy = channel_path(name, tmp_path)
    channel_copy.parent.mkdir(parents=True, exist_ok=True)
    shutil.copy(channel_path(name, ROOT), channel_copy)
    one = {"level": level, "channels": {name: tolerances["channels"][name]}}
    failures = check(one, root=tmp_path)
    assert len(failures) == 1 and "did not converge" in failures[0]
