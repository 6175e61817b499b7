"""Transient laminar references: the statistics of a time series, the verdict of a transient
run, the two references side by side, and (with OpenFOAM) a steady flow's time average against
its steady solution."""

import json
from dataclasses import replace
import shutil
from pathlib import Path

import numpy as np
import pytest

from channel_format import load_channel
from pipeline.foam.judge import judge_transient, window_statistics
from pipeline.settings import load_config, transient_settings
from pipeline.tables import attach_model_form

ROOT = Path(__file__).resolve().parents[1]
CHANNELS = ROOT / "cases" / "channels"


def test_window_statistics_of_a_sine():
    """y = m + a sin(2 pi t / P) over whole periods after the start: mean m, RMS a / sqrt(2),
    amplitude a, and equal means of the two halves (each holds whole periods)."""
    t = np.linspace(0.0, 12.0, 24001)
    y = 3.0 + 0.5 * np.sin(2 * np.pi * t)
    stats = window_statistics(np.column_stack([t, y]), start=4.0)
    assert stats["mean"] == pytest.approx(3.0, abs=1e-6)
    assert stats["rms"] == pytest.approx(0.5 / np.sqrt(2), rel=1e-4)
    assert stats["amplitude"] == pytest.approx(0.5, rel=1e-6)
    assert stats["halves_difference"] < 1e-6


def test_window_statistics_sees_a_drift():
    """y = 1 + t / 10 on [0, 10]: the halves' means are 1.25 and 1.75 over 2 after start 0,
    a difference of 0.5 / 1.5 = 1/3 of the mean."""
    t = np.linspace(0.0, 10.0, 1001)
    stats = window_statistics(np.column_stack([t, 1 + t / 10]), start=0.0)
    assert stats["halves_difference"] == pytest.approx(1 / 3, rel=1e-2)


def _transient_case(tmp_path, flow, last_time=1.0, end=1.0, blow_up=False):
    (tmp_path / "setup.json").write_text(json.dumps({
        "average_start_s": 0.2, "end_time_s": end, "flow_through_time_s": 0.1}))
    times = np.linspace(0.0, last_time, 501)
    log = "".join(f"Time = {t:.6g}\nsmoothSolver:  Solving for Ux, Initial residual = 1e-3, "
                  f"Final residual = 1e-9, No Iterations 2\n" for t in times)
    if blow_up:
        log += "#0  Foam::error::printStack(Foam::Ostream&)\n#1  Foam::sigFpe::sigHandler(int)\n"
    (tmp_path / "log.pimpleFoam").write_text(log)
    for name, values in (("inletFlow", flow(times)), ("inletPressure", 0 * times + 2.0)):
        folder = tmp_path / "postProcessing" / name / "0"
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "surfaceFieldValue.dat").write_text(
            "# Time value\n" + "".join(f"{t:.6g} {v:.9g}\n" for t, v in zip(times, values)))


@pytest.mark.parametrize("case, status", [
    ("settled", "time_averaged"), ("drifting", "not_converged"), ("short", "not_converged"),
    ("blown", "diverged")])
def test_transient_verdicts(tmp_path, case, status):
    """A pressure-driven channel (its flow is the free output): a flow oscillating about a
    constant mean is time_averaged; one drifting by 10 % over the window has halves 5 % apart
    (> settle_tolerance 1 %) and is not_converged; a run that stopped at half its end time is
    not_converged; a floating-point trap in the log is diverged."""
    channel = load_channel(ROOT / "cases" / "channels" / "cosine_bump_re2000.yaml")
    channel = replace(channel, flow_rate_m3s=None, pressure_drop_pa=10.0)
    flows = {"settled": lambda t: -1e-3 * (1 + 0.01 * np.sin(40 * np.pi * t)),
             "drifting": lambda t: -1e-3 * (1 + 0.125 * t),
             "short": lambda t: -1e-3 + 0 * t, "blown": lambda t: -1e-3 + 0 * t}
    _transient_case(tmp_path, flows[case], last_time=0.5 if case == "short" else 1.0,
                    blow_up=case == "blown")
    report = judge_transient(tmp_path, channel, transient_settings(load_config()), "", 1.0)
    assert report.status == status
    assert report.converged == (status == "time_averaged")
    if case == "settled":
        flow = report.average["flow_rate_m3s"]
        assert flow["mean"] == pytest.approx(-1e-3, rel=1e-4)
        assert flow["rms"] == pytest.approx(1e-5 / np.sqrt(2), rel=2e-2)
        assert report.average["inlet_pressure_pa"]["mean"] == pytest.approx(
            2.0 * channel.density_kg_m3)


def test_model_form_spread_of_the_two_references():
    """Primary Q = 1.0, laminar Q = 0.95: spread 5 %; separation errors +0.4 and -0.1 gaps
    against the same reduced point: the references are 0.5 gaps apart."""
    rows = [{"channel": "A", "level": "small", "converged": True, "flow_rate_cfd_m3s": 1.0,
             "separation_error_gaps": 0.4, "flow_rate_error": 0.1}]
    laminar = [{"channel": "A", "level": "small", "converged": True, "status": "time_averaged",
                "flow_rate_cfd_m3s": 0.95, "separation_error_gaps": -0.1,
                "flow_rate_error": 0.158}]
    attach_model_form(rows, laminar)
    assert rows[0]["model_form_flow_uncertainty"] == pytest.approx(0.05)
    assert rows[0]["model_form_separation_gaps"] == pytest.approx(0.5)
    assert rows[0]["status_laminar"] == "time_averaged"
    laminar[0]["converged"] = False
    rows[0].pop("model_form_flow_uncertainty")
    attach_model_form(rows, laminar)
    assert "model_form_flow_uncertainty" not in rows[0]


@pytest.mark.skipif(shutil.which("pimpleFoam") is None, reason="needs OpenFOAM")
def test_time_average_of_a_steady_flow_is_its_steady_solution(tmp_path):
    """cosine_bump_re100 (Re = q/nu = 100) has a steady solution: the transient laminar run's
    time average over its window agrees with the steady run on the same mesh to 0.5 % in the
    pressure drop (the flow rate is prescribed: it must be exact), its fluctuations vanish,
    and the steady run stopped itself before max_iterations."""
    from pipeline import steps

    channel_file = CHANNELS / "cosine_bump_re100.yaml"
    config = load_config()
    # Wall cells of 2 % of the gap instead of the wall-resolved default 0.3 %: the claim does
    # not depend on them, and on the default ones the Courant-limited step is ten times
    # smaller (benchmarks/piso_wall_cells.py runs there: docs/theory/cfd.md, known limits).
    config["mesh"]["first_cell_fraction"] = 0.02
    summaries = {}
    for reference in ("auto", "laminar_transient"):
        work = tmp_path / reference
        work.mkdir()
        steps.mesh_step(channel_file, "small", work / "mesh.msh", work / "mesh.json", config)
        steps.case_step(channel_file, work / "mesh.msh", work / "mesh.json", work / "case", 1,
                        config, reference)
        steps.solve_step(channel_file, work / "case", 1, work / "solve.json", config)
        steps.post_step(channel_file, work / "case", work / "solve.json", work / "mesh.json",
                        "small", work / "summary.json", work / "walls.csv",
                        work / "velocity.png", config)
        summaries[reference] = json.loads((work / "summary.json").read_text())
    steady, averaged = summaries["auto"], summaries["laminar_transient"]
    assert steady["status"] == "steady" and averaged["status"] == "time_averaged"
    assert steady["iterations"] < config["solver"]["max_iterations"]
    assert averaged["pressure_drop_pa"] == pytest.approx(steady["pressure_drop_pa"], rel=5e-3)
    assert averaged["flow_rate_m3s"] == pytest.approx(steady["flow_rate_m3s"], rel=1e-6)
    # what is left of the start-up's decay: a steady flow has no fluctuation of its own
    pressure = averaged["average"]["inlet_pressure_pa"]
    assert pressure["rms"] < 1e-3 * abs(pressure["mean"])
    assert all(w["pressure_rms_max_pa"] < 1e-2 * averaged["pressure_drop_pa"]
               for w in averaged["walls"].values())


def test_a_longer_window_doubles_on_the_write_grid():
    """A window of 0.8 s (8 writes of 0.1 s, flow-through time 0.1 s: 8 T) after 0.2 s doubles
    to 16 T, ending at 1.8 s; the next doubling (32 T) passes a 24 T cap."""
    from pipeline.foam.run import longer_window_end_s

    assert longer_window_end_s(0.2, 1.0, 0.1, 0.1, 24.0) == pytest.approx(1.8)
    assert longer_window_end_s(0.2, 1.8, 0.1, 0.1, 24.0) is None
    assert longer_window_end_s(0.2, 1.8, 0.1, 0.1, 32.0) == pytest.approx(3.4)


def _fake_pimple(flow):
    """A stand-in for pimpleFoam: the log and the monitored series of ``flow`` from 0 up to the
    case's current end time (as a continued run leaves them), and the calls it was given."""
    import re

    calls = []

    def run_foam(args, case, log_name, timeout_s=3600, append=False):
        calls.append(list(args))
        text = (case / "system" / "controlDict").read_text()
        end = float(re.search(r"^endTime\s+([^;]+);", text, re.M).group(1))
        times = np.linspace(0.0, end, int(round(500 * end)) + 1)
        (case / "log.pimpleFoam").write_text("".join(
            f"Time = {t:.6g}\nsmoothSolver:  Solving for Ux, Initial residual = 1e-3, "
            f"Final residual = 1e-9, No Iterations 2\n" for t in times))
        for name, values in (("inletFlow", flow(times)), ("inletPressure", 0 * times + 2.0)):
            folder = case / "postProcessing" / name / "0"
            folder.mkdir(parents=True, exist_ok=True)
            (folder / "surfaceFieldValue.dat").write_text("# Time value\n" + "".join(
                f"{t:.6g} {v:.9g}\n" for t, v in zip(times, values)))
        return case / f"log.{log_name}"

    return run_foam, calls


@pytest.mark.parametrize("flow, runs, end, status", [
    # a start-up decay e^(-t / 0.2 s), 10 % at t = 0: the halves of [0.2, 1] s differ by
    # 1.4 % (> 1 %), those of [0.2, 1.8] s by 0.89 %: settled on the second, doubled window
    (lambda t: -1e-3 * (1 + 0.1 * np.exp(-t / 0.2)), 2, 1.8, "time_averaged"),
    # a drift of 12.5 % a second never settles: 8, 16 T, and the cap of 24 T stops it
    (lambda t: -1e-3 * (1 + 0.125 * t), 2, 1.8, "not_converged"),
    # settled on the first window: no second run
    (lambda t: -1e-3 * (1 + 0.01 * np.sin(40 * np.pi * t)), 1, 1.0, "time_averaged")])
def test_an_unsettled_average_is_continued_on_a_doubled_window(tmp_path, monkeypatch, flow,
                                                                runs, end, status):
    from pipeline.foam import run as foam_run

    channel = load_channel(CHANNELS / "cosine_bump_re2000.yaml")
    channel = replace(channel, flow_rate_m3s=None, pressure_drop_pa=10.0)
    (tmp_path / "system").mkdir()
    (tmp_path / "system" / "controlDict").write_text(
        "endTime         1;\nwriteInterval   0.1;\nfunctions\n{\n    inletFlow\n    {\n"
        "        writeInterval   1;\n    }\n}\n")
    (tmp_path / "setup.json").write_text(json.dumps({
        "average_start_s": 0.2, "end_time_s": 1.0, "flow_through_time_s": 0.1}))
    fake, calls = _fake_pimple(flow)
    monkeypatch.setattr(foam_run, "run_foam", fake)
    settings = replace(transient_settings(load_config()), max_average_flow_throughs=24.0)
    report = foam_run.solve(tmp_path, channel, None, threads=1, transient=settings)
    assert report.status == status and len(calls) == runs
    setup = json.loads((tmp_path / "setup.json").read_text())
    assert setup["end_time_s"] == pytest.approx(end)
    assert setup.get("average_extensions", 0) == runs - 1
    assert report.average["flow_throughs"] == pytest.approx((end - 0.2) / 0.1)
    control = (tmp_path / "system" / "controlDict").read_text()
    assert f"endTime         {end:.12g};" in control and "writeInterval   1;" in control
    assert report.unsettled == (status == "not_converged")


def test_the_second_reference_averages_longer_than_the_primary_fallback():
    """The second reference runs with model_form_transient over the transient section: up to
    48 flow-through times (the 2.5 ms baseline shape settles there, docs/theory/cfd.md)
    with PISO (its runs are pressure-driven: docs/theory/cfd.md, known limits), the rest of
    the section, and the primary
    references' 24 with 3 outer correctors, as configured; a key the transient section does
    not have is refused."""
    from pipeline.params import second_reference_transient
    from pipeline.settings import complete

    config = load_config()
    second = second_reference_transient(config)
    own = {"max_average_flow_throughs", "outer_correctors"}
    assert second["max_average_flow_throughs"] == 48.0 and second["outer_correctors"] == 1
    assert config["transient"]["max_average_flow_throughs"] == 24.0
    assert config["transient"]["outer_correctors"] == 3
    assert {k: v for k, v in second.items() if k not in own} == \
        {k: v for k, v in config["transient"].items() if k not in own}
    tuned = second_reference_transient(complete({"transient": {"settle_tolerance": 0.02}}))
    assert tuned["settle_tolerance"] == 0.02 and tuned["max_average_flow_throughs"] == 48.0
    with pytest.raises(Exception, match="window_size"):
        second_reference_transient(complete({"model_form_transient": {"window_size": 3}}))


def test_outer_correctors_reach_the_pimple_dictionary(tmp_path):
    """transient.outer_correctors is pimpleFoam's nOuterCorrectors; above 1 each outer pass is
    SIMPLEC-consistent; 1 is plain PISO (no consistent keyword)."""
    from pipeline.foam.case import write_case
    from pipeline.settings import complete, solver_settings

    channel = load_channel(CHANNELS / "cosine_bump_re100.yaml")
    texts = {}
    for outer in (1, 3):
        config = complete({"transient": {"outer_correctors": outer}})
        case = tmp_path / str(outer)
        case.mkdir()
        write_case(channel, case, solver_settings(config), transient=transient_settings(config))
        text = (case / "system" / "fvSolution").read_text()
        texts[outer] = text[text.index("PIMPLE"):text.index("}", text.index("PIMPLE"))]
    assert "nOuterCorrectors 1;" in texts[1] and "consistent" not in texts[1]
    assert "nOuterCorrectors 3;" in texts[3] and "consistent      yes;" in texts[3]
    with pytest.raises(Exception, match="outer_correctors"):
        transient_settings(complete({"transient": {"outer_correctors": 0}}))


def test_wall_shear_stress_every_step_only_where_it_is_averaged(tmp_path):
    """A steady run computes the wall shear stress at its last iteration only (the same field,
    bit for bit: docs/theory/cfd.md); a transient run's fieldAverage needs it at every step."""
    from pipeline.foam.case import write_case
    from pipeline.settings import solver_settings

    channel = load_channel(CHANNELS / "cosine_bump_re100.yaml")
    config = load_config()
    blocks = {}
    for transient in (None, transient_settings(config)):
        case = tmp_path / ("transient" if transient else "steady")
        case.mkdir()
        write_case(channel, case, solver_settings(config), transient=transient)
        text = (case / "system" / "controlDict").read_text()
        start = text.index("type            wallShearStress;")
        blocks[case.name] = text[start:text.index("}", start)]
    assert "executeControl  writeTime;" in blocks["steady"]
    assert "executeControl" not in blocks["transient"]
    assert "wallShearStress { mean on;" in (tmp_path / "transient" / "system" /
                                            "controlDict").read_text()
