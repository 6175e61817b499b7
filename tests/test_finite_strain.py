"""The finite-strain velum in the coupled model (velum.material: neo_hookean): its linear
limit, its time-step convergence, and what it keeps that the linear one does not."""

import numpy as np
import pytest

from reduced_model.io.case import CaseError, load_case
from reduced_model.runner import run_case


def case(**overrides):
    return load_case(raw={}, overrides=[f"{k}={v}" for k, v in overrides.items()])


def tip_and_flow(result, times):
    model = result.model
    tip = int(np.argmax(model.face_points[:, 0]))
    t = np.array([r.t_s for r in result.run.records])
    uy = np.array([r.dofs_at(model.face_dofs[tip])[1] for r in result.run.records])
    q = np.array([r.flow.flow_m3s for r in result.run.records])
    return np.interp(times, t, uy), np.interp(times, t, q)


def test_a_gentle_breath_gives_the_linear_answer():
    """pmax = 0.1 Pa moves the tip 0.08 mm (0.3 % of the velum's length): the neo-Hookean
    tip and flow series equal the linear (full) model's within 0.1 % of their peaks
    (measured 0.015 % and 2e-4 %, both falling in proportion to the load)."""
    times = np.linspace(0, 0.125, 51)
    runs = {m: tip_and_flow(run_case(case(**{"drive.pmax_pa": 0.1, "velum.material": m,
                                             "solver.reduction": "none",
                                             "drive.duration_s": 0.125,
                                             "solver.rtol": 1e-4})), times)
            for m in ("linear", "neo_hookean")}
    for k in (0, 1):
        linear, nonlinear = runs["linear"][k], runs["neo_hookean"][k]
        assert np.abs(nonlinear - linear).max() <= 1e-3 * np.abs(linear).max()


def test_time_step_convergence_of_the_finite_strain_run():
    """At pmax = 20 Pa (the tip moves 4 mm, 13 % of the length; the linear model's tip is 5.6 %
    off) tighter tolerances converge the tip history to the rtol = 1e-6 one: measured errors
    8.7e-6, 2.7e-6, 3.3e-7 m at rtol 1e-2, 1e-3, 1e-4 (a decade buys >= 3x; 4.6 expected
    asymptotically, tests/test_timeint.py)."""
    times = np.round(np.arange(11) * 0.00625, 9)
    series = {}
    for rtol in (1e-2, 1e-3, 1e-4, 1e-6):
        result = run_case(case(**{"drive.pmax_pa": 20, "velum.material": "neo_hookean",
                                  "drive.duration_s": 0.0625, "solver.rtol": rtol,
                                  "solver.atol_m": 1e-9, "velum.mesh_size_m": 1.5e-3,
                                  "output.shape_interval_s": 0.00625}))
        series[rtol] = tip_and_flow(result, times)[0]
    errors = [np.abs(series[r] - series[1e-6]).max() for r in (1e-2, 1e-3, 1e-4)]
    assert errors[0] > errors[1] > errors[2], errors
    assert errors[2] < 0.3 * errors[1]
    assert errors[1] < 5e-3 * np.abs(series[1e-6]).max()


@pytest.fixture(scope="module")
def baselines():
    return {m: run_case(load_case("cases/paper/baseline.yaml",
                                  overrides=[f"velum.material={m}"]))
            for m in ("linear", "neo_hookean")}


def test_the_finite_strain_velum_keeps_its_length_and_area(baselines):
    """Under the baseline's large rotation the linear body appears to stretch: its face
    reaches 33.8 mm along the airway from a 31 mm outline (9 % longer,
    docs/theory/finite-strain.md); the neo-Hookean one reaches 31.1 mm (within 1 %) and keeps
    its area within 0.5 % (measured 0.13 %; nu = 0.49: volumetric strain ~ p / lambda)."""
    extents = {}
    for material, result in baselines.items():
        model = result.model
        extents[material] = max(float(np.max(model.face_points[:, 0]
                                             + r.dofs_at(model.face_dofs)[:, 0]))
                                for r in result.run.records)
    length = float(np.ptp(baselines["linear"].model.geometry.outline[:, 0]))
    assert extents["linear"] > 1.06 * length
    assert extents["neo_hookean"] < 1.01 * length
    nonlinear = baselines["neo_hookean"]
    body = nonlinear.model.body
    change = max(abs(body.volume(r.dofs) / body.volume() - 1) for r in nonlinear.run.records)
    assert change < 5e-3


def test_the_finite_strain_summary_reports_newton(baselines, tmp_path):
    from reduced_model.io.output import summary_document

    summary = summary_document(baselines["neo_hookean"])
    assert summary["material"] == "neo_hookean" and summary["reduction"] == "none"
    assert 1 <= summary["newton_iterations_per_step"] <= 10
    assert summary["jacobian_factorizations"] >= 1
    assert not any("small-strain" in w for w in summary["warnings"])
    linear = summary_document(baselines["linear"])
    assert linear["material"] == "linear" and "newton_iterations" not in linear
    assert any("small-strain" in w for w in linear["warnings"])


def test_an_unknown_material_is_refused_naming_the_key():
    with pytest.raises(CaseError, match=r"velum.material.*'rubber'.*'linear', 'neo_hookean'"):
        case(**{"velum.material": "rubber"})
