"""The verification gate (pytest -m tolerances): the pipeline runs the CI set of
cases/tolerances.yaml at its level, and every flow model must stay within its own bounds
(claims and locks); broken variants of each must not."""

import json
import shutil
import subprocess
import sys
from dataclasses import replace

import pytest

from pipeline.channels import channel_path, result_dir
from pipeline.compare import FLOW_MODELS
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


@pytest.mark.parametrize("model", FLOW_MODELS)
def test_every_flow_model_passes_its_own_bounds(tolerances, model):
    assert model in tolerances["models"], f"{model} has no entry in cases/tolerances.yaml"
    assert check(tolerances, model=model) == []


def shifted_calibration(shift):
    from reduced_model.flow import calibrated

    fit = calibrated.load_calibration()
    return replace(fit, s0=fit.s0 + shift)


#: Broken variants of each flow model that its gate entry must catch: separation ratios far
#: from the production 1.2, the paper's 1/A1^2 term dropped, Thwaites' criterion moved by a
#: factor 3 either way from -0.09, the calibrated fit shifted by 0.1 in its ratio (about 10 %
#: in flow rate, three times its residual).
BROKEN = [("paper", {"separation_ratio": 1.0}), ("paper", {"separation_ratio": 1.5}),
          ("paper", {"upstream_area_term": False}),
          ("consistent", {"separation_ratio": 1.0}), ("consistent", {"separation_ratio": 1.5}),
          ("viscous", {"separation_ratio": 1.0}), ("viscous", {"separation_ratio": 1.5}),
          ("boundary_layer", {"thwaites_separation": -0.03}),
          ("boundary_layer", {"thwaites_separation": -0.27}),
          ("calibrated", {"calibration_shift": 0.1}), ("calibrated", {"calibration_shift": -0.1})]


@pytest.mark.parametrize("model, broken", BROKEN,
                         ids=[f"{m}-{next(iter(b))}={next(iter(b.values()))}" for m, b in BROKEN])
def test_a_broken_flow_model_fails_the_gate(tolerances, model, broken, monkeypatch):
    if "calibration_shift" in broken:
        from reduced_model.flow import calibrated

        shifted = shifted_calibration(broken.pop("calibration_shift"))
        monkeypatch.setattr(calibrated, "load_calibration", lambda: shifted)
    failures = check(tolerances, model=model, **broken)
    assert failures, f"the gate let {model} with {broken} through"


def test_a_changed_production_default_fails_the_gate(tolerances, monkeypatch):
    """The gate judges the model users run: change the production default of the separation
    ratio (the case defaults every run starts from) to 1.5 and the gate must fail."""
    from dataclasses import replace

    from reduced_model import keys

    assert check(tolerances) == []
    monkeypatch.setattr(keys, "KEYS", tuple(
        replace(k, default=1.5) if k.name == "flow.separation_ratio" else k for k in keys.KEYS))
    failures = check(tolerances)
    assert failures, "the gate did not notice a changed production default"


def test_an_unconverged_cfd_run_fails_the_gate(tolerances, tmp_path):
    """Copy one result, mark its run unconverged: the gate must refuse it."""
    name = tolerances["channels"][0]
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
    one = {"level": level, "channels": [name], "models": tolerances["models"]}
    failures = check(one, root=tmp_path)
    assert len(failures) == 1 and "did not converge" in failures[0]
