"""A sparse matrix times a dense block, in compiled code: the reduction's projections
(V^T M V and the like, a block as wide as the reduced model).

scipy's product of a CSR matrix and a block (``csr_matvecs``) adds, row by row, each nonzero
times its row of the block; this does the same additions in the same order, so the answer
is scipy's bit for bit, and faster on the velum's mass matrix and basis (2488 rows, 275
columns; ``benchmarks/step_floor.py`` prints both).

Numba (``cache=True``), imported when the first reduction is computed.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit


@njit(cache=True)
def _multiply(start, column, value, block, out):
    """out := A block, A in compressed rows (start, column, value)."""
    rows, width = out.shape
    for i in range(rows):
        for c in range(width):
            out[i, c] = 0.0
        for k in range(start[i], start[i + 1]):
            a = value[k]
            j = column[k]
            for c in range(width):
                out[i, c] += a * block[j, c]


def sparse_times_block(A, block: np.ndarray) -> np.ndarray:
    """A @ block for a sparse A (n, m) and a dense block (m, w): scipy's answer bit for bit
    (module docstring)."""
    A = sp.csr_matrix(A)
    block = np.ascontiguousarray(block, dtype=float)
    if block.ndim != 2 or block.shape[0] != A.shape[1]:
        raise ValueError(f"a block of shape {block.shape} for a matrix of shape {A.shape}: "
                         f"expected ({A.shape[1]}, w)")
    out = np.empty((A.shape[0], block.shape[1]))
    _multiply(A.indptr, A.indices, A.data.astype(float, copy=False), block, out)
    return out


#: Column blocks of :func:`symmetric_projection`: V^T W over the 10 of 16 blocks on and below
#: the diagonal (on the velum's 2488 x 275 basis 7.0 ms against 10.2 ms for the whole
#: product; 3, 6 or 8 blocks gain less: measured)
SYMMETRIC_BLOCKS = 4


def symmetric_projection(V: np.ndarray, W: np.ndarray) -> np.ndarray:
    """V^T W where it is symmetric (W = A V with A symmetric: a reduction's V^T A V), from the
    products of V's column blocks with W's on and below the diagonal, the upper triangle the
    lower's mirror: exactly symmetric, and V.T @ W to round-off."""
    from reduced_model.dynamics.step_kernel import symmetric_from_lower

    if V.shape != W.shape:
        raise ValueError(f"a projection of blocks of shapes {V.shape} and {W.shape}: "
                         "expected the same")
    m = V.shape[1]
    lower = np.empty((m, m))
    edges = np.linspace(0, m, SYMMETRIC_BLOCKS + 1).astype(int)
    for start, stop in zip(edges[:-1], edges[1:]):
        lower[start:stop, :stop] = V[:, start:stop].T @ W[:, :stop]
    return symmetric_from_lower(lower)

