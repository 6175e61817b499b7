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
