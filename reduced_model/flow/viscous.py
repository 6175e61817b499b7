"""``viscous``: Bernoulli flow plus the viscous loss of plane Poiseuille flow along the channel
up to separation (separation at A_s = separation_ratio * A0, no recovery after it; the
quasi-steady form of the glottal-flow models of Lous et al. 1998, Acta Acustica 84:1135, and
Vilain et al. 2004, J. Sound Vib. 276:475):

    p1 - p(x) = rho Phi^2 / 2 (1 / A(x)^2 - 1 / A1^2) + Phi K(x),
    K(x)      = 12 mu w^2 int_{x1}^{x} A^-3 dx'     (= 12 mu / w int h^-3 dx', A = w h)

and the flow rate solves p1 - p(x_sep) = p1 - p2, a quadratic in Phi:

    Phi = 2 (p1 - p2) / (K_s + sqrt(K_s^2 + 4 a (p1 - p2))),  a = rho/2 (1/A_s^2 - 1/A1^2).

A straight channel (A_s = A1) gives Poiseuille's p1 - p2 = 12 mu L Phi / (w h^3) exactly; as
mu -> 0 it tends to ``consistent``. The integral is the trapezoidal rule on the stations
(second order in the station spacing).
"""

from __future__ import annotations

import numpy as np

from reduced_model.errors import InputError
from reduced_model.flow.base import FlowSettings, Jet, fixed_ratio_exit


def poiseuille_resistance(x: np.ndarray, area: np.ndarray, settings: FlowSettings) -> np.ndarray:
    """K(x) = 12 mu w^2 int_{x1}^{x} A^-3 dx' at every station (Pa s / m^3)."""
    integrand = area ** -3.0
    steps = 0.5 * (integrand[1:] + integrand[:-1]) * np.diff(x)
    return 12 * settings.dynamic_viscosity_pa_s * settings.depth_m**2 * np.concatenate(
        [[0.0], np.cumsum(steps)])


def jet_with_loss(x: np.ndarray, area: np.ndarray, dp_pa: float, settings: FlowSettings,
                  x_sep: float | None, x_jet: float, a_jet: float, model: str,
                  resistance: np.ndarray | None = None) -> Jet:
    """The flow of a jet leaving at ``x_jet`` with area ``a_jet``, Bernoulli plus Poiseuille
    loss (the module's equations), for any separation rule; ``resistance``: K(x) of
    :func:`poiseuille_resistance`, when the caller already has it."""
    if resistance is None:
        resistance = poiseuille_resistance(x, area, settings)
    k_jet = float(np.interp(x_jet, x, resistance))
    a = 0.5 * settings.density_kg_m3 * (1 / a_jet**2 - 1 / area[0] ** 2)
    discriminant = k_jet**2 + 4 * a * dp_pa
    if discriminant < 0 or k_jet + np.sqrt(max(discriminant, 0.0)) <= 0:
        raise InputError(
            f"flow model '{model}': the jet's area {a_jet:.4g} m^2 exceeds the inlet's "
            f"{area[0]:.4g} m^2 by more than the viscous loss can balance at dp = "
            f"{dp_pa:.4g} Pa: no steady flow")
    flow = 2 * dp_pa / (k_jet + np.sqrt(discriminant))
    drop = 0.5 * settings.density_kg_m3 * flow**2 * (1 / area**2 - 1 / area[0] ** 2) \
        + flow * resistance
    return Jet(float(flow), x_sep, drop)


def jet(x: np.ndarray, area: np.ndarray, dp_pa: float, settings: FlowSettings) -> Jet:
    x_sep, x_jet, a_jet = fixed_ratio_exit(x, area, settings.separation_ratio)
    return jet_with_loss(x, area, dp_pa, settings, x_sep, x_jet, a_jet, "viscous")
