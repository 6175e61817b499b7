"""Grid uncertainty of the CFD (pipeline/uncertainty.py): each branch of the three-grid study
against a worked example, and the safety factors taken from the configuration."""

import json
import math

import numpy as np
import pytest
import yaml

from pipeline.settings import complete
from pipeline.steps import gci_rows
from pipeline.uncertainty import grid_convergence, level_uncertainties

FS, FS3 = 1.25, 3.0  # Celik et al. (2008) and Roache (1998): the schema's defaults


def test_monotonic_branch_reproduces_celik_2008_table_1():
    """Celik et al. (2008), Table 1, first column (dimensionless reattachment length, 2D,
    N = 18000, 8000, 4500 cells; phi = 6.063, 5.972, 5.863): r21 = 1.5, r32 = 1.333,
    p = 1.53, phi_ext = 6.1685, e_a = 1.5 %, e_ext = 1.7 %, GCI_fine = 2.2 % (the paper's
    rounding; pyGCS, which implements the paper, prints 2.17 %)."""
    h = [1 / math.sqrt(n) for n in (18000, 8000, 4500)]
    result = grid_convergence(h, (6.063, 5.972, 5.863), FS, FS3)
    assert result["convergence"] == "monotonic"
    assert result["r21"] == pytest.approx(1.5) and result["r32"] == pytest.approx(4 / 3)
    assert round(result["observed_order"], 2) == 1.53
    assert result["extrapolated"] == pytest.approx(6.1685, abs=5e-5)
    assert round(100 * result["approx_relative_error"], 1) == 1.5
    assert round(100 * abs(result["extrapolated"] - 6.063) / result["extrapolated"], 1) == 1.7
    assert round(100 * result["gci_fine"], 2) == 2.17
    u = level_uncertainties(result, FS, FS3)
    # the fine level's uncertainty is its GCI, set against phi_ext rather than phi_fine
    assert u["fine"] == pytest.approx(result["gci_fine"] * 6.063 / result["extrapolated"])
    assert u["small"] == pytest.approx(FS * abs(5.863 - result["extrapolated"])
                                       / result["extrapolated"])


def test_grid_convergence_index_against_the_nasa_example():
    """NPARC/NASA verification example (grids 1, 2, 4; f = 0.97050, 0.96854, 0.96178):
    p = 1.78618479, f_exact = 0.971300304, GCI_12 = 0.103080 %."""
    result = grid_convergence((1.0, 2.0, 4.0), (0.97050, 0.96854, 0.96178), FS, FS3)
    assert result["convergence"] == "monotonic"
    # The published figures come from a single-precision Fortran program: agreement to 1e-5.
    assert result["observed_order"] == pytest.approx(1.78618479, rel=1e-5)
    assert result["extrapolated"] == pytest.approx(0.971300304, rel=1e-7)
    assert result["gci_fine"] == pytest.approx(0.103080e-2, rel=1e-4)


def test_unequal_ratios_recover_the_order():
    """phi = 1 + h^2 on grids with r21 = 1.5, r32 = 1.333: the fixed-point iteration of
    Celik's eq. (5) recovers p = 2 and phi_ext = 1; each level's uncertainty is then
    Fs |phi - 1|."""
    h = np.array([1.0, 1.5, 2.0])
    result = grid_convergence(h, 1 + h**2, FS, FS3)
    assert result["observed_order"] == pytest.approx(2.0, rel=1e-8)
    assert result["extrapolated"] == pytest.approx(1.0, rel=1e-10)
    u = level_uncertainties(result, FS, FS3)
    assert [u[lv] for lv in ("fine", "medium", "small")] == pytest.approx(FS * h**2)


def test_oscillatory_branch_falls_back_on_the_two_finest_grids():
    """eps21/eps32 < 0 is oscillatory convergence (Celik et al. 2008, after eq. 6): no order;
    the GCI falls back to Fs = 3 on the two finest grids (Roache 1998), and so does the fine
    level's uncertainty; coarser levels use their difference to the next finer one."""
    result = grid_convergence((1.0, 1.5, 2.0), (1.0, 1.1, 0.95), FS, FS3)
    assert result["convergence"] == "oscillatory" and result["observed_order"] is None
    assert result["gci_fine"] == pytest.approx(FS3 * 0.1 / 1.0)
    u = level_uncertainties(result, FS, FS3)
    assert u["fine"] == pytest.approx(FS3 * 0.1 / 1.0)
    assert u["medium"] == pytest.approx(FS3 * 0.1 / 1.1)
    assert u["small"] == pytest.approx(FS3 * 0.15 / 0.95)


def test_no_observed_order_when_the_grids_diverge():
    """0 < eps21/eps32 is necessary but not enough: eps21/eps32 > 1 (the change grows under
    refinement) has no order either, and takes the same fallback."""
    result = grid_convergence((1.0, 1.5, 2.0), (1.0, 1.2, 1.25), FS, FS3)
    assert result["convergence"] == "divergent" and result["observed_order"] is None
    assert result["gci_fine"] == pytest.approx(FS3 * 0.2 / 1.0)
    u = level_uncertainties(result, FS, FS3, scale=0.1)
    assert u["fine"] == pytest.approx(FS3 * 0.2 / 0.1)  # in units of the scale
    assert u["small"] == pytest.approx(FS3 * 0.05 / 0.1)


def _fake_study(tmp_path, phi_by_level):
    """A straight channel's three summaries with given flow rates, and no separation."""
    channel = tmp_path / "straight.yaml"
    channel.write_text(yaml.safe_dump({
        "lower": [[0, 0], [0.03, 0]], "upper": [[0, 0.002], [0.03, 0.002]],
        "depth_m": 0.03, "fluid": {"density_kg_m3": 1.2, "kinematic_viscosity_m2_s": 1.5e-5},
        "flow_rate_m3s": 9e-6}))
    summaries = {}
    for level, (h, q) in phi_by_level.items():
        path = tmp_path / f"{level}.json"
        path.write_text(json.dumps({"converged": True, "mesh": {"representative_size_m": h},
                                    "flow_rate_m3s": q, "pressure_drop_pa": 1.0,
                                    "walls": {"lower": {"separation_m": []},
                                              "upper": {"separation_m": []}}}))
        summaries[("straight", level)] = path
    return {"straight": channel}, summaries


@pytest.mark.parametrize("phi", [(1.0, 1.1, 0.95), tuple(1 + np.array([1.0, 1.5, 2.0])**2)],
                         ids=["oscillatory", "monotonic"])
def test_safety_factors_come_from_the_configuration(tmp_path, phi):
    channels, summaries = _fake_study(tmp_path, dict(zip(("fine", "medium", "small"),
                                                         zip((1.0, 1.5, 2.0), phi))))
    default = [r for r in gci_rows(channels, summaries, complete({}))
               if r["metric"] == "flow_rate_m3s"][0]
    doubled = [r for r in gci_rows(channels, summaries, complete(
        {"gci": {"safety_factor": 2 * FS, "fallback_safety_factor": 2 * FS3}}))
        if r["metric"] == "flow_rate_m3s"][0]
    for level in ("fine", "medium", "small"):
        assert doubled[f"uncertainty_{level}"] == pytest.approx(2 * default[f"uncertainty_{level}"])
    assert doubled["gci_fine"] == pytest.approx(2 * default["gci_fine"])
