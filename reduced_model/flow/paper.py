"""``paper``: the seed paper's flow theory, eqs. 3-4 (Payan, Pelorson & Perrier; after Pelorson
et al. 1994, J. Acoust. Soc. Am. 96:3416). Inviscid, quasi-steady Bernoulli flow up to the
point where the area first reaches A_s = separation_ratio * A0 downstream of the minimum A0, a
free jet with no pressure recovery after it:

    Phi  = A_s sqrt(2 (p1 - p2) / rho)                       (eq. 3)
    p(x) = p1 + rho Phi^2 / 2 (1 / A1^2 - 1 / A(x)^2)        (eq. 4)

Eq. 3 drops the upstream area A1 that eq. 4 keeps, so p(x_sep) = p2 + rho Phi^2 / (2 A1^2):
the pressure jumps at the separation point (``consistent`` removes the jump).
"""

from __future__ import annotations

import numpy as np

from reduced_model.flow.base import FlowSettings, Jet
from reduced_model.flow.channel import first_crossing


def jet(x: np.ndarray, area: np.ndarray, dp_pa: float, settings: FlowSettings) -> Jet:
    i_min = int(np.argmin(area))
    a_sep = settings.separation_ratio * float(area[i_min])
    flow = a_sep * np.sqrt(2 * dp_pa / settings.density_kg_m3)
    inlet_term = 1 / area[0] ** 2 if settings.upstream_area_term else 0.0
    drop = 0.5 * settings.density_kg_m3 * flow**2 * (1 / area**2 - inlet_term)
    return Jet(float(flow), first_crossing(x, area, i_min, a_sep), drop)
