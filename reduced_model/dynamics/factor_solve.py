"""Blocks of right-hand sides through a SuperLU factorization, in compiled code.

scipy's ``SuperLU.solve`` takes a block of right-hand sides through SuperLU's own triangular
solves. The same substitutions run faster done here, column by column of the factors, each
nonzero one update of a whole row of the block: about three times on the velum's constraint
modes (-K_II^-1 K_IR, the 264 unknowns of the face, a block as wide as the reduced model;
``benchmarks/step_floor.py`` prints both) and on the kept modes' pressures (a column each). A
single right-hand side is faster through SuperLU itself. The factorization itself stays SuperLU's
(scipy.sparse.linalg.splu), and so do its permutations: with Pr A Pc = L U (scipy's
convention), A x = b is L U w = Pr b, x = Pc w.

Numba (``cache=True``), imported when the first reduction is computed.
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
        for k in range(l_start[j], l_start[j + 1]):
            i = l_row[k]
            if i > j:
                factor = l_value[k]
                for c in range(width):
                    block[i, c] -= factor * block[j, c]
    for j in range(n - 1, -1, -1):
        diagonal = 0.0
        for k in range(u_start[j], u_start[j + 1]):
            if u_row[k] == j:
                diagonal = u_value[k]
        for c in range(width):
            block[j, c] /= diagonal
        for k in range(u_start[j], u_start[j + 1]):
            i = u_row[k]
            if i < j:
                factor = u_value[k]
                for c in range(width):
                    block[i, c] -= factor * block[j, c]


class Factor:
    """A SuperLU factorization ``lu`` (scipy.sparse.linalg.splu) with its factors' arrays
    taken out once, for many blocks of solves."""

    def __init__(self, lu):
        L, U = lu.L, lu.U
        self.shape = lu.shape
        self._perm_r, self._perm_c = lu.perm_r, lu.perm_c
        self._factors = (L.indptr, L.indices, L.data, U.indptr, U.indices, U.data)

    def solve(self, rhs: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """A^-1 rhs for a block ``rhs`` (n, m): ``lu.solve(rhs)`` to round-off. With ``rows``
        (indices into 0..n-1), ``rhs`` holds only those rows of the block (the others are
        0)."""
        rhs = np.asarray(rhs, dtype=float)
        height = self.shape[0] if rows is None else len(rows)
        if rhs.ndim != 2 or rhs.shape[0] != height:
            raise ValueError(f"right-hand sides of shape {rhs.shape} for a factorization of "
                             f"{self.shape}: expected ({height}, m)")
        if rows is None:
            block = np.empty(rhs.shape)
            block[self._perm_r] = rhs
        else:
            block = np.zeros((self.shape[0], rhs.shape[1]))
            block[self._perm_r[rows]] = rhs
        _substitute(*self._factors, block)
        return block[self._perm_c]


def solve_many(lu, rhs: np.ndarray) -> np.ndarray:
    """A^-1 rhs for the factorization ``lu`` of A (scipy.sparse.linalg.splu) and a block
    ``rhs`` (n, m): ``lu.solve(rhs)`` to round-off."""
    return Factor(lu).solve(rhs)
