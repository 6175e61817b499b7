"""``boundary_layer``: separation where Thwaites' integral boundary-layer criterion is met on the
diverging walls (after Pelorson et al. 1994, J. Acoust. Soc. Am. 96:3416), with the core flow's
viscous loss of ``viscous``. The separation ratio A(x_sep) / A0 is an output.

Thwaites' method (Thwaites 1949; White, Viscous Fluid Flow, 3rd ed. 2006, sec. 4-6.6) for a
laminar boundary layer under the core velocity U(x), grown from theta = 0 at the inlet:

    theta^2(x) = 0.45 nu / U^6 int_{x1}^{x} U^5 dx',    lambda = theta^2 / nu dU/dx,

separating where lambda falls to ``thwaites_separation`` (-0.09, Thwaites' value). With the
one-dimensional core velocity U = Phi / A(x), lambda = -0.45 A^4 A' int A^-5 dx' depends on the
channel's shape only, not on Phi, nu or w: the separation point is Reynolds-independent
(a property of the method without viscous-inviscid interaction, not a choice made here).
"""

from __future__ import annotations

import numpy as np

from reduced_model.flow.base import FlowSettings, Jet
from reduced_model.flow.channel import first_crossing
from reduced_model.flow.viscous import jet_with_loss

#: Thwaites' (1949) empirical constant of theta^2 U^6 / nu = a int U^5 dx (White 2006, eq. 4-134).
THWAITES_A = 0.45


def thwaites(x: np.ndarray, velocity: np.ndarray, nu_m2_s: float
             ) -> tuple[np.ndarray, np.ndarray]:
    """(theta, lambda) at every station of a laminar boundary layer under the outer velocity
    ``velocity`` (> 0), grown from theta = 0 at the first station (trapezoidal integral,
    dU/dx by second-order differences)."""
    u = np.asarray(velocity, dtype=float)
    steps = 0.5 * (u[1:] ** 5 + u[:-1] ** 5) * np.diff(x)
    theta2 = THWAITES_A * nu_m2_s * np.concatenate([[0.0], np.cumsum(steps)]) / u**6
    return np.sqrt(theta2), theta2 * np.gradient(u, x) / nu_m2_s


def separation_point(x: np.ndarray, area: np.ndarray, criterion: float) -> float | None:
    """First abscissa downstream of the minimum area where Thwaites' lambda of the core flow
    U = Phi / A falls to ``criterion``; None if it never does."""
    x_unique, first = np.unique(x, return_index=True)
    area_unique = area[first]
    _, lam = thwaites(x_unique, 1 / area_unique, 1.0)
    i_min = int(np.argmin(area_unique))
    return first_crossing(x_unique, lam, i_min, criterion, falling=True)


def jet(x: np.ndarray, area: np.ndarray, dp_pa: float, settings: FlowSettings) -> Jet:
    x_sep = separation_point(x, area, settings.thwaites_separation)
    if x_sep is None:
        x_jet, a_jet = float(x[-1]), float(area[-1])
    else:
        x_jet, a_jet = x_sep, float(np.interp(x_sep, x, area))
    return jet_with_loss(x, area, dp_pa, settings, x_sep, x_jet, a_jet, "boundary_layer")
