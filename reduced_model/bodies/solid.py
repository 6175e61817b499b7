"""The velum's solid operator for time integration: the FE body clamped at its attachment,
its mass, damping and stiffness (or, finite-strain, its internal force and tangent) on the
unknowns the clamp leaves free, and the airway face's load and interpolation operators
restricted to the few unknowns they touch."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp

from reduced_model import defaults
from reduced_model.fem import Clamped, ElasticBody, rayleigh_coefficients
from reduced_model.bodies.velum import VelumGeometry


@dataclass
class FaceOperators:
    """The face on the load subset R of the reduced unknowns: ``load`` (|R|, 2n) assembles a
    traction given at the n face quadrature points (x components, then y), ``interp_x``
    (n, |R|) interpolates the x displacement there, ``tangential`` (2n, |R|) the displacement's
    derivative along the face (the deformed face's direction is ``tangents`` + that), and
    ``vertex_dofs`` (K', 2) are the positions in R of the x and y unknowns of the face vertices
    free to move (``free``)."""

    R: np.ndarray
    load: sp.csr_matrix
    interp_x: sp.csc_matrix
    vertex_dofs: np.ndarray
    free: np.ndarray
    points_x: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    tangential: sp.csr_matrix
    side: "SideOperators | None" = None


@dataclass
class SideOperators:
    """The body's faces loaded by a uniform pressure of their own (a ring's reservoir-facing
    faces and its cavity), on the same subset R: ``load`` (|R|, 2m) at their m quadrature
    points, whose outward ``normals`` and ``tangents`` are (2, m), ``tangential`` (2m, |R|)
    as for the face, and ``group`` (m,) the index of each point's face kind in SIDE_GROUPS."""

    load: sp.csr_matrix
    normals: np.ndarray
    tangents: np.ndarray
    tangential: sp.csr_matrix
    group: np.ndarray
    points: np.ndarray
    weights: np.ndarray
    interp: sp.csr_matrix

    def cavity_area(self, sub: np.ndarray) -> float:
        """Area enclosed by the deformed cavity faces (group ``cavity_edges``) of the state
        ``sub``: -1/2 int (x dy - y dx) along them (the body's direction runs clockwise round
        a hole), exact for the P2 faces by the quadrature's order."""
        cavity = self.group == SIDE_GROUPS.index("cavity_edges")
        m = len(self.group)
        u = (self.interp @ sub).reshape(2, m)
        d = self.tangents + (self.tangential @ sub).reshape(2, m)
        x = self.points + u
        cross = x[0] * d[1] - x[1] * d[0]
        return float(-0.5 * np.sum((self.weights * cross)[cavity]))

    def follower_load(self, sub: np.ndarray, pressure: np.ndarray) -> np.ndarray:
        """The load (on R) of ``pressure`` at the side faces' points on the faces deformed by
        ``sub`` (:func:`follower_load`)."""
        return follower_load(self.load, self.tangents, self.tangential, sub, pressure)

    def cavity_load_per_pressure(self, sub: np.ndarray) -> np.ndarray:
        """The load (on R) of a unit pressure in the cavity, on its deformed faces: also the
        derivative of cavity_area (virtual work: the pressure's work p dA)."""
        cavity = (self.group == SIDE_GROUPS.index("cavity_edges")).astype(float)
        return self.follower_load(sub, cavity)


def follower_load(load, tangents: np.ndarray, tangential, sub: np.ndarray,
                  pressure: np.ndarray) -> np.ndarray:
    """``load`` (|R|, 2n) of a pressure (n,) on a face deformed by ``sub``: the traction
    -p n da/dA, n da/dA (Nanson's cof(F) N) the deformed direction T + du/dS turned by
    -90 deg."""
    direction = tangents + (tangential @ sub).reshape(2, -1)
    return load @ np.concatenate([-direction[1] * pressure, direction[0] * pressure])


#: The kinds of side face, in the order of FaceFlowLoad.side_pressures.
SIDE_GROUPS = ("inlet_edges", "outlet_edges", "cavity_edges")


class VelumOperator:
    def __init__(self, geometry: VelumGeometry, youngs_modulus_pa: float, poisson_ratio: float,
                 mesh_size_m: float, material: str = "linear"):
        self.geometry = geometry
        self.body = ElasticBody(geometry.outline, youngs_modulus=youngs_modulus_pa,
                                poisson_ratio=poisson_ratio, mesh_size=mesh_size_m,
                                material=material, holes=geometry.holes)
        self.constraints = self.body.constraints({tuple(geometry.attached_edges): Clamped()})
        #: [u; p] = T [u_free; p]
        self.T = sp.block_diag([self.constraints.T, sp.identity(self.body.n_p)]).tocsr()
        self.face_load = self.body.edge_load(geometry.airway_edges)
        side_edges = [(k, e) for k, name in enumerate(SIDE_GROUPS)
                      for e in getattr(geometry, name)]
        #: the side faces' quadrature (None: the velum, whose other faces carry no net load)
        self.side_load = self.body.edge_load([e for _, e in side_edges]) if side_edges else None
        self.side_group = np.repeat([k for k, _ in side_edges],
                                    [len(self.body.edge_facets(e)) for _, e in side_edges])
        vertices, _ = self.body.edge_nodes(geometry.airway_edges)
        self.face_points = self.body.mesh.p[:, vertices].T
        self.face_dofs = self.body.displacement_dofs.nodal_dofs[:, vertices].T  # (K, 2)
        held = np.asarray(self.constraints.T.getnnz(axis=1) == 0)
        #: Face vertices on the attachment cannot move; the others may touch the wall.
        self.free_face = ~(held[self.face_dofs[:, 0]] | held[self.face_dofs[:, 1]])

    @property
    def n_reduced(self) -> int:
        return self.T.shape[1]

    @staticmethod
    def damping_coefficients(damping_ratio: float) -> tuple[float, float]:
        """(alpha, beta) of the Rayleigh damping D = alpha M + beta K_uu (K_uu: the
        displacement block of K, its shear stiffness) that :meth:`matrices` builds."""
        return rayleigh_coefficients(damping_ratio, *defaults.DAMPING_FREQUENCIES_HZ)

    def matrices(self, density_kg_m3: float, damping_ratio: float):
        """(M, D, K, mask) on the reduced unknowns; ``mask`` marks the displacement ones (the
        pressure unknowns carry no mass and stay out of the error estimate)."""
        body = self.body
        alpha, beta = self.damping_coefficients(damping_ratio)
        M = self.restricted(body.mass_matrix(density_kg_m3))
        D = self.restricted(body.damping_matrix(density_kg_m3, alpha, beta))
        K = self.restricted(body.stiffness_matrix)
        mask = np.zeros(K.shape[0], dtype=bool)
        mask[: self.constraints.n_free] = True
        return M, D, K, mask

    def restricted(self, A) -> sp.csr_matrix:
        """T^T A T: where the constraints are a selection of unknowns (a clamp: T's columns
        unit vectors), the rows and columns of A that T keeps, taken out instead of
        multiplied (the same entries: each is one product with 1)."""
        if self._selection:
            return sp.csr_matrix(A)[self._kept][:, self._kept]
        return (self.T.T @ A @ self.T).tocsr()

    @cached_property
    def _selection(self) -> bool:
        try:
            self._kept
        except ValueError:
            return False
        return True

    def internal_force(self, z: np.ndarray) -> np.ndarray:
        """T^T f_int(T z) on the reduced unknowns (the neo-Hookean body's internal force)."""
        return self.T.T @ self.body.internal_force(self.T @ z)

    def tangent(self, z: np.ndarray) -> sp.csr_matrix:
        """T^T K_t(T z) T, the tangent of :meth:`internal_force`: the clamp only removes
        unknowns (T selects the others), so it is assembled on those directly."""
        return self.body.neo_hookean.tangent(self.T @ z, kept=self._kept)

    @cached_property
    def _kept(self) -> np.ndarray:
        """The full unknowns the reduced ones are, in order (T is a selection matrix)."""
        T = self.T.tocsc()
        if not (np.all(np.diff(T.indptr) == 1) and np.all(T.data == 1.0)):
            raise ValueError("the velum's constraints are not a selection of unknowns")
        return T.indices[T.indptr[:-1]].astype(np.int64)

    def face_operators(self) -> FaceOperators:
        """The face's (and side faces') operators on the load subset R (built once)."""
        return self._face_operators

    @cached_property
    def _face_operators(self) -> FaceOperators:
        load_reduced = (self.T.T @ self.face_load.assembly_matrix).tocsr()
        row_size = np.abs(load_reduced).max(axis=1).toarray().ravel()
        touched = row_size > 1e-12 * row_size.max()
        side = self.side_load
        if side is not None:
            side_reduced = (self.T.T @ side.assembly_matrix).tocsr()
            side_size = np.abs(side_reduced).max(axis=1).toarray().ravel()
            touched |= side_size > 1e-12 * side_size.max()
        R = np.flatnonzero(touched)
        interp_x = (self.face_load.interpolation_matrix[: self.face_load.n] @ self.T).tocsc()
        position_in_R = np.full(self.n_reduced, -1)
        position_in_R[R] = np.arange(len(R))
        vertex_dofs = position_in_R[self.reduced_index(self.face_dofs[self.free_face])]
        if np.any(vertex_dofs < 0):
            raise RuntimeError("a face vertex carries no face load; the edge tags are broken")
        tangential = (self.face_load.tangential_derivative_matrix @ self.T).tocsc()[:, R]
        side_operators = None
        if side is not None:
            side_operators = SideOperators(
                load=side_reduced[R], normals=side.normals, tangents=side.tangents,
                tangential=(side.tangential_derivative_matrix @ self.T).tocsc()[:, R].tocsr(),
                group=np.repeat(self.side_group, side.n_qp), points=side.points,
                weights=side.weights,
                interp=(side.interpolation_matrix @ self.T).tocsc()[:, R].tocsr())
        return FaceOperators(R=R, load=load_reduced[R], interp_x=interp_x[:, R],
                             vertex_dofs=vertex_dofs, free=self.free_face,
                             points_x=self.face_load.points[0], normals=self.face_load.normals,
                             tangents=self.face_load.tangents, tangential=tangential.tocsr(),
                             side=side_operators)

    def side_stiffness(self, pressures: np.ndarray) -> sp.csr_matrix:
        """d f / d z (n_reduced square) of the follower loads of the side faces, at the net
        pressure ``pressures[k]`` on each kind SIDE_GROUPS[k]: the load R^T [-dir_y p;
        dir_x p] with dir = T + dz/dS is linear in z in 2D, so this is a sum of constant
        matrices."""
        return sum(p * L for p, L in zip(pressures, self._side_unit_stiffness))

    @cached_property
    def _side_unit_stiffness(self) -> list[sp.csr_matrix]:
        face = self.face_operators()
        side, R = face.side, face.R
        m = side.normals.shape[1]
        n = self.n_reduced
        matrices = []
        for k in range(len(SIDE_GROUPS)):
            P = sp.diags((side.group == k).astype(float))
            block = sp.coo_matrix(side.load @ sp.vstack([-P @ side.tangential[m:],
                                                         P @ side.tangential[:m]]))
            matrices.append(sp.csr_matrix((block.data, (R[block.row], R[block.col])),
                                          shape=(n, n)))
        return matrices

    def reduced_index(self, full_dofs: np.ndarray) -> np.ndarray:
        """Index in the reduced unknowns of unconstrained full dofs (T has a unit column)."""
        Tc = self.constraints.T.tocsr()
        out = np.empty(full_dofs.shape, dtype=np.int64)
        for k, d in np.ndenumerate(full_dofs):
            out[k] = int(Tc.indices[Tc.indptr[int(d)]])
        return out
