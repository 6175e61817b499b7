"""The one-way response check of the reduced solver's shapes (pipeline/response.py): its
bookkeeping (states written and read back by channel name) and its arithmetic (a CFD load equal
to the reduced one, or a multiple of it, gives the errors linear elasticity says)."""

import numpy as np
import pytest

from pipeline import response
from pipeline.compare import compare, reduced_answer
from pipeline.steps import reduced_baseline_step
from channel_format import load_channel

TIMES = [0.0025, 0.005]
NAMES = [f"baseline_t{t:.4f}" for t in TIMES]


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("reduced")
    channels = [folder / f"{n}.yaml" for n in NAMES]
    reduced_baseline_step(response_case(), 0.005, 0.0025, TIMES, NAMES, folder / "run",
                          channels)
    return folder, channels


def response_case():
    from pathlib import Path

    return Path(__file__).resolve().parents[1] / "cases" / "paper" / "baseline.yaml"


def test_states_are_stored_per_shape_and_read_back(shapes):
    folder, _ = shapes
    states = folder / "run" / response.STATES_FILE
    for name, t in zip(NAMES, TIMES):
        state = response.read_state(states, name)
        assert state.time_s == pytest.approx(t) and np.all(np.isfinite(state.dofs))
        assert state.case_file.endswith("baseline.yaml")
    assert response.read_state(states, "cosine_bump_re100") is None
    assert response.read_state(folder / "none.npz", NAMES[0]) is None
    # the shape's own channel is the state's deformed face
    model = response._model(state.case_file, state.overrides)
    lower, upper = model.channel(state.dofs)
    assert np.allclose(load_channel(shapes[1][-1]).upper, upper, atol=1e-9)


def fake_cfd(channel, state, scale):
    """A 'CFD' whose upper-wall pressure is the reduced model's own net face pressure times
    ``scale`` (plus the other faces' pressure), at the face's quadrature points."""
    model = response._model(state.case_file, state.overrides)
    dp = 50.0
    flow = reduced_answer(channel, dp)
    face = model.solid.face_load
    x_q = face.points[0] + face.interpolate(state.dofs)[0]
    net = response.reduced_face_pressure(model, state.dofs, flow)
    p_other = model.fluid.other_faces_pressure(dp)
    order = np.argsort(x_q)
    profiles = {"upperWall": {"x_m": x_q[order], "p_pa": p_other + scale * net[order]}}
    summary = {"pressure_drop_pa": dp, "flow_rate_m3s": flow.flow_m3s, "converged": True,
               "status": "steady", "walls": {"upper": {"force_n": [0.0, 1.0],
                                                      "separation_m": []},
                                             "lower": {"force_n": [0.0, 0.0],
                                                       "separation_m": []}}}
    return profiles, summary, flow


@pytest.mark.parametrize("scale", [1.0, 1.1, 0.8])
def test_the_response_error_of_a_scaled_load_is_its_inverse(shapes, scale):
    """Linear elasticity: a CFD load s times the reduced one moves the velum s times as far,
    so velum_response_error = 1/s - 1 and face_displacement_rms_error = |1/s - 1|."""
    folder, channels = shapes
    state = response.read_state(folder / "run" / response.STATES_FILE, NAMES[1])
    channel = load_channel(channels[1])
    profiles, summary, flow = fake_cfd(channel, state, scale)
    errors = response.response_errors(state, profiles, summary, flow)
    assert errors["tip_uy_cfd_m"] == pytest.approx(scale * errors["tip_uy_reduced_m"], rel=1e-9)
    assert errors["velum_response_error"] == pytest.approx(1 / scale - 1, abs=1e-9)
    assert errors["face_displacement_rms_error"] == pytest.approx(abs(1 / scale - 1), abs=1e-9)
    assert errors["tip_uy_reduced_m"] < 0  # the inspiratory suction pulls the tip to the wall


def test_the_comparison_row_carries_the_response_only_with_a_state(shapes):
    folder, channels = shapes
    state = response.read_state(folder / "run" / response.STATES_FILE, NAMES[1])
    channel = load_channel(channels[1])
    profiles, summary, _ = fake_cfd(channel, state, 1.25)
    with_state = compare(channel, summary, profiles, velum=state)
    assert with_state["velum_response_error"] == pytest.approx(1 / 1.25 - 1, abs=1e-9)
    assert "velum_response_error" not in compare(channel, summary, profiles)
