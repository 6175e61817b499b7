"""Quasi-steady Bernoulli flow through a 2D channel, separating at a ratio of the minimum area.

The reduced flow theory of Payan, Pelorson & Perrier (seed paper, eqs. 1-4), after Pelorson et
al. (1994, J. Acoust. Soc. Am. 96:3416): incompressible, inviscid and quasi-steady up to the
point where the area first reaches ``separation_ratio`` * A0 downstream of the minimum A0; a free
jet with no pressure recovery after it:

    Phi  = A_s sqrt(2 (p1 - p2) / rho),   A_s = separation_ratio * A0
    p(x) = p1 + rho Phi^2 / 2 (1 / A1^2 - 1 / A(x)^2)   upstream of separation, p2 downstream

with A(x) = depth * gap(x) and A1 the inlet area. The flow runs from the first to the last
point when p1 > p2 and the other way (expiration) when p1 < p2.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from reduced_model import defaults
from reduced_model.errors import InputError



@dataclass(frozen=True)
class ChannelFlow:
    """Answer of the reduced flow model for one rigid channel.

    Stations ``x_m`` are the union of both walls' abscissae (inlet to outlet); ``gap_m`` and
    ``pressure_pa`` are given there; ``lower_pressure_pa``/``upper_pressure_pa`` at each wall's
    own points. ``x_sep_m`` is None when the area never reaches the separation ratio (the jet
    then leaves at the outlet). Forces are per wall, over the depth, in newtons (x, y).
    """

    flow_m3s: float
    dp_pa: float
    p_inlet_pa: float
    area_min_m2: float
    x_min_m: float
    x_sep_m: float | None
    closed: bool
    x_m: np.ndarray
    gap_m: np.ndarray
    pressure_pa: np.ndarray
    lower_pressure_pa: np.ndarray
    upper_pressure_pa: np.ndarray
    lower_force_n: np.ndarray
    upper_force_n: np.ndarray

    @property
    def downstream_pressure_pa(self) -> float:
        """p2: the outlet's pressure in inspiration (dp >= 0), the inlet's in expiration."""
        return self.p_inlet_pa - self.dp_pa if self.dp_pa >= 0 else self.p_inlet_pa

    def pressure_at(self, x) -> np.ndarray:
        """p at abscissae x: interpolated between stations upstream of separation, p2 after."""
        x = np.asarray(x, dtype=float)
        p = np.interp(x, self.x_m, self.pressure_pa)
        if self.x_sep_m is not None:
            past = x > self.x_sep_m if self.dp_pa >= 0 else x < self.x_sep_m
            p = np.where(past, self.downstream_pressure_pa, p)
        return p

    def summary(self) -> dict:
        """Scalars as plain Python numbers (for JSON/YAML)."""
        return {"flow_m3s": float(self.flow_m3s), "dp_pa": float(self.dp_pa),
                "area_min_m2": float(self.area_min_m2), "x_min_m": float(self.x_min_m),
                "x_sep_m": None if self.x_sep_m is None else float(self.x_sep_m),
                "closed": bool(self.closed),
                "lower_force_n": [float(v) for v in self.lower_force_n],
                "upper_force_n": [float(v) for v in self.upper_force_n]}


def _wall(points, name: str) -> np.ndarray:
    wall = np.asarray(points, dtype=float)
    if wall.ndim != 2 or wall.shape[1] != 2 or len(wall) < 2:
        raise InputError(
            f"{name} wall: expected at least two [x, y] points, got shape {wall.shape}")
    if not np.all(np.isfinite(wall)):
        raise InputError(f"{name} wall: contains NaN or infinite coordinates")
    if np.any(np.diff(wall[:, 0]) < 0):
        k = int(np.flatnonzero(np.diff(wall[:, 0]) < 0)[0])
        raise InputError(
            f"{name} wall: x must not decrease from inlet to outlet (point {k + 1} goes back); "
            "the reduced model needs the gap as a function of x")
    return wall


def wall_height(wall: np.ndarray, x: np.ndarray) -> np.ndarray:
    """y of a polyline at abscissae x; at a vertical step, the value after the step."""
    return np.interp(x, wall[:, 0], wall[:, 1])


def channel_gap(lower, upper) -> tuple[np.ndarray, np.ndarray]:
    """(x, gap) on the union of both walls' abscissae, clipped to where both walls exist."""
    lower, upper = _wall(lower, "lower"), _wall(upper, "upper")
    x0, x1 = max(lower[0, 0], upper[0, 0]), min(lower[-1, 0], upper[-1, 0])
    if x1 <= x0:
        raise InputError("lower and upper walls do not overlap in x")
    x = np.unique(np.concatenate([lower[:, 0], upper[:, 0]]))
    x = x[(x >= x0) & (x <= x1)]
    return x, wall_height(upper, x) - wall_height(lower, x)


def _separation(x, area, i_min, area_sep):
    """First abscissa after the minimum where the area reaches area_sep (linear between
    stations), or None."""
    after = np.flatnonzero(area[i_min:] >= area_sep)
    if after.size == 0:
        return None
    j = i_min + int(after[0])
    if j == i_min:
        return float(x[j])
    a0, a1 = area[j - 1], area[j]
    s = (area_sep - a0) / (a1 - a0) if a1 != a0 else 0.0
    return float(x[j - 1] + s * (x[j] - x[j - 1]))


def _wall_force(wall, pressure, depth):
    """Sum over segments of depth * p_mean * (ty, -tx): the force of a pressure (given at the
    wall's points) on a wall whose fluid lies to the left of the inlet-to-outlet tangent."""
    seg = np.diff(wall, axis=0)
    p_mid = 0.5 * (pressure[1:] + pressure[:-1])
    normal_times_length = np.column_stack([seg[:, 1], -seg[:, 0]])
    return depth * (p_mid[:, None] * normal_times_length).sum(axis=0)


def flow_on_stations(x: np.ndarray, gap: np.ndarray, dp_pa: float, p_inlet_pa: float,
                     depth_m: float, density_kg_m3: float, separation_ratio: float,
                     closed_gap_m: float = 0.0, upstream_area_term: bool = True) -> ChannelFlow:
    """The model on stations x (increasing) with gaps ``gap`` >= 0, unchecked; wall pressures
    and forces left empty (:func:`bernoulli_flow` adds them). ``upstream_area_term=False``
    drops the 1/A1^2 of eq. 4 (the A1 >> A0 limit), for checks that must notice it gone."""
    forward = dp_pa >= 0
    order = slice(None) if forward else slice(None, None, -1)
    xs, area = x[order], depth_m * gap[order]
    p1 = p_inlet_pa if forward else p_inlet_pa - dp_pa  # the upstream end's pressure
    p2 = p1 - abs(dp_pa)
    i_min = int(np.argmin(area))
    a_min, a_in = float(area[i_min]), float(area[0])
    closed = a_min <= depth_m * closed_gap_m
    if closed or dp_pa == 0:
        flow = 0.0
        x_sep = float(xs[i_min]) if closed else None
        pressure = np.full(len(xs), p1)
        if closed:
            pressure[i_min + 1:] = p2
    else:
        a_sep = separation_ratio * a_min
        flow = a_sep * np.sqrt(2 * abs(dp_pa) / density_kg_m3)
        x_sep = _separation(xs, area, i_min, a_sep)
        with np.errstate(divide="ignore"):
            inlet_term = 1 / a_in**2 if upstream_area_term else 0.0
            pressure = p1 + 0.5 * density_kg_m3 * flow**2 * (inlet_term - 1 / area**2)
        if x_sep is not None:
            past = (xs > x_sep) if forward else (xs < x_sep)
            pressure = np.where(past, p2, pressure)
    return ChannelFlow(
        flow_m3s=float(flow if forward else -flow), dp_pa=float(dp_pa),
        p_inlet_pa=float(p_inlet_pa), area_min_m2=a_min, x_min_m=float(xs[i_min]), x_sep_m=x_sep,
        closed=bool(closed), x_m=xs[order], gap_m=gap, pressure_pa=pressure[order],
        lower_pressure_pa=np.empty(0), upper_pressure_pa=np.empty(0),
        lower_force_n=np.zeros(2), upper_force_n=np.zeros(2))


def bernoulli_flow(lower, upper, dp_pa: float, p_inlet_pa: float = 0.0,
                   depth_m: float = defaults.DEPTH_M,
                   density_kg_m3: float = defaults.AIR_DENSITY_KG_M3,
                   separation_ratio: float = defaults.SEPARATION_RATIO,
                   closed_gap_m: float = 0.0, upstream_area_term: bool = True) -> ChannelFlow:
    """Reduced flow through the rigid channel between ``lower`` and ``upper`` (polylines from
    inlet to outlet, x non-decreasing) under ``dp_pa`` = p(inlet) - p(outlet).

    ``closed_gap_m``: a minimum gap at or below it closes the channel (no flow, p1 upstream of
    the closure, p2 after it). Forces are those the fluid exerts on each wall.
    """
    if not separation_ratio >= 1.0:
        raise InputError(f"separation_ratio must be >= 1, got {separation_ratio}")
    if not (depth_m > 0 and density_kg_m3 > 0):
        raise InputError("depth_m and density_kg_m3 must be > 0")
    lower, upper = _wall(lower, "lower"), _wall(upper, "upper")
    x, gap = channel_gap(lower, upper)
    if np.any(gap < 0):
        raise InputError(f"walls cross: negative gap {gap.min():.3g} m at x = "
                         f"{x[np.argmin(gap)]:.4g} m")
    flow_result = flow_on_stations(x, gap, dp_pa, p_inlet_pa, depth_m, density_kg_m3,
                                   separation_ratio, closed_gap_m, upstream_area_term)
    p_lower, p_upper = flow_result.pressure_at(lower[:, 0]), flow_result.pressure_at(upper[:, 0])
    # Fluid lies above the lower wall and below the upper one: its force on the lower wall is
    # p (ty, -tx) per unit length of the inlet-to-outlet tangent, on the upper wall -p (ty, -tx).
    return replace(flow_result, lower_pressure_pa=p_lower, upper_pressure_pa=p_upper,
                   lower_force_n=_wall_force(lower, p_lower, depth_m),
                   upper_force_n=-_wall_force(upper, p_upper, depth_m))
