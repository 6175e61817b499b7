"""The code-to-code table (pipeline/crosscode.py) and the two-code step table
(pipeline/benchmarks.py) on made-up runs whose answers are known."""

from __future__ import annotations

import math

import numpy as np
import pytest

from channel_format import load_channel
from pipeline import crosscode
from pipeline.benchmarks import attach_grid_convergence
from pipeline.uncertainty import grid_convergence

from tests.test_fe_cfd import CHANNELS


def profile(s, p):
    return {"s_m": np.asarray(s, float), "p_pa": np.asarray(p, float)}


def test_the_wall_pressure_rms_is_zero_for_one_profile_and_the_offset_for_a_shifted_one():
    s = np.linspace(0.0, 0.03, 31)
    p = 5.0 * (1 - s / 0.03)
    a = {"lowerWall": profile(s, p), "upperWall": profile(s, p)}
    shifted = {w: profile(s[::2] + 1e-4, 5.0 * (1 - (s[::2] + 1e-4) / 0.03) + 0.2)
               for w in a}
    assert crosscode.wall_pressure_rms(a, a, 5.0) == pytest.approx(0.0, abs=1e-15)
    # the same linear profile raised by 0.2 Pa on other faces: RMS 0.2 Pa over dp 5 Pa
    assert crosscode.wall_pressure_rms(a, shifted, 5.0) == pytest.approx(0.04, rel=1e-12)
    assert crosscode.wall_pressure_rms({}, a, 5.0) is None


def summary(q, dp, x_sep, h, converged=True):
    return {"converged": converged, "status": "steady" if converged else "not_converged",
            "flow_rate_m3s": q, "pressure_drop_pa": dp,
            "walls": {"lower": {"separation_m": [], "reattachment_m": []},
                      "upper": {"separation_m": [x_sep], "reattachment_m": []}},
            "mesh": {"representative_size_m": h}}


def test_each_codes_uncertainty_and_the_difference_are_set_side_by_side():
    """Both codes' pressure drops converge at second order to values 1 % apart (dp = dp* (1 +
    c h^2)): the difference at each level is theirs, each code's uncertainty is Celik's of its
    own three levels, and the combination is their root sum of squares."""
    ch = load_channel(CHANNELS / "cosine_bump_re100.yaml")
    h = {"small": 4e-4, "medium": 2e-4, "fine": 1e-4}
    x_sep = ch.x_throat_m + 0.004
    runs = {}
    for code, dp_exact, c in (("openfoam", 2.0, 2e5), ("fe_newton", 2.02, -1e5)):
        for lv, size in h.items():
            runs[(code, lv)] = summary(1e-4, dp_exact * (1 + c * size**2), x_sep, size)
    rows = crosscode.rows_for_channel(ch, runs, {}, ["medium", "fine"], 1.25, 3.0)
    fine = rows[1]
    assert fine["pressure_drop_diff"] == pytest.approx(
        2.02 * (1 - 1e-3) / (2.0 * (1 + 2e-3)) - 1, rel=1e-12)
    own = {}
    for code, dp_exact, c in (("openfoam", 2.0, 2e5), ("fe_newton", 2.02, -1e5)):
        result = grid_convergence([h[lv] for lv in ("fine", "medium", "small")],
                                  [dp_exact * (1 + c * h[lv]**2)
                                   for lv in ("fine", "medium", "small")], 1.25, 3.0)
        assert result["observed_order"] == pytest.approx(2.0, rel=1e-9)
        own[code] = 1.25 * abs(dp_exact * (1 + c * 1e-8) - dp_exact) / dp_exact
    assert fine["pressure_drop_u_openfoam"] == pytest.approx(own["openfoam"], rel=1e-6)
    assert fine["pressure_drop_u_combined"] == pytest.approx(
        math.hypot(own["openfoam"], own["fe_newton"]), rel=1e-6)
    # 1 % apart, each code within 0.25 % of its own limit: a disagreement, and said so
    assert fine["pressure_drop_agree"] is False
    assert fine["separation_diff"] == 0.0 and fine["flow_rate_diff"] == 0.0
    assert "pressure_drop differs" in crosscode.markdown(rows)


def test_a_run_that_did_not_converge_gives_no_difference_and_no_uncertainty():
    ch = load_channel(CHANNELS / "cosine_bump_re100.yaml")
    runs = {(code, lv): summary(1e-4, 2.0, ch.x_throat_m + 0.004, size)
            for code in crosscode.CODES
            for lv, size in (("small", 4e-4), ("medium", 2e-4), ("fine", 1e-4))}
    runs[("openfoam", "fine")] = {**summary(1e-4, 2.5, 0.0, 1e-4, converged=False),
                                  "status_message": "inlet pressure oscillates"}
    rows = crosscode.rows_for_channel(ch, runs, {}, ["medium", "fine"], 1.25, 3.0)
    assert rows[1]["openfoam_status"] == "not_converged"
    assert ("- cosine_bump_re100 at fine, OpenFOAM: not_converged (inlet pressure "
            "oscillates)") in crosscode.markdown(rows)
    assert rows[0]["openfoam_message"] == rows[1]["fe_message"] == ""
    assert rows[1]["pressure_drop_diff"] is None
    assert rows[0]["pressure_drop_diff"] == 0.0
    assert rows[0]["pressure_drop_u_openfoam"] is None  # no three converged levels
    assert rows[0]["pressure_drop_u_fe"] == 0.0


def test_the_step_table_gives_each_codes_observed_order_and_extrapolation():
    """x_r/S = 2.922 (1 + 50 h^2) at h = 0.1, 0.05, 0.025 (relative sizes): order 2 and the
    extrapolation 2.922, Erturk's value, so its error is zero."""
    rows = [{"code": "fe_newton", "channel": "bfs_re100", "level": lv, "h_m": size,
             "x_r_over_s": 2.922 * (1 + 50 * size**2), "erturk_2008": 2.922}
            for lv, size in (("small", 0.1), ("medium", 0.05), ("fine", 0.025))]
    rows.append({"code": "openfoam", "channel": "bfs_re100", "level": "medium", "h_m": 0.05,
                 "x_r_over_s": 2.93, "erturk_2008": 2.922})
    attach_grid_convergence(rows, 1.25, 3.0)
    assert rows[0]["observed_order"] == pytest.approx(2.0, rel=1e-9)
    assert rows[1]["x_r_extrapolated"] == pytest.approx(2.922, rel=1e-12)
    assert abs(rows[2]["extrapolated_error"]) < 1e-12
    assert "observed_order" not in rows[3]  # one level only: no study


def test_a_difference_below_what_the_files_resolve_is_agreement():
    """Flow rates 1.6e-8 apart (OpenFOAM's 8-digit output, as measured on the prescribed
    flows of Poiseuille and the Re 100 bump) with grid uncertainties of 1e-9: agreement; a
    1e-6 difference is not."""
    ch = load_channel(CHANNELS / "cosine_bump_re100.yaml")
    sizes = (("small", 4e-4), ("medium", 2e-4), ("fine", 1e-4))
    for q_fe, agree in ((1e-4 * (1 + 1.6e-8), True), (1e-4 * (1 + 1e-6), False)):
        runs = {("openfoam", lv): summary(1e-4 * (1 + 1e-9 * size / 1e-4), 2.0,
                                          ch.x_throat_m + 0.004, size) for lv, size in sizes}
        runs.update({("fe_newton", lv): summary(q_fe, 2.0, ch.x_throat_m + 0.004, size)
                     for lv, size in sizes})
        fine = crosscode.rows_for_channel(ch, runs, {}, ["fine"], 1.25, 3.0)[0]
        assert fine["flow_rate_u_combined"] < 1e-8
        assert fine["flow_rate_agree"] is agree
