"""The natural modes of an elastic body: K x = omega^2 M x with the pressure eliminated
exactly, by ARPACK's shift-invert mode about 0."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

if TYPE_CHECKING:
    from reduced_model.fem.body import ElasticBody


def natural_modes(body: ElasticBody, conditions: Mapping, density: float,
                  count: int = 6) -> tuple[np.ndarray, np.ndarray]:
    """Lowest ``count`` natural frequencies (Hz) and mode shapes ([u; p] columns) of
    K x = omega^2 M x under the homogeneous part of ``conditions``.

    The pressure is eliminated exactly: K_eff = A + lambda B^T C^-1 B acts on u, and
    ARPACK's shift-invert mode about 0 solves with the mixed matrix.
    """
    constraints = body.constraints(conditions)
    T = sp.block_diag([constraints.T, sp.identity(body.n_p)]).tocsr()
    K = (T.T @ body.stiffness_matrix @ T).tocsc()
    n_free = constraints.n_free
    M = (constraints.T.T @ body.mass_matrix(density)[: body.n_u, : body.n_u]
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
