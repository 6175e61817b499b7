"""The coupled velum-flow model: consistency, convergence, contact, and the paper's trends."""

import numpy as np
import pytest

from reduced_model.io.case import load_case
from reduced_model.fem import Clamped
from reduced_model.runner import build_geometry, run_case


def case(**overrides):
    """A case from dotted overrides on the defaults (E = 10 kPa, pmax = 800 Pa, ...)."""
    return load_case(raw={}, overrides=[f"{k}={v}" for k, v in overrides.items()])


def tip_uy(result, t_s):
    model = result.model
    tip = int(np.argmax(model.face_points[:, 0]))
    record = min(result.run.records, key=lambda r: abs(r.t_s - t_s))
    assert abs(record.t_s - t_s) < 1e-9
    return float(record.dofs[model.face_dofs[tip, 1]])


def static_coupled_tip(c, dp_pa, iterations=60):
    """Static equilibrium K u = f(u) of the same coupling, by relaxed fixed-point iteration."""
    result_model = run_case(case(**{**c, "drive.duration_s": 1e-3})).model
    body, model = result_model.body, result_model
    dofs = np.zeros(body.n_dofs)
    conditions = {tuple(model.geometry.attached_edges): Clamped()}
    for _ in range(iterations):
        load = model.face_load_vector(dofs, model.flow(dofs, dp_pa))
        new = body.solve_static(conditions, load=load).dofs
        dofs = 0.5 * dofs + 0.5 * new
    tip = int(np.argmax(model.face_points[:, 0]))
    return float(dofs[model.face_dofs[tip, 1]]), float(np.max(np.abs(new - dofs)[: body.n_u]))


STIFF = {"velum.youngs_modulus_pa": 1e6, "airway.min_gap_m": 0.005}


def test_slow_drive_reaches_the_static_coupled_equilibrium():
    """At a drive 50x slower than the first mode (~10 Hz at E = 1 MPa) inertia is negligible:
    at peak effort the dynamic deflection equals the static fixed point of the same loads."""
    c = {**STIFF, "drive.frequency_hz": 0.2, "drive.duration_s": 1.25,
         "output.shape_interval_s": 1.25, "velum.mesh_size_m": 1.5e-3}
    dynamic = tip_uy(run_case(case(**c)), 1.25)
    static, residual = static_coupled_tip(c, dp_pa=800.0)
    assert residual < 1e-3 * abs(static)
    # The dynamic response lags by the damping: 2 zeta f / f1 ~ 0.4 % (zeta = 0.1).
    assert dynamic == pytest.approx(static, rel=0.02)


def tip_series(result, times):
    return np.array([tip_uy(result, t) for t in times])


def test_time_step_convergence():
    """Tighter error tolerances converge the tip deflection history (11 times over 0-0.125 s)
    towards a reference at rtol = 1e-6 (global error ~ rtol^(2/3), tests/test_timeint.py)."""
    times = np.round(np.arange(11) * 0.0125, 9)
    series = {}
    for rtol in (1e-2, 1e-3, 1e-4, 1e-6):
        c = case(**STIFF, **{"drive.duration_s": 0.125, "solver.rtol": rtol,
                             "solver.atol_m": 1e-9, "velum.mesh_size_m": 1.5e-3,
                             "output.shape_interval_s": 0.0125})
        series[rtol] = tip_series(run_case(c), times)
    errors = [np.abs(series[r] - series[1e-6]).max() for r in (1e-2, 1e-3, 1e-4)]
    scale = np.abs(series[1e-6]).max()
    assert errors[0] > errors[1] > errors[2], errors
    # Measured 1.4e-5, 1.2e-5, 1.9e-6 m: a decade of rtol gives 6x once asymptotic (4.6 expected).
    assert errors[2] < 0.3 * errors[1]
    assert errors[1] < 5e-3 * scale  # the default rtol = 1e-3 is good to 0.5 % of the motion


def test_mesh_convergence():
    """The tip deflection at t = 0.0625 s under mesh refinement (2, 1, 0.5 mm) settles within
    0.2 % of its value (measured changes 0.09 % then 0.12 %). It does not yet converge at a
    rate at that level: the load jumps at the separation point (to p2, or to nothing with
    velum.load_past_separation: false) and the flow's stations are the outline's points, 0.5 mm
    apart whatever the mesh. The FE body's own convergence is tested against closed forms."""
    values = []
    for h in (2e-3, 1e-3, 0.5e-3):
        c = case(**STIFF, **{"drive.duration_s": 0.0625, "velum.mesh_size_m": h,
                             "solver.rtol": 1e-6, "solver.atol_m": 1e-9})
        values.append(tip_uy(run_case(c), 0.0625))
    d1, d2 = abs(values[0] - values[1]), abs(values[1] - values[2])
    assert max(d1, d2) < 2e-3 * abs(values[2]), values


@pytest.fixture(scope="module")
def baseline():
    return run_case(load_case("cases/paper/baseline.yaml"))


def test_baseline_narrows_and_limits_the_flow(baseline):
    """Seed paper, Figs. 4-5: the constriction narrows and the flow stops following dp."""
    m = baseline.measures
    gaps = np.array([r.flow.area_min_m2 for r in baseline.run.records])
    assert gaps.min() < 0.5 * gaps[0]
    assert m["negative_effort_dependence"] >= 0.1
    assert m["flow_ratio"] < 0.5
    assert baseline.classification in ("hypopnea", "apnea")


def test_contact_keeps_the_velum_out_of_the_wall(baseline):
    model = baseline.model
    worst = min(float(model.face_gaps(r.dofs)[0].min()) for r in baseline.run.records)
    assert worst > -1e-9
    assert any(r.contact for r in baseline.run.records)
    assert all(r.flow.flow_m3s == 0.0 for r in baseline.run.records if r.flow.closed)
    assert all(np.all(np.isfinite(r.dofs)) for r in baseline.run.records)


def test_a_much_stiffer_velum_removes_the_limitation():
    """A stiffer velum (the paper's Fig. 5 left, uvulopalatoplasty): here 100x E with a 10 mm
    gap is needed; 10x E still closes the airway of this default outline (docs/theory/model.md)."""
    result = run_case(case(**{"velum.youngs_modulus_pa": 1e6, "airway.min_gap_m": 0.01}))
    assert result.classification == "normal"
    assert result.measures["negative_effort_dependence"] < 0.1


def test_larger_gap_less_limitation_smaller_gap_worse():
    """The paper's Fig. 5 right, at E = 1 MPa: the limitation falls as the gap grows (measured
    NED 0.71, 0.12, 0.001 and airflow left 0.31, 0.65, 0.85 at 2, 5, 10 mm)."""
    ned, left = [], []
    for gap in (0.002, 0.005, 0.01):
        result = run_case(case(**{"velum.youngs_modulus_pa": 1e6, "airway.min_gap_m": gap}))
        ned.append(result.measures["negative_effort_dependence"])
        left.append(result.measures["volume_ratio"])
    assert ned[0] > ned[1] > ned[2] and left[0] < left[1] < left[2]
    assert ned[0] >= 0.1 and ned[2] < 0.1


def test_smaller_gap_worse_at_the_paper_stiffness():
    ratios = []
    for gap in (0.002, 0.005, 0.01):
        result = run_case(case(**{"airway.min_gap_m": gap, "velum.mesh_size_m": 1.5e-3}))
        ratios.append(result.measures["flow_ratio"])
    assert ratios[0] < ratios[1] < ratios[2]


def test_extreme_parameters_close_without_nan():
    """A very soft velum at a tiny gap under a strong effort (strains far beyond the small-
    strain model's validity): it closes, rebounds, and nothing breaks."""
    result = run_case(case(**{"velum.youngs_modulus_pa": 2e3, "airway.min_gap_m": 3e-4,
                              "drive.pmax_pa": 3000, "drive.duration_s": 0.1}))
    assert result.measures["closure_fraction"] > 0.5
    assert all(np.all(np.isfinite(r.dofs)) for r in result.run.records)
    assert min(float(result.model.face_gaps(r.dofs)[0].min()) for r in result.run.records) > -1e-9


def test_expiration_reverses_the_flow():
    result = run_case(case(**{"drive.pmax_pa": -400, "drive.duration_s": 0.1,
                              "velum.mesh_size_m": 1.5e-3}))
    flows = np.array([r.flow.flow_m3s for r in result.run.records])
    assert flows.min() < 0 and flows.max() <= 0


def test_geometry_of_the_default_case():
    geometry = build_geometry(load_case("cases/paper/baseline.yaml"))
    assert geometry.min_gap_m == pytest.approx(0.005)
    from reduced_model.fem.geometry import signed_area
    # Mean thickness 5 mm over the 30 mm length (seed paper, sec. 3); the tip cap adds 0.05 mm.
    assert signed_area(geometry.outline) / 0.030 == pytest.approx(0.005, rel=0.02)


def test_breath_measures_of_a_channel_that_closes_half_way():
    """dp = sin(pi t) over [0, 1], flow = rigid flow until t = 0.5, then closed: the volume
    ratio is the integral of sin over [0, 0.5] over that over [0, 1], 1/2; the first closure
    is at the first closed sample."""
    from reduced_model.studies.metrics import breath_measures

    t = np.linspace(0, 1, 2001)
    dp = np.sin(np.pi * t)
    closed = t > 0.5
    rigid = dp.copy()
    flow = np.where(closed, 0.0, dp)
    m = breath_measures(t, dp, flow, rigid, closed)
    # The trapezoidal rule across the step at 0.5 adds half a sample: (dt/2) / (2/pi) = 4e-4.
    assert m["volume_ratio"] == pytest.approx(0.5 + 0.25e-3 * np.pi / 2, rel=1e-6)
    assert m["first_closure_s"] == pytest.approx(t[np.flatnonzero(closed)[0]])
    never = breath_measures(t, dp, dp, rigid, np.zeros_like(closed))
    assert never["first_closure_s"] is None and never["volume_ratio"] == pytest.approx(1.0)


def test_a_solve_runs_on_one_blas_thread_unless_the_user_says_otherwise(monkeypatch):
    """reduced_model.dynamics.coupling.solver_threads: one BLAS thread in a solve (a sweep's runs
    were 3.4x slower with OpenBLAS's default threads, docs/theory/reduced-order.md), the user's
    setting kept."""
    from threadpoolctl import threadpool_info

    from reduced_model.dynamics.coupling import BLAS_THREAD_VARIABLES, solver_threads

    for var in BLAS_THREAD_VARIABLES:
        monkeypatch.delenv(var, raising=False)
    with solver_threads():
        assert all(p["num_threads"] == 1 for p in threadpool_info() if p["user_api"] == "blas")
    monkeypatch.setenv("OPENBLAS_NUM_THREADS", "2")
    before = [p["num_threads"] for p in threadpool_info()]
    with solver_threads():
        assert [p["num_threads"] for p in threadpool_info()] == before
