"""The command line: outputs of a run and a sweep, and refusal of bad input."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from reduced_model.cli import main
from reduced_model.output import TIMESERIES_COLUMNS

BASELINE = Path(__file__).resolve().parents[1] / "cases" / "paper" / "baseline.yaml"
SHORT = ["--set", "drive.duration_s=0.05", "--set", "velum.mesh_size_m=0.0015", "--quiet"]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "baseline"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 0
    return out


def test_run_writes_every_output(run_dir):
    with open(run_dir / "timeseries.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert list(rows[0]) == TIMESERIES_COLUMNS
    t = np.array([float(r["t_s"]) for r in rows])
    dp = np.array([float(r["dp_pa"]) for r in rows])
    assert t[0] == 0 and np.all(np.diff(t) > 0) and t[-1] == pytest.approx(0.05)
    # the drive is the seed's dp = pmax sin(4 pi t), pmax = 800 Pa, at every recorded step
    assert np.allclose(dp, 800 * np.sin(4 * np.pi * t), rtol=0, atol=1e-9)
    summary = json.loads((run_dir / "summary.json").read_text())
    for key in ("peak_flow_m3s", "rigid_peak_flow_m3s", "negative_effort_dependence",
                "volume_ratio", "min_gap_m", "classification", "wall_time_s"):
        assert key in summary
    # The velum reaches the wall at t ~ 21 ms (README) and the airway stays shut for most of
    # these 50 ms: measured volume ratio 0.20, closed 83 % of the time, so a hypopnea
    # (0.1 < volume ratio <= 0.5) with full flow limitation.
    assert summary["classification"] == "hypopnea"
    assert 0.1 < summary["volume_ratio"] <= 0.5 and summary["min_gap_m"] == 0.0
    assert summary["negative_effort_dependence"] == pytest.approx(1.0)
    assert summary["parameters"]["drive"]["duration_s"] == 0.05
    shapes = sorted((run_dir / "shapes").glob("*.yaml"))
    assert len(shapes) == 3  # t = 0, 0.025, 0.05 at the default 0.025 s interval
    channel = yaml.safe_load(shapes[-1].read_text())
    assert set(channel) >= {"lower", "upper", "depth_m", "fluid", "inlet_profile",
                            "pressure_drop_pa", "model", "reduced"}
    lower, upper = np.array(channel["lower"]), np.array(channel["upper"])
    assert np.all(upper[:, 1] >= lower[:, 1]) and np.all(np.diff(upper[:, 0]) >= 0)
    assert channel["reduced"]["flow_m3s"] >= 0
    pvd = (run_dir / "velum" / "velum.pvd").read_text()
    assert pvd.count("<DataSet") == 3
    for name in ("snapshots.png", "flow.png"):
        assert (run_dir / "figures" / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, message", [
    (["--set", "velum.youngs_modulus=5"], "unknown key 'velum.youngs_modulus'"),
    (["--set", "velum.youngs_modulus_pa=-5"], r"velum.youngs_modulus_pa.*\(0, 1000000000"),
    (["--set", "velum.poisson_ratio=0.5"], r"velum.poisson_ratio.*\[0, 0.5\)"),
    (["--set", "drive.pmax_pa=lots"], "drive.pmax_pa"),
    (["--set", "airway.min_gap_m=0"], "airway.min_gap_m"),
    (["--set", "flow.separation_ratio=0.8"], r"flow.separation_ratio.*\[1, 5\]"),
    (["--set", "nonsense"], "expected KEY=VALUE"),
])
def test_bad_overrides_exit_non_zero_and_write_nothing(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    assert main(["run", str(BASELINE), "--out", str(out), *args, "--quiet"]) == 2
    error = capsys.readouterr().err
    assert str(BASELINE) in error
    assert __import__("re").search(message, error), error
    assert not out.exists() and not list(tmp_path.glob(".out*"))


def test_missing_case_file(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.yaml"), "--out", str(tmp_path / "o")]) == 2
    assert "no such case file" in capsys.readouterr().err


def test_unknown_section_in_file(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("velum: {youngs_modulus_pa: 1.0e4}\nbreathing: {rate: 12}\n")
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    error = capsys.readouterr().err
    assert "bad.yaml" in error and "breathing" in error and "known keys" in error


def write_rectangle_case(tmp_path, y0):
    """A 20 x 4 mm rectangular velum from a CSV, bottom edge facing the wall y = 0."""
    (tmp_path / "velum.csv").write_text("x,y\n0,{0}\n0.02,{0}\n0.02,{1}\n0,{1}\n".format(
        y0, y0 + 0.004))
    case = tmp_path / "rect.yaml"
    case.write_text(yaml.safe_dump({
        "name": "rectangle",
        "velum": {"outline": "velum.csv", "attached_edges": [3], "airway_edges": [0],
                  "mesh_size_m": 0.001, "youngs_modulus_pa": 1e6},
        "drive": {"duration_s": 0.05}}))
    return case


def test_custom_outline_from_csv(tmp_path):
    case = write_rectangle_case(tmp_path, y0=0.004)
    out = tmp_path / "out"
    assert main(["run", str(case), "--out", str(out), "--quiet", "--no-figures"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["initial_min_gap_m"] == pytest.approx(0.004)
    assert main(["run", str(case), "--out", str(out), "--quiet", "--no-figures",
                 "--set", "airway.min_gap_m=0.002"]) == 0
    assert json.loads((out / "summary.json").read_text())["initial_min_gap_m"] == \
        pytest.approx(0.002)


def test_outline_crossing_the_wall_is_refused(tmp_path, capsys):
    case = write_rectangle_case(tmp_path, y0=-0.001)
    assert main(["run", str(case), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    error = capsys.readouterr().err
    assert "rect.yaml" in error and "crosses or touches the pharyngeal wall at t = 0" in error


def test_sweep_runs_in_parallel_and_tabulates(tmp_path):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({
        "name": "tiny", "base": str(BASELINE),
        "vary": {"velum.youngs_modulus_pa": [1e5, 1e6]},
        "set": {"drive.duration_s": 0.03, "velum.mesh_size_m": 0.002}}))
    out = tmp_path / "sweep_out"
    assert main(["sweep", str(sweep), "--out", str(out), "--jobs", "2", "--quiet"]) == 0
    with open(out / "sweep.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert [float(r["velum.youngs_modulus_pa"]) for r in rows] == [1e5, 1e6]
    assert all(r["status"] == "ok" for r in rows)
    assert (out / "flow.png").exists() and (out / "measures.png").exists()
    assert len(list((out / "runs").glob("*.csv"))) == 2


def test_sweep_with_a_bad_value_runs_nothing(tmp_path, capsys):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({"base": str(BASELINE),
                                     "vary": {"velum.poisson_ratio": [0.3, 0.7]}}))
    assert main(["sweep", str(sweep), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    assert "velum.poisson_ratio" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
