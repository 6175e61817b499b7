"""The documentation: the example script runs, the generated pages follow their sources, the
site builds with --strict (a broken link or a missing page fails)."""

import json
import runpy
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from reduced_model.io.output import TIMESERIES_COLUMNS
from verification import docs_pages

ROOT = Path(__file__).resolve().parents[1]


def test_the_custom_velum_example_runs(tmp_path):
    module = runpy.run_path(str(ROOT / "examples" / "run_custom_velum.py"))
    measures = module["main"](tmp_path / "out")
    assert (tmp_path / "out" / "summary.json").exists()
    assert 0 <= measures["volume_ratio"] <= 1.5


def test_a_runs_series_are_named_as_the_csv_columns(tmp_path):
    from reduced_model import load_case, run_case

    case = load_case(ROOT / "cases" / "paper" / "baseline.yaml",
                     overrides=["drive.duration_s=0.01", "velum.mesh_size_m=0.002"])
    result = run_case(case)
    for name in TIMESERIES_COLUMNS:
        assert len(result.column(name)) == len(result.run.records)
    # the drive dp = pmax sin(4 pi t) of the seed paper, pmax 800 Pa
    t, dp = result.column("t_s"), result.column("dp_pa")
    assert np.allclose(dp, 800 * np.sin(4 * np.pi * t), atol=1e-9)
    with pytest.raises(KeyError, match="timeseries.csv's columns"):
        result.column("flow")


def test_the_keys_page_follows_the_defaults(monkeypatch):
    from dataclasses import replace

    from reduced_model import keys

    assert "| `drive.pmax_pa` | `800.0` |" in docs_pages.keys_markdown()
    monkeypatch.setattr(keys, "KEYS", tuple(replace(k, default=900.0) if k.name == "drive.pmax_pa"
                                            else k for k in keys.KEYS))
    assert "| `drive.pmax_pa` | `900.0` |" in docs_pages.keys_markdown()


def test_the_performance_page_reads_the_benchmarks_json(tmp_path):
    assert "run `make bench`" in docs_pages.performance_markdown(tmp_path)
    (tmp_path / "x.json").write_text(json.dumps({
        "benchmark": "x", "title": "A benchmark", "command": "benchmarks/x.py --json",
        "finished": "now", "machine": {"cpus": 2, "platform": "p", "python": "3"},
        "figures": [{"name": "solver", "value": 0.5, "unit": "s", "note": "best of 5",
                     "bar": 0.1, "bar_kind": "max", "met": False},
                    {"name": "ratio", "value": None, "unit": "x", "note": "one code failed",
                     "bar": 5.0, "bar_kind": "min", "met": False}]}))
    page = docs_pages.performance_markdown(tmp_path)
    assert "| solver | 0.5 s | ≤ 0.1 s: **not met** | best of 5 |" in page
    assert "| ratio | none | ≥ 5 x: **not met** | one code failed |" in page


def test_the_verification_page_includes_what_the_workflow_wrote(tmp_path):
    results = tmp_path / "results"
    (results / "verify").mkdir(parents=True)
    (results / "verify" / "verdict.md").write_text("# Verdict\n\nBest: `calibrated`.\n")
    page = docs_pages.verification_markdown(results, tmp_path / "fig", "generated/figures")
    assert "### Verdict" in page and "Best: `calibrated`." in page
    assert "Not produced yet: `snakemake bfs`" in page


def test_the_site_builds_strictly(tmp_path):
    mkdocs = shutil.which("mkdocs", path=str(Path(sys.executable).parent))
    if mkdocs is None:
        pytest.fail("mkdocs is not installed: make docs installs it (requirements.lock)")
    # the build writes its generated pages into its docs folder: a copy of it, the code and
    # the results it reads linked in, so that the test writes only under its own folder
    project = tmp_path / "project"
    project.mkdir()
    shutil.copytree(ROOT / "docs", project / "docs",
                    ignore=shutil.ignore_patterns("generated", "keys.md", "verification.md",
                                                  "performance.md", "sensitivity.md",
                                                  "changelog.md"))
    for name in ("mkdocs.yml", "CHANGELOG.md", "README.md"):
        shutil.copy(ROOT / name, project / name)
    for name in ("reduced_model", "channel_format", "pipeline", "verification", "workflow",
                 "config", "cases", "results", "benchmarks", "examples"):
        if (ROOT / name).exists():
            (project / name).symlink_to(ROOT / name)
    before = sorted(p.relative_to(ROOT) for p in (ROOT / "docs").rglob("*"))
    run = subprocess.run([mkdocs, "build", "--strict", "--site-dir", str(tmp_path / "site")],
                         cwd=project, capture_output=True, text=True)
    assert sorted(p.relative_to(ROOT) for p in (ROOT / "docs").rglob("*")) == before
    assert run.returncode == 0, run.stdout + run.stderr
    for page in ("index.html", "guide/keys/index.html", "verification/index.html",
                 "performance/index.html", "sensitivity/index.html", "api/index.html",
                 "changelog/index.html"):
        assert (tmp_path / "site" / page).is_file(), page


def test_the_verification_page_shows_the_installed_calibrated_fit(tmp_path):
    fit = yaml.safe_load(docs_pages.CALIBRATION.read_text())
    page = docs_pages.verification_markdown(tmp_path / "results", tmp_path / "fig", "g")
    section = page.split("## The calibrated flow model's fit")[1]
    assert f"{fit['fit']['s0']:.6g}" in section
    assert f"{fit['residual']['leave_one_out_rms']:.4g}" in section
    left_out = [d["channel"] for d in fit["data"] if d["status"] == "not_converged"]
    assert all(f"`{name}`" in section for name in left_out)
    assert "Not produced yet: `snakemake calibration`" in section
