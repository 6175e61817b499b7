"""Where points lie in a triangle mesh, and the matrices taking a basis' dofs to values at
points."""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp
from skfem import Basis, ElementTriP1, ElementTriP2, ElementVector

from reduced_model.errors import InputError


class PointLocator:
    """Points located in ``mesh`` (a scikit-fem triangle mesh): the triangle holding each, and
    the probe matrices of a basis on the mesh."""

    def __init__(self, mesh):
        self.mesh = mesh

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
