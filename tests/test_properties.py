"""Property-based tests (hypothesis) of the case schema, the channel format and the solver:
random invalid input is refused naming its key, random valid cases finish without NaN."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from channel_format import ChannelError, channel_from_dict
from reduced_model.io.case import SCHEMA, CaseError, load_case
from reduced_model.runner import run_case


def _bounded_number_keys():
    keys = []
    for section, spec in SCHEMA["properties"].items():
        for key, prop in spec.get("properties", {}).items():
            if prop.get("type") == "number" and (
                    "maximum" in prop or "exclusiveMaximum" in prop):
                keys.append((f"{section}.{key}", prop))
    return keys


BOUNDED = _bounded_number_keys()


@st.composite
def out_of_range(draw):
    key, prop = draw(st.sampled_from(BOUNDED))
    hi = prop.get("maximum", prop.get("exclusiveMaximum"))
    lo = prop.get("minimum", prop.get("exclusiveMinimum"))
    choices = [st.just(math.nan), st.just(math.inf), st.just(-math.inf),
               st.floats(min_value=hi, max_value=hi * 1e6 + 1e6, exclude_min="maximum" in prop)]
    if lo is not None:
        choices.append(st.floats(min_value=lo - 1e6, max_value=lo,
                                 exclude_max="minimum" in prop))
    return key, draw(st.one_of(*choices))


@settings(max_examples=200, deadline=None)
@given(out_of_range())
def test_any_out_of_range_or_non_finite_number_is_refused_naming_its_key(bad):
    key, value = bad
    section, name = key.split(".")
    with pytest.raises(CaseError) as refusal:
        load_case(raw={section: {name: value}})
    assert f"'{key}'" in str(refusal.value) and "allowed" in str(refusal.value)


@settings(max_examples=8, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(youngs=st.floats(3e3, 3e6), nu=st.floats(0.0, 0.499), gap=st.floats(1e-3, 1e-2),
       pmax=st.floats(50.0, 2000.0), frequency=st.floats(1.0, 4.0),
       ratio=st.floats(1.0, 2.0), rho=st.floats(900.0, 2000.0))
def test_random_valid_cases_finish_without_nan(youngs, nu, gap, pmax, frequency, ratio, rho):
    """Short runs (20 ms, 2 mm elements) anywhere in these ranges finish, every recorded flow
    and displacement finite."""
    case = load_case(raw={
        "velum": {"youngs_modulus_pa": youngs, "poisson_ratio": nu, "mesh_size_m": 2e-3,
                  "density_kg_m3": rho},
        "airway": {"min_gap_m": gap}, "flow": {"separation_ratio": ratio},
        "drive": {"pmax_pa": pmax, "frequency_hz": frequency, "duration_s": 0.02},
        "output": {"shape_interval_s": 0.01}})
    result = run_case(case)
    flows = np.array([r.flow.flow_m3s for r in result.run.records])
    dofs = np.array([r.dofs for r in result.run.records])
    assert np.all(np.isfinite(flows)) and np.all(np.isfinite(dofs))
    assert result.classification in ("normal", "flow-limited", "hypopnea", "apnea")


AIR = {"density_kg_m3": 1.2, "kinematic_viscosity_m2_s": 1.5e-5}


@settings(max_examples=100, deadline=None)
@given(key=st.sampled_from(["flow_rate_m3s", "depth_m", "fluid.kinematic_viscosity_m2_s",
                            "fluid.density_kg_m3", "lower.1.1"]),
       value=st.sampled_from([math.nan, math.inf, -math.inf]))
def test_any_non_finite_number_in_a_channel_file_is_refused(key, value):
    raw = {"lower": [[0, 0], [0.03, 0]], "upper": [[0, 0.002], [0.03, 0.002]],
           "depth_m": 0.03, "fluid": dict(AIR), "flow_rate_m3s": 9e-6}
    node, parts = raw, key.split(".")
    for part in parts[:-1]:
        node = node[int(part)] if part.isdigit() else node[part]
    last = parts[-1]
    node[int(last) if last.isdigit() else last] = value
    with pytest.raises(ChannelError, match=f"'{key}'.*not a finite number"):
        channel_from_dict(raw, "channel.yaml")
