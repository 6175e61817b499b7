"""The seed paper's in-vitro set-up (sec. 6, Figs. 6-7): a water-filled latex tube, standing
for the back of the tongue, facing a rigid wall, air driven through the gap between them.

Its 2D model is the tube's cross-section: a thin latex ring of outer radius R and thickness t,
its centre at R + gap above the flat wall y = 0, x along the flow. The water is a reservoir at
a prescribed pressure (the ring's cavity carries ``internal_pressure_pa`` whatever its volume:
the water's mass and any change of its volume are not modelled). The ring is held along an arc
of its top (half-angle ``attached_half_angle_deg`` about the vertical): the 2D section has no
other way to be held (the real tube is glued at its ends; that support, and the tube's bending
along its axis, are outside a plane-strain model). The outer faces: the arc from the
attachment round the upstream side down to the leftmost point sees the upstream reservoir
(``inlet_edges``), the lower half the channel's reduced flow (``airway_edges``, leftmost to
rightmost point), the arc up the downstream side the downstream reservoir (``outlet_edges``).
Pressures are relative to the downstream one (atmospheric in the set-up).

Defaults (:data:`DEFAULTS`) are declared in :mod:`reduced_model.keys`; docs/invitro.md says
where each comes from.
"""

from __future__ import annotations

import numpy as np

from reduced_model.errors import InputError
from reduced_model.keys import section_defaults
from reduced_model.bodies.velum import VelumGeometry

#: The water in the ring: a sealed, incompressible volume (its pressure at rest
#: ``internal_pressure_pa``, then whatever holds the cavity's area), or a reservoir holding the
#: pressure whatever the volume.
WATER_MODELS = ("enclosed", "reservoir")

#: The ring's defaults, declared with their sources in reduced_model.keys (``ring.*``).
DEFAULTS = section_defaults("ring")

#: The gap between the inflated ring at rest and the wall (the set-up's constriction height).
DEFAULT_GAP_M = 0.25e-3

#: The rigid wall reaches this many radii upstream and downstream of the ring's centre: the
#: channel's inlet and outlet lie at the ring's leftmost and rightmost points, and a ring
#: pushed downstream still meets the wall.
WALL_REACH_RADII = (3.0, 5.0)


def _arc(radius: float, start_deg: float, stop_deg: float, spacing: float) -> np.ndarray:
    """Points on a circle about the origin from start to stop (counter-clockwise), the stop
    left out, at most ``spacing`` apart, an even number of segments (a vertex mid-arc: the
    ring's lowest point is one)."""
    count = max(2, int(np.ceil(np.deg2rad(stop_deg - start_deg) * radius / spacing)))
    count += count % 2
    angles = np.deg2rad(np.linspace(start_deg, stop_deg, count + 1)[:-1])
    return radius * np.column_stack([np.cos(angles), np.sin(angles)])


def latex_ring(radius_m: float = DEFAULTS["radius_m"],
               thickness_m: float = DEFAULTS["thickness_m"], min_gap_m: float = DEFAULT_GAP_M,
               attached_half_angle_deg: float = DEFAULTS["attached_half_angle_deg"],
               mesh_size_m: float = DEFAULTS["mesh_size_m"]) -> VelumGeometry:
    """The ring above the wall y = 0 (module docstring), its polygons' edges no longer than
    ``mesh_size_m`` (so that every edge is one element facet)."""
    if not 0 < thickness_m < radius_m:
        raise InputError(f"ring.thickness_m: {thickness_m} m must lie in (0, ring.radius_m = "
                         f"{radius_m} m): a ring's wall is thinner than its radius")
    if not min_gap_m > 0:
        raise InputError(f"airway.min_gap_m must be > 0, got {min_gap_m}")
    alpha = float(attached_half_angle_deg)
    if not 0 < alpha < 90:
        raise InputError(f"ring.attached_half_angle_deg: {alpha} must lie in (0, 90)")
    top, h = 90.0, float(mesh_size_m)
    arcs = [_arc(radius_m, top + alpha, 180.0, h), _arc(radius_m, 180.0, 360.0, h),
            _arc(radius_m, 360.0, 360.0 + top - alpha, h),
            _arc(radius_m, 360.0 + top - alpha, 360.0 + top + alpha, h)]
    sizes = np.cumsum([0, *(len(a) for a in arcs)])
    centre = np.array([0.0, min_gap_m + radius_m])
    outline = np.vstack(arcs) + centre
    hole = _arc(radius_m - thickness_m, top, top + 360.0, h) + centre
    n = len(outline)
    reach = np.array(WALL_REACH_RADII) * radius_m
    wall = np.array([[-reach[0], 0.0], [reach[1], 0.0]])
    return VelumGeometry(outline=outline, hole=hole, wall=wall, kind="ring",
                         inlet_edges=tuple(range(sizes[0], sizes[1])),
                         airway_edges=tuple(range(sizes[1], sizes[2])),
                         outlet_edges=tuple(range(sizes[2], sizes[3])),
                         attached_edges=tuple(range(sizes[3], sizes[4])),
                         cavity_edges=tuple(range(n, n + len(hole))))


def quarter_ring(radius_m: float, thickness_m: float, mesh_size_m: float) -> tuple:
    """The quarter x, y >= 0 of a free ring about the origin (for its closed forms: held by
    symmetry, a roller on each cut): (outline, outer-arc edges, inner-arc edges, cut on
    y = 0, cut on x = 0)."""
    outer = _arc(radius_m, 0.0, 90.0, mesh_size_m)
    inner = _arc(radius_m - thickness_m, 0.0, 90.0, mesh_size_m)
    outline = np.vstack([outer, [[0.0, radius_m]], [[0.0, radius_m - thickness_m]],
                         inner[::-1]])
    n_out = len(outer)
    return (outline, tuple(range(n_out)), tuple(range(n_out + 1, n_out + 1 + len(inner))),
            len(outline) - 1, n_out)


# -- closed forms of the inflated thin ring ----------------------------------------------------
def bending_stiffness(youngs_modulus_pa: float, poisson_ratio: float, thickness_m: float):
    """Plane-strain plate bending stiffness D = E t^3 / (12 (1 - nu^2)) (N m)."""
    return youngs_modulus_pa * thickness_m**3 / (12 * (1 - poisson_ratio**2))


def buckling_pressure_pa(youngs_modulus_pa: float, poisson_ratio: float, thickness_m: float,
                         radius_m: float) -> float:
    """External pressure at which a free thin ring buckles, 3 D / r^3 (r its mid-surface
    radius; Timoshenko & Gere, Theory of Elastic Stability, 2nd ed., sec. 7.3, plane strain)."""
    r = radius_m - thickness_m / 2
    return 3 * bending_stiffness(youngs_modulus_pa, poisson_ratio, thickness_m) / r**3


def thin_ring_stretch(pressure_pa: float, youngs_modulus_pa: float, poisson_ratio: float,
                      thickness_m: float, radius_m: float, material: str) -> float:
    """Hoop stretch of the mid-surface of a thin ring (outer radius ``radius_m``) inflated by
    ``pressure_pa`` in plane strain: the membrane balance sigma t = p r on the deformed
    mid-surface (radius lambda r0, thickness lambda_r t0), the radial stress neglected
    (thin wall: O((t/r)^2) from the thick-walled solution).

    Linear: lambda - 1 = p r0 (1 - nu^2) / (E t0). Neo-Hookean (W = mu/2 (I1 - 3) - mu ln J +
    lam/2 (ln J)^2): sigma = (mu (b - I) + lam ln J I) / J with sigma_rr = 0 fixing lambda_r,
    solved for lambda by scipy's brentq."""
    from scipy.optimize import brentq

    from reduced_model.fem.body import plane_strain_lame

    r0, t0 = radius_m - thickness_m / 2, thickness_m
    if material == "linear":
        return 1 + pressure_pa * r0 * (1 - poisson_ratio**2) / (youngs_modulus_pa * t0)
    lam, mu = plane_strain_lame(youngs_modulus_pa, poisson_ratio)

    def radial_stretch(stretch):
        return brentq(lambda s: mu * (s**2 - 1) + lam * np.log(s * stretch), 1e-3, 10.0)

    def balance(stretch):
        s = radial_stretch(stretch)
        j = s * stretch
        hoop = (mu * (stretch**2 - 1) + lam * np.log(j)) / j
        return hoop * s * t0 - pressure_pa * stretch * r0

    return brentq(balance, 1.0, 3.0)
