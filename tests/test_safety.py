"""Nothing lost, no nonsense called a result: the user's folders, refused inputs, kills."""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from channel_format import load_channel
from reduced_model.cli import main
from reduced_model.io.output import RESULT_MARKER, lock_holder_alive, process_start

BASELINE = Path(__file__).resolve().parents[1] / "cases" / "paper" / "baseline.yaml"
SHORT = ["--set", "drive.duration_s=0.02", "--set", "velum.mesh_size_m=0.002", "--quiet",
         "--no-figures"]


def test_a_folder_that_is_not_a_result_is_never_replaced(tmp_path, capsys):
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "thesis.tex").write_text("\\chapter{Three years}")
    assert main(["run", str(BASELINE), "--out", str(thesis), *SHORT]) == 2
    assert "not a result of reduced-model" in capsys.readouterr().err
    assert (thesis / "thesis.tex").read_text() == "\\chapter{Three years}"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_a_result_folder_is_replaced_and_marked(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 0
    assert (out / RESULT_MARKER).is_file()
    (out / "stale.txt").write_text("from the run before")
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 0
    assert not (out / "stale.txt").exists() and (out / "summary.json").is_file()


def test_an_empty_folder_is_written(tmp_path):
    out = tmp_path / "empty"
    out.mkdir()
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 0
    assert (out / "summary.json").is_file()


def test_a_symlinked_out_is_followed_and_kept(tmp_path):
    target = tmp_path / "target"
    link = tmp_path / "link"
    link.symlink_to(target, target_is_directory=True)
    assert main(["run", str(BASELINE), "--out", str(link), *SHORT]) == 0
    assert link.is_symlink() and (target / "summary.json").is_file()
    assert main(["run", str(BASELINE), "--out", str(link), *SHORT]) == 0
    assert link.is_symlink() and (target / "summary.json").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["link", "target"]


@pytest.mark.parametrize("name", ["", ".", "..", "x" * 300])
def test_names_that_are_no_folder_of_their_own_are_refused_before_work(tmp_path, capsys,
                                                                       monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    start = time.perf_counter()
    assert main(["run", str(BASELINE), "--out", name, *SHORT]) == 2
    assert time.perf_counter() - start < 3.0, "the refusal came after the run"
    assert "--out" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_killed_runs_lock_and_partial_folder_are_cleaned_by_the_next_run(tmp_path):
    out = tmp_path / "run"
    (tmp_path / ".run.lock").write_text("999999999 1")  # a dead process's lock
    partial = tmp_path / ".run.partial-abc123"
    partial.mkdir()
    (partial / "timeseries.csv").write_text("t_s\n")
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_a_lock_is_judged_by_its_process_and_its_start_time():
    me = os.getpid()
    assert lock_holder_alive(f"{me} {process_start(me)}") == me
    # the same PID with another start time: a later process reusing the number
    assert lock_holder_alive(f"{me} 1") is None
    assert lock_holder_alive("999999999 1") is None
    assert lock_holder_alive("") is None and lock_holder_alive("junk") is None


@pytest.mark.slow
def test_a_killed_sweeps_workers_end_with_it(tmp_path):
    """SIGKILL of a sweep's main process: its pool workers die with it (PR_SET_PDEATHSIG)."""
    import yaml

    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(yaml.safe_dump({"name": "kill", "base": str(BASELINE),
                                     "vary": {"velum.youngs_modulus_pa": [1e4, 2e4, 3e4, 4e4]},
                                     "set": {"drive.duration_s": 1.0}}))
    proc = subprocess.Popen([sys.executable, "-m", "reduced_model", "sweep", str(sweep),
                             "--out", str(tmp_path / "out"), "--jobs", "2", "--quiet"])
    children = []
    for _ in range(300):
        children = [int(p) for p in Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
                    .read_text().split()] if Path(f"/proc/{proc.pid}").exists() else []
        if len(children) >= 2:
            break
        time.sleep(0.1)
    assert len(children) >= 2, "the pool never started"
    proc.kill()
    proc.wait()
    time.sleep(5)
    alive = [c for c in children if Path(f"/proc/{c}").exists()
             and "Z" not in Path(f"/proc/{c}/stat").read_text().rsplit(")", 1)[-1].split()[0]]
    assert not alive, alive


@pytest.mark.parametrize("text, message", [
    ("velum:\n  youngs_modulus_pa: 1e4\n  youngs_modulus_pa: 2e4\n", "given twice"),
    ("drive: {pmax_pa: 800}\ndrive: {pmax_pa: 900}\n", "given twice"),
    ("", "empty"),
    ("# nothing but a comment\n", "holds no YAML content"),
])
def test_case_files_that_cannot_mean_one_thing_are_refused(tmp_path, capsys, text, message):
    case = tmp_path / "case.yaml"
    case.write_text(text)
    assert main(["run", str(case), "--out", str(tmp_path / "out"), *SHORT]) == 2
    err = capsys.readouterr().err
    assert str(case) in err and message in err and "Traceback" not in err


@pytest.mark.parametrize("data, message", [
    ("velum: {}\n".encode("utf-16"), "binary file"),
    (b"\xff\xfe\x00\x01\x02", "binary file"),
    ("name: café\n".encode("latin-1"), "not UTF-8 text"),
])
def test_binary_and_foreign_encodings_are_refused(tmp_path, capsys, data, message):
    case = tmp_path / "case.yaml"
    case.write_bytes(data)
    assert main(["run", str(case), "--out", str(tmp_path / "out"), *SHORT]) == 2
    err = capsys.readouterr().err
    assert str(case) in err and message in err


@pytest.mark.parametrize("csv_text", ["", "x_m,y_m\n", "x_m,y_m\n0,0\n0.01,0\n"])
def test_an_outline_with_too_few_points_is_refused(tmp_path, capsys, csv_text):
    (tmp_path / "velum.csv").write_text(csv_text)
    case = tmp_path / "case.yaml"
    case.write_text("velum: {outline: velum.csv, attached_edges: [0], airway_edges: [1]}\n")
    assert main(["run", str(case), "--out", str(tmp_path / "out"), *SHORT]) == 2
    err = capsys.readouterr().err
    assert "velum.outline" in err and "at least 3" in err


@pytest.mark.parametrize("override, key", [
    ("velum.youngs_modulus_pa=1e-300", "velum.youngs_modulus_pa"),
    ("velum.density_kg_m3=1e-300", "velum.density_kg_m3"),
    ("velum.density_kg_m3=1e-9", "velum.density_kg_m3"),
    ("output.shape_interval_s=1e-300", "output.shape_interval_s"),
    ("airway.min_gap_m=1e-300", "airway.min_gap_m"),
    ("airway.min_gap_m=1e-9", "airway.min_gap_m"),
    ("airway.depth_m=1e-300", "airway.depth_m"),
    ("fluid.density_kg_m3=1e-9", "fluid.density_kg_m3"),
    ("fluid.density_kg_m3=1e-300", "fluid.density_kg_m3"),
    ("fluid.kinematic_viscosity_m2_s=15", "fluid.kinematic_viscosity_m2_s"),
    ("drive.pmax_pa=0", "drive.pmax_pa"),
    ("drive.duration_s=1e-300", "drive.duration_s"),
    ("drive.duration_s=1e-9", "drive.duration_s"),
    ("velum.geometry.length_m=1e-300", "velum.geometry.length_m"),
])
def test_implausible_values_are_refused_naming_the_key_and_range(tmp_path, capsys, override,
                                                                  key):
    start = time.perf_counter()
    assert main(["run", str(BASELINE), "--out", str(tmp_path / "o"), *SHORT, "--set",
                 override]) == 2
    assert time.perf_counter() - start < 3.0, "the refusal came after real work"
    err = capsys.readouterr().err
    assert f"'{key}'" in err and "allowed" in err and "Traceback" not in err


def test_a_negative_effort_is_an_expiration_measured_on_its_own_flow(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), "--set", "drive.pmax_pa=-800",
                 *SHORT]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["breath"] == "expiration"
    assert summary["peak_flow_m3s"] > 0 and summary["rigid_peak_flow_m3s"] > 0


def test_a_polyline_wall_through_the_velum_is_refused(tmp_path, capsys):
    # A wall with a spike 12 mm high at x = 15 mm, between face vertices of the default
    # velum (its face is 5 mm above y = 0 there)
    wall = "[[-0.02, 0.0], [0.01502, 0.0], [0.01504, 0.012], [0.01506, 0.0], [0.06, 0.0]]"
    assert main(["run", str(BASELINE), "--out", str(tmp_path / "o"), "--set",
                 f"airway.wall={wall}", *SHORT]) == 2
    err = capsys.readouterr().err
    assert "airway.wall" in err and "crosses or touches" in err


@pytest.mark.parametrize("override, reason", [
    # heliox-light air at the paper's 800 Pa: v = sqrt(2 dp / rho) = 179 m/s, Mach 0.52
    ("fluid.density_kg_m3=0.05", "Mach"),
    # 100 kPa on the velum's other faces pushes it far through the wall's line
    ("velum.other_faces_pressure=1e5", "of the body's length"),
])
def test_a_run_outside_the_models_validity_is_marked_so(tmp_path, capsys, override, reason):
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT, "--set", override,
                 "--set", "drive.duration_s=0.05"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "outside_validity" and summary["validity"] == "outside"
    assert any(reason in r for r in summary["validity_reasons"])
    assert "outside validity" in capsys.readouterr().err


def test_the_baseline_is_within_the_models_validity(tmp_path):
    out = tmp_path / "run"
    assert main(["run", str(BASELINE), "--out", str(out), *SHORT]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "completed" and summary["validity_reasons"] == []


def _channel(**changes):
    """A 30 mm x 10 mm straight channel; a change to None removes the key."""
    from channel_format import channel_from_dict

    raw = {"lower": [[0.0, 0.0], [0.03, 0.0]], "upper": [[0.0, 0.01], [0.03, 0.01]],
           "depth_m": 0.03, "fluid": {"density_kg_m3": 1.2, "kinematic_viscosity_m2_s": 1.5e-5},
           "flow_rate_m3s": 1e-4}
    raw.update(changes)
    return channel_from_dict({k: v for k, v in raw.items() if v is not None}, "test.yaml")


@pytest.mark.parametrize("changes, message", [
    # the same 30 mm channel written in millimetres: 30 m long
    ({"lower": [[0.0, 0.0], [30.0, 0.0]], "upper": [[0.0, 10.0], [30.0, 10.0]]}, "millimetres"),
    ({"upper": [[0.0, 1e-7], [0.03, 1e-7]]}, "below the 1e-05 m"),
    ({"fluid": {"density_kg_m3": 1.2, "kinematic_viscosity_m2_s": 15.0}},
     "kinematic_viscosity_m2_s"),
    ({"fluid": {"density_kg_m3": 1e-9, "kinematic_viscosity_m2_s": 1.5e-5}}, "density_kg_m3"),
    ({"flow_rate_m3s": None, "pressure_drop_pa": 1e9}, "pressure_drop_pa"),
    # Re = q / nu = (Q / w) / nu = 1e7 for Q = 4.5 m3/s over 30 mm
    ({"flow_rate_m3s": 4.5}, "Re = q/nu"),
])
def test_channel_files_of_implausible_units_are_refused_before_meshing(changes, message):
    from channel_format import ChannelError

    with pytest.raises(ChannelError, match=message):
        _channel(**changes)


def test_a_cfd_result_of_the_wrong_sign_or_outside_validity_is_no_reference():
    from pipeline.steps import judged_validity

    channel = _channel()
    steady = {"status": "steady", "converged": True, "flow_rate_m3s": 1e-4}
    wrong = judged_validity(channel, {**steady, "pressure_drop_pa": -9.2e8})
    assert wrong["status"] == "wrong_sign" and wrong["converged"] is False
    assert wrong["solver_status"] == "steady"
    outside = judged_validity(channel, {**steady, "pressure_drop_pa": 5.0,
                                        "validity_warnings": ["Mach 0.5 at the throat"]})
    assert outside["status"] == "outside_validity" and outside["converged"] is False
    assert judged_validity(channel, {**steady, "pressure_drop_pa": 5.0,
                                     "validity_warnings": []}) == {}


def test_a_widening_channel_may_recover_pressure_but_not_more_than_its_kinetic_energy():
    """The step at Re 500 (inlet 5 mm, outlet 10 mm, 30 mm deep, Q = 1.125e-4 m3/s: U_in =
    0.75 m/s, U_out = 0.375 m/s): the finite-element code's steady drop of -0.075 Pa is a
    recovery within rho (U_in^2 - U_out^2) = 0.506 Pa, a result; a rise of 1 Pa is not."""
    from pipeline.steps import judged_validity
    from pipeline.steps.post import recoverable_rise_pa

    step = load_channel(Path(__file__).resolve().parents[1] / "cases" / "channels"
                        / "bfs_re500.yaml")
    assert recoverable_rise_pa(step, step.flow_rate_m3s) == pytest.approx(
        1.2 * (0.75**2 - 0.375**2), rel=1e-12)
    steady = {"status": "steady", "converged": True, "flow_rate_m3s": step.flow_rate_m3s,
              "validity_warnings": []}
    assert judged_validity(step, {**steady, "pressure_drop_pa": -0.07483}) == {}
    assert judged_validity(step, {**steady, "pressure_drop_pa": -1.0})["status"] == "wrong_sign"
    assert recoverable_rise_pa(_channel(), 1e-4) == 0.0  # a channel that does not widen


def test_a_job_dies_with_the_workflow_even_behind_a_shell(tmp_path):
    """A fake workflow (python) starts `sh -c "python child"` as Snakemake starts its jobs; the
    child watches the workflow; SIGKILL of the workflow ends the child within a second."""
    child = tmp_path / "child.py"
    child.write_text("import time\nfrom reduced_model.processes import die_with_ancestor\n"
                     "die_with_ancestor(interval_s=0.1)\n"
                     "open(__file__ + '.started', 'w').close()\ntime.sleep(60)\n")
    parent = tmp_path / "parent.py"
    parent.write_text("import subprocess, sys, time\n"
                      f"subprocess.Popen(['/bin/sh', '-c', sys.executable + ' {child}; true'])\n"
                      "time.sleep(60)\n")
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[1])}
    workflow = subprocess.Popen([sys.executable, str(parent)], env=env)
    for _ in range(100):
        if Path(f"{child}.started").exists():
            break
        time.sleep(0.1)
    assert Path(f"{child}.started").exists(), "the job never started"
    pids = subprocess.run(["pgrep", "-f", str(child)], capture_output=True, text=True)
    job = [int(p) for p in pids.stdout.split() if process_name_of(int(p)) == "python"
           or "python" in process_name_of(int(p))]
    workflow.kill()
    workflow.wait()
    time.sleep(2)
    alive = [p for p in job if Path(f"/proc/{p}").exists()
             and "Z" not in Path(f"/proc/{p}/stat").read_text().rsplit(")", 1)[-1].split()[0]]
    assert job and not alive, (job, alive)


def process_name_of(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/comm").read_text().strip()
    except OSError:
        return ""


def test_the_mesh_estimate_is_exact_for_a_structured_mesh_and_close_for_the_fallback(tmp_path):
    """pipeline.mesh.estimated_cells before gmsh: the structured mesh's columns × rows are its
    cells; the unstructured fallback's size-field integral within a factor 2 of gmsh's count
    (quads recombined from triangles)."""
    from dataclasses import replace

    from channel_format import load_channel
    from pipeline import mesh
    from pipeline.channels import channel_path
    from pipeline.settings import load_config, mesh_settings

    channel = load_channel(channel_path("cosine_bump_re100"))
    settings = mesh_settings(load_config())
    info = mesh.mesh_channel(channel, "small", tmp_path / "s.msh", settings)
    assert info["mesh_kind"] == "structured"
    assert info["estimated_cells"] == info["cells"]
    fallback = replace(settings, structured=False)
    info = mesh.mesh_channel(channel, "small", tmp_path / "u.msh", fallback)
    assert 0.5 < info["estimated_cells"] / info["cells"] < 2.0


def test_a_mesh_that_would_not_fit_in_memory_is_refused_before_gmsh_naming_the_figures():
    from dataclasses import replace

    from channel_format import load_channel
    from pipeline import mesh
    from pipeline.channels import channel_path
    from pipeline.settings import load_config, mesh_settings

    channel = load_channel(channel_path("cosine_bump_re100"))
    settings = mesh_settings(load_config())
    huge = replace(settings, cells_along_gap=2e4)  # about 1.8e8 cells at level fine
    with pytest.raises(mesh.MeshTooLarge, match=r"about [\d,]+ cells .* GB of this machine"):
        mesh.check_memory(channel, "fine", huge)
    with pytest.raises(mesh.MeshTooLarge, match=r"mesh.max_memory_mb"):
        mesh.check_memory(channel, "small", replace(settings, max_memory_mb=10.0))
    assert mesh.check_memory(channel, "small", settings)["estimated_cells"] > 0
