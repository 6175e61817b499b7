"""Loads varying along a body's edges: quadrature on the edge facets."""

from __future__ import annotations

import copy

import numpy as np
import scipy.sparse as sp
from skfem import FacetBasis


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

    def read_only(self) -> "EdgeLoad":
        """This load with its arrays and matrices read-only (one shared by many bodies)."""
        arrays = [self.facet_points, self.facet_weights, self.points, self.normals,
                  self.weights, self.tangents]
        for matrix in (self._interp, self._tangential, self._assemble):
            arrays += [matrix.data, matrix.indices, matrix.indptr]
        for array in arrays:
            array.flags.writeable = False
        return self

    def translated(self, shift) -> "EdgeLoad":
        """The same load on the body moved by ``shift`` (2,): only its points move."""
        moved = copy.copy(self)
        moved.points = self.points + np.asarray(shift, dtype=float)[:, None]
        moved.points.flags.writeable = False
        return moved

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
