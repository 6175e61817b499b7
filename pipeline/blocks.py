"""Structured (mapped) blocking of a channel: columns between x-cuts, rows between division
lines that follow both walls.

Within a column the two walls are graphs of x and every division line sits at a constant
fraction eta of the local gap, y = lower(x) + eta gap(x): the midline (eta = 1/2) splits the
column into a row graded toward the lower wall and one graded toward the upper wall. Where a
wall has a vertical piece that widens the channel downstream (a backward-facing step), the
column after it gets two rows more, on the face: one graded toward the wall below the face and
one toward the face's corner (the shear layer that leaves it); the rows of the column before it
carry on. Any other vertical piece, an overhang or a narrowing step, cannot be blocked this way
and :func:`block_channel` raises :class:`NotBlockable` (the caller falls back to an
unstructured mesh).

Cell counts and progressions are those of level ``small``; every finer level doubles every
count and takes the square root of every progression ratio, so each cell splits in two in
both directions and the refinement ratio is exactly 2 (Celik et al. 2008).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


class NotBlockable(ValueError):
    """A channel whose walls the structured blocking cannot follow."""


@dataclass
class Row:
    """A row of a column between division fractions eta_lo < eta_hi (of the column's local gap
    at its left end for a face row, see Column), with ``cells`` graded by ``ratio`` from its
    bottom (ratio > 1: cells grow upward; < 1: they shrink toward the top)."""

    cells: int
    ratio: float


@dataclass
class Column:
    """x from x0 to x1, its cell edges at level small ``x_nodes`` (x0 and x1 included); each
    of those cells splits into ``x_split`` equal ones (2^level). Rows from the lower wall up,
    division heights y_k(x) = lower(x) + eta_k gap(x)."""

    x0: float
    x1: float
    x_nodes: np.ndarray
    etas: list[float]
    rows: list[Row]
    #: rows (indices) whose left side is a wall: the face of a step at x0
    face_rows: list[int] = field(default_factory=list)
    x_split: int = 1

    @property
    def cells(self) -> int:
        return (len(self.x_nodes) - 1) * self.x_split


def geometric_cells(length: float, first: float, growth: float) -> tuple[int, float]:
    """Fewest cells n of a progression starting at ``first`` with ratio at most ``growth`` that
    fill ``length``, and the ratio q that makes them fill it exactly:
    length = first (q^n - 1) / (q - 1)."""
    if first >= length:
        return 1, 1.0
    n = max(1, math.ceil(math.log(1 + length * (growth - 1) / first) / math.log(growth)))
    if first * n >= length:  # uniform cells already fill it: take uniform
        return n, 1.0
    return n, _filling_ratio(first, n, length, 1.0 + 1e-12, growth)


def _filling_ratio(first: float, n: int, length: float, lo: float, hi: float) -> float:
    """The ratio q in [lo, hi] with first (q^n - 1) / (q - 1) = length (bisection: the sum
    grows with q)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        growth = n * math.log(mid)
        total = math.inf if growth > 700 else first * (mid**n - 1) / (mid - 1)
        lo, hi = (mid, hi) if total < length else (lo, mid)
    return 0.5 * (lo + hi)


def end_sizes_cells(length: float, s0: float, s1: float) -> tuple[int, float]:
    """Cells n and ratio q of a progression from about s0 at x0 to about s1 at x1."""
    if length <= 0:
        raise NotBlockable("a column of zero length")
    s0, s1 = min(s0, 0.5 * length), min(s1, 0.5 * length)
    if abs(s1 - s0) < 1e-9 * length:
        return max(1, round(length / s0)), 1.0
    q = (length - s0) / (length - s1)
    n = max(1, round(1 + math.log(s1 / s0) / math.log(q)))
    # the ratio for this n that keeps s0 and fills the length
    bound = (s1 / s0) ** (1 / max(n - 1, 1))
    lo, hi = (1.0 + 1e-12, 1.5 * bound) if s1 > s0 else (bound / 1.5, 1.0 - 1e-12)
    return n, _filling_ratio(s0, n, length, lo, hi)


def graded_sizes(cuts: list[float], sizes: list[float], ratio: float) -> list[float]:
    """The cell sizes wanted at ``cuts`` lowered where a neighbour's cannot be reached with
    cells growing by at most ``ratio`` a cell: cells from s growing by r over a length L end
    at most at (s + (r − 1) L)/r (their sum s(rⁿ − 1)/(r − 1) = L), applied from left to
    right and back. Where a short column joins sizes far apart (past the in-vitro ring's
    separated zone the gap opens a hundredfold within 9 mm), one progression between them
    would grow at up to 2.4 a cell; the smaller size then governs both ends' neighbourhood."""
    out = list(sizes)
    lengths = np.diff(cuts)
    for k in range(len(out) - 1):
        out[k + 1] = min(out[k + 1], (out[k] + (ratio - 1) * lengths[k]) / ratio)
    for k in range(len(out) - 2, -1, -1):
        out[k] = min(out[k], (out[k + 1] + (ratio - 1) * lengths[k]) / ratio)
    return out


def wall_y(wall: np.ndarray, x: float, side: str) -> float:
    """y of a wall at x; at a vertical piece, its value just before (side 'left') or after."""
    xs = wall[:, 0]
    if side == "left":
        k = int(np.searchsorted(xs, x, side="left"))
        k = min(max(k, 1), len(xs) - 1)
        return float(np.interp(x, xs[: k + 1], wall[: k + 1, 1]))
    k = int(np.searchsorted(xs, x, side="right")) - 1
    k = min(max(k, 0), len(xs) - 2)
    return float(np.interp(x, xs[k:], wall[k:, 1]))


def vertical_pieces(wall: np.ndarray) -> list[tuple[float, float, float]]:
    """(x, y before, y after) of each vertical piece of a wall (consecutive points, same x)."""
    out = []
    for a, b in zip(wall[:-1], wall[1:]):
        if a[0] == b[0]:
            out.append((float(a[0]), float(a[1]), float(b[1])))
    return out


def block_channel(lower: np.ndarray, upper: np.ndarray, cuts: list[float],
                  x_sizes: list[float], first_fraction: float, growth: float) -> list[Column]:
    """Columns between consecutive ``cuts`` (sorted, the domain's ends included), the cells of
    each graded from ``x_sizes`` at its left cut to the next one's; every vertical piece of a
    wall must lie on a cut."""
    for name, wall in (("lower", lower), ("upper", upper)):
        if np.any(np.diff(wall[:, 0]) < 0):
            raise NotBlockable(f"the {name} wall runs back in x")
    steps = {x for x, _, _ in vertical_pieces(lower) + vertical_pieces(upper)}
    for x in steps:
        if not any(abs(x - c) <= 1e-12 for c in cuts):
            raise NotBlockable(f"a vertical piece at x = {x} is not on a cut")
    # half the gap graded from each wall, first cell first_fraction of the gap
    n_half, q_half = geometric_cells(0.5, first_fraction, growth)
    etas = [0.0, 0.5, 1.0]
    rows = [Row(n_half, q_half), Row(n_half, 1 / q_half)]
    columns = []
    for i, (x0, x1) in enumerate(zip(cuts[:-1], cuts[1:])):
        face_rows = []
        if i > 0 and x0 in steps:
            y_lo_l, y_hi_l = wall_y(lower, x0, "left"), wall_y(upper, x0, "left")
            y_lo_r, y_hi_r = wall_y(lower, x0, "right"), wall_y(upper, x0, "right")
            if y_lo_r > y_lo_l + 1e-15 or y_hi_r < y_hi_l - 1e-15:
                raise NotBlockable(f"the channel narrows at a vertical piece at x = {x0} "
                                   "(a forward-facing step)")
            gap_l, gap_r = y_hi_l - y_lo_l, y_hi_r - y_lo_r
            heights = [y_lo_l + e * gap_l for e in etas]
            new_etas, new_rows = [], []
            if y_lo_r < y_lo_l:
                face = y_lo_l - y_lo_r
                n_f, q_f = geometric_cells(0.5 * face, first_fraction * gap_l, growth)
                new_etas += [0.0, 0.5 * face / gap_r]
                new_rows += [Row(n_f, q_f), Row(n_f, 1 / q_f)]
                face_rows += [0, 1]
            new_etas += [(h - y_lo_r) / gap_r for h in heights]
            new_rows += rows
            if y_hi_r > y_hi_l:
                face = y_hi_r - y_hi_l
                n_f, q_f = geometric_cells(0.5 * face, first_fraction * gap_l, growth)
                new_etas += [1.0 - 0.5 * face / gap_r, 1.0]
                face_rows += [len(new_rows), len(new_rows) + 1]
                new_rows += [Row(n_f, q_f), Row(n_f, 1 / q_f)]
            etas = [e for k, e in enumerate(new_etas)
                    if k == 0 or e > new_etas[k - 1] + 1e-12]
            if len(etas) != len(new_rows) + 1:
                raise NotBlockable(f"degenerate rows at the step at x = {x0}")
            rows = new_rows
        nodes = x_nodes(x0, x1, x_sizes[i], x_sizes[i + 1])
        columns.append(Column(x0, x1, nodes, list(etas), list(rows), face_rows))
    return columns


def x_nodes(x0: float, x1: float, s0: float, s1: float) -> np.ndarray:
    """Cell edges along a column at level small: a geometric progression from about s0 at x0
    to about s1 at x1 (smooth spacing: a second difference along a wall then measures the
    field, not the grid)."""
    n, q = end_sizes_cells(x1 - x0, s0, s1)
    nodes = x0 + np.concatenate([[0.0], np.cumsum(s0 * q ** np.arange(n))])
    nodes[-1] = x1
    return nodes


class SmoothWall:
    """A wall polyline read as samples of a smooth wall: y(x) is the monotone cubic (PCHIP,
    Fritsch & Carlson 1980) through its vertices, piece by piece between its vertical pieces,
    so it passes through every vertex, keeps flat and straight stretches straight, never
    overshoots, and has no kinks for a mesh finer than the vertex spacing to resolve."""

    def __init__(self, wall: np.ndarray):
        from scipy.interpolate import PchipInterpolator

        self.wall = wall
        breaks = [0] + [k + 1 for k in range(len(wall) - 1) if wall[k, 0] == wall[k + 1, 0]]
        self.pieces = []
        for a, b in zip(breaks, breaks[1:] + [len(wall)]):
            piece = wall[a:b]
            if len(piece) >= 2:
                self.pieces.append((piece[0, 0], piece[-1, 0], PchipInterpolator(
                    piece[:, 0], piece[:, 1]) if len(piece) > 2 else None, piece))

    def __call__(self, x: float, side: str = "left") -> float:
        for x0, x1, spline, piece in self.pieces:
            inside = x0 < x < x1 or (x == x0 and side == "right") or (x == x1 and side == "left")
            if inside:
                return float(spline(x)) if spline is not None else float(
                    np.interp(x, piece[:, 0], piece[:, 1]))
        return wall_y(self.wall, x, side)


def refine(columns: list[Column], level: int) -> list[Column]:
    """The same blocking at a finer level: every cell of level small split into 2^level in
    each direction (rows: counts x 2^level, ratios ^ (1 / 2^level))."""
    f = 2**level
    return [Column(c.x0, c.x1, c.x_nodes, c.etas,
                   [Row(r.cells * f, r.ratio ** (1 / f)) for r in c.rows], c.face_rows, f)
            for c in columns]
