"""The command line: outputs of a run and a sweep, and refusal of bad input."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest
import yaml

from reduced_model.cli import main
from reduced_model.io.output import TIMESERIES_COLUMNS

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
    # The velum reaches the wall at t ~ 21 ms (docs/theory/model.md) and the airway stays
    # shut for most of these 50 ms: measured volume ratio 0.20, closed 85 % of the driven
    # time, so a hypopnea (0.1 < volume ratio <= 0.5) with full flow limitation.
    assert summary["classification"] == "hypopnea"
    assert 0.1 < summary["volume_ratio"] <= 0.5 and summary["min_gap_m"] == 0.0
    assert summary["negative_effort_dependence"] == pytest.approx(1.0)
    assert summary["parameters"]["drive"]["duration_s"] == 0.05
    shapes = sorted((run_dir / "shapes").glob("*.yaml"))
    assert len(shapes) == 3  # t = 0, 0.025, 0.05 at the default 0.025 s interval
    channel = yaml.safe_load(shapes[-1].read_text())
    # written by libyaml's emitter: the very text of Python's (yaml.safe_dump)
    assert shapes[-1].read_text() == yaml.safe_dump(channel, sort_keys=False,
                                                    default_flow_style=None)
    assert set(channel) >= {"lower", "upper", "depth_m", "fluid", "inlet_profile",
                            "pressure_drop_pa", "model", "reduced"}
    lower, upper = np.array(channel["lower"]), np.array(channel["upper"])
    assert np.all(upper[:, 1] >= lower[:, 1]) and np.all(np.diff(upper[:, 0]) >= 0)
    assert channel["reduced"]["flow_m3s"] >= 0
    pvd = (run_dir / "velum" / "velum.pvd").read_text()
    # the body and its airway face at each of the 3 output times (0, 25, 50 ms)
    assert pvd.count('part="0"') == 3 and pvd.count('part="1"') == 3
    for name in ("snapshots.png", "flow.png"):
        assert (run_dir / "figures" / name).read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("args, message", [
    (["--set", "velum.youngs_modulus=5"], "unknown key 'velum.youngs_modulus'"),
    (["--set", "velum.youngs_modulus_pa=-5"], r"velum.youngs_modulus_pa.*\[100, 1e\+09\]"),
    (["--set", "velum.poisson_ratio=0.5"], r"velum.poisson_ratio.*\[0, 0.5\)"),
    (["--set", "drive.pmax_pa=lots"], "drive.pmax_pa"),
    (["--set", "airway.min_gap_m=0"], "airway.min_gap_m"),
    (["--set", "flow.separation_ratio=0.8"], r"flow.separation_ratio.*\[1, 5\]"),
    (["--set", "flow.model=ideal"],
     r"flow.model.*'ideal'.*one of 'paper', 'consistent', 'viscous', 'boundary_layer', "
     r"'calibrated'"),
    (["--set", "flow.thwaites_separation=0.1"], r"flow.thwaites_separation.*\(-1, 0\)"),
    (["--set", "velum.material=mooney_rivlin"],
     r"velum.material.*'mooney_rivlin'.*one of 'linear', 'neo_hookean'"),
    # A 40 mm gap at pmax 10 kPa: Re = 1.2 h0 sqrt(2 pmax / rho) / nu = 4e5, 40 x the top of
    # the calibration's data (Re 1e4), beyond its refusal factor of 10.
    (["--set", "flow.model=calibrated", "--set", "drive.pmax_pa=1e4", "--set",
      "airway.min_gap_m=0.04"], r"flow.model.*calibrated.*far outside its data"),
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
    error = capsys.readouterr().err
    # the sweep file that holds the bad value is named first, then the key and its range
    assert error.startswith(f"error: {sweep}:") and "velum.poisson_ratio=0.7" in error
    assert "[0, 0.5)" in error
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("target", ["file", "inside_a_file", "unwritable"])
def test_an_output_place_that_cannot_be_a_folder_is_refused_before_any_work(tmp_path, capsys,
                                                                            target):
    existing = tmp_path / "notes.txt"
    existing.write_text("keep me")
    out = {"file": existing, "inside_a_file": existing / "sub",
           "unwritable": Path("/proc/no-such-dir/run")}[target]
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet"]) == 2
    assert f"--out {out}" in capsys.readouterr().err
    assert existing.read_text() == "keep me"  # never moved aside, never replaced
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_a_second_writer_of_the_same_folder_is_refused_and_a_stale_lock_is_not(tmp_path,
                                                                               capsys):
    import os

    out = tmp_path / "run"
    lock = tmp_path / ".run.lock"
    lock.write_text(str(os.getpid()))  # a live process holds it
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 2
    assert "another run" in capsys.readouterr().err and not out.exists()
    lock.write_text("999999999")  # no such process: a stale lock left by a hard kill
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT, "--no-figures"]) == 0
    assert out.is_dir() and not lock.exists()


@pytest.mark.parametrize("signum, status, line", [
    ("SIGINT", 130, "interrupted: nothing was written"),
    ("SIGTERM", 143, "terminated: nothing was written")])
def test_ctrl_c_or_sigterm_stops_with_one_line_and_writes_nothing(tmp_path, signum, status,
                                                                 line):
    """SIGINT (Ctrl-C) or SIGTERM (a scheduler, kill) during the run: exit status 130 or 143,
    a one-line message, no folder, no partial."""
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    # SIGINT's default action in the run, as a terminal gives it: a test suite started in the
    # background by a non-interactive shell inherits SIGINT ignored, which Python keeps
    proc = subprocess.Popen([sys.executable, "-m", "reduced_model", "run", str(BASELINE),
                             "--out", str(out), "--quiet", "--set", "drive.duration_s=2.0"],
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    lock = tmp_path / ".run.lock"  # taken once the case is read and the run begins
    for _ in range(600):
        if lock.exists() or proc.poll() is not None:
            break
        time.sleep(0.1)
    assert lock.exists(), "the run never started"
    time.sleep(0.5)
    proc.send_signal(getattr(signal, signum))
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == status, err
    assert err.strip().splitlines() == [line]
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("stop, status, line", [
    ("KeyboardInterrupt", 130, "interrupted: nothing was written"),
    ("Terminated", 143, "terminated: nothing was written")])
def test_a_signal_inside_compiled_code_ends_as_that_signal(tmp_path, monkeypatch, capsys, stop,
                                                           status, line):
    """A signal's handler that raises inside a Python callback of compiled code (Numba
    unpickling the kernel's constants on its first call) reaches the command as a SystemError
    whose context is the interrupt: seen once in CI, exit status 1 and a traceback."""
    import reduced_model.processes as processes
    import reduced_model.runner as runner

    interrupt = KeyboardInterrupt if stop == "KeyboardInterrupt" else processes.Terminated

    def compiled_caller(case, progress=None):
        try:
            raise interrupt()
        except KeyboardInterrupt:
            raise SystemError("CPUDispatcher(<function step>) returned a result with an "
                              "exception set")

    monkeypatch.setattr(runner, "run_case", compiled_caller)
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == status
    assert capsys.readouterr().err.strip().splitlines() == [line]
    assert not out.exists()


def test_an_error_with_no_interrupt_behind_it_is_not_called_one():
    from reduced_model.processes import Terminated, interruption

    try:
        try:
            raise ValueError("first")
        except ValueError as first:
            raise SystemError("second") from first
    except SystemError as second:
        assert interruption(second) is None
    stop = Terminated()
    assert interruption(stop) is stop
    assert interruption(RuntimeError()) is None


def test_result_folders_get_the_users_permissions(tmp_path):
    import os
    import stat

    previous = os.umask(0o022)
    try:
        out = tmp_path / "run"
        assert main(["run", str(BASELINE), "--out", str(out), *SHORT, "--no-figures"]) == 0
    finally:
        os.umask(previous)
    assert stat.S_IMODE(out.stat().st_mode) == 0o755


@pytest.mark.parametrize("key", ["drive.frequency_hz", "drive.duration_s",
                                 "output.shape_interval_s", "velum.damping_ratio",
                                 "fluid.kinematic_viscosity_m2_s", "solver.rtol",
                                 "drive.pmax_pa", "velum.density_kg_m3", "airway.depth_m",
                                 "flow.separation_ratio"])
@pytest.mark.parametrize("value", [".nan", ".inf", "-.inf"])
def test_non_finite_numbers_are_refused_with_file_and_key(tmp_path, capsys, key, value):
    out = tmp_path / "out"
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet", "--set",
                 f"{key}={value}"]) == 2
    error = capsys.readouterr().err
    assert str(BASELINE) in error and f"'{key}'" in error and "not a finite number" in error
    assert "allowed:" in error and not out.exists()


@pytest.mark.parametrize("override, key", [("velum.mesh_size_m=1e-6", "velum.mesh_size_m"),
                                           ("output.shape_interval_s=1e-6",
                                            "output.shape_interval_s")])
def test_runs_that_would_hang_are_refused_before_any_work(tmp_path, capsys, override, key):
    """1e-6 m elements (3.5e8 triangles) or 250,001 output times: refused at once, naming
    the key and the smallest value allowed."""
    import time

    start = time.perf_counter()
    assert main(["run", str(BASELINE), "--out", str(tmp_path / "o"), "--quiet",
                 "--set", override]) == 2
    assert time.perf_counter() - start < 5.0, "the refusal came after real work"
    error = capsys.readouterr().err
    assert f"'{key}'" in error and "allowed" in error


def test_a_run_out_of_step_budget_stops_and_says_so(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(BASELINE), "--out", str(out), "--quiet", "--no-figures",
                 "--set", "solver.max_steps=50"]) == 1
    assert "solver.max_steps" in capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "stopped" and summary["classification"] == "stopped"
    assert summary["steps_accepted"] + summary["steps_rejected"] == 50


def test_zero_poisson_ratio_runs(tmp_path):
    """nu = 0 is inside the documented range [0, 0.5) and runs (it ended in a
    ZeroDivisionError before)."""
    out = tmp_path / "out"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT, "--no-figures",
                 "--set", "velum.poisson_ratio=0"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and np.isfinite(summary["volume_ratio"])


def test_a_gap_below_the_element_size_is_flagged(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT, "--no-figures",
                 "--set", "airway.min_gap_m=0.0005", "--set", "drive.duration_s=0.01"]) == 0
    warnings = json.loads((out / "summary.json").read_text())["warnings"]
    assert any("below the velum's element size" in w for w in warnings)


def test_an_interrupt_dropped_in_a_ctypes_callback_stops_the_run(tmp_path, monkeypatch, capsys):
    """SIGTERM or Ctrl-C whose handler raised inside a ctypes callback (llvmlite's object
    cache, while Numba compiles a kernel on a fresh cache: seen in the tests, the run then
    went on and wrote everything, exit status 0): ctypes hands it to sys.unraisablehook,
    which keeps it instead of printing it, and the run stops at its next step as that
    signal. Any other exception dropped there is printed as before."""
    import ctypes
    import sys

    import reduced_model.processes as processes

    printed = []
    monkeypatch.setattr(sys, "unraisablehook", lambda unraisable: printed.append(
        unraisable.exc_value))
    monkeypatch.setattr(processes, "_lost", [])
    processes.keep_lost_interrupts()

    def handler_inside():
        raise processes.Terminated()

    ctypes.CFUNCTYPE(None)(handler_inside)()
    assert printed == [] and len(processes._lost) == 1
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 143
    assert capsys.readouterr().err.strip().splitlines() == ["terminated: nothing was written"]
    assert not out.exists() and processes._lost == []

    def other_error():
        raise ValueError("not an interrupt")

    ctypes.CFUNCTYPE(None)(other_error)()
    assert [str(e) for e in printed] == ["not an interrupt"] and processes._lost == []
