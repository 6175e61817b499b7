"""Does the flow theory's error matter to the velum? The one-way check of a shape from the
reduced solver: the FE velum's static response to the CFD's wall load and to a reduced flow
model's load, on the same shape at the same pressure drop.

The reduced solver's run that made the channel (``reduced_baseline_step``) also stores the
velum's state at the shape's time (``states.npz`` beside its outputs, with the case it ran).
From it: the deformed face's quadrature points x_q, and the velum as the case builds it (its
material, its attachment, its other faces' pressure p_other, its load past separation). Two
loads on the face, each as the coupled model applies one (the pressure p(x_q) - p_other along
the face's normals, reduced_model.dynamics.coupling):

- CFD: the upper wall's pressure of the CFD run at x_q (its outlet the zero, its inlet at the
  CFD's own pressure drop, as the reduced flow's);
- reduced: the flow model's face pressure on the same channel at the same pressure drop
  (attached up to its separation point, p2 past it: reduced_model.dynamics.fluid_load).

The body's static answers to each, u_cfd and u_red, give

- ``velum_response_error`` = (u_red,y - u_cfd,y) / u_cfd,y at the velum's tip (the face vertex
  farthest along the airway): negative when the theory pulls the velum shut less than the CFD;
- ``face_displacement_rms_error`` = rms |u_red - u_cfd| / rms |u_cfd| over the face's vertices.

The state's own displacement only places the load (where the face is); the response is that of
the reference body, linear in the load for the linear velum: the same question the coupled
model's every step asks of its load.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

#: The file of velum states beside the reduced run's outputs.
STATES_FILE = "states.npz"


@dataclass(frozen=True)
class VelumState:
    """The reduced solver's velum at one shape: the case it ran (``case_file`` with
    ``overrides``) and its FE unknowns ``dofs`` [u; p] at ``time_s``."""

    case_file: str
    overrides: tuple[str, ...]
    time_s: float
    dofs: np.ndarray


def write_states(path: Path, case_file: Path, overrides, names, times_s, dofs) -> None:
    """``states.npz``: one state per channel name."""
    np.savez(path, names=np.array(list(names)), times_s=np.asarray(times_s, dtype=float),
             dofs=np.array([np.asarray(d, dtype=float) for d in dofs]),
             meta=np.array(json.dumps({"case_file": str(case_file),
                                       "overrides": list(overrides)})))


def read_state(path: Path, name: str) -> VelumState | None:
    """The state of channel ``name`` in ``path`` (None if it has none, or no file)."""
    path = Path(path)
    if not path.is_file():
        return None
    with np.load(path) as data:
        names = [str(n) for n in data["names"]]
        if name not in names:
            return None
        k = names.index(name)
        meta = json.loads(str(data["meta"]))
        return VelumState(case_file=meta["case_file"], overrides=tuple(meta["overrides"]),
                          time_s=float(data["times_s"][k]), dofs=data["dofs"][k].copy())


def _model(case_file: str, overrides: tuple[str, ...]):
    """The velum as the case builds it with the production defaults of now (read at every
    call, so that a changed default is judged)."""
    from reduced_model.io.case import load_case

    case = load_case(Path(case_file), overrides=list(overrides))  # relative: the project's
    return _built(json.dumps(case.config, sort_keys=True, default=str))


@lru_cache(maxsize=4)
def _built(config_json: str):
    from reduced_model.io.case import load_case
    from reduced_model.dynamics.coupling import CoupledModel
    from reduced_model.runner import build_geometry, build_parameters

    case = load_case(raw=json.loads(config_json))
    return CoupledModel(build_geometry(case), build_parameters(case))


def static_response(model, net_pressure_pa: np.ndarray) -> np.ndarray:
    """[u; p] of the velum (clamped at its attachment) under the net face pressure given at
    its face's quadrature points (a dead load on the reference face, as the coupled model's)."""
    return model.static_response(model.solid.face_load.assemble_pressure(net_pressure_pa))


def cfd_face_pressure(model, dofs: np.ndarray, profiles: dict, summary: dict) -> np.ndarray:
    """The CFD's net pressure p_cfd(x_q) - p_other on the quadrature points of the face in
    the state ``dofs``."""
    upper = profiles["upperWall"]
    order = np.argsort(upper["x_m"])
    p_cfd = np.interp(model.face_quadrature_x(dofs), upper["x_m"][order], upper["p_pa"][order])
    return p_cfd - model.fluid.other_faces_pressure(summary["pressure_drop_pa"])


def reduced_face_pressure(model, dofs: np.ndarray, flow, fluid=None) -> np.ndarray:
    """A reduced flow's (ChannelFlow) net face pressure as the coupled model applies it
    (``fluid``: a FaceFlowLoad, the model's own if None)."""
    fluid = model.fluid if fluid is None else fluid
    return fluid.face_pressure(flow, model.face_quadrature_x(dofs))


def response_errors(state: VelumState, profiles: dict, summary: dict, flow) -> dict:
    """``velum_response_error``, ``face_displacement_rms_error`` and the tip's y displacement
    under each load (``tip_uy_cfd_m``, ``tip_uy_reduced_m``) of the reduced flow ``flow``."""
    model = _model(state.case_file, state.overrides)
    u_cfd = static_response(model, cfd_face_pressure(model, state.dofs, profiles, summary))
    u_red = static_response(model, reduced_face_pressure(model, state.dofs, flow))
    face = model.face_dofs
    tip = model.tip_vertex
    d_cfd, d_red = u_cfd[face], u_red[face]
    rms = float(np.sqrt(np.mean(np.sum(d_cfd**2, axis=1))))
    diff = float(np.sqrt(np.mean(np.sum((d_red - d_cfd) ** 2, axis=1))))
    tip_cfd, tip_red = float(d_cfd[tip, 1]), float(d_red[tip, 1])
    return {"tip_uy_cfd_m": tip_cfd, "tip_uy_reduced_m": tip_red,
            "velum_response_error": (tip_red - tip_cfd) / tip_cfd if tip_cfd else None,
            "face_displacement_rms_error": diff / rms if rms else None}
