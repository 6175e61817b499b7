"""The flow models beside the paper's (reduced_model/flow/) against closed forms and published
boundary-layer results, with a station-spacing convergence test for each numerical method."""

import numpy as np
import pytest

from reduced_model.errors import InputError
from reduced_model.flow import MODELS, FlowSettings, bernoulli_flow
from reduced_model.flow.boundary_layer import separation_point, thwaites
from reduced_model.flow.calibrated import (Calibration, CalibrationRangeWarning,
                                           convergence_slope)
from reduced_model.flow.calibrated import jet as calibrated_jet

RHO = 1.2  # air, kg/m^3
NU = 1.5e-5  # air, m^2/s
DEPTH = 0.03  # the paper's frontal width, m
MU = RHO * NU
#: A calibration for the tests that need one, independent of the fitted file: s = 1.45 -
#: 0.1 lg Re + 0.1 beta is 1.25 at Re 100 and 1.05 at Re 10^4 (beta = 0).
TEST_CALIBRATION = Calibration(s0=1.45, s_re=-0.1, s_slope=0.1, s_slope_re=0.0,
                               reynolds_min=100.0, reynolds_max=1e4, slope_min=0.0,
                               slope_max=2.0)
FIXED_RATIO_MODELS = ("paper", "consistent", "viscous")
CONSISTENT_MODELS = ("consistent", "viscous", "boundary_layer", "calibrated")


def bump(h_in=10e-3, h0=2e-3, length=30e-3, n=301):
    """Flat lower wall, cosine-bump upper wall: h(x) = h0 + (h_in - h0)(1 + cos(2 pi x/L))/2."""
    x = np.linspace(0.0, length, n)
    gap = h0 + (h_in - h0) * 0.5 * (1 + np.cos(2 * np.pi * x / length))
    return np.column_stack([x, 0 * x]), np.column_stack([x, gap])


def flow(model, lower, upper, dp, nu=NU, **kw):
    if model == "calibrated":
        return calibrated(lower, upper, dp, nu, **kw)
    return bernoulli_flow(lower, upper, dp_pa=dp, p_inlet_pa=kw.pop("p_inlet_pa", dp),
                          depth_m=DEPTH, density_kg_m3=RHO, model=model,
                          kinematic_viscosity_m2_s=nu, **kw)


def calibrated(lower, upper, dp, nu=NU, calibration=TEST_CALIBRATION, **kw):
    """The calibrated model with ``calibration`` (the registered one reads the fitted file)."""
    saved = MODELS["calibrated"]
    MODELS["calibrated"] = lambda x, a, d, s: calibrated_jet(x, a, d, s, calibration)
    try:
        return bernoulli_flow(lower, upper, dp_pa=dp, p_inlet_pa=kw.pop("p_inlet_pa", dp),
                              depth_m=DEPTH, density_kg_m3=RHO, model="calibrated",
                              kinematic_viscosity_m2_s=nu, **kw)
    finally:
        MODELS["calibrated"] = saved


# -- consistent ---------------------------------------------------------------------------
def test_consistent_flow_rate_is_bernoulli_from_inlet_to_separation():
    lower, upper = bump()
    dp = 200.0
    result = flow("consistent", lower, upper, dp)
    a1, a_s = DEPTH * 10e-3, 1.2 * DEPTH * 2e-3
    assert result.flow_m3s == pytest.approx(a_s * np.sqrt(2 * dp / (RHO * (1 - (a_s / a1) ** 2))),
                                            rel=1e-12)
    paper = flow("paper", lower, upper, dp)
    assert result.x_sep_m == pytest.approx(paper.x_sep_m, rel=1e-12)


@pytest.mark.parametrize("model", CONSISTENT_MODELS)
def test_pressure_is_continuous_at_separation(model):
    """p reaches p2 at x_sep: the last two stations upstream, extrapolated linearly to x_sep,
    give p2 to O(dx^2) (1e-3 dp here), while the paper's eqs. 3-4 jump there by
    rho Phi^2 / (2 A1^2) = (A_s / A1)^2 dp = 5.8 % of dp on this channel."""
    lower, upper = bump(n=1201)
    dp = 150.0

    def extrapolated_jump(result):
        up = np.flatnonzero(result.x_m < result.x_sep_m)[-2:]
        x, p = result.x_m[up], result.pressure_pa[up]
        return p[1] + (p[1] - p[0]) / (x[1] - x[0]) * (result.x_sep_m - x[1])

    assert abs(extrapolated_jump(flow(model, lower, upper, dp, p_inlet_pa=dp))) < 1e-3 * dp
    assert extrapolated_jump(flow("paper", lower, upper, dp, p_inlet_pa=dp)) == pytest.approx(
        (1.2 * 2 / 10) ** 2 * dp, rel=0.02)


def test_consistent_refuses_a_jet_wider_than_its_inlet():
    x = np.linspace(0, 0.02, 21)
    gap = 2e-3 + 1e-3 * x / 0.02  # widening from the inlet: A_s = 1.2 A0 > A1
    with pytest.raises(InputError, match="consistent.*inlet"):
        flow("consistent", np.column_stack([x, 0 * x]), np.column_stack([x, gap]), 100.0)


# -- viscous ------------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["viscous", "boundary_layer", "calibrated"])
def test_straight_channel_is_plane_poiseuille(model):
    """dp = 12 mu L Q / (w h^3) to round-off (no separation in a straight channel; the jet
    leaves at the outlet with the inlet's area, so the Bernoulli term vanishes)."""
    length, h, dp = 0.05, 1e-3, 20.0
    x = np.linspace(0, length, 11)
    result = flow(model, np.column_stack([x, 0 * x]), np.column_stack([x, 0 * x + h]), dp)
    assert result.x_sep_m is None
    assert result.flow_m3s == pytest.approx(dp * DEPTH * h**3 / (12 * MU * length), rel=1e-12)
    assert np.allclose(result.pressure_pa, dp * (1 - x / length), rtol=0, atol=1e-12 * dp)


def test_viscous_tends_to_consistent_at_high_reynolds():
    """The viscous loss relative to the Bernoulli term scales as 1/Re: shrinking nu by 10
    brings the flow rate 10 times closer to the inviscid one."""
    lower, upper = bump()
    inviscid = flow("consistent", lower, upper, 200.0).flow_m3s
    gaps = [inviscid - flow("viscous", lower, upper, 200.0, nu=nu).flow_m3s
            for nu in (1.5e-5, 1.5e-6, 1.5e-7, 1.5e-12)]
    assert all(g > 0 for g in gaps[:3])
    assert gaps[0] / gaps[1] == pytest.approx(10, rel=0.1)
    assert gaps[1] / gaps[2] == pytest.approx(10, rel=0.02)
    assert abs(gaps[3]) < 1e-8 * inviscid  # 1e-7 of nu = 1.5e-5's 1.4 %


def test_viscous_flow_rate_converges_at_second_order_in_the_station_spacing():
    """The trapezoidal loss integral: the error against a 25,601-station answer falls 4-fold
    per halving. The separation ratio 3 puts the separation point at x = 3L/4, a station of
    every grid (h(3L/4) = (h0 + h_in)/2 = 3 h0), so that the crossing's own interpolation
    error, which varies with where it falls in a cell, does not blur the order."""
    dp, nu = 50.0, 1.5e-4  # Re about 180: the viscous term is a large part of dp
    reference = flow("viscous", *bump(n=25601), dp, nu=nu, separation_ratio=3.0)
    assert reference.x_sep_m == pytest.approx(0.75 * 30e-3, rel=1e-9)
    errors = [abs(flow("viscous", *bump(n=n), dp, nu=nu, separation_ratio=3.0).flow_m3s
                  - reference.flow_m3s) for n in (101, 201, 401, 801)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.allclose(orders, 2.0, atol=0.05), orders


# -- boundary layer -----------------------------------------------------------------------
def test_thwaites_on_a_flat_plate_is_within_1_percent_of_blasius():
    """U constant: theta = sqrt(0.45 nu x / U) = 0.671 sqrt(nu x / U); Blasius 0.664 (White
    2006, eq. 4-44): Thwaites' constant is 1 % high."""
    x = np.linspace(0, 0.1, 201)
    theta, lam = thwaites(x, np.full_like(x, 10.0), NU)
    blasius = 0.664 * np.sqrt(NU * x / 10.0)
    assert np.allclose(theta[1:] / blasius[1:], np.sqrt(0.45) / 0.664, rtol=1e-12)
    assert theta[1:] / blasius[1:] == pytest.approx(1.0, rel=0.011)
    assert np.allclose(lam, 0.0)


def test_thwaites_on_stagnation_flow():
    """U = C x (Hiemenz): Thwaites gives lambda = 0.45 / 6 = 0.075 everywhere (White 2006,
    sec. 4-6.6; the exact similarity value is 0.0855)."""
    x = np.linspace(1e-4, 0.05, 2001)
    _, lam = thwaites(x, 100.0 * x, NU)
    assert np.allclose(lam[200:], 0.075, rtol=2e-3)


def howarth_separation(n):
    """Thwaites on Howarth's linearly retarded flow U = U0 (1 - x/L), L = 1: lambda =
    -0.075 ((1 - x)^-6 - 1) reaches -0.09 at x = 1 - 2.2^(-1/6) = 0.1231."""
    x = np.linspace(0.0, 0.3, n)
    _, lam = thwaites(x, 5.0 * (1 - x), NU)
    after = np.flatnonzero(lam <= -0.09)[0]
    s = (-0.09 - lam[after - 1]) / (lam[after] - lam[after - 1])
    return x[after - 1] + s * (x[after] - x[after - 1])


def test_thwaites_separates_howarths_retarded_flow_where_published():
    """Closed form of the method 0.1231; Howarth's (1938) exact series solution 0.1199 (White
    2006, sec. 4-6.6): within 3 %."""
    x_sep = howarth_separation(3001)
    assert x_sep == pytest.approx(1 - 2.2 ** (-1 / 6), rel=1e-4)
    assert x_sep == pytest.approx(0.1199, rel=0.03)


def test_thwaites_separation_converges_with_the_station_spacing():
    exact = 1 - 2.2 ** (-1 / 6)
    errors = [abs(howarth_separation(n) - exact) for n in (31, 61, 121, 241)]
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.5), (errors, orders)


def test_boundary_layer_separation_depends_on_shape_not_on_reynolds():
    """lambda of U = Phi / A is -0.45 A^4 A' int A^-5 dx: independent of Phi and nu. Its
    separation area ratio is an output and lies after the throat."""
    lower, upper = bump()
    a = flow("boundary_layer", lower, upper, 50.0, nu=1.5e-5)
    b = flow("boundary_layer", lower, upper, 500.0, nu=1.5e-6)
    assert a.x_sep_m == pytest.approx(b.x_sep_m, rel=1e-12)
    assert a.x_sep_m > a.x_min_m and a.separation_area_ratio > 1.0
    # Stretching x leaves lambda unchanged (A' ~ 1/L, int dx ~ L): the length does not
    # matter either, only the form of the area profile.
    longer = flow("boundary_layer", *bump(length=90e-3), 50.0)
    assert longer.separation_area_ratio == pytest.approx(a.separation_area_ratio, rel=1e-9)
    deeper = flow("boundary_layer", *bump(h0=6e-3), 50.0)
    assert deeper.separation_area_ratio != pytest.approx(a.separation_area_ratio, rel=1e-3)
    x = upper[:, 0]
    assert separation_point(x, DEPTH * upper[:, 1], -0.09) == pytest.approx(a.x_sep_m)


# -- calibrated ---------------------------------------------------------------------------
def test_calibrated_is_viscous_at_its_own_fixed_point_ratio():
    lower, upper = bump()
    result = calibrated(lower, upper, 100.0)
    ratio = TEST_CALIBRATION.ratio(result.reynolds, convergence_slope(upper[:, 0], upper[:, 1]))
    assert result.separation_area_ratio == pytest.approx(ratio, rel=1e-9)
    same = flow("viscous", lower, upper, 100.0, separation_ratio=ratio)
    assert result.flow_m3s == pytest.approx(same.flow_m3s, rel=1e-9)


def test_calibrated_contracts_only_a_converging_jet():
    """With a fit whose ratio is below 1 (s = 0.8), a bump's jet leaves at its throat with 0.8
    A0, while a straight channel (throat at the inlet) stays plane Poiseuille."""
    contracting = Calibration(s0=0.8, s_re=0.0, s_slope=0.0, s_slope_re=0.0,
                              reynolds_min=1.0, reynolds_max=1e4, slope_min=0.0, slope_max=2.0)
    bumped = calibrated(*bump(), 100.0, calibration=contracting)
    x = np.linspace(0, 0.05, 11)
    straight = calibrated(np.column_stack([x, 0 * x]), np.column_stack([x, 0 * x + 1e-3]),
                          20.0, calibration=contracting)
    assert bumped.x_sep_m == pytest.approx(bumped.x_min_m) and \
        bumped.separation_area_ratio == pytest.approx(1.0)
    assert straight.flow_m3s == pytest.approx(20.0 * DEPTH * 1e-9 / (12 * MU * 0.05), rel=1e-12)


def test_calibrated_warns_outside_its_data_and_refuses_far_outside():
    lower, upper = bump(h0=0.2e-3)
    with pytest.warns(CalibrationRangeWarning, match="outside its data"):
        calibrated(lower, upper, 0.01)  # Re about 1
    with pytest.raises(InputError, match="far outside its data"):
        calibrated(*bump(h0=8e-3), 5000.0, nu=1e-8)  # Re about 10^7


def test_a_run_outside_the_calibrations_data_warns_once_and_says_so_in_its_summary():
    # The 1.1 mm-to-closure baseline leaves the data's Re (100-10,000) at every flow
    # evaluation near closure: one warning for the run, not one per evaluation.
    import warnings

    from reduced_model.io.case import load_case
    from reduced_model.runner import run_case

    case = load_case("cases/paper/baseline.yaml",
                     overrides=["flow.model=calibrated", "drive.duration_s=0.05"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = run_case(case)
    held = [w for w in caught if issubclass(w.category, CalibrationRangeWarning)]
    assert len(held) == 1
    assert "outside its data" in str(held[0].message)
    assert int(str(held[0].message).split(" in ")[1].split()[0]) > 1  # evaluations gathered
    assert result.run.stats.warnings[0] == str(held[0].message)


def test_convergence_slope_of_a_cosine_bump():
    """h = h0 + (H - h0)(1 + cos(2 pi x / L)) / 2 reaches 2 h0 where cos = 2 h0 / (H - h0) - 1
    upstream of the throat at L/2: beta = h0 / (L/2 - x_a); inlet narrower than 2 h0: from the
    inlet; a throat at the inlet: 0."""
    h0, big, length = 2e-3, 10e-3, 30e-3
    x = np.linspace(0, length, 20001)
    gap = h0 + (big - h0) * 0.5 * (1 + np.cos(2 * np.pi * x / length))
    x_a = length / (2 * np.pi) * np.arccos(2 * h0 / (big - h0) - 1)
    assert convergence_slope(x, gap) == pytest.approx(h0 / (length / 2 - x_a), rel=1e-6)
    shallow = h0 + (3e-3 - h0) * 0.5 * (1 + np.cos(2 * np.pi * x / length))
    assert convergence_slope(x, shallow) == pytest.approx(1e-3 / (length / 2), rel=1e-6)
    assert convergence_slope(x, h0 + x) == 0.0


# -- every model --------------------------------------------------------------------------
@pytest.mark.parametrize("model", list(MODELS))
def test_every_model_mirrors_expiration_and_closes(model):
    lower, upper = bump(n=201)
    forward = flow(model, lower, upper, 150.0, p_inlet_pa=150.0)
    mirrored = [np.column_stack([-w[::-1, 0], w[::-1, 1]]) for w in (lower, upper)]
    backward = flow(model, *mirrored, -150.0, p_inlet_pa=0.0)
    assert backward.flow_m3s == pytest.approx(-forward.flow_m3s, rel=1e-12)
    assert backward.x_sep_m == pytest.approx(-forward.x_sep_m, rel=1e-12)
    assert np.allclose(backward.upper_pressure_pa[::-1], forward.upper_pressure_pa)
    closed = upper.copy()
    closed[100, 1] = 0.0
    shut = flow(model, lower, closed, 150.0, closed_gap_m=1e-6)
    assert shut.closed and shut.flow_m3s == 0.0


@pytest.mark.parametrize("model", FIXED_RATIO_MODELS)
def test_fixed_ratio_models_separate_at_their_ratio(model):
    result = flow(model, *bump(), 120.0, separation_ratio=1.3)
    assert result.separation_area_ratio == pytest.approx(1.3, rel=1e-12)


def test_unknown_model_and_bad_parameters_are_refused():
    lower, upper = bump()
    with pytest.raises(InputError, match="unknown flow model 'ideal'.*paper, consistent"):
        bernoulli_flow(lower, upper, 100.0, model="ideal")
    with pytest.raises(InputError, match="thwaites_separation"):
        bernoulli_flow(lower, upper, 100.0, model="boundary_layer", thwaites_separation=0.1)


def test_settings_carry_the_fluid():
    assert FlowSettings(density_kg_m3=2.0, kinematic_viscosity_m2_s=3.0).dynamic_viscosity_pa_s \
        == 6.0


def test_the_range_warning_names_only_what_is_outside_the_data():
    from reduced_model.flow.calibrated import load_calibration

    data = load_calibration()
    inside_re = 0.5 * (data.reynolds_min + data.reynolds_max)
    with pytest.warns(CalibrationRangeWarning) as caught:
        data.ratio(inside_re, 0.5 * data.slope_min)  # the slope alone outside
    text = str(caught[0].message)
    assert "convergence slope" in text and "Re =" not in text
    with pytest.warns(CalibrationRangeWarning) as caught:
        data.ratio(2 * data.reynolds_max, 0.5 * (data.slope_min + data.slope_max))
    text = str(caught[0].message)
    assert "Re =" in text and "slope" not in text
