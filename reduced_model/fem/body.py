"""An elastic, plane-strain body on a polygonal outline: Taylor-Hood P2-P1 u-p elements.

The material is linear (small strain) or neo-Hookean (finite strain, total-Lagrangian,
:mod:`reduced_model.fem.hyperelastic`). Stiffness, mass, damping, internal-force and load
operators are exposed for the time integration of the coupled model;
:meth:`ElasticBody.solve_static` solves the static equilibrium under boundary conditions
(K [u; p] = f, or Newton's method over load steps: :mod:`reduced_model.fem.static`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTriP1, ElementTriP2, ElementVector, FacetBasis
from skfem.assembly import Dofs

from reduced_model import defaults
from reduced_model.errors import InputError
from reduced_model.fem.affine_forms import unit_operators as affine_unit_operators
from reduced_model.fem import modes, static
from reduced_model.fem.boundary import (ESSENTIAL, NATURAL, Constraints, build_constraints,
                                        normalize_conditions)
from reduced_model.fem.hyperelastic import MATERIALS, NeoHookeanOperators
from reduced_model.fem.edge_load import EdgeLoad
from reduced_model.fem.mesh import (SHAPE_MEMORY, PolygonShape, ShapeMemory,
                                    edge_boundary_name, polygon_shape, shape_mesh)
from reduced_model.fem.mesh import forget_shapes as forget_meshes
from reduced_model.fem.probes import PointLocator
from reduced_model.fem.solution import Solution
from reduced_model.fem.geometry import outward_normals, validate_holes, validate_outline

#: Quadrature order: exact for the P2 x P2 mass and the P2 x P1 divergence on straight triangles.
INTORDER = 4

#: Taylor-Hood: P2 displacements, P1 pressures.
DISPLACEMENT_ELEMENT = ElementVector(ElementTriP2())
PRESSURE_ELEMENT = ElementTriP1()

#: |lambda| / mu below which the mixed form takes its nu -> 0 limit (see stiffness_matrix).
LAMBDA_FLOOR = 1e-12

#: Default Rayleigh damping (reduced_model.defaults, where its source is given).
DEFAULT_DAMPING_RATIO = defaults.DAMPING_RATIO
DEFAULT_DAMPING_FREQUENCIES_HZ = defaults.DAMPING_FREQUENCIES_HZ


def plane_strain_lame(youngs_modulus: float, poisson_ratio: float) -> tuple[float, float]:
    """(lambda, mu) of an isotropic solid: lambda = E nu / ((1+nu)(1-2nu)), mu = E / (2(1+nu))."""
    lam = youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio))
    return lam, youngs_modulus / (2 * (1 + poisson_ratio))


def rayleigh_coefficients(damping_ratio: float, f1_hz: float, f2_hz: float) -> tuple[float, float]:
    """(alpha, beta) of D = alpha M + beta K giving ``damping_ratio`` at f1 and f2.

    zeta(omega) = alpha / (2 omega) + beta omega / 2 (Chopra, Dynamics of Structures, 11.4).
    """
    w1, w2 = 2 * np.pi * f1_hz, 2 * np.pi * f2_hz
    return 2 * damping_ratio * w1 * w2 / (w1 + w2), 2 * damping_ratio / (w1 + w2)


@dataclass(frozen=True)
class UnitOperators:
    """The material-free operators of a shape's mesh, assembled once in its own frame
    (:func:`reduced_model.fem.mesh.polygon_shape`; a translate of the body has the same
    ones): ``shear`` a(u, v) = int 2 eps(u):eps(v) (mu = 1), ``divergence`` b(u, q) = int q
    div u, ``pressure_mass`` c(p, q) = int p q and ``mass`` [[int u.v, 0], [0, 0]] (rho = 1),
    every one read-only."""

    shear: sp.csr_matrix
    divergence: sp.csr_matrix
    pressure_mass: sp.csr_matrix
    mass: sp.csr_matrix


_UNIT_OPERATORS = ShapeMemory()


def _read_only(matrix) -> sp.csr_matrix:
    matrix = sp.csr_matrix(matrix)
    for array in (matrix.data, matrix.indices, matrix.indptr):
        array.flags.writeable = False
    return matrix


def unit_operators(shape: PolygonShape) -> UnitOperators:
    """:class:`UnitOperators` of ``shape``'s mesh, kept for the process's last
    :data:`~reduced_model.fem.mesh.SHAPE_MEMORY` shapes (a sweep over stiffness,
    compressibility and gap assembles its velum once)."""
    return _UNIT_OPERATORS.get(shape, lambda: _assembled_unit_operators(shape))


def _assembled_unit_operators(shape: PolygonShape) -> UnitOperators:
    """The shape's unit operators, integrated in closed form on its straight triangles
    (:func:`reduced_model.fem.affine_forms.unit_operators`; scikit-fem's quadrature of the
    vector forms in reduced_model.fem.forms is their reference, to round-off:
    tests/test_shape_memory.py)."""
    shear, divergence, pressure_mass, mass = affine_unit_operators(shape_mesh(shape))
    return UnitOperators(shear=_read_only(shear), divergence=_read_only(divergence),
                         pressure_mass=_read_only(pressure_mass), mass=_read_only(mass))


#: Each shape's edge sets' vertex runs (:meth:`ElasticBody.edge_nodes`) and quadrature
#: operators (:meth:`ElasticBody.edge_load`), a few edge sets per shape.
_EDGE_VERTICES = ShapeMemory(size=4 * SHAPE_MEMORY)
_EDGE_LOADS = ShapeMemory(size=4 * SHAPE_MEMORY)


def _edge_vertex_runs(shape: PolygonShape, edges: list[int]) -> list[np.ndarray]:
    """The mesh vertices on each of the consecutive ``edges`` of ``shape``, from the edge's
    start along it (by their distance from it), the vertex each shares with the edge
    before it left out: topology only, the same for every translate."""
    mesh = shape_mesh(shape)
    starts = np.vstack([shape.outline, *shape.holes])
    runs = []
    for k, e in enumerate(edges):
        verts = np.unique(mesh.facets[:, mesh.boundaries[edge_boundary_name(e)]])
        verts = verts[np.argsort(np.linalg.norm(mesh.p[:, verts].T - starts[e], axis=1))]
        runs.append(verts[1:] if k else verts)
    return runs


def forget_shapes() -> None:
    """Empty the memories of :func:`unit_operators` and of the meshes
    (:func:`reduced_model.fem.mesh.forget_shapes`): the next body is meshed and assembled
    anew, as in a new process (the answers are the same either way)."""
    for memory in (_UNIT_OPERATORS, _EDGE_VERTICES, _EDGE_LOADS):
        memory.clear()
    forget_meshes()


class ElasticBody:
    """Plane-strain elastic body on a polygon, locking-free as nu -> 1/2.

    ``outline`` (N, 2) counter-clockwise; edge i runs from vertex i to vertex i+1 (the last back
    to vertex 0). ``holes``: polygons (counter-clockwise) cut out of it, their edges numbered
    after the outline's, hole by hole (the body's outward normal on a hole points into it).
    Units are the caller's, used consistently. Unknowns are ordered [u; p]: the P2
    displacement dofs (``n_u``) then the P1 pressure dofs (``n_p``), p = -lambda div u
    (``material="linear"``) or p = -lambda ln J (``material="neo_hookean"``, finite strain).

    The body assembles its operators and boundary conditions here; its static solve
    (:mod:`.static`), its modes (:mod:`.modes`), the location of points (:mod:`.probes`) and
    its solutions (:mod:`.solution`) are modules of their own.
    """

    #: Quadrature order of every form on the body.
    intorder = INTORDER

    def __init__(self, outline, youngs_modulus: float, poisson_ratio: float, mesh_size: float,
                 material: str = "linear", holes=()):
        if material not in MATERIALS:
            raise InputError(f"material must be one of {', '.join(MATERIALS)}, got {material!r}")
        self.material = material
        self.outline = validate_outline(outline)
        self.holes = validate_holes(self.outline, holes)
        try:
            youngs_modulus, poisson_ratio, mesh_size = (
                float(youngs_modulus), float(poisson_ratio), float(mesh_size))
        except (TypeError, ValueError):
            raise InputError(
                "youngs_modulus, poisson_ratio and mesh_size must be numbers") from None
        if not (np.isfinite(youngs_modulus) and youngs_modulus > 0):
            raise InputError(f"youngs_modulus must be > 0, got {youngs_modulus}")
        if not (np.isfinite(poisson_ratio) and -1.0 < poisson_ratio < 0.5):
            raise InputError(
                f"poisson_ratio must lie in (-1, 0.5) (0.5 itself is incompressible, "
                f"outside linear elasticity), got {poisson_ratio}")
        size = float(np.ptp(self.outline, axis=0).max())
        if not (np.isfinite(mesh_size) and 0 < mesh_size):
            raise InputError(f"mesh_size must be > 0, got {mesh_size}")
        if mesh_size > size:
            raise InputError(
                f"mesh_size {mesh_size} is larger than the body ({size}); use at most {size}")
        self.youngs_modulus = youngs_modulus
        self.poisson_ratio = poisson_ratio
        self.mesh_size = mesh_size
        self.lame_lambda, self.lame_mu = plane_strain_lame(youngs_modulus, poisson_ratio)
        #: where each edge starts: the outline's vertices, then each hole's
        self.edge_starts = np.vstack([self.outline, *self.holes])
        self.n_edges = len(self.edge_starts)
        self.edge_normals = np.vstack([outward_normals(self.outline),
                                       *(-outward_normals(h) for h in self.holes)])
        sizes = [len(self.outline), *(len(h) for h in self.holes)]
        first = np.repeat(np.cumsum([0, *sizes[:-1]]), sizes)
        last = np.repeat(np.cumsum(sizes) - 1, sizes)
        index = np.arange(self.n_edges)
        #: the edge after each one along its own polygon
        self.next_edge = np.where(index == last, first, index + 1)
        self.shape = polygon_shape(self.outline, mesh_size, self.holes)
        self.mesh = shape_mesh(self.shape).translated(self.shape.origin)
        #: the unknowns' numbering (scikit-fem's, the bases' own; topology only)
        self.displacement_dofs = Dofs(self.mesh, DISPLACEMENT_ELEMENT)
        self.pressure_dofs = Dofs(self.mesh, PRESSURE_ELEMENT)
        self.n_u = self.displacement_dofs.N
        self.n_p = self.pressure_dofs.N
        self.n_dofs = self.n_u + self.n_p

    @cached_property
    def displacement_basis(self) -> Basis:
        """The P2 displacement basis on the mesh (built when first asked for: the reduced
        velum's operators come from the shape's memory and need none)."""
        return Basis(self.mesh, DISPLACEMENT_ELEMENT, intorder=INTORDER)

    @cached_property
    def pressure_basis(self) -> Basis:
        """The P1 pressure basis on the mesh (built when first asked for)."""
        return Basis(self.mesh, PRESSURE_ELEMENT, intorder=INTORDER)

    # -- operators -------------------------------------------------------------------------
    @cached_property
    def shear_stiffness(self) -> sp.csr_matrix:
        """a(u, v) = int 2 mu eps(u):eps(v), (n_u, n_u): mu times the shape's unit form."""
        return self.lame_mu * self._unit.shear

    @cached_property
    def _unit(self) -> UnitOperators:
        return unit_operators(self.shape)

    @cached_property
    def stiffness_matrix(self) -> sp.csr_matrix:
        """Mixed stiffness [[A, -B^T], [-B, -C/lambda]], (n_dofs, n_dofs), symmetric indefinite.

        At nu = 0 (lambda = 0) the pressure vanishes: the limit lambda -> 0+ of the second
        equation is p = 0, taken with |lambda| floored at LAMBDA_FLOOR mu (p then is of order
        1e-12 mu div u, and the displacement that of pure shear stiffness)."""
        B, C = self._unit.divergence, self._unit.pressure_mass
        lam = self.lame_lambda
        if abs(lam) < LAMBDA_FLOOR * self.lame_mu:
            lam = LAMBDA_FLOOR * self.lame_mu
        return sp.bmat([[self.shear_stiffness, -B.T], [-B, -C / lam]]).tocsr()

    @cached_property
    def neo_hookean(self) -> NeoHookeanOperators:
        """Residual and tangent operators of the neo-Hookean material (same Lame constants)."""
        lam = self.lame_lambda
        if abs(lam) < LAMBDA_FLOOR * self.lame_mu:
            lam = LAMBDA_FLOOR * self.lame_mu
        return NeoHookeanOperators(self.displacement_basis, self.pressure_basis, self.lame_mu,
                                   lam)

    @property
    def linear(self) -> bool:
        return self.material == "linear"

    def internal_force(self, dofs: np.ndarray) -> np.ndarray:
        """The internal force of the state [u; p] (n_dofs,): K [u; p] (linear), or the
        neo-Hookean residual [int P : grad v; int (-ln J - p/lambda) q]; InvertedElementError
        where J <= 0."""
        if self.linear:
            return self.stiffness_matrix @ dofs
        return self.neo_hookean.internal_force(dofs)

    def tangent_matrix(self, dofs: np.ndarray) -> sp.csr_matrix:
        """d(internal_force)/d[u; p] at the state ``dofs`` (the stiffness matrix if linear)."""
        if self.linear:
            return self.stiffness_matrix
        return self.neo_hookean.tangent(dofs)

    def volume(self, dofs: np.ndarray | None = None) -> float:
        """Area of the body (per unit depth), deformed by ``dofs`` (int J dX; the reference
        area if None)."""
        ops = self.neo_hookean
        return ops.volume(np.zeros(self.n_dofs) if dofs is None else dofs)

    def mass_matrix(self, density: float) -> sp.csr_matrix:
        """Consistent mass int rho u.v in the displacement block, zero pressure block."""
        if not density > 0:
            raise InputError(f"density must be > 0, got {density}")
        return float(density) * self._unit.mass

    def damping_matrix(self, density: float, alpha: float | None = None,
                       beta: float | None = None) -> sp.csr_matrix:
        """Rayleigh damping alpha M + beta A on the displacement block.

        A is the shear (deviatoric) stiffness: the volumetric part moves nothing in a
        quasi-incompressible body, so the damping is that of a Kelvin-Voigt solid of shear
        viscosity beta mu. Defaults: damping ratio DEFAULT_DAMPING_RATIO at
        DEFAULT_DAMPING_FREQUENCIES_HZ.
        """
        a0, b0 = rayleigh_coefficients(DEFAULT_DAMPING_RATIO, *DEFAULT_DAMPING_FREQUENCIES_HZ)
        alpha = a0 if alpha is None else float(alpha)
        beta = b0 if beta is None else float(beta)
        A = sp.block_diag([self.shear_stiffness, sp.csr_matrix((self.n_p, self.n_p))])
        return (alpha * self.mass_matrix(density) + beta * A).tocsr()

    # -- boundary --------------------------------------------------------------------------
    def edge_facets(self, edges) -> np.ndarray:
        """Mesh facets on outline edge(s) ``edges`` (an int or an iterable of ints)."""
        edges = self._edge_list(edges)
        return np.concatenate([self.mesh.boundaries[edge_boundary_name(e)] for e in edges])

    def edge_nodes(self, edges) -> tuple[np.ndarray, np.ndarray]:
        """Mesh vertices along consecutive outline edges, in outline order.

        Returns (vertex indices (K,), outward unit normals (K, 2), averaged at vertices shared
        by two edges). Edges must be consecutive, e.g. range(10, 40).
        """
        edges = self._edge_list(edges)
        for a, b in zip(edges[:-1], edges[1:]):
            if b != self.next_edge[a]:
                raise InputError(f"edge_nodes needs consecutive edges, got {edges}")
        runs = _EDGE_VERTICES.get(self.shape, lambda: _edge_vertex_runs(self.shape, edges),
                                  part=np.asarray(edges, dtype=np.int64).tobytes())
        counts = [len(run) for run in runs]
        normals = np.repeat(self.edge_normals[edges], counts, axis=0)
        ends = np.cumsum(counts)
        for k in range(1, len(edges)):
            # the vertex an edge shares with the one before it: both edges' normals
            normals[ends[k - 1] - 1] = normals[ends[k - 1] - 1] + self.edge_normals[edges[k]]
        return np.concatenate(runs), normals / np.linalg.norm(normals, axis=1, keepdims=True)

    def edge_load(self, edges) -> EdgeLoad:
        """Quadrature operator for loads varying along outline edge(s) ``edges``: made once
        per process on the shape's mesh (a translate has the same operators, its points
        moved)."""
        edges = self._edge_list(edges)
        facets = self.edge_facets(edges)

        def make():
            fb = FacetBasis(shape_mesh(self.shape), DISPLACEMENT_ELEMENT, facets=facets,
                            intorder=INTORDER)
            return EdgeLoad(fb, self.n_dofs).read_only()

        load = _EDGE_LOADS.get(self.shape, make, part=np.asarray(edges, np.int64).tobytes())
        return load.translated(self.shape.origin)

    def _edge_list(self, edges) -> list[int]:
        edges = [edges] if isinstance(edges, (int, np.integer)) else list(edges)
        for e in edges:
            if not 0 <= e < self.n_edges:
                raise InputError(
                    f"edge index {e} out of range: this outline has {self.n_edges} edges, "
                    f"numbered 0 to {self.n_edges - 1}")
        return [int(e) for e in edges]

    @cached_property
    def _sites(self) -> tuple[np.ndarray, np.ndarray]:
        """(dofs (n_sites, 2), points (n_sites, 2)) of displacement sites: vertices, midpoints."""
        ub = self.displacement_dofs
        dofs = np.vstack([ub.nodal_dofs.T, ub.facet_dofs.T])
        mid = self.mesh.p[:, self.mesh.facets].mean(axis=1)
        return dofs, np.vstack([self.mesh.p.T, mid.T])

    def constraints(self, conditions: Mapping) -> Constraints:
        """Constraint space of the essential conditions (Clamped, Roller, Displacement)."""
        per_edge = normalize_conditions(conditions, self.n_edges)
        site_dofs, site_points = self._sites
        n_vertices = self.mesh.p.shape[1]
        site_conditions: dict[int, list] = {}
        for edge, condition in per_edge.items():
            if not isinstance(condition, ESSENTIAL):
                continue
            facets = self.mesh.boundaries[edge_boundary_name(edge)]
            sites = np.concatenate([np.unique(self.mesh.facets[:, facets]), n_vertices + facets])
            for s in sites:
                site_conditions.setdefault(int(s), []).append((condition, self.edge_normals[edge]))
        return build_constraints(site_dofs, site_points, site_conditions, self.n_u)

    def load_vector(self, conditions: Mapping) -> np.ndarray:
        """Load vector (n_dofs,) of the natural conditions (Traction, Pressure)."""
        per_edge = normalize_conditions(conditions, self.n_edges)
        f = np.zeros(self.n_dofs)
        for edge, condition in per_edge.items():
            if isinstance(condition, NATURAL):
                load = self.edge_load(edge)
                x, y = load.points
                f += load.assemble(condition.traction(x, y, load.normals))
        return f

    # -- solving ---------------------------------------------------------------------------
    def solve_static(self, conditions: Mapping, load: np.ndarray | None = None,
                     load_steps: int = 1) -> Solution:
        """Static equilibrium under ``conditions`` {edge: condition} plus an optional dead load
        (:func:`reduced_model.fem.static.solve_static`)."""
        return static.solve_static(self, conditions, load, load_steps)

    def natural_modes(self, conditions: Mapping, density: float,
                      count: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """Lowest natural frequencies (Hz) and mode shapes
        (:func:`reduced_model.fem.modes.natural_modes`)."""
        return modes.natural_modes(self, conditions, density, count)

    # -- evaluation ------------------------------------------------------------------------
    @cached_property
    def locator(self) -> PointLocator:
        """Where points lie in the body's mesh (:class:`reduced_model.fem.probes.PointLocator`)."""
        return PointLocator(self.mesh)

    def locate(self, points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Index of the triangle holding each point (M, 2); InputError for points outside."""
        return self.locator.locate(points, tol)

    def probe_matrix(self, basis: Basis, points: np.ndarray) -> sp.csr_matrix:
        """Sparse matrix taking a ``basis`` dof vector to its values at ``points`` (M, 2)
        (:meth:`PointLocator.probe_matrix`)."""
        return self.locator.probe_matrix(basis, points)

    def located_probe_matrix(self, basis: Basis, points: np.ndarray) -> sp.csr_matrix:
        """:meth:`probe_matrix` with every point located in the mesh."""
        return self.locator.located_probe_matrix(basis, points)
