"""The reduced solver installs as a package: a non-editable ``pip install .`` into a fresh
virtual environment runs the paper's baseline outside the project's folder, with the very
series of the checkout, and brings neither ``pipeline`` nor ``verification`` into
site-packages."""

import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What a copy of the project leaves out: environments, results and build output.
NOT_SOURCES = shutil.ignore_patterns(".venv", ".git", "results", "site", "build", "*.egg-info",
                                     "__pycache__", ".snakemake", "output", "generated")


def _run(command, cwd, **kw):
    done = subprocess.run([str(c) for c in command], cwd=cwd, capture_output=True, text=True,
                          timeout=600, **kw)
    assert done.returncode == 0, done.stdout + done.stderr
    return done.stdout


@pytest.mark.slow
def test_a_non_editable_install_runs_the_baseline(tmp_path):
    source = tmp_path / "source"
    shutil.copytree(ROOT, source, ignore=NOT_SOURCES)
    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", venv], tmp_path)
    python = venv / "bin" / "python"
    # The dependencies: this environment's, reached by a path file (the packages' own .pth
    # files, this checkout's editable install among them, are not read from there).
    site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                     tmp_path).strip())
    (site / "dependencies.pth").write_text(sysconfig.get_path("purelib") + "\n")
    # The wheel, built as pip builds one (its backend from the registry), installed there.
    _run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps",
          "--disable-pip-version-check", "-w", tmp_path / "dist", source], tmp_path)
    wheel, = (tmp_path / "dist").glob("reduced_model-*.whl")
    _run([python, "-m", "pip", "install", "-q", "--no-deps", "--disable-pip-version-check",
          wheel], tmp_path)

    where = _run([python, "-c", "import reduced_model, channel_format; "
                  "print(reduced_model.__file__); print(channel_format.__file__)"], tmp_path)
    assert all(line.startswith(str(site)) for line in where.split()), where
    for workflow_code in ("pipeline", "verification"):
        absent = subprocess.run([python, "-c", f"import {workflow_code}"], cwd=tmp_path,
                                capture_output=True, text=True)
        assert absent.returncode != 0 and "No module named" in absent.stderr

    baseline = source / "cases" / "paper" / "baseline.yaml"
    _run([venv / "bin" / "reduced-model", "run", baseline, "--out", tmp_path / "installed",
          "--quiet"], tmp_path)
    _run([Path(sys.executable).with_name("reduced-model"), "run", ROOT / "cases" / "paper" /
          "baseline.yaml", "--out", tmp_path / "checkout", "--quiet"], tmp_path)
    installed = (tmp_path / "installed" / "timeseries.csv").read_bytes()
    assert installed == (tmp_path / "checkout" / "timeseries.csv").read_bytes()
    assert _run([venv / "bin" / "reduced-model", "--version"], tmp_path).strip().endswith(
        "0.1.0")
