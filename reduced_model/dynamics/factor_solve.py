"""Many right-hand sides through a SuperLU factorization, in compiled code.

scipy's ``SuperLU.solve`` takes a block of right-hand sides through SuperLU's own triangular
solves. For the velum's constraint modes (-K_II^-1 K_IR: the 264 unknowns of the face, a
block as wide as the reduced model) the same substitutions run about three times faster done
here, column by column of the factors, each nonzero one update of a whole row of the block
(contiguous, so the compiler vectorizes it); ``benchmarks/step_floor.py`` prints both. The
factorization itself stays SuperLU's (scipy.sparse.linalg.splu), and so do its
permutations: with Pr A Pc = L U (scipy's convention), A x = b is L U w = Pr b, x = Pc w.

Numba (``cache=True``), imported when the first reduction is computed. A single right-hand
side is faster through SuperLU itself (no block to vectorize over): :func:`solve_many` is
for blocks.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _substitute(l_start, l_row, l_value, u_start, u_row, u_value, block):
    """block := U^-1 L^-1 block in place, L unit lower and U upper triangular, both in
    compressed columns (L's diagonal, stored or not, is taken as 1)."""
    n, width = block.shape
    for j in range(n):
        source = block[j]
        for k in range(l_start[j], l_start[j + 1]):
            i = l_row[k]
            if i > j:
                factor = l_value[k]
                target = block[i]
                for c in range(width):
                    target[c] -= factor * source[c]
    for j in range(n - 1, -1, -1):
        source = block[j]
        diagonal = 0.0
        for k in range(u_start[j], u_start[j + 1]):
            if u_row[k] == j:
                diagonal = u_value[k]
        for c in range(width):
            source[c] /= diagonal
        for k in range(u_start[j], u_start[j + 1]):
            i = u_row[k]
            if i < j:
                factor = u_value[k]
                target = block[i]
                for c in range(width):
                    target[c] -= factor * source[c]


def solve_many(lu, rhs: np.ndarray) -> np.ndarray:
    """A^-1 rhs for the factorization ``lu`` of A (scipy.sparse.linalg.splu) and a block
    ``rhs`` (n, m): ``lu.solve(rhs)`` to round-off."""
    rhs = np.asarray(rhs, dtype=float)
    if rhs.ndim != 2 or rhs.shape[0] != lu.shape[0]:
        raise ValueError(f"right-hand sides of shape {rhs.shape} for a factorization of "
                         f"{lu.shape}: expected ({lu.shape[0]}, m)")
    L, U = lu.L, lu.U
    block = np.empty(rhs.shape)
    block[lu.perm_r] = rhs
    _substitute(L.indptr, L.indices, L.data, U.indptr, U.indices, U.data, block)
    return block[lu.perm_c]
