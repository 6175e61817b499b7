"""Closed-form plane-strain elasticity solutions that verify :class:`ElasticBody`.

Plane strain follows from plane stress by E -> E / (1 - nu^2), nu -> nu / (1 - nu)
(Timoshenko & Goodier, Theory of Elasticity, 3rd ed., 1970, sec. 16).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def plane_strain_to_plane_stress(youngs_modulus: float,
                                 poisson_ratio: float) -> tuple[float, float]:
    """(E', nu') for which the plane-stress formulas give the plane-strain answer."""
    return youngs_modulus / (1 - poisson_ratio**2), poisson_ratio / (1 - poisson_ratio)


@dataclass(frozen=True)
class TimoshenkoCantilever:
    """Cantilever 0 <= x <= L, -D/2 <= y <= D/2, unit thickness, end load P (+y) at x = L
    distributed parabolically; exact solution of Timoshenko & Goodier (1970, sec. 21) as used
    by Augarde & Deeks (2008, Finite Elem. Anal. Des. 44:595), in plane strain.

    The exact displacement is prescribed at x = 0 and the exact shear traction at x = L.
    """

    length: float
    depth: float
    load: float
    youngs_modulus: float
    poisson_ratio: float

    @property
    def outline(self) -> np.ndarray:
        """Edges: 0 bottom, 1 loaded end (x = L), 2 top, 3 fixed end (x = 0)."""
        L, h = self.length, self.depth / 2
        return np.array([[0.0, -h], [L, -h], [L, h], [0.0, h]])

    @property
    def second_moment(self) -> float:
        return self.depth**3 / 12.0

    def displacement(self, x, y) -> np.ndarray:
        """(u_x, u_y) of shape (2, ...)."""
        E, nu = plane_strain_to_plane_stress(self.youngs_modulus, self.poisson_ratio)
        P, L, D, I = self.load, self.length, self.depth, self.second_moment
        ux = -P * y / (6 * E * I) * ((6 * L - 3 * x) * x + (2 + nu) * (y**2 - D**2 / 4))
        uy = P / (6 * E * I) * (3 * nu * y**2 * (L - x) + (4 + 5 * nu) * D**2 * x / 4
                                + (3 * L - x) * x**2)
        return np.stack([ux, uy])

    def end_shear(self, x, y):
        """Shear traction t_y on the end x = L: P/(2I) (D^2/4 - y^2), total P."""
        return self.load / (2 * self.second_moment) * (self.depth**2 / 4 - y**2)


@dataclass(frozen=True)
class ThickCylinder:
    """Lamé's thick cylinder a <= r <= b under internal pressure p, plane strain:
    u_r = (1+nu) a^2 p / (E (b^2 - a^2)) ((1 - 2 nu) r + b^2 / r)
    (Timoshenko & Goodier 1970, sec. 28). A quarter with symmetry rollers on the axes."""

    inner_radius: float
    outer_radius: float
    pressure: float
    youngs_modulus: float
    poisson_ratio: float

    def radial_displacement(self, r):
        a, b, p = self.inner_radius, self.outer_radius, self.pressure
        E, nu = self.youngs_modulus, self.poisson_ratio
        return (1 + nu) * a**2 * p / (E * (b**2 - a**2)) * ((1 - 2 * nu) * r + b**2 / r)

    def quarter_outline(self, segments: int) -> tuple[np.ndarray, dict[str, list[int]]]:
        """Polygon of the quarter ring with ``segments`` edges per arc, and its edge groups:
        ``x_axis`` (y = 0), ``outer``, ``y_axis`` (x = 0), ``inner``."""
        theta = np.linspace(0.0, np.pi / 2, segments + 1)
        outer = self.outer_radius * np.column_stack([np.cos(theta), np.sin(theta)])
        inner = self.inner_radius * np.column_stack([np.cos(theta), np.sin(theta)])[::-1]
        outline = np.vstack([outer, inner])
        n = segments
        groups = {"x_axis": [2 * n + 1], "outer": list(range(0, n)), "y_axis": [n],
                  "inner": list(range(n + 1, 2 * n + 1))}
        return outline, groups
