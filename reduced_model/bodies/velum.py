"""Geometry of the velum and of the airway it faces.

Coordinates: x along the airway in the direction of inspiratory flow (nasopharynx to
oropharynx), y across it; SI units. The rigid pharyngeal wall lies below, the velum above, so
the velum's airway face is its lower surface, run from the palate attachment (x = 0) to the free
tip (uvula). The default outline approximates the seed paper's Figure 2, which gives no
coordinates; each number below says where it comes from.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from reduced_model import defaults
from reduced_model.errors import InputError
from reduced_model.keys import default
from reduced_model.fem.geometry import validate_holes, validate_outline

#: The default outline's shape: declared, with where each number comes from, in
#: reduced_model.keys (``velum.geometry.*``).
DEFAULT_LENGTH_M = default("velum.geometry.length_m")
DEFAULT_ROOT_THICKNESS_M = default("velum.geometry.root_thickness_m")
DEFAULT_TIP_THICKNESS_M = default("velum.geometry.tip_thickness_m")
DEFAULT_THROAT_FRACTION = default("velum.geometry.throat_fraction")
DEFAULT_ROOT_EXTRA_GAP_M = default("velum.geometry.root_extra_gap_m")
DEFAULT_ATTACHED_TOP_FRACTION = default("velum.geometry.attached_top_fraction")
#: Points on the airway face and on each other face (the outline is a polygon).
DEFAULT_FACE_POINTS = 61
DEFAULT_TIP_POINTS = 13
#: The rigid pharyngeal wall runs on past the uvula, so a tip swung downstream still meets it.
DEFAULT_WALL_OVERHANG_M = 20e-3


def wall_crossing(outline: np.ndarray, wall: np.ndarray) -> np.ndarray | None:
    """A point where the wall polyline crosses or touches an outline edge, or where a wall
    vertex lies inside the body (between the face's vertices, where their gaps do not see it),
    or None."""
    from matplotlib.path import Path

    from channel_format.geometry import segments_cross

    outline, wall = np.asarray(outline, float), np.asarray(wall, float)
    scale = float(max(np.ptp(outline, axis=0).max(), np.ptp(wall, axis=0).max()))
    inside = Path(outline).contains_points(wall)
    if inside.any():
        return wall[int(np.argmax(inside))]
    a0, a1 = outline, np.roll(outline, -1, axis=0)
    for w0, w1 in zip(wall[:-1], wall[1:]):
        hit = segments_cross(a0, a1, w0[None, :], w1[None, :], tol=1e-12 * scale**2)
        if hit.any():
            k = int(np.argmax(hit))
            return 0.5 * (a0[k] + a1[k])
    return None


@dataclass(frozen=True)
class VelumGeometry:
    """An outline with its attached edges (clamped to the palate) and its airway-facing edges
    (consecutive, ordered from upstream to downstream), and the rigid wall (polyline from inlet
    to outlet, the fluid above it).

    The same describes any soft body facing the wall (``kind``: ``velum`` or ``ring``, the
    in-vitro set-up's latex ring, :mod:`reduced_model.bodies.ring`): an optional ``hole`` (a
    counter-clockwise polygon, its edges numbered after the outline's) and outer faces that
    see the upstream (``inlet_edges``) or downstream (``outlet_edges``) reservoir's pressure
    instead of the other faces' one, and faces of a cavity at a prescribed pressure
    (``cavity_edges``)."""

    outline: np.ndarray
    attached_edges: tuple[int, ...]
    airway_edges: tuple[int, ...]
    wall: np.ndarray
    hole: np.ndarray | None = None
    inlet_edges: tuple[int, ...] = ()
    outlet_edges: tuple[int, ...] = ()
    cavity_edges: tuple[int, ...] = ()
    kind: str = "velum"

    @property
    def holes(self) -> list[np.ndarray]:
        return [] if self.hole is None else [np.asarray(self.hole, dtype=float)]

    @property
    def n_edges(self) -> int:
        return len(self.outline) + sum(len(h) for h in self.holes)

    def check(self, source: str = "velum") -> "VelumGeometry":
        """Validate: outline (and hole), edge indices, airway edges consecutive and clear of
        the wall."""
        outline = validate_outline(self.outline, name=f"{source}: outline")
        validate_holes(outline, self.holes, name=f"{source}: outline")
        n, n_all = len(outline), self.n_edges
        groups = (("attached_edges", self.attached_edges, n_all),
                  ("airway_edges", self.airway_edges, n),
                  ("inlet_edges", self.inlet_edges, n), ("outlet_edges", self.outlet_edges, n),
                  ("cavity_edges", self.cavity_edges, n_all))
        for name, edges, limit in groups:
            if len(edges) == 0 and name in ("attached_edges", "airway_edges"):
                raise InputError(f"{source}: {name} is empty; name at least one edge")
            bad = [e for e in edges if not 0 <= e < limit]
            if bad:
                raise InputError(f"{source}: {name} {bad} out of range 0..{limit - 1}")
        for k, (name_a, a, _) in enumerate(groups):
            for name_b, b, _ in groups[k + 1:]:
                if set(a) & set(b):
                    raise InputError(f"{source}: an edge cannot be in both {name_a} and "
                                     f"{name_b}")
        for a, b in zip(self.airway_edges[:-1], self.airway_edges[1:]):
            if b != (a + 1) % n:
                raise InputError(f"{source}: airway_edges must be consecutive, got {a} then {b}")
        wall = np.asarray(self.wall, dtype=float)
        if wall.ndim != 2 or wall.shape[1] != 2 or len(wall) < 2 or np.any(np.diff(wall[:, 0]) < 0):
            raise InputError(f"{source}: wall must be >= 2 [x, y] points with x non-decreasing")
        face = self.airway_points()
        if face[0, 0] < wall[0, 0] or face[-1, 0] > wall[-1, 0]:
            raise InputError(f"{source}: the wall must span the airway face in x "
                             f"({face[0, 0]:.4g} to {face[-1, 0]:.4g} m)")
        gap = face[:, 1] - np.interp(face[:, 0], wall[:, 0], wall[:, 1])
        if np.any(gap <= 0):
            k = int(np.argmin(gap))
            raise InputError(
                f"{source}: the velum crosses or touches the pharyngeal wall at t = 0 "
                f"(gap {gap[k] * 1e3:.3g} mm at x = {face[k, 0] * 1e3:.3g} mm): key "
                "'airway.min_gap_m' must be > 0 and key 'airway.wall' below the face")
        crossing = wall_crossing(outline, wall)
        if crossing is not None:
            raise InputError(
                f"{source}: the wall (airway.wall) crosses or touches the body at t = 0 near "
                f"x = {crossing[0] * 1e3:.3g} mm, y = {crossing[1] * 1e3:.3g} mm; the wall "
                "must stay below the airway face everywhere")
        return self

    def airway_points(self) -> np.ndarray:
        """Outline vertices along the airway face, upstream to downstream."""
        n = len(self.outline)
        idx = [self.airway_edges[0]] + [(e + 1) % n for e in self.airway_edges]
        return np.asarray(self.outline)[idx]

    @property
    def min_gap_m(self) -> float:
        face = self.airway_points()
        return float(np.min(face[:, 1] - np.interp(face[:, 0], self.wall[:, 0], self.wall[:, 1])))


def default_velum(min_gap_m: float = defaults.MIN_GAP_M, length_m: float = DEFAULT_LENGTH_M,
                  root_thickness_m: float = DEFAULT_ROOT_THICKNESS_M,
                  tip_thickness_m: float = DEFAULT_TIP_THICKNESS_M,
                  throat_fraction: float = DEFAULT_THROAT_FRACTION,
                  root_extra_gap_m: float = DEFAULT_ROOT_EXTRA_GAP_M,
                  face_points: int = DEFAULT_FACE_POINTS,
                  attached_top_fraction: float = DEFAULT_ATTACHED_TOP_FRACTION,
                  ) -> VelumGeometry:
    """The default velum above a flat pharyngeal wall y = 0.

    Airway face y(x) = min_gap + root_extra_gap ((x - x_t) / x_t)^2 for 0 <= x <= L (a parabola
    with its minimum min_gap at x_t = throat_fraction L), thickness t(x) linear from root to tip,
    a semicircular tip of diameter tip_thickness, the attachment a straight edge at x = 0 and,
    with ``attached_top_fraction`` f > 0, the top (nasal) face over 0 <= x <= f L too (the velum
    continuing the palate rather than hanging from its edge).
    """
    if not min_gap_m > 0:
        raise InputError(f"airway.min_gap_m must be > 0, got {min_gap_m}")
    L, xt = length_m, throat_fraction * length_m
    x = np.linspace(0.0, L, face_points)
    lower = min_gap_m + root_extra_gap_m * ((x - xt) / xt) ** 2
    thickness = root_thickness_m + (tip_thickness_m - root_thickness_m) * x / L
    upper = lower + thickness
    # Tip: semicircle through (L, lower[-1]) and (L, upper[-1]), bulging downstream; its lower
    # quarter belongs to the airway face (it faces the wall and the jet).
    r = 0.5 * (upper[-1] - lower[-1])
    centre = np.array([L, lower[-1] + r])
    angles = np.linspace(-np.pi / 2, np.pi / 2, DEFAULT_TIP_POINTS)[1:-1]
    tip = centre + r * np.column_stack([np.cos(angles), np.sin(angles)])
    lower_tip, upper_tip = tip[angles <= 0], tip[angles > 0]
    face = np.vstack([np.column_stack([x, lower]), lower_tip])
    top = np.vstack([upper_tip, np.column_stack([x, upper])[::-1]])
    outline = np.vstack([face, top])
    n_face_edges = len(face) - 1
    n = len(outline)
    wall = np.array([[0.0, 0.0], [float(face[:, 0].max()) + DEFAULT_WALL_OVERHANG_M, 0.0]])
    top_edges = [i for i in range(len(face), n - 1)
                 if max(outline[i, 0], outline[i + 1, 0]) <= attached_top_fraction * L + 1e-12]
    return VelumGeometry(outline=outline, attached_edges=(*top_edges, n - 1),
                         airway_edges=tuple(range(n_face_edges)), wall=wall).check("default velum")
