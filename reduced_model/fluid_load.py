"""The fluid load on the velum: the reduced flow of the channel its deformed airway face makes
with the wall (seed paper, sec. 5), as a pressure on the face relative to the velum's other
faces."""

from __future__ import annotations

import numpy as np

from reduced_model.flow import ChannelFlow, FlowSettings, bernoulli_flow, flow_on_stations
from reduced_model.wall import Wall

#: A minimum gap at or below this is closure (no flow): 1 um, far below any airway gap; a face
#: vertex in contact sits at gap 0 exactly.
CLOSED_GAP_M = 1e-6


class FaceFlowLoad:
    """Reduced flow (the flow model ``model`` with ``settings``) between ``wall`` and the
    velum's airway face; the inlet is at p = max(dp, 0) and the outlet at p = max(dp, 0) - dp
    (the outlet is the zero in inspiration). ``other_faces_pressure``: ``upstream``,
    ``downstream`` or a number (Pa). ``load_past_separation`` False: the face downstream of the
    separation (or closure) point carries no net load, the seed paper's "integrating the
    pressure ... up to the flow separation point"."""

    def __init__(self, wall: Wall, settings: FlowSettings, model: str, other_faces_pressure,
                 load_past_separation: bool = True):
        self.wall = wall
        self.load_past_separation = bool(load_past_separation)
        self.settings = settings
        self.model = model
        self.other_faces_choice = other_faces_pressure

    def channel(self, face_position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) walls of the rigid channel of a face at ``face_position`` (K, 2),
        inlet to outlet; x made non-decreasing, the face clipped to the wall."""
        upper = face_position.copy()
        upper[:, 0] = np.maximum.accumulate(upper[:, 0])
        x = upper[:, 0]
        lower = np.column_stack([x, self.wall.height(x)])
        return lower, np.column_stack([x, np.maximum(upper[:, 1], lower[:, 1])])

    def flow(self, face_position: np.ndarray, dp_pa: float) -> ChannelFlow:
        """The reduced flow of that channel, wall pressures and forces included."""
        lower, upper = self.channel(face_position)
        s = self.settings
        return bernoulli_flow(lower, upper, dp_pa=dp_pa, p_inlet_pa=max(dp_pa, 0.0),
                              depth_m=s.depth_m, density_kg_m3=s.density_kg_m3,
                              separation_ratio=s.separation_ratio, closed_gap_m=CLOSED_GAP_M,
                              model=self.model, kinematic_viscosity_m2_s=s.kinematic_viscosity_m2_s,
                              thwaites_separation=s.thwaites_separation)

    def station_flow(self, face_position: np.ndarray, dp_pa: float) -> ChannelFlow:
        """The reduced flow on the face's stations, without wall pressures and forces (cheap:
        what every fixed-point iterate of every step needs)."""
        x = np.maximum.accumulate(face_position[:, 0])
        gap = np.maximum(face_position[:, 1] - self.wall.height(x), 0.0)
        return flow_on_stations(x, gap, dp_pa, max(dp_pa, 0.0), self.settings, self.model,
                                CLOSED_GAP_M)

    def other_faces_pressure(self, dp_pa: float) -> float:
        """p on the velum's non-airway faces; the outlet (downstream end) is the zero."""
        p_inlet = max(dp_pa, 0.0)
        p_outlet = p_inlet - dp_pa
        if self.other_faces_choice == "upstream":
            return p_inlet if dp_pa >= 0 else p_outlet
        if self.other_faces_choice == "downstream":
            return p_outlet if dp_pa >= 0 else p_inlet
        return float(self.other_faces_choice)

    def face_pressure(self, flow: ChannelFlow, x_m) -> np.ndarray:
        """The net pressure p(x) - p_other pushing on the face at abscissae ``x_m`` (0 past the
        separation point when the face is loaded only up to it)."""
        net = flow.pressure_at(x_m) - self.other_faces_pressure(flow.dp_pa)
        if not self.load_past_separation and flow.x_sep_m is not None:
            net = np.where(flow.past_separation(x_m), 0.0, net)
        return net
