"""A solution carried from one mesh of a channel to another (grid sequencing: a coarser level's
steady solution as the initial guess of Newton's method on the next level, as the OpenFOAM
runs start from the coarser level's field with ``solver.initialise_from_coarser``).

The stored state holds the mesh (nondimensional points and triangles) and the Taylor–Hood
coefficients [u; p]; on the new mesh each velocity component is the coarse P2 field at the new
P2 nodes and the pressure the coarse P1 field at the new vertices. Nodes that lie outside the
coarse mesh (a curved wall's finer polyline bulges past the coarser one's chords) take the
value at the nearest point of the nearest coarse triangle. The converged answer does not
depend on the guess; the number of Newton iterations does.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy import sparse
from scipy.spatial import cKDTree
from skfem import Basis, ElementTriP1, ElementTriP2, ElementVector, MeshTri

from pipeline.fe_cfd.discrete import SteadyFlow

#: How many of the nearest triangles (by centroid) are searched for a node.
CANDIDATES = 16


def save_state(path: Path, flow: SteadyFlow, state: np.ndarray, length_m: float) -> None:
    """The mesh and the coefficients of a solved ``flow``, with the length scale L (m) that
    made the mesh nondimensional."""
    np.savez(path, points=flow.mesh.p, triangles=flow.mesh.t, state=state,
             n_u=flow.n_u, length_m=length_m)


def locate(mesh: MeshTri, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(points, triangles): each of ``points`` (2, N) with the triangle that holds it
    (matplotlib's trapezoid-map search, exact on these stretched triangles where a search
    among the nearest centroids is not); a point outside the mesh moved to the nearest point
    of the edges of the nearest of the :data:`CANDIDATES` triangles around it (by centroid,
    the one it is least outside of), a hair inside."""
    from matplotlib.tri import Triangulation

    cells = np.asarray(Triangulation(mesh.p[0], mesh.p[1], mesh.t.T).get_trifinder()(
        points[0], points[1]), dtype=np.int64)
    outside = cells < 0
    moved = points.copy()
    if np.any(outside):
        centroids = mesh.p[:, mesh.t].mean(axis=1)
        q = points[:, outside]
        _, near = cKDTree(centroids.T).query(q.T, k=min(CANDIDATES, mesh.t.shape[1]))
        near = near.reshape(q.shape[1], -1)
        scores = np.stack([_barycentric(mesh.p[:, mesh.t[:, near[:, k]]], q).min(axis=0)
                           for k in range(near.shape[1])], axis=1)
        cells[outside] = near[np.arange(q.shape[1]), np.argmax(scores, axis=1)]
        corners = mesh.p[:, mesh.t[:, cells[outside]]]                 # (2, 3, n)
        best, best_distance = None, None
        for i, j in ((0, 1), (1, 2), (2, 0)):
            a, b = corners[:, i], corners[:, j]
            t = np.clip(np.sum((q - a) * (b - a), axis=0) / np.sum((b - a) ** 2, axis=0),
                        0.0, 1.0)
            foot = a + t * (b - a)
            distance = np.linalg.norm(q - foot, axis=0)
            if best is None:
                best, best_distance = foot, distance
            else:
                closer = distance < best_distance
                best[:, closer], best_distance[closer] = foot[:, closer], distance[closer]
        centre = corners.mean(axis=1)
        moved[:, outside] = best + 1e-9 * (centre - best)
    return moved, cells


def probes(basis: Basis, points: np.ndarray) -> sparse.coo_matrix:
    """The matrix that evaluates a scalar field of ``basis`` at ``points`` (as
    :meth:`skfem.CellBasis.probes`, with the triangles found by :func:`locate`)."""
    moved, cells = locate(basis.mesh, points)
    reference = basis.mapping.invF(moved[:, :, np.newaxis], tind=cells)
    phis = np.array([basis.elem.gbasis(basis.mapping, reference, k, tind=cells)[0]
                     for k in range(basis.Nbfun)]).reshape(basis.Nbfun, -1)
    rows = np.tile(np.arange(points.shape[1]), basis.Nbfun)
    cols = basis.element_dofs[:, cells].ravel()
    return sparse.coo_matrix((phis.ravel(), (rows, cols)),
                             shape=(points.shape[1], basis.N)).tocsr()


def _barycentric(corners: np.ndarray, points: np.ndarray) -> np.ndarray:
    a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
    v0, v1, v2 = b - a, c - a, points - a
    det = v0[0] * v1[1] - v0[1] * v1[0]
    l1 = (v2[0] * v1[1] - v2[1] * v1[0]) / det
    l2 = (v0[0] * v2[1] - v0[1] * v2[0]) / det
    return np.vstack([1 - l1 - l2, l1, l2])


def interpolated_state(path: Path, flow: SteadyFlow, length_m: float) -> np.ndarray:
    """The state stored at ``path`` on ``flow``'s mesh (velocities and pressures in the same
    nondimensional units: the same channel, so the same scales; a different length scale is
    an error)."""
    stored = np.load(path)
    if not np.isclose(float(stored["length_m"]), length_m, rtol=1e-12):
        raise ValueError(f"{path}: stored for a length scale of {float(stored['length_m'])} m, "
                         f"not {length_m} m: another channel's state")
    coarse = MeshTri(stored["points"], stored["triangles"])
    state, n_u = stored["state"], int(stored["n_u"])
    coarse_u = Basis(coarse, ElementTriP2())
    coarse_p = Basis(coarse, ElementTriP1())
    fine_u = Basis(flow.mesh, ElementTriP2(), quadrature=flow.u_basis.quadrature)
    x = np.zeros(flow.n_u + flow.n_p)
    coarse_components = Basis(coarse, ElementVector(ElementTriP2())).split_indices()
    velocity_probes = probes(coarse_u, fine_u.doflocs)
    for fine_dofs, coarse_dofs in zip(flow.u_basis.split_indices(), coarse_components):
        x[fine_dofs] = velocity_probes @ state[:n_u][coarse_dofs]
    x[flow.n_u:] = probes(coarse_p, flow.p_basis.doflocs) @ state[n_u:]
    return x
