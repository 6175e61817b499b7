"""Fully developed laminar flow in a rectangular duct: the exact series solution.

A duct of gap ``h`` (y from 0 to h) and depth ``w`` (z from 0 to w), driven by the pressure
gradient G = -dp/dx, solves mu (u_yy + u_zz) = -G with u = 0 on its four walls. Expanded in
the sines across the gap (White, Viscous Fluid Flow, 3rd ed., eq. 3-48; Shah & London 1978,
ch. VII):

    u(y, z) = (4 G h^2 / (mu pi^3)) sum_{n odd} sin(n pi y / h) / n^3
              * [1 - cosh(n pi (z - w/2) / h) / cosh(n pi w / (2 h))]

    Q = (G h^3 w / (12 mu)) [1 - (192 h / (pi^5 w)) sum_{n odd} tanh(n pi w / (2 h)) / n^5]

The bracket is the duct's flow over that of the plane channel of the same gap and depth
(:func:`plane_fraction`): 1 - 0.630 h / w as w / h grows (the side walls' share), 0.4217 for
the square duct (f Re = 56.91 on the hydraulic diameter, Shah & London table 35).
"""

from __future__ import annotations

import numpy as np

#: Terms of the series: the flow rate's converges as n^-5 (error below 1e-15 at 200 terms),
#: the velocity's as n^-3.
TERMS = 200


def _odd(terms: int = TERMS) -> np.ndarray:
    return np.arange(1, 2 * terms, 2, dtype=float)


def plane_fraction(gap_m: float, depth_m: float, terms: int = TERMS) -> float:
    """Q_duct / Q_plane = 1 - (192 h / (pi^5 w)) sum_{n odd} tanh(n pi w / (2 h)) / n^5,
    the same for either side taken as the gap (the duct is symmetric in its two sides)."""
    h, w = sorted((float(gap_m), float(depth_m)))
    n = _odd(terms)
    return float(1.0 - 192.0 * h / (np.pi**5 * w) * np.sum(np.tanh(n * np.pi * w / (2 * h))
                                                           / n**5))


def flow_rate_m3s(gap_m: float, depth_m: float, gradient_pa_m: float, mu_pa_s: float) -> float:
    """Q of the duct under G = -dp/dx: the plane channel's G h^3 w / (12 mu) times
    :func:`plane_fraction`."""
    return (gradient_pa_m * gap_m**3 * depth_m / (12.0 * mu_pa_s)
            * plane_fraction(gap_m, depth_m))


def pressure_gradient_pa_m(gap_m: float, depth_m: float, flow_rate: float,
                           mu_pa_s: float) -> float:
    """G = -dp/dx that drives ``flow_rate`` (m^3/s) through the duct: the inverse of
    :func:`flow_rate_m3s` (Q is linear in G)."""
    return flow_rate / flow_rate_m3s(gap_m, depth_m, 1.0, mu_pa_s)


def velocity(y_m, z_m, gap_m: float, depth_m: float, gradient_pa_m: float, mu_pa_s: float,
             terms: int = TERMS) -> np.ndarray:
    """u(y, z) of the series above (y across the gap from one wall, z across the depth from
    one side wall), broadcast over ``y_m`` and ``z_m``."""
    y, z = np.broadcast_arrays(np.asarray(y_m, float), np.asarray(z_m, float))
    h, w = float(gap_m), float(depth_m)
    n = _odd(terms).reshape((-1,) + (1,) * y.ndim)
    # cosh(a) / cosh(b) as exp(|a| - b) (1 + e^-2|a|) / (1 + e^-2b): no overflow for long sides
    a = np.abs(n * np.pi * (z - 0.5 * w) / h)
    b = n * np.pi * w / (2 * h)
    ratio = np.exp(a - b) * (1 + np.exp(-2 * a)) / (1 + np.exp(-2 * b))
    series = np.sum(np.sin(n * np.pi * y / h) / n**3 * (1 - ratio), axis=0)
    return 4.0 * gradient_pa_m * h**2 / (mu_pa_s * np.pi**3) * series
