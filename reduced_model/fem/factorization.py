"""Sparse factorization of the mixed u-p body's symmetric quasi-definite matrices.

The mixed body's stiffness, with its clamp applied, is [[A, B^T], [B, -C]]: A (the
displacements' block) positive definite and C (the pressures', 1/lambda times their mass)
positive definite. Such a matrix is symmetric quasi-definite, and every symmetric ordering
of it factors without pivoting (Vanderbei 1995, SIAM J. Optim. 5:100), stably while A and C
are well conditioned relative to B (Gill, Saunders & Shinnerl 1996, SIAM J. Matrix Anal.
Appl. 17:35). SuperLU's default, threshold pivoting with COLAMD, instead swaps displacement
and pressure rows whose scales lie about 16 orders apart, and its solves keep only about half
of the digits, which change with the order the matrix's entries come in. So these matrices
are factored in SuperLU's symmetric mode (minimum degree on A^T + A, the diagonal as pivot),
checked on a probe, and with pivoting where the check fails.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

#: Largest componentwise backward error of the probe's solve through the pivot-free factors
#: before the pivoted factorization is used instead. A stable solve gives a few eps (1e-15
#: on the velum at nu 0-0.49 and E 100 Pa-1 GPa, 5e-10 at nu = 0.4999999; measured); a tiny
#: pivot's growth shows as far more.
PIVOT_FREE_BACKWARD_ERROR = 1e-8


def backward_error(A, x: np.ndarray, b: np.ndarray) -> float:
    """Componentwise backward error max_i |A x - b|_i / (|A| |x| + |b|)_i of x as the
    solution of A x = b (Oettli & Prager 1964, Numer. Math. 6:405; Higham, Accuracy and
    Stability of Numerical Algorithms, 2002, thm. 7.3): the smallest relative change of the
    entries of A and b that makes x exact. A row where both sides vanish counts 0."""
    A = sp.csr_matrix(A)
    residual = np.abs(A @ x - b)
    scale = abs(A) @ np.abs(x) + np.abs(b)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(scale > 0, residual / scale, np.where(residual > 0, np.inf, 0.0))
    return float(ratio.max(initial=0.0))


def factor_quasi_definite(A) -> spla.SuperLU:
    """SuperLU's factorization of the symmetric quasi-definite ``A`` (module docstring):
    pivot-free in a symmetric minimum-degree order, where a probe's solve through it has a
    backward error of at most :data:`PIVOT_FREE_BACKWARD_ERROR`; else (a matrix that is not
    quasi-definite, or singular so) SuperLU's threshold pivoting. (A zero diagonal SuperLU
    pivots off by itself.)"""
    A = sp.csc_matrix(A)
    try:
        lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
    except RuntimeError:  # singular without pivoting
        lu = None
    if lu is not None:
        # a probe with no structure of the mesh's (0.7 rad: no period in the numbering)
        b = A @ np.cos(np.arange(A.shape[1]) * 0.7)
        if backward_error(A, lu.solve(b), b) <= PIVOT_FREE_BACKWARD_ERROR:
            return lu
    return spla.splu(A)
