"""``consistent``: the paper's assumptions (inviscid, quasi-steady, separation at A_s =
separation_ratio * A0, no recovery) with the upstream area kept in the flow rate as in the
pressure, so that Bernoulli between the inlet and the separation point holds exactly and
p(x_sep) = p2:

    Phi  = A_s sqrt(2 (p1 - p2) / (rho (1 - A_s^2 / A1^2)))
    p(x) = p1 + rho Phi^2 / 2 (1 / A1^2 - 1 / A(x)^2)

Where the area never reaches A_s the jet leaves at the outlet, A_s being the outlet's area.
The theory needs A1 > A_s (an accelerating jet); otherwise it has no finite answer.
"""

from __future__ import annotations

import numpy as np

from reduced_model.errors import InputError
from reduced_model.flow.base import FlowSettings, Jet, fixed_ratio_exit


def jet(x: np.ndarray, area: np.ndarray, dp_pa: float, settings: FlowSettings) -> Jet:
    x_sep, _, a_jet = fixed_ratio_exit(x, area, settings.separation_ratio)
    contraction = 1 - (a_jet / area[0]) ** 2
    if contraction <= 0:
        raise InputError(
            f"flow model 'consistent': the jet's area {a_jet:.4g} m^2 is not below the inlet's "
            f"{area[0]:.4g} m^2, so inviscid Bernoulli flow has no finite flow rate; use "
            "flow.model 'viscous' or 'paper' for this channel")
    flow = a_jet * np.sqrt(2 * dp_pa / (settings.density_kg_m3 * contraction))
    drop = 0.5 * settings.density_kg_m3 * flow**2 * (1 / area**2 - 1 / area[0] ** 2)
    return Jet(float(flow), x_sep, drop)
