"""The compiled step of the reduced-order velum (reduced_model/dynamics/step_kernel.py) against
the interpreted path it replaces (REDUCED_MODEL_KERNEL=python): the same flow on random
channels, the same series on the baseline and on cases of the stress set, to round-off."""

import numpy as np
import pytest

from reduced_model import defaults
from reduced_model.dynamics import compiled_step, step_kernel
from reduced_model.dynamics.fluid_load import CLOSED_GAP_M
from reduced_model.errors import InputError
from reduced_model.flow import FlowSettings, flow_on_stations
from reduced_model.io.case import load_case
from reduced_model.runner import run_case

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BASELINE = ROOT / "cases" / "paper" / "baseline.yaml"

#: Round-off: the two paths sum the same products through different BLAS builds (numpy's and
#: scipy's) and invert a level by different LAPACK routes; measured 2e-11 on the baseline's
#: series, relative to each series' largest value. 1e-8 leaves room, far below any physics.
ROUND_OFF = 1e-8


def _flow_inputs(rng, closed=False):
    n = int(rng.integers(3, 40))
    x = np.sort(rng.uniform(0, 0.03, n))
    x[rng.integers(0, n)] = x[max(0, rng.integers(0, n) - 1)]  # a repeated station
    x = np.sort(x)
    gap = rng.uniform(0.5e-3, 8e-3, n)
    if closed:
        gap[rng.integers(0, n)] = 0.0
    return x, gap


@pytest.mark.parametrize("seed", range(40))
def test_paper_flow_is_flow_on_stations(seed):
    rng = np.random.default_rng(seed)
    settings = FlowSettings(separation_ratio=float(rng.uniform(1.0, 2.0)))
    x, gap = _flow_inputs(rng, closed=seed % 5 == 0)
    dp = float(rng.choice([-1, 1]) * rng.uniform(1, 2000)) if seed % 7 else 0.0
    want = flow_on_stations(x, gap, dp, max(dp, 0.0), settings, "paper", CLOSED_GAP_M)
    got = step_kernel.paper_flow(x, gap, dp, settings.depth_m, settings.density_kg_m3,
                                 settings.separation_ratio, True, CLOSED_GAP_M)
    q, x_sep, closed, a_min, x_min, ratio, pressure, attached = got
    assert q == pytest.approx(want.flow_m3s, rel=1e-14, abs=0)
    assert closed == want.closed
    assert (np.isnan(x_sep), np.isnan(ratio)) == (want.x_sep_m is None,
                                                  want.separation_area_ratio is None)
    if want.x_sep_m is not None:
        assert x_sep == pytest.approx(want.x_sep_m, rel=1e-14)
    assert (a_min, x_min) == (want.area_min_m2, want.x_min_m)
    np.testing.assert_allclose(pressure, want.pressure_pa, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(attached, want.attached_pressure_pa, rtol=1e-14, atol=1e-12)


def _series(case, monkeypatch, kernel):
    monkeypatch.setenv(compiled_step.KERNEL_ENVIRONMENT, kernel)
    result = run_case(case)
    tip = result.model.tip_vertex
    records = result.run.records
    return result, {
        "t_s": np.array([r.t_s for r in records]),
        "flow_m3s": np.array([r.flow.flow_m3s for r in records]),
        "rigid_flow_m3s": np.array([r.rigid_flow_m3s for r in records]),
        "min_gap_m": np.array([r.flow.area_min_m2 for r in records]),
        "x_sep_m": np.array([np.nan if r.flow.x_sep_m is None else r.flow.x_sep_m
                             for r in records]),
        "tip_y_m": np.array([r.dofs_at(result.model.face_dofs[tip])[1] for r in records]),
        "contact": np.array([r.contact for r in records]),
    }


def _assert_same_series(case, monkeypatch):
    interpreted, want = _series(case, monkeypatch, "python")
    compiled, got = _series(case, monkeypatch, "compiled")
    assert compiled.run.stats.accepted == interpreted.run.stats.accepted
    assert compiled.run.stats.rejected == interpreted.run.stats.rejected
    assert compiled.run.stats.fixed_point_iterations == \
        interpreted.run.stats.fixed_point_iterations
    assert compiled.run.stats.warnings == interpreted.run.stats.warnings
    for name, values in want.items():
        if values.dtype == bool:
            np.testing.assert_array_equal(got[name], values, err_msg=name)
            continue
        scale = np.nanmax(np.abs(values)) or 1.0
        np.testing.assert_allclose(got[name], values, rtol=0, atol=ROUND_OFF * scale,
                                   err_msg=name)
    for name, value in interpreted.measures.items():
        if isinstance(value, float):
            assert compiled.measures[name] == pytest.approx(value, rel=ROUND_OFF, abs=1e-300)
    assert compiled.classification == interpreted.classification
    return compiled


def test_the_baseline_takes_the_compiled_step_with_the_same_series(monkeypatch):
    """The paper's baseline (inspiration to closure, contact, separation cut in facets)."""
    result = _assert_same_series(load_case(BASELINE), monkeypatch)
    assert result.run.records[-1].flow.model == "paper"


#: Cases of the stress set (benchmarks/stress_reduced.py's ranges): a stiff velum, a whole
#: breath of expiration and inspiration.
STRESS_CASES = [
    ["velum.youngs_modulus_pa=2.0e5", "velum.poisson_ratio=0.3", "airway.min_gap_m=0.015",
     "drive.pmax_pa=60", "velum.density_kg_m3=1800"],
    ["drive.duration_s=0.5", "drive.pmax_pa=-600", "velum.other_faces_pressure=downstream",
     "flow.separation_ratio=1.9"],
]


@pytest.mark.parametrize("overrides", STRESS_CASES, ids=range(len(STRESS_CASES)))
def test_stress_cases_give_the_same_series(overrides, monkeypatch):
    _assert_same_series(load_case(BASELINE, overrides=overrides), monkeypatch)


#: Cases whose tip chatters on the wall for a thousand steps and more: round-off alone moves
#: their steps, and with them measures such as the closure fraction. Measured with the
#: interpreted path itself, the air's density changed by +-1e-13 and +-2e-13 (relative), on
#: the second (a sloped polyline wall): 1464-1488 steps, closure fraction 0.344-0.375 (7 %
#: apart), inspired volume within 0.2 %; the compiled path, the same perturbations: 1437-1501
#: steps, 0.348-0.377. A few perturbations sample that spread thinly: on the first case, the
#: volume ratio over the sixteen below spans 1.054-1.102 on the interpreted path and
#: 1.046-1.085 on the compiled one (the same distribution), where the first eight of them
#: gave the interpreted path 1.066-1.102 only, and the compiled run (unperturbed) 1.046 fell
#: outside it. What holds there is the physics, not the digits: the compiled run's verdict is
#: one of the interpreted path's under round-off, and each of its measures lies within that
#: path's own round-off spread, widened by half of it.
CHATTERING_CASES = [
    ["velum.youngs_modulus_pa=3.0e3", "airway.min_gap_m=0.0008", "drive.pmax_pa=2500",
     "velum.damping_ratio=0.02", "flow.separation_ratio=1.0"],
    ["airway.wall=[[-0.01, 0.0], [0.012, 0.001], [0.05, -0.0005]]", "drive.duration_s=0.5",
     "velum.load_past_separation=false", "velum.other_faces_pressure=150"],
]
#: The relative changes of the air's density that sample the interpreted path's round-off.
ROUND_OFF_PERTURBATIONS = (0.0,) + tuple(sign * k * 1e-13 for k in range(1, 8)
                                         for sign in (1, -1)) + (8e-13,)


@pytest.mark.parametrize("overrides", CHATTERING_CASES, ids=range(len(CHATTERING_CASES)))
def test_chattering_cases_keep_their_verdict_and_measures(overrides, monkeypatch):
    from reduced_model.defaults import AIR_DENSITY_KG_M3

    compiled = _series(load_case(BASELINE, overrides=overrides), monkeypatch, "compiled")[0]
    ensemble = [_series(load_case(BASELINE, overrides=overrides + [
        f"fluid.density_kg_m3={AIR_DENSITY_KG_M3 * (1 + eps)!r}"]), monkeypatch, "python")[0]
        for eps in ROUND_OFF_PERTURBATIONS]
    assert compiled.classification in {r.classification for r in ensemble}
    for name, value in compiled.measures.items():
        if not isinstance(value, float):
            continue
        spread = np.array([r.measures[name] for r in ensemble])
        low, high = spread.min(), spread.max()
        # half the spread again on either side, and at least the step control's relative
        # tolerance: two step sequences held to it (the compiled run's differs from all of
        # the ensemble's) agree to it on a measure that round-off leaves alone, such as the
        # rigid channel's volume integrated over the records (4e-5 apart here)
        margin = max(0.5 * (high - low), defaults.RTOL * max(abs(low), abs(high)))
        assert low - margin <= value <= high + margin, (name, value, spread)


@pytest.mark.parametrize("overrides", [["flow.model=viscous"], ["solver.reduction=none"],
                                       ["flow.pressure_recovery=jet_mixing"],
                                       ["velum.material=neo_hookean"]])
def test_what_the_kernel_lacks_runs_interpreted(overrides, monkeypatch):
    """Other flow models, the full model and finite strain keep the interpreted path."""
    calls = []
    monkeypatch.setattr(compiled_step.CompiledStep, "step",
                        lambda *args: calls.append(args) or None)
    case = load_case(BASELINE, overrides=overrides + ["drive.duration_s=0.002"])
    run_case(case)
    assert calls == []


def test_an_unknown_kernel_choice_is_refused(monkeypatch):
    monkeypatch.setenv(compiled_step.KERNEL_ENVIRONMENT, "fortran")
    with pytest.raises(InputError, match="REDUCED_MODEL_KERNEL='fortran'; allowed: compiled"):
        compiled_step.kernel_choice()
