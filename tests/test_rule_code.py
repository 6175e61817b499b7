"""A rule's code comes from the modules' real imports (pipeline.steps.code.code_files): what a
module imports anywhere, the parents Python runs first, the packages' data; nothing listed by
hand, and nothing a rule does not run."""

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from pipeline.steps.code import code_files

ROOT = Path(__file__).resolve().parents[1]


def write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))


def test_a_module_s_code_is_what_it_imports_at_any_depth_and_its_packages_data(tmp_path):
    write(tmp_path, {
        "pipeline/__init__.py": "",
        "pipeline/a.py": """
            from . import c
            import numpy


            def late():
                from pipeline.b import thing
                return thing
            """,
        "pipeline/b.py": "thing = 1\n",
        "pipeline/c.py": "from .deep import leaf\n",
        "pipeline/deep/__init__.py": "",
        "pipeline/deep/leaf.py": "",
        "pipeline/deep/table.csv": "owned by pipeline.deep\n",
        "pipeline/unused.py": "import pipeline.a\n",
        "pipeline/templates/system/controlDict": "data of the package pipeline\n",
    })
    assert code_files(["pipeline.a"], root=tmp_path) == [
        "pipeline/__init__.py", "pipeline/a.py", "pipeline/b.py", "pipeline/c.py",
        "pipeline/deep/__init__.py", "pipeline/deep/leaf.py", "pipeline/deep/table.csv",
        "pipeline/templates/system/controlDict"]
    assert "pipeline/templates/system/controlDict" not in code_files(
        ["pipeline.a"], root=tmp_path, exclude=["pipeline/templates/system/controlDict"])


def test_a_parent_package_counts_with_what_its_import_runs_not_its_lazy_exports(tmp_path):
    """``from reduced_model.processes import x`` runs reduced_model/__init__.py but none of
    the solver its __getattr__ loads on demand; ``from reduced_model import run_case`` (a
    name of the package, possibly lazy) counts all of it."""
    write(tmp_path, {
        "reduced_model/__init__.py": """
            from typing import TYPE_CHECKING

            from reduced_model import spine

            if TYPE_CHECKING:
                from reduced_model.runner import run_case


            def __getattr__(name):
                from reduced_model.runner import run_case
                return run_case
            """,
        "reduced_model/spine.py": "",
        "reduced_model/processes.py": "",
        "reduced_model/runner.py": "",
        "pipeline/__init__.py": "",
        "pipeline/light.py": "from reduced_model.processes import die\n",
        "pipeline/heavy.py": "from reduced_model import run_case\n",
        "pipeline/modules_only.py": "from reduced_model import processes\n",
    })
    light = code_files(["pipeline.light"], root=tmp_path)
    assert "reduced_model/spine.py" in light and "reduced_model/runner.py" not in light
    assert "reduced_model/runner.py" in code_files(["pipeline.heavy"], root=tmp_path)
    assert "reduced_model/runner.py" not in code_files(["pipeline.modules_only"], root=tmp_path)


def test_a_name_that_is_not_a_project_module_is_refused(tmp_path):
    with pytest.raises(ValueError, match="pipeline.nowhere: not a module of the project"):
        code_files(["pipeline.nowhere"], root=tmp_path)


#: The modules each rule of the workflow calls (workflow/rules/common.smk's *_CODE).
RULE_ENTRIES = ["pipeline.steps.__main__", "pipeline.steps.solve", "pipeline.steps.post",
                "pipeline.steps.compare", "pipeline.steps.tables", "pipeline.steps.shapes",
                "pipeline.calibrate", "pipeline.constrictions", "pipeline.envelope",
                "pipeline.verdict", "pipeline.coupled", "reduced_model.studies.sweep",
                "verification.paper_figures", "verification.materials", "verification.invitro"]


@pytest.mark.parametrize("entry", [e for e in RULE_ENTRIES if not e.endswith("__main__")])
def test_every_project_module_an_import_really_loads_is_in_the_rule_s_code(entry):
    """The static scan against Python itself: importing the entry in a fresh interpreter
    loads no project module the scan left out."""
    script = ("import importlib, json, sys; importlib.import_module(sys.argv[1]); "
              "print(json.dumps([getattr(m, '__file__', None) "
              "for m in list(sys.modules.values())]))")
    out = subprocess.run([sys.executable, "-c", script, entry], cwd=ROOT, capture_output=True,
                         text=True, check=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    loaded = {Path(f).resolve().relative_to(ROOT).as_posix() for f in json.loads(out.stdout)
              if f and Path(f).resolve().is_relative_to(ROOT)
              and ".venv" not in Path(f).resolve().relative_to(ROOT).parts}
    assert loaded, entry
    assert loaded <= set(code_files([entry], root=ROOT)), loaded - set(code_files([entry], ROOT))


def test_the_rules_code_follows_what_they_run():
    """Where a change reruns what: the mesh is no flow theory's, a flow theory is the
    comparison's, the OpenFOAM templates are the solve's, the calibrated model's fit is the
    comparison's but not the calibration's (which writes it)."""
    mesh = code_files(["pipeline.steps.__main__"], root=ROOT)
    assert {"pipeline/mesh.py", "pipeline/steps/mesh.py", "channel_format/channel.py",
            "reduced_model/fem/mesh.py"} <= set(mesh)
    assert not [f for f in mesh if f.startswith(("reduced_model/flow/", "pipeline/foam/",
                                                 "reduced_model/dynamics/"))]
    solve = code_files(["pipeline.steps.solve"], root=ROOT)
    assert "pipeline/foam/templates/system/fvSolution" in solve
    assert not [f for f in solve if f.startswith("reduced_model/flow/")]
    compare = code_files(["pipeline.steps.compare"], root=ROOT)
    assert {"reduced_model/flow/paper.py", "reduced_model/flow/calibration.yaml"} <= set(compare)
    calibration = code_files(["pipeline.calibrate"], root=ROOT,
                             exclude=["reduced_model/flow/calibration.yaml"])
    assert "reduced_model/flow/paper.py" in calibration
    assert "reduced_model/flow/calibration.yaml" not in calibration
    tables = code_files(["pipeline.steps.tables"], root=ROOT)
    assert not [f for f in tables if f.startswith("reduced_model/flow/")]


@pytest.mark.slow  # runs Snakemake: make test runs it, make check does not
def test_the_workflow_s_code_inputs_are_the_scan_s():
    """The digest jobs of the workflow read exactly the files the scan finds for the modules
    their rules call (workflow/rules/common.smk), with the step's log."""
    proc = subprocess.run([sys.executable, "-m", "snakemake", "-n", "--nolock", "--forceall",
                           "results/code/mesh.sha256", "results/code/compare.sha256"],
                          cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
    planned = {}
    for block in re.split(r"\n(?=(?:local)?rule )", proc.stdout + proc.stderr):
        inputs = re.search(r"input: (.*)", block)
        output = re.search(r"output: results/code/(\w+)\.sha256", block)
        if inputs and output:
            planned[output.group(1)] = sorted(inputs.group(1).split(", "))
    for group, entry in (("mesh", "pipeline.steps.__main__"),
                         ("compare", "pipeline.steps.compare")):
        assert planned[group] == code_files(["pipeline.steps.log", entry], root=ROOT), group


def test_the_steps_lazy_names_are_the_ones_their_type_checking_imports_declare():
    """pipeline/steps/__init__.py says twice where each name lives (the TYPE_CHECKING imports
    the scan reads, the table __getattr__ loads from): the two agree, and every name loads."""
    import ast

    from pipeline import steps

    tree = ast.parse((ROOT / "pipeline" / "steps" / "__init__.py").read_text())
    declared = {alias.name: node.module.rsplit(".", 1)[-1] for node in ast.walk(tree)
                if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                    "pipeline.steps.") for alias in node.names}
    assert declared == steps._HOME_OF
    assert all(getattr(steps, name) is not None for name in steps.__all__)
