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
from reduced_model.velum import VelumGeometry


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


class VelumOperator:
    def __init__(self, geometry: VelumGeometry, youngs_modulus_pa: float, poisson_ratio: float,
                 mesh_size_m: float, material: str = "linear"):
        self.geometry = geometry
        self.body = ElasticBody(geometry.outline, youngs_modulus=youngs_modulus_pa,
                                poisson_ratio=poisson_ratio, mesh_size=mesh_size_m,
                                material=material)
        self.constraints = self.body.constraints({tuple(geometry.attached_edges): Clamped()})
        #: [u; p] = T [u_free; p]
        self.T = sp.block_diag([self.constraints.T, sp.identity(self.body.n_p)]).tocsr()
        self.face_load = self.body.edge_load(geometry.airway_edges)
        vertices, _ = self.body.edge_nodes(geometry.airway_edges)
        self.face_points = self.body.mesh.p[:, vertices].T
        self.face_dofs = self.body.displacement_basis.nodal_dofs[:, vertices].T  # (K, 2)
        held = np.asarray(self.constraints.T.getnnz(axis=1) == 0)
        #: Face vertices on the attachment cannot move; the others may touch the wall.
        self.free_face = ~(held[self.face_dofs[:, 0]] | held[self.face_dofs[:, 1]])

    @property
    def n_reduced(self) -> int:
        return self.T.shape[1]

    def matrices(self, density_kg_m3: float, damping_ratio: float):
        """(M, D, K, mask) on the reduced unknowns; ``mask`` marks the displacement ones (the
        pressure unknowns carry no mass and stay out of the error estimate)."""
        T, body = self.T, self.body
        alpha, beta = rayleigh_coefficients(damping_ratio, *defaults.DAMPING_FREQUENCIES_HZ)
        M = T.T @ body.mass_matrix(density_kg_m3) @ T
        D = T.T @ body.damping_matrix(density_kg_m3, alpha, beta) @ T
        K = T.T @ body.stiffness_matrix @ T
        mask = np.zeros(K.shape[0], dtype=bool)
        mask[: self.constraints.n_free] = True
        return M, D, K, mask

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
        if not (np.all(np.diff(T.indptr) == 1) and np.allclose(T.data, 1.0)):
            raise ValueError("the velum's constraints are not a selection of unknowns")
        return T.indices[T.indptr[:-1]].astype(np.int64)

    def face_operators(self) -> FaceOperators:
        load_reduced = (self.T.T @ self.face_load.assembly_matrix).tocsr()
        row_size = np.abs(load_reduced).max(axis=1).toarray().ravel()
        R = np.flatnonzero(row_size > 1e-12 * row_size.max())
        interp_x = (self.face_load.interpolation_matrix[: self.face_load.n] @ self.T).tocsc()
        position_in_R = np.full(self.n_reduced, -1)
        position_in_R[R] = np.arange(len(R))
        vertex_dofs = position_in_R[self.reduced_index(self.face_dofs[self.free_face])]
        if np.any(vertex_dofs < 0):
            raise RuntimeError("a face vertex carries no face load; the edge tags are broken")
        tangential = (self.face_load.tangential_derivative_matrix @ self.T).tocsc()[:, R]
        return FaceOperators(R=R, load=load_reduced[R], interp_x=interp_x[:, R],
                             vertex_dofs=vertex_dofs, free=self.free_face,
                             points_x=self.face_load.points[0], normals=self.face_load.normals,
                             tangents=self.face_load.tangents, tangential=tangential.tocsr())

    def reduced_index(self, full_dofs: np.ndarray) -> np.ndarray:
        """Index in the reduced unknowns of unconstrained full dofs (T has a unit column)."""
        Tc = self.constraints.T.tocsr()
        out = np.empty(full_dofs.shape, dtype=np.int64)
        for k, d in np.ndenumerate(full_dofs):
            out[k] = int(Tc.indices[Tc.indptr[int(d)]])
        return out
