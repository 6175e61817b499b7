"""Boundary conditions on outline edges, and the constraint space they define.

Essential conditions (Clamped, Roller, Displacement) are imposed exactly by writing the
displacement as u = T @ u_free + u_prescribed, with T built node by node from the null space of
that node's constraint rows; natural ones (Traction, Pressure) become load vectors.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from reduced_model.errors import InputError

ScalarField = float | Callable[[np.ndarray, np.ndarray], np.ndarray]

#: Roller edges meeting at an angle below this are one smooth surface (a polygon standing in
#: for a curve) and share an averaged normal; at sharper corners both normals hold.
SMOOTH_ROLLER_ANGLE_DEG = 30.0


def evaluate_field(field: ScalarField, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """A constant or a function of (x, y) evaluated on arrays x, y."""
    if callable(field):
        return np.broadcast_to(np.asarray(field(x, y), dtype=float), x.shape)
    return np.full(x.shape, float(field))


def _check_field(value, name: str):
    if callable(value):
        return value
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(
            f"{name} must be a number or a function of (x, y), got {value!r}") from None
    if not np.isfinite(number):
        raise InputError(f"{name} must be finite, got {value!r}")
    return number


@dataclass(frozen=True)
class Clamped:
    """Both displacement components zero."""


@dataclass(frozen=True)
class Roller:
    """Normal displacement zero, tangential free (frictionless support)."""


@dataclass(frozen=True)
class Displacement:
    """Prescribed displacement (ux, uy); each a number or a function of (x, y)."""

    ux: ScalarField = 0.0
    uy: ScalarField = 0.0

    def __post_init__(self):
        _check_field(self.ux, "Displacement.ux")
        _check_field(self.uy, "Displacement.uy")


@dataclass(frozen=True)
class Traction:
    """Surface force per unit area (tx, ty); each a number or a function of (x, y)."""

    tx: ScalarField = 0.0
    ty: ScalarField = 0.0

    def __post_init__(self):
        _check_field(self.tx, "Traction.tx")
        _check_field(self.ty, "Traction.ty")

    def traction(self, x, y, normal):
        """Traction vector (2, ...) at points (x, y); ``normal`` is unused."""
        return np.stack([evaluate_field(self.tx, x, y), evaluate_field(self.ty, x, y)])


@dataclass(frozen=True)
class Pressure:
    """Pressure p pushing along the inward normal: traction = -p n, n the outward normal."""

    p: ScalarField = 0.0

    def __post_init__(self):
        _check_field(self.p, "Pressure.p")

    def traction(self, x, y, normal):
        """Traction vector -p n (2, ...) at points (x, y) with outward normals ``normal``."""
        return -evaluate_field(self.p, x, y) * normal


ESSENTIAL = (Clamped, Roller, Displacement)
NATURAL = (Traction, Pressure)


def normalize_conditions(conditions: Mapping, n_edges: int) -> dict[int, object]:
    """Map each edge index to its condition; keys may be ints or iterables of ints (a range).

    Raises InputError for an index outside 0..n_edges-1, an edge named twice, or a value that
    is not one of Clamped, Roller, Displacement, Traction, Pressure.
    """
    if not isinstance(conditions, Mapping):
        raise InputError("boundary conditions must be a dict {edge index: condition}")
    per_edge: dict[int, object] = {}
    for key, condition in conditions.items():
        if not isinstance(condition, ESSENTIAL + NATURAL):
            raise InputError(
                f"edge {key!r}: {condition!r} is not a boundary condition; use one of "
                "Clamped(), Roller(), Displacement(ux, uy), Traction(tx, ty), Pressure(p)")
        edges = list(key) if isinstance(key, Iterable) and not isinstance(key, str) else [key]
        for edge in edges:
            if isinstance(edge, bool) or not isinstance(edge, (int, np.integer)):
                raise InputError(f"edge index {edge!r} is not an integer")
            if not 0 <= edge < n_edges:
                raise InputError(
                    f"edge index {edge} out of range: this outline has {n_edges} edges, "
                    f"numbered 0 to {n_edges - 1}")
            if int(edge) in per_edge:
                raise InputError(f"edge {edge} is given more than one boundary condition")
            per_edge[int(edge)] = condition
    return per_edge


@dataclass
class Constraints:
    """Admissible displacements u = T @ u_free + prescribed.

    ``T`` is (n_u, n_free) with orthonormal columns per node, ``prescribed`` is (n_u,), and
    ``rows``/``row_points`` hold every constraint direction and where it acts (for the
    rigid-motion check).
    """

    T: sp.csr_matrix
    prescribed: np.ndarray
    rows: np.ndarray
    row_points: np.ndarray

    @property
    def n_free(self) -> int:
        return self.T.shape[1]

    def unheld_rigid_motions(self, length_scale: float) -> list[str]:
        """Names of the rigid motions (translation x, y, rotation) the constraints leave free."""
        if len(self.rows) == 0:
            return ["translation in x", "translation in y", "rotation"]
        centre = self.row_points.mean(axis=0)
        rel = (self.row_points - centre) / length_scale
        modes = np.column_stack([
            self.rows[:, 0], self.rows[:, 1],
            -self.rows[:, 0] * rel[:, 1] + self.rows[:, 1] * rel[:, 0]])
        _, s, vt = np.linalg.svd(modes, full_matrices=True)
        s = np.concatenate([s, np.zeros(3 - len(s))])
        free = vt[s <= 1e-8 * max(s.max(), 1.0)]
        names = []
        for v in free:
            k = int(np.argmax(np.abs(v)))
            names.append(["translation in x", "translation in y", "rotation"][k])
        return names


def build_constraints(site_dofs: np.ndarray, site_points: np.ndarray,
                      site_conditions: dict[int, list[tuple[object, np.ndarray]]],
                      n_u: int) -> Constraints:
    """Constraint space from essential conditions at displacement sites.

    ``site_dofs`` (n_sites, 2) are the x/y dofs of each site (vertex or edge midpoint),
    ``site_points`` their coordinates, ``site_conditions[s]`` the (condition, outward edge
    normal) pairs acting on site ``s``.
    """
    constrained = np.zeros(len(site_dofs), dtype=bool)
    constrained[list(site_conditions)] = True
    free_dofs = site_dofs[~constrained].ravel()
    cols_rows = free_dofs.tolist()
    cols_cols = list(range(len(free_dofs)))
    cols_vals = [1.0] * len(free_dofs)
    col = len(free_dofs)
    prescribed = np.zeros(n_u)
    all_rows, all_points = [], []
    for s in sorted(site_conditions):
        dofs = site_dofs[s]
        rows, values, roller_normals = [], [], []
        x, y = site_points[s]
        for condition, normal in site_conditions[s]:
            if isinstance(condition, Clamped):
                rows += [(1.0, 0.0), (0.0, 1.0)]
                values += [0.0, 0.0]
            elif isinstance(condition, Displacement):
                rows += [(1.0, 0.0), (0.0, 1.0)]
                values += [float(evaluate_field(condition.ux, np.array(x), np.array(y))),
                           float(evaluate_field(condition.uy, np.array(x), np.array(y)))]
            elif isinstance(condition, Roller):
                roller_normals.append(np.asarray(normal, dtype=float))
        if roller_normals:
            normals = np.array(roller_normals)
            cos_min = np.min(normals @ normals.T)
            if cos_min >= np.cos(np.radians(SMOOTH_ROLLER_ANGLE_DEG)):
                mean = normals.sum(axis=0)
                normals = (mean / np.linalg.norm(mean))[None, :]
            rows += [tuple(n) for n in normals]
            values += [0.0] * len(normals)
        rows_arr, values_arr = np.array(rows, dtype=float), np.array(values, dtype=float)
        all_rows.append(rows_arr)
        all_points.append(np.repeat([[x, y]], len(rows_arr), axis=0))
        if all(isinstance(condition, Clamped) for condition, _ in site_conditions[s]):
            continue  # rows (1, 0), (0, 1): no displacement prescribed, no direction free
        particular = np.linalg.lstsq(rows_arr, values_arr, rcond=None)[0]
        prescribed[dofs] = particular
        _, sing, vt = np.linalg.svd(rows_arr)
        rank = int(np.sum(sing > 1e-10))
        for direction in vt[rank:]:
            cols_rows += [dofs[0], dofs[1]]
            cols_cols += [col, col]
            cols_vals += [direction[0], direction[1]]
            col += 1
    T = sp.csr_matrix((cols_vals, (cols_rows, cols_cols)), shape=(n_u, col))
    rows = np.concatenate(all_rows) if all_rows else np.zeros((0, 2))
    points = np.concatenate(all_points) if all_points else np.zeros((0, 2))
    return Constraints(T=T, prescribed=prescribed, rows=rows, row_points=points)
