"""Every figure the project writes, rendered from a small run, judged by what can be checked
without looking: labels present, no legend over the data, no overlapping tick labels, no
title over an axes (tests/figure_checks.py)."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from figure_checks import capture_figures, problems

ROOT = Path(__file__).resolve().parents[1]
BASELINE = ROOT / "cases" / "paper" / "baseline.yaml"
SHORT = ["drive.duration_s=0.05", "velum.mesh_size_m=0.0015"]


def assert_clean(figures: dict, names):
    for name in names:
        assert name in figures, f"{name} was not written"
        found = problems(figures[name])
        assert not found, f"{name}: {found}"


@pytest.fixture(scope="module")
def short_run():
    from reduced_model import load_case, run_case

    return run_case(load_case(BASELINE, overrides=SHORT + ["output.shape_interval_s=0.01"]))


def test_a_runs_figures(short_run, tmp_path):
    from reduced_model.io.output import write_figures

    with capture_figures() as figures:
        write_figures(short_run, tmp_path / "figures")
    assert_clean(figures, ["snapshots.png", "flow.png"])


def test_the_flow_loop_shows_its_direction(short_run, tmp_path):
    from reduced_model.io.output import write_figures

    with capture_figures() as figures:
        write_figures(short_run, tmp_path / "figures")
    loop_axes = figures["flow.png"].axes[1]
    arrows = [p for p in loop_axes.patches if type(p).__name__ == "FancyArrowPatch"]
    arrows += [t for t in loop_axes.texts if getattr(t, "arrow_patch", None) is not None]
    assert arrows, "the flow against dp loop has no arrow"


def test_the_snapshots_mark_contact_and_separation(short_run, tmp_path):
    from reduced_model.io.output import write_figures

    with capture_figures() as figures:
        write_figures(short_run, tmp_path / "figures")
    labels = {t.get_text() for t in figures["snapshots.png"].legends[0].get_texts()}
    assert {"contact", "separation point"} <= labels, labels


def _sweep(tmp_path, vary, name):
    from reduced_model.studies.sweep import load_sweep, run_sweep

    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"name": name, "base": str(BASELINE), "vary": vary,
                                    "set": {"drive.duration_s": 0.03,
                                            "velum.mesh_size_m": 0.002}}))
    with capture_figures() as figures:
        run_sweep(load_sweep(path), tmp_path / name, jobs=2, progress=False)
    return figures


def test_a_one_key_sweeps_figures(tmp_path):
    figures = _sweep(tmp_path, {"airway.min_gap_m": [0.003, 0.005, 0.01]}, "gap")
    assert_clean(figures, ["flow.png", "measures.png"])
    measures = figures["measures.png"].axes[0]
    labels = [t.get_text() for t in figures["measures.png"].legends[0].get_texts()]
    assert any("volume ratio" in t for t in labels), labels
    assert "mm" in measures.get_xlabel()  # a gap in metres is shown in millimetres


def test_a_sweeps_rigid_references_are_its_runs_own(tmp_path):
    # Each gap has a rigid airway of its own: one rigid curve per run, none shared.
    figures = _sweep(tmp_path, {"airway.min_gap_m": [0.003, 0.01]}, "gap2")
    axes = figures["flow.png"].axes[0]
    rigid = [ln for ln in axes.lines if ln.get_linestyle() == ":"]
    assert len(rigid) == 2


def test_a_factorial_sweeps_figures(tmp_path):
    figures = _sweep(tmp_path, {"velum.youngs_modulus_pa": [1e5, 1e6],
                                "airway.min_gap_m": [0.004, 0.006],
                                "velum.damping_ratio": [0.05, 0.2]}, "grid")
    assert_clean(figures, ["classification_maps.png", "volume_ratio.png"])


def test_the_fe_convergence_figure(tmp_path):
    from verification.fem_report import convergence_figure

    sizes = [6.0, 3.0, 1.5, 0.75]
    curves = {nu: [3e-3 * (h / 6.0) ** 3 for h in sizes] for nu in (0.3, 0.49, 0.4999)}
    with capture_figures() as figures:
        convergence_figure(sizes, curves, tmp_path / "convergence.png")
    assert_clean(figures, ["convergence.png"])
    assert "12 deep" in figures["convergence.png"].axes[0].get_xlabel()


def _bump_channel():
    from channel_format import load_channel

    return load_channel(ROOT / "cases" / "channels" / "cosine_bump_re100.yaml")


def test_the_wall_pressure_figure_marks_every_models_separation(tmp_path):
    from pipeline.compare import reduced_answer
    from pipeline.plots import wall_pressure_plot
    from reduced_model.flow import MODELS

    channel = _bump_channel()
    dp = 4.0
    answers = {}
    for name in MODELS:
        try:
            answers[name] = reduced_answer(channel, dp, model=name)
        except Exception:  # a model with no answer on this channel is left out, as in compare
            continue
    x = np.linspace(channel.x_inlet, channel.x_outlet, 80)
    paper = answers["paper"]
    profiles = {"lowerWall": {"x_m": x, "p_pa": paper.pressure_at(x) * 0.9},
                "upperWall": {"x_m": x, "p_pa": paper.pressure_at(x) * 0.95}}
    with capture_figures() as figures:
        wall_pressure_plot(profiles, answers, channel, tmp_path / "wall_pressure.png",
                           production="paper")
    assert_clean(figures, ["wall_pressure.png"])
    ax = figures["wall_pressure.png"].axes[0]
    separated = [n for n, a in answers.items() if a.x_sep_m is not None]
    marks = [ln for ln in ax.lines if ln.get_label().endswith("separation")]
    assert len(marks) == len(separated) > 1
    styles = [(ln.get_color(), ln.get_linestyle()) for ln in ax.lines
              if not ln.get_label().endswith("separation") and not ln.get_label().startswith("CFD")]
    assert len(set(styles)) == len(styles)  # every model drawn its own way


def test_the_velocity_figure_has_axes_a_scale_and_the_channel(tmp_path):
    from pipeline.plots import velocity_figure

    channel = _bump_channel()
    x, y = np.meshgrid(np.linspace(channel.x_inlet, channel.x_outlet, 30),
                       np.linspace(0.0, 0.01, 10))
    points = np.column_stack([x.ravel(), y.ravel()])
    from matplotlib.tri import Triangulation

    tri = Triangulation(points[:, 0], points[:, 1])
    speed = np.hypot(points[:, 0], points[:, 1])
    with capture_figures() as figures:
        velocity_figure(points, tri.triangles, speed, channel, tmp_path / "velocity.png")
    assert_clean(figures, ["velocity.png"])
    fig = figures["velocity.png"]
    assert channel.name in fig.axes[0].get_title()
    assert any("m/s" in a.get_ylabel() or "m/s" in a.get_xlabel() for a in fig.axes[1:])


def _fake_sweep(folder: Path, key: str, values, rigid_differs: bool):
    """A finished sweep folder (sweep.csv and runs/) of synthetic series, for the figures that
    read sweep folders."""
    import csv

    (folder / "runs").mkdir(parents=True)
    t = np.linspace(0, 0.25, 60)
    dp = 800 * np.sin(4 * np.pi * t)
    with open(folder / "sweep.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["run", key, "status", "classification"])
        writer.writeheader()
        for k, value in enumerate(values):
            writer.writerow({"run": k, key: value, "status": "ok", "classification": "apnea"})
            scale = (k + 1) if rigid_differs else 1
            rigid = 1e-3 * scale * np.sqrt(dp)
            with open(folder / "runs" / f"run_{k:04d}.csv", "w") as series:
                series.write("t_s,dp_pa,flow_m3s,rigid_flow_m3s,min_gap_m\n")
                for ti, di, ri in zip(t, dp, rigid):
                    series.write(f"{ti},{di},{0.5 * ri},{ri},0.004\n")


def test_the_paper_figure_5_draws_each_gaps_own_rigid_airway(tmp_path):
    from verification.paper_figures import figure_5

    _fake_sweep(tmp_path / "stiff", "velum.youngs_modulus_pa", [1e4, 1e5], False)
    _fake_sweep(tmp_path / "gap", "airway.min_gap_m", [0.002, 0.005, 0.01], True)
    with capture_figures() as figures:
        figure_5(tmp_path / "stiff", tmp_path / "gap", tmp_path / "figure5.png")
    assert_clean(figures, ["figure5.png"])
    left, right = figures["figure5.png"].axes[:2]
    assert len([ln for ln in left.lines if ln.get_linestyle() == ":"]) == 1
    assert len([ln for ln in right.lines if ln.get_linestyle() == ":"]) == 3


def test_the_paper_figure_4(tmp_path):
    from reduced_model import load_case, run_case
    from verification.paper_figures import figure_4

    result = run_case(load_case(BASELINE, overrides=[
        "drive.duration_s=0.125", "output.shape_interval_s=0.025", "velum.mesh_size_m=0.002"]))
    with capture_figures() as figures:
        figure_4(result, tmp_path / "figure4.png", tmp_path / "figure4.csv")
    assert_clean(figures, ["figure4.png"])


def test_the_envelopes_best_model_map_draws_the_aim(tmp_path):
    from pipeline.constrictions import envelope_name
    from pipeline.envelope import write_maps

    rows = []
    for re, viscous_error in ((100.0, 0.05), (500.0, 0.15)):
        for model, flow_error in (("paper", 0.5), ("viscous", viscous_error)):
            rows.append({"channel": envelope_name(re, 0.2, 3.0), "reynolds": re,
                         "gap_ratio": 0.2, "length_ratio": 3.0, "flow_model": model,
                         "converged": True, "status": "steady", "flow_rate_error": flow_error,
                         "pressure_rms_error": 0.01, "separation_error_gaps": 0.1,
                         "velum_force_error": 0.01})
    with capture_figures() as figures:
        write_maps(rows, tmp_path / "envelope.csv", tmp_path / "maps", aim=0.10)
    fig = figures["best_model.png"]
    texts = [t.get_text() for t in fig.axes[0].texts]
    # Re 100: viscous 5 % within the 10 % aim; Re 500: viscous 15 % beyond it, hatched
    assert "viscous\n5.0 % ✓" in texts and "viscous\n15.0 % ✗" in texts
    assert [p for p in fig.axes[0].patches if p.get_hatch() == "///"]
    assert_clean(figures, ["best_model.png"])
