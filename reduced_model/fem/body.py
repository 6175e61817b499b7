"""An elastic, plane-strain body on a polygonal outline: Taylor-Hood P2-P1 u-p elements.

The material is linear (small strain) or neo-Hookean (finite strain, total-Lagrangian,
:mod:`reduced_model.fem.hyperelastic`). Stiffness, mass, damping, internal-force and load
operators are exposed for the time integration of the coupled model;
:meth:`ElasticBody.solve_static` solves the static equilibrium under boundary conditions
(K [u; p] = f, or Newton's method over load steps).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import (Basis, BilinearForm, ElementTriP1, ElementTriP2, ElementVector, FacetBasis,
                   LinearForm, asm)

from reduced_model import defaults
from reduced_model.errors import InputError
from reduced_model.fem import forms
from reduced_model.fem.boundary import (ESSENTIAL, NATURAL, Constraints, Pressure,
                                        build_constraints, evaluate_field,
                                        normalize_conditions)
from reduced_model.fem.hyperelastic import (MATERIALS, InvertedElementError, NeoHookeanOperators,
                                            NewtonError)
from reduced_model.fem.mesh import edge_boundary_name, mesh_polygon
from reduced_model.geometry import outward_normals, validate_holes, validate_outline

#: Quadrature order: exact for the P2 x P2 mass and the P2 x P1 divergence on straight triangles.
INTORDER = 4

#: |lambda| / mu below which the mixed form takes its nu -> 0 limit (see stiffness_matrix).
LAMBDA_FLOOR = 1e-12

#: Newton's method of a neo-Hookean static solve: converged when the residual is below
#: NEWTON_RTOL times the larger of the load and the internal force (1e-9: a few digits above
#: round-off of the assembled forces), at most NEWTON_MAX_ITERATIONS per load step, and an
#: update that would invert an element is halved up to NEWTON_BACKTRACKS times.
NEWTON_RTOL = 1e-9
NEWTON_MAX_ITERATIONS = 30
NEWTON_BACKTRACKS = 12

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


class EdgeLoad:
    """Quadrature on a set of outline edges, for loads that vary along them.

    ``points`` (2, n) and ``normals`` (2, n) are the reference quadrature points and outward
    normals, facet by facet (``n_facets`` of ``n_qp`` points, at ``facet_points`` in [0, 1]
    along each with the rule's ``facet_weights``); ``assemble(traction)`` gives the load vector
    int t . v ds of a traction (2, n) at those points, and ``interpolate(u)`` the displacement
    there.
    """

    def __init__(self, basis: FacetBasis, n_total: int):
        n_comp, n_facets, n_qp = np.asarray(basis.basis[0][0]).shape
        self.n = n_facets * n_qp
        self.n_facets, self.n_qp = n_facets, n_qp
        self.facet_points = np.asarray(basis.X, dtype=float).reshape(-1)
        self.facet_weights = np.asarray(basis.W, dtype=float).reshape(-1)
        self.points = np.asarray(basis.global_coordinates()).reshape(2, -1)
        self.normals = np.asarray(basis.normals).reshape(2, -1)
        self.weights = np.asarray(basis.dx).reshape(-1)
        rows, cols, vals, d_vals = [], [], [], []
        qp_index = np.arange(self.n).reshape(n_facets, n_qp)
        #: unit tangents (2, n) along the outline's direction (N = (T_y, -T_x))
        self.tangents = np.array([-self.normals[1], self.normals[0]])
        tangent = self.tangents.reshape(2, n_facets, n_qp)
        for i in range(basis.Nbfun):
            phi = np.asarray(basis.basis[i][0])
            grad = np.asarray(basis.basis[i][0].grad)  # (component, direction, facet, qp)
            dof = np.broadcast_to(basis.element_dofs[i][:, None], (n_facets, n_qp))
            for c in range(n_comp):
                rows.append((c * self.n + qp_index).ravel())
                cols.append(dof.ravel())
                vals.append(phi[c].ravel())
                d_vals.append((grad[c, 0] * tangent[0] + grad[c, 1] * tangent[1]).ravel())
        rows, cols = np.concatenate(rows), np.concatenate(cols)
        self._interp = sp.csr_matrix((np.concatenate(vals), (rows, cols)),
                                     shape=(2 * self.n, n_total))
        self._interp.sum_duplicates()
        d_vals = np.concatenate(d_vals)
        # only the face's own dofs move a tangential derivative along it (the rest is round-off)
        d_vals[np.abs(d_vals) < 1e-9 * np.abs(d_vals).max()] = 0.0
        self._tangential = sp.csr_matrix((d_vals, (rows, cols)), shape=(2 * self.n, n_total))
        self._tangential.sum_duplicates()
        self._tangential.eliminate_zeros()
        self._assemble = (self._interp.T @ sp.diags(np.tile(self.weights, 2))).tocsr()

    @property
    def interpolation_matrix(self) -> sp.csr_matrix:
        """(2n, n_total): the displacement's x components at the n points, then its y ones."""
        return self._interp

    @property
    def tangential_derivative_matrix(self) -> sp.csr_matrix:
        """(2n, n_total): d u / d S along the reference face at the n points (x, then y
        components), S its arc length: the deformed face's tangent is T + du/dS, and
        its normal times the stretch, n da / dA = (that tangent rotated by -90 deg), is
        Nanson's cof(F) N."""
        return self._tangential

    @property
    def assembly_matrix(self) -> sp.csr_matrix:
        """(n_total, 2n): the load vector of a traction given as (x components, y ones)."""
        return self._assemble

    def interpolate(self, u: np.ndarray) -> np.ndarray:
        """Displacement (2, n) at the quadrature points, from a dof vector [u; p] or u."""
        return (self._interp @ u[: self._interp.shape[1]]).reshape(2, -1)

    def assemble(self, traction: np.ndarray) -> np.ndarray:
        """Load vector (n_total,) of a traction (2, n) given at the quadrature points."""
        return self._assemble @ np.asarray(traction, dtype=float).reshape(-1)

    def assemble_pressure(self, pressure: np.ndarray) -> np.ndarray:
        """Load vector of a pressure (n,) pushing along the inward normal (traction -p n)."""
        return self.assemble(-np.asarray(pressure, dtype=float) * self.normals)


class ElasticBody:
    """Plane-strain elastic body on a polygon, locking-free as nu -> 1/2.

    ``outline`` (N, 2) counter-clockwise; edge i runs from vertex i to vertex i+1 (the last back
    to vertex 0). ``holes``: polygons (counter-clockwise) cut out of it, their edges numbered
    after the outline's, hole by hole (the body's outward normal on a hole points into it).
    Units are the caller's, used consistently. Unknowns are ordered [u; p]: the P2
    displacement dofs (``n_u``) then the P1 pressure dofs (``n_p``), p = -lambda div u
    (``material="linear"``) or p = -lambda ln J (``material="neo_hookean"``, finite strain).
    """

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
        self.mesh = mesh_polygon(self.outline, mesh_size, self.holes)
        self.displacement_basis = Basis(self.mesh, ElementVector(ElementTriP2()), intorder=INTORDER)
        self.pressure_basis = Basis(self.mesh, ElementTriP1(), intorder=INTORDER)
        self.n_u = self.displacement_basis.N
        self.n_p = self.pressure_basis.N
        self.n_dofs = self.n_u + self.n_p

    # -- operators -------------------------------------------------------------------------
    @cached_property
    def shear_stiffness(self) -> sp.csr_matrix:
        """a(u, v) = int 2 mu eps(u):eps(v), (n_u, n_u)."""
        return asm(BilinearForm(forms.shear_stiffness), self.displacement_basis,
                   mu=self.lame_mu).tocsr()

    @cached_property
    def stiffness_matrix(self) -> sp.csr_matrix:
        """Mixed stiffness [[A, -B^T], [-B, -C/lambda]], (n_dofs, n_dofs), symmetric indefinite.

        At nu = 0 (lambda = 0) the pressure vanishes: the limit lambda -> 0+ of the second
        equation is p = 0, taken with |lambda| floored at LAMBDA_FLOOR mu (p then is of order
        1e-12 mu div u, and the displacement that of pure shear stiffness)."""
        B = asm(BilinearForm(forms.divergence), self.displacement_basis, self.pressure_basis)
        C = asm(BilinearForm(forms.pressure_mass), self.pressure_basis)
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
        return float(density) * self._unit_mass

    @cached_property
    def _unit_mass(self) -> sp.csr_matrix:
        M = asm(BilinearForm(forms.mass), self.displacement_basis, density=1.0)
        return sp.block_diag([M, sp.csr_matrix((self.n_p, self.n_p))]).tocsr()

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
        order, normals = [], []
        for e in edges:
            facets = self.mesh.facets[:, self.mesh.boundaries[edge_boundary_name(e)]]
            start = self.edge_starts[e]
            verts = np.unique(facets)
            dist = np.linalg.norm(self.mesh.p[:, verts].T - start, axis=1)
            verts = verts[np.argsort(dist)]
            if order:
                verts = verts[1:]
                normals[-1] = normals[-1] + self.edge_normals[e]
            order.extend(verts.tolist())
            normals.extend([self.edge_normals[e].copy() for _ in verts])
        normals = np.array(normals)
        return np.array(order), normals / np.linalg.norm(normals, axis=1, keepdims=True)

    def edge_load(self, edges) -> EdgeLoad:
        """Quadrature operator for loads varying along outline edge(s) ``edges``."""
        fb = FacetBasis(self.mesh, self.displacement_basis.elem, facets=self.edge_facets(edges),
                        intorder=INTORDER)
        return EdgeLoad(fb, self.n_dofs)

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
        ub = self.displacement_basis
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
                     load_steps: int = 1) -> "Solution":
        """Static equilibrium under ``conditions`` {edge: condition} plus an optional extra
        dead load vector (n_dofs,). Raises InputError if the body is free to move rigidly.

        Linear: K [u; p] = f in one solve (``load_steps`` is checked and has nothing to do).
        Neo-Hookean: the load (and any prescribed displacement) is applied in ``load_steps``
        equal increments, each solved by Newton's method with the consistent tangent; a
        Traction is a dead load per unit reference length, a Pressure follows the deformed
        face (Nanson's formula; the pressure field is evaluated at the reference position).
        Raises NewtonError if a load step does not converge, InvertedElementError if the
        equilibrium found turns an element inside out."""
        if isinstance(load_steps, bool) or not isinstance(load_steps, (int, np.integer)) \
                or load_steps < 1:
            raise InputError(f"load_steps must be an integer >= 1, got {load_steps!r}")
        constraints = self.constraints(conditions)
        unheld = constraints.unheld_rigid_motions(float(np.ptp(self.outline, axis=0).max()))
        if unheld:
            raise InputError(
                "the body is not held: its boundary conditions leave "
                f"{', '.join(unheld)} free; clamp, roll or prescribe enough edges")
        T = sp.block_diag([constraints.T, sp.identity(self.n_p)]).tocsr()
        prescribed = np.concatenate([constraints.prescribed, np.zeros(self.n_p)])
        if self.linear:
            f = self.load_vector(conditions)
            if load is not None:
                f = f + load
            K = self.stiffness_matrix
            reduced = (T.T @ K @ T).tocsc()
            rhs = T.T @ (f - K @ prescribed)
            x = spla.spsolve(reduced, rhs)
            return Solution(self, T @ x + prescribed)
        per_edge = normalize_conditions(conditions, self.n_edges)
        followers = {e: c for e, c in per_edge.items() if isinstance(c, Pressure)}
        dead = self.load_vector({e: c for e, c in per_edge.items() if e not in followers})
        if load is not None:
            dead = dead + load
        follower = self._follower_pressure(followers)
        z = np.zeros(T.shape[1])
        iterations = []
        for step in range(1, load_steps + 1):
            s = step / load_steps
            z, count = self._newton(T, s * prescribed, (step - 1) / load_steps * prescribed, z,
                                    s * dead, follower, s, step, load_steps)
            iterations.append(count)
        return Solution(self, T @ z + prescribed, newton_iterations=iterations)

    def _follower_pressure(self, followers: dict):
        """(load(u, scale), tangent(u, scale)) of Pressure conditions on the deformed face."""
        if not followers:
            return None
        parts = []
        for edge, condition in followers.items():
            fb = FacetBasis(self.mesh, self.displacement_basis.elem,
                            facets=self.edge_facets(edge), intorder=INTORDER)
            x, y = fb.global_coordinates()
            parts.append((fb, evaluate_field(condition.p, np.asarray(x), np.asarray(y))))

        def load(dofs, scale):
            f = np.zeros(self.n_dofs)
            for fb, pressure in parts:
                f[: self.n_u] += asm(LinearForm(forms.follower_pressure_load), fb,
                                     u=fb.interpolate(dofs[: self.n_u]), pressure=scale * pressure)
            return f

        def tangent(dofs, scale):
            K = sp.csr_matrix((self.n_dofs, self.n_dofs))
            for fb, pressure in parts:
                block = asm(BilinearForm(forms.follower_pressure_tangent), fb,
                            pressure=scale * pressure)
                K = K + sp.block_diag([block, sp.csr_matrix((self.n_p, self.n_p))])
            return K

        return load, tangent

    def _newton(self, T, prescribed, previous, z, dead, follower, scale, step, n_steps):
        """Newton's method for internal_force(T z + prescribed) = dead + follower load, from
        the equilibrium z of the previous load step at the prescribed displacement
        ``previous``: the first update carries the prescribed increment through the tangent
        (so that it spreads into the body instead of shearing the boundary's elements)."""
        ops = self.neo_hookean

        def residual(x):
            f_int = ops.internal_force(x)
            f_ext = dead + (follower[0](x, scale) if follower else 0.0)
            reference = max(np.linalg.norm(f_ext), np.linalg.norm(f_int), 1e-300)
            return T.T @ (f_int - f_ext), reference

        x = T @ z + previous
        r, reference = residual(x)
        increment = prescribed - previous
        for iteration in range(NEWTON_MAX_ITERATIONS + 1):
            if iteration and np.linalg.norm(r) <= NEWTON_RTOL * reference:
                return z, iteration
            K = ops.tangent(x)
            if follower:
                K = K - follower[1](x, scale)
            rhs = -r if iteration else -(r + T.T @ (K @ increment))
            dz = spla.spsolve((T.T @ K @ T).tocsc(), rhs)
            base = T @ z + prescribed
            for _ in range(NEWTON_BACKTRACKS):
                try:
                    x_new = base + T @ dz
                    r_new, reference = residual(x_new)
                    break
                except InvertedElementError:
                    dz = 0.5 * dz
            else:
                raise InvertedElementError(
                    f"load step {step} of {n_steps}: every Newton update inverts an element "
                    "(J <= 0): the load is too large for the body, or use more load_steps")
            z, x, r = z + dz, x_new, r_new
        raise NewtonError(
            f"Newton's method did not converge at load step {step} of {n_steps}: residual "
            f"{np.linalg.norm(r) / reference:.2g} of the load after {NEWTON_MAX_ITERATIONS} "
            f"iterations (tolerance {NEWTON_RTOL:g}); use more load_steps or a smaller load")

    def natural_modes(self, conditions: Mapping, density: float,
                      count: int = 6) -> tuple[np.ndarray, np.ndarray]:
        """Lowest ``count`` natural frequencies (Hz) and mode shapes ([u; p] columns) of
        K x = omega^2 M x under the homogeneous part of ``conditions``.

        The pressure is eliminated exactly: K_eff = A + lambda B^T C^-1 B acts on u, and
        ARPACK's shift-invert mode about 0 solves with the mixed matrix.
        """
        constraints = self.constraints(conditions)
        T = sp.block_diag([constraints.T, sp.identity(self.n_p)]).tocsr()
        K = (T.T @ self.stiffness_matrix @ T).tocsc()
        n_free = constraints.n_free
        M = (constraints.T.T @ self.mass_matrix(density)[: self.n_u, : self.n_u]
             @ constraints.T).tocsc()
        mixed = spla.splu(K)

        def solve_mixed(x):
            rhs = np.zeros(K.shape[0])
            rhs[:n_free] = np.ravel(x)
            return mixed.solve(rhs)

        C = spla.splu((K[n_free:, n_free:] * -1.0).tocsc())  # C / lambda
        A = K[:n_free, :n_free]
        Bt = -K[:n_free, n_free:]

        def k_eff(x):
            x = np.ravel(x)
            return A @ x + Bt @ C.solve(Bt.T @ x)

        op = spla.LinearOperator((n_free, n_free), matvec=lambda x: solve_mixed(x)[:n_free])
        values, vectors = spla.eigsh(spla.LinearOperator((n_free, n_free), matvec=k_eff),
                                     k=count, M=M, sigma=0.0, OPinv=op, which="LM")
        order = np.argsort(values)
        values, vectors = values[order], vectors[:, order]
        shapes = np.column_stack([T @ solve_mixed(M @ v) * v_scale
                                  for v, v_scale in zip(vectors.T, values)])
        return np.sqrt(np.abs(values)) / (2 * np.pi), shapes

    # -- evaluation ------------------------------------------------------------------------
    @cached_property
    def _centroid_tree(self):
        from scipy.spatial import cKDTree  # 0.1-0.2 s to import, needed only off the vertices

        return cKDTree(self.mesh.p[:, self.mesh.t].mean(axis=1).T)

    @cached_property
    def _vertex_index(self) -> dict[tuple[float, float], int]:
        return {(float(x), float(y)): k for k, (x, y) in enumerate(self.mesh.p.T)}

    def locate(self, points: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        """Index of the triangle holding each point (M, 2); InputError for points outside."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if points.ndim != 2 or points.shape[1] != 2:
            raise InputError(f"points must have shape (M, 2), got {points.shape}")
        k = min(8, self.mesh.t.shape[1])
        _, candidates = self._centroid_tree.query(points, k=k)
        candidates = np.asarray(candidates).reshape(len(points), k)
        best, score = self._best_triangle(points, candidates)
        lost = np.flatnonzero(score < -tol)
        if lost.size:
            n_cells = self.mesh.t.shape[1]
            everything = np.broadcast_to(np.arange(n_cells), (lost.size, n_cells))
            best[lost], score[lost] = self._best_triangle(points[lost], everything)
        outside = np.flatnonzero(score < -tol)
        if outside.size:
            raise InputError(
                f"{outside.size} point(s) lie outside the body, "
                f"first {points[outside[0]].tolist()}")
        return best

    def _best_triangle(self, points, candidates):
        corners = self.mesh.p[:, self.mesh.t[:, candidates]]  # (2, 3, M, k)
        a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
        x = points.T[:, :, None]
        det = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
        l1 = ((x[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (x[1] - a[1])) / det
        l2 = ((b[0] - a[0]) * (x[1] - a[1]) - (x[0] - a[0]) * (b[1] - a[1])) / det
        score = np.minimum(np.minimum(l1, l2), 1 - l1 - l2)
        pick = np.argmax(score, axis=1)
        rows = np.arange(len(points))
        return candidates[rows, pick].copy(), score[rows, pick].copy()

    def probe_matrix(self, basis: Basis, points: np.ndarray) -> sp.csr_matrix:
        """Sparse matrix taking a ``basis`` dof vector to its values at ``points`` (M, 2).

        Rows are component-major: component c of point m is row c * M + m. A point that is a
        mesh vertex takes the vertex's nodal dofs (a Lagrange basis is 1 there for its own
        function, 0 for the others); the others are located in the mesh.
        """
        points = np.atleast_2d(np.asarray(points, dtype=float))
        m = len(points)
        vertex = np.array([self._vertex_index.get((float(x), float(y)), -1)
                           for x, y in points]) if _is_lagrange(basis) else np.full(m, -1)
        if np.all(vertex >= 0):
            n_comp = basis.nodal_dofs.shape[0]
            rows = np.arange(n_comp * m)
            cols = basis.nodal_dofs[:, vertex].ravel()
            return sp.csr_matrix((np.ones(n_comp * m), (rows, cols)), shape=(n_comp * m, basis.N))
        return self.located_probe_matrix(basis, points)

    def located_probe_matrix(self, basis: Basis, points: np.ndarray) -> sp.csr_matrix:
        """:meth:`probe_matrix` with every point located in the mesh (its shape functions
        evaluated there), vertices included."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        cells = self.locate(points)
        x = points.T
        ref = basis.mapping.invF(x[:, :, None], tind=cells)
        values = [np.asarray(basis.elem.gbasis(basis.mapping, ref, k, tind=cells)[0])
                  for k in range(basis.Nbfun)]
        n_comp = values[0].shape[0] if values[0].ndim == 3 else 1
        vals = np.array([v.reshape(n_comp, -1) for v in values])  # (Nbfun, comp, M)
        m = len(points)
        rows = np.broadcast_to((np.arange(n_comp)[:, None] * m + np.arange(m)[None, :]),
                               vals.shape)
        cols = np.broadcast_to(basis.element_dofs[:, cells][:, None, :], vals.shape)
        return sp.csr_matrix((vals.ravel(), (rows.ravel(), cols.ravel())),
                             shape=(n_comp * m, basis.N))


def _is_lagrange(basis: Basis) -> bool:
    """Whether ``basis`` is the P1 or P2 Lagrange basis (scalar or vector) of the body."""
    elem = basis.elem
    inner = elem.elem if isinstance(elem, ElementVector) else elem
    return type(inner) in (ElementTriP1, ElementTriP2)


@dataclass
class Solution:
    """A displacement-pressure field [u; p] on an ElasticBody; ``newton_iterations`` per load
    step of a neo-Hookean solve."""

    body: ElasticBody
    dofs: np.ndarray
    newton_iterations: list[int] = field(default_factory=list)

    @property
    def u(self) -> np.ndarray:
        return self.dofs[: self.body.n_u]

    @property
    def p(self) -> np.ndarray:
        return self.dofs[self.body.n_u:]

    def displacement(self, points) -> np.ndarray:
        """Displacement (M, 2) at points (M, 2) inside or on the body."""
        P = self.body.probe_matrix(self.body.displacement_basis, points)
        return (P @ self.u).reshape(2, -1).T

    def pressure(self, points) -> np.ndarray:
        """Pressure p (M,) at points (M, 2): -lambda div u, or -lambda ln J (neo-Hookean)."""
        return self.body.probe_matrix(self.body.pressure_basis, points) @ self.p

    def nodal_displacement(self) -> np.ndarray:
        """Displacement (n_vertices, 2) at the mesh vertices."""
        return self.u[self.body.displacement_basis.nodal_dofs].T

    def to_meshio(self):
        """The mesh with point data ``displacement`` (3 components, for ParaView) and
        ``pressure``."""
        import meshio

        disp = np.column_stack([self.nodal_displacement(), np.zeros(self.body.mesh.p.shape[1])])
        points = np.column_stack([self.body.mesh.p.T, np.zeros(self.body.mesh.p.shape[1])])
        return meshio.Mesh(points, [("triangle", self.body.mesh.t.T)],
                           point_data={"displacement": disp,
                                       "pressure": self.p[self.body.pressure_basis.nodal_dofs[0]]})
