"""The rigid channel every flow model works on: walls, gap on stations, separation crossing and
the force of a pressure on a wall."""

from __future__ import annotations

import numpy as np

from reduced_model.errors import InputError


def check_wall(points, name: str) -> np.ndarray:
    """A wall as an (N, 2) array of finite points with x non-decreasing; InputError otherwise."""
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
    lower, upper = check_wall(lower, "lower"), check_wall(upper, "upper")
    x0, x1 = max(lower[0, 0], upper[0, 0]), min(lower[-1, 0], upper[-1, 0])
    if x1 <= x0:
        raise InputError("lower and upper walls do not overlap in x")
    x = np.unique(np.concatenate([lower[:, 0], upper[:, 0]]))
    x = x[(x >= x0) & (x <= x1)]
    return x, wall_height(upper, x) - wall_height(lower, x)


def first_crossing(x: np.ndarray, value: np.ndarray, start: int, level: float,
                   falling: bool = False) -> float | None:
    """First abscissa at or after station ``start`` where ``value`` reaches ``level`` (rises to
    it, or falls to it when ``falling``), linear between stations; None if it never does."""
    v = -np.asarray(value) if falling else np.asarray(value)
    target = -level if falling else level
    after = np.flatnonzero(v[start:] >= target)
    if after.size == 0:
        return None
    j = start + int(after[0])
    if j == start:
        return float(x[j])
    a0, a1 = v[j - 1], v[j]
    s = (target - a0) / (a1 - a0) if a1 != a0 else 0.0
    return float(x[j - 1] + s * (x[j] - x[j - 1]))


def wall_force(wall: np.ndarray, pressure: np.ndarray, depth_m: float) -> np.ndarray:
    """Sum over segments of depth * p_mean * (ty, -tx): the force of a pressure (given at the
    wall's points) on a wall whose fluid lies to the left of the inlet-to-outlet tangent."""
    seg = np.diff(wall, axis=0)
    p_mid = 0.5 * (pressure[1:] + pressure[:-1])
    normal_times_length = np.column_stack([seg[:, 1], -seg[:, 0]])
    return depth_m * (p_mid[:, None] * normal_times_length).sum(axis=0)
