"""The verdict: aims, pass/fail, the reference's uncertainty, the generated summary."""

import re

import pytest

from pipeline.settings import complete
from pipeline.verdict import (Aim, aims_from_config, cell_verdict, combined, judge,
                              summary_sentences, groups_of, two_grid_uncertainty,
                              verdict_markdown)

AIMS = aims_from_config(complete({}))
GROUPS = [{"name": "velum", "channels": ["baseline_t*"]},
          {"name": "bumps", "channels": ["cosine_bump_*"]}]


def row(channel, model, flow, pressure=0.05, sep=0.1, response=None, converged=True):
    return {"channel": channel, "flow_model": model, "flow_rate_error": flow,
            "pressure_rms_error": pressure, "separation_error_gaps": sep,
            "velum_response_error": response, "converged": converged,
            "status": "steady" if converged else "not_converged", "model": "kOmegaSST",
            "reynolds": 2500.0}


def test_the_default_aims_are_the_declared_ones():
    aims = {a.name: a for a in AIMS}
    assert aims["flow_rate"].limit == pytest.approx(0.10)
    assert aims["wall_pressure"].limit == pytest.approx(0.10)
    assert aims["separation"].limit == pytest.approx(0.5) and aims["separation"].in_gaps
    assert aims["velum_response"].limit == pytest.approx(0.10)


def test_two_grid_uncertainty_is_roaches_gci_with_fs_3_and_order_2():
    # Fs |f - c| / (r^p - 1) with r = 2, p = 2: 3 * 0.03 / 3 = 0.03 of the fine value
    assert two_grid_uncertainty(1.0, 1.03) == pytest.approx(0.03)
    # in units of a scale (the separation point in minimum gaps): 3 * 0.4e-3 / 3 / 2e-3
    assert two_grid_uncertainty(0.0100, 0.0104, scale=2e-3) == pytest.approx(0.2)
    assert two_grid_uncertainty(None, 1.0) is None


def test_cell_verdicts():
    assert cell_verdict(0.05, 0.10, 0.01, True) == "pass"
    assert cell_verdict(-0.15, 0.10, 0.01, True) == "fail"
    assert cell_verdict(0.005, 0.10, 0.01, True) == "not resolved"
    assert cell_verdict(0.15, 0.10, 0.20, True) == "not resolved"  # the reference can't tell
    assert cell_verdict(None, 0.10, 0.01, True) == "no answer"
    assert cell_verdict(0.01, 0.10, 0.01, False) == "no reference"
    assert combined(0.03, 0.04) == pytest.approx(0.05) and combined(None, None) is None


def _rows():
    return [row("baseline_t0.0025", "paper", 0.085), row("baseline_t0.0025", "calibrated", 0.079),
            row("baseline_t0.0200", "paper", 0.311), row("baseline_t0.0200", "calibrated", 0.004),
            row("cosine_bump_re100", "paper", 0.537), row("cosine_bump_re100", "calibrated",
                                                          -0.008),
            row("cosine_bump_re300", "paper", 0.2, converged=False),
            row("cosine_bump_re300", "calibrated", 0.01, converged=False)]


UNCERTAINTY = {"baseline_t0.0200": {"flow_rate": 0.01, "pressure_drop": 0.01,
                                    "separation": 0.05, "source": "two-grid"}}


def test_the_verdict_is_in_percentages_with_aims_marks_and_the_best_in_bold():
    text = verdict_markdown(_rows(), AIMS, GROUPS, UNCERTAINTY, {}, level="medium")
    assert "| flow_rate | 10.0 % |" in text
    assert "+8.5 % ✓" in text and "+31.1 % ✗" in text and "**+7.9 % ✓**" in text
    assert "+0.4 % ≈" in text  # within the 1 % reference uncertainty: not resolved
    assert "±1.0 % (two-grid)" in text
    assert "CFD not converged" in text and "cosine_bump_re300 (not_converged)" in text
    # no raw fractions of the error rows
    for raw in ("0.085", "0.311", "0.537"):
        assert raw not in text


def test_the_summary_is_computed_from_the_tables():
    rows = _rows()
    judged = judge(rows, AIMS, UNCERTAINTY, {})
    channels = list(dict.fromkeys(r["channel"] for r in rows))
    lines = "\n".join(summary_sentences(judged, AIMS, groups_of(channels, GROUPS)))
    velum = lines.split("**bumps**")[0]
    assert re.search(r"Flow rate \(aim 10.0 %, 2 channels with a converged reference\): "
                     r"within the aim everywhere: `calibrated` \(worst 7.9 %\)", velum)
    assert "Best: `calibrated`, worst error 7.9 %" in velum
    bumps = lines.split("**bumps**")[1]
    # the unconverged bump is left out: one channel with a reference
    assert "1 channel with a converged reference" in bumps
    # a worse calibrated model changes the sentence: nothing is written by hand
    rows[1]["flow_rate_error"] = 0.12
    judged = judge(rows, AIMS, UNCERTAINTY, {})
    lines = "\n".join(summary_sentences(judged, AIMS, groups_of(channels, GROUPS)))
    assert "Flow rate (aim 10.0 %, 2 channels with a converged reference): no model is within " \
        "the aim on every channel. Best: `calibrated`, worst error 12.0 %" in lines


def test_a_channel_no_group_names_is_summarised_on_its_own():
    assert groups_of(["poiseuille", "baseline_t1"], GROUPS) == [
        ("velum", ["baseline_t1"]), ("other channels", ["poiseuille"])]


def test_separation_is_shown_in_minimum_gaps():
    aim = Aim("separation", "separation_error_gaps", 0.5, "Separation point", in_gaps=True)
    assert aim.show(0.617) == "+0.62 gaps" and aim.bar == "0.50 gaps"


def test_the_two_codes_difference_joins_the_reference_uncertainty_in_quadrature():
    """A prescribed-flow bump whose codes differ by 3 % in dp (the flow rate's uncertainty
    there: Q is exact, the reduced model is judged at the CFD's dp) and 0.4 gaps in the
    separation point, with a 4 % grid uncertainty: u = 5 % (3-4-5), so a 4.5 % flow error
    is not resolved, where the grid uncertainty alone fails it against a 4 % aim; the fine
    level's row is not read for the medium level's verdict."""
    from pipeline.verdict import code_differences

    rows = [{"channel": "cosine_bump_re100", "level": "medium", "flow_rate_diff": "0.0",
             "pressure_drop_diff": "-0.03", "separation_diff": "0.4",
             "wall_pressure_rms_diff": "0.02"},
            {"channel": "cosine_bump_re100", "level": "fine", "pressure_drop_diff": "0.5"}]
    code = code_differences(rows, "medium", {"cosine_bump_re100": True})
    assert code["cosine_bump_re100"] == {"flow_rate": pytest.approx(0.03),
                                         "separation": pytest.approx(0.4),
                                         "wall_pressure": pytest.approx(0.02)}
    assert code_differences(rows, "medium", {})["cosine_bump_re100"]["flow_rate"] == 0.0
    aim = Aim("flow_rate", "flow_rate_error", 0.04, "")
    grid = {"cosine_bump_re100": {"flow_rate": 0.04}}
    error_rows = [row("cosine_bump_re100", "paper", 0.045)]
    alone = judge(error_rows, [aim], grid, {})[0]
    with_code = judge(error_rows, [aim], grid, {}, code)[0]
    assert alone.verdict == "fail"
    assert with_code.uncertainty == pytest.approx(0.05) and with_code.verdict == "not resolved"
