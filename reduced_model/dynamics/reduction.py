"""Reduced-order velum: Craig-Bampton reduction onto the airway face with a modal interior.

The unknowns split into the boundary set R (every unknown the face load touches: the face's
vertex and mid-edge displacements) and the interior I (all other displacements and every
pressure unknown of the mixed u-p body). The basis (Craig & Bampton 1968, AIAA J. 6:1313;
Craig & Kurdila, Fundamentals of Structural Dynamics, 2006, sec. 17.2) is

    u = [u_R; u_I] = [[I, 0], [Psi, Phi]] [u_R; q],   Psi = -K_II^-1 K_IR,

with Psi the static constraint modes (the interior's static answer to a face displacement, so
any static face load is answered exactly) and Phi the lowest fixed-interface modes of the
interior (K_II phi = omega^2 M_II phi with u_R = 0). The face's unknowns stay physical
coordinates: the load, the contact constraints and the flow act on them exactly as on the full
model; only the interior's dynamics is truncated.

Truncation rule: keep every fixed-interface mode below ``cutoff_hz``; the interior's motion
above it is carried quasi-statically by Psi. The pressure unknowns are interior: Psi and Phi
carry the pressure of their displacement (the mixed solves give it), so V^T K V is the
pressure-eliminated stiffness of the basis and V^T M V its mass.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import scipy.linalg

from reduced_model.errors import InputError
from reduced_model.fem.factorization import factor_quasi_definite

#: Reductions a case may ask for (``solver.reduction``).
REDUCTIONS = ("craig_bampton", "none")

#: How many fixed-interface modes are asked for after the lowest, f1, where it lies below the
#: cutoff: WEYL_FACTOR (cutoff / f1)^2 + WEYL_SPARE. By Weyl's law a 2D body's count of modes
#: below f grows as f^2 (Courant & Hilbert, Methods of Mathematical Physics I, 1953,
#: ch. VI.4); the factor leaves room for the shape's share of it (the baseline velum keeps 11
#: where (cutoff / f1)^2 is 6.8). The batch decides the work only: more are asked for while
#: the highest found is still below the cutoff.
WEYL_FACTOR = 2.0
WEYL_SPARE = 4
#: The lowest mode's estimate that sizes the batch: Rayleigh-Ritz after ESTIMATE_STEPS steps
#: of block inverse iteration from the two gravity loads (:func:`_lowest_estimate`; on the
#: velum at nu 0.45 to 0.499, 1.8e-2 to 3.2e-2 above the lowest after one step, 1.3e-3 to
#: 1.7e-3 after two: measured).
ESTIMATE_STEPS = 2
#: Most fixed-interface modes a reduction may keep: past it the reduced model is no longer
#: small (the baseline keeps 11 at its 300 Hz cutoff) and ARPACK's cost grows as their square.
MAX_MODES = 200


class ReductionError(InputError):
    """A reduction the model cannot honour (its cutoff asks for too many modes)."""


@dataclass
class ReducedSystem:
    """M, D, K (dense, m x m) on the reduced coordinates z = [u_R; q]; ``basis`` (n x m) maps
    them to the full unknowns; the first ``n_boundary`` coordinates are the unknowns
    ``boundary`` of the full vector. ``mode_frequencies_hz``: the kept fixed-interface modes;
    ``first_dropped_hz``: the lowest one left out (None if the interior has no more)."""

    M: np.ndarray
    D: np.ndarray
    K: np.ndarray
    basis: np.ndarray
    boundary: np.ndarray
    mode_frequencies_hz: np.ndarray
    first_dropped_hz: float | None
    cutoff_hz: float
    #: read from the store of reductions (reduced_model.dynamics.reduction_cache), not computed
    from_cache: bool = False
    #: where the time integrator keeps this system's level inverses between runs
    #: (reduced_model.dynamics.reduction_cache.LevelStore; None: computed in every run)
    levels: object | None = None

    @property
    def n_boundary(self) -> int:
        return len(self.boundary)

    @property
    def size(self) -> int:
        return self.M.shape[0]


def _fixed_interface_modes(M_II, displacement: np.ndarray, cutoff_hz: float,
                           solve, solve_block) -> tuple[np.ndarray, np.ndarray, float | None]:
    """Lowest modes of K_II phi = omega^2 M_II phi below ``cutoff_hz``, their frequencies and
    the first frequency above it (None if there is none). ``solve`` applies K_II^-1 to a
    vector (mixed: the pressure unknowns, massless, are eliminated exactly by it); ARPACK's
    shift-invert mode about 0 needs only that and M. ``solve_block``: the same for a block
    of right-hand sides, for the kept modes' pressures."""
    idx = np.flatnonzero(displacement)
    n_all, n_disp = len(displacement), len(idx)
    M_uu = sp.csr_matrix(M_II)[idx][:, idx].tocsc()

    def inverse(x):
        rhs = np.zeros(n_all)
        rhs[idx] = np.ravel(x)
        return solve(rhs)[idx]

    def never(_x):  # mode 3 of ARPACK applies OPinv and M only
        raise RuntimeError("shift-invert eigsh applied K itself")

    # M as a plain product: ARPACK asks for about three a solve, and a sparse matrix's
    # operator wrapper would take each through five more layers (the same product)
    mass = spla.LinearOperator((n_disp, n_disp), matvec=M_uu.__matmul__, dtype=float)

    def lowest(count):
        values, vectors = spla.eigsh(
            spla.LinearOperator((n_disp, n_disp), matvec=never, dtype=float), k=count,
            M=mass, sigma=0.0, which="LM", v0=np.ones(n_disp),
            OPinv=spla.LinearOperator((n_disp, n_disp), matvec=inverse, dtype=float))
        order = np.argsort(values)
        return values[order], vectors[:, order]

    # a batch sized by the lowest mode's estimate, an upper bound; where that lies above the
    # cutoff, the lowest mode alone (a stiff velum keeps none, and that needs no more)
    estimate_hz = _lowest_estimate(M_uu, idx, n_all, solve, cutoff_hz)
    count = 1 if estimate_hz > cutoff_hz else _weyl_count(cutoff_hz, estimate_hz, n_disp)
    values, vectors = lowest(count)
    while True:
        freqs = np.sqrt(np.abs(values)) / (2 * np.pi)
        if freqs[-1] > cutoff_hz or count >= n_disp - 2:
            break
        if count >= MAX_MODES:
            raise ReductionError(
                f"a cutoff of {cutoff_hz:g} Hz keeps more than {MAX_MODES} fixed-interface "
                f"modes (the {count}th is at {freqs[-1]:.4g} Hz); allowed: up to "
                f"{freqs[-1]:.4g} Hz, or no reduction (solver.reduction: none)")
        count = _weyl_count(cutoff_hz, freqs[0], n_disp) if count == 1 else \
            min(2 * count, n_disp - 2, MAX_MODES)
        values, vectors = lowest(count)
    keep = freqs <= cutoff_hz
    rhs = np.zeros((n_all, int(keep.sum())))
    rhs[idx] = M_uu @ vectors[:, keep]
    # [phi; p(phi)] = omega^2 K_II^-1 M phi
    shapes = solve_block(rhs) * values[keep]
    dropped = float(freqs[~keep][0]) if np.any(~keep) else None
    return shapes, freqs[keep], dropped


def _weyl_count(cutoff_hz: float, lowest_hz: float, n_disp: int) -> int:
    """How many modes to ask for where the lowest lies at ``lowest_hz``, below the cutoff:
    WEYL_FACTOR (cutoff / f1)^2 + WEYL_SPARE, within what ARPACK and MAX_MODES allow."""
    count = int(np.ceil(WEYL_FACTOR * (cutoff_hz / lowest_hz) ** 2)) + WEYL_SPARE
    return min(count, n_disp - 2, MAX_MODES)


def _lowest_estimate(M_uu, idx: np.ndarray, n_all: int, solve,
                     cutoff_hz: float = np.inf) -> float:
    """An upper bound (Hz) of the lowest fixed-interface frequency, or inf where none is
    found: the lowest Ritz value of K phi = omega^2 M phi after ESTIMATE_STEPS steps of block
    inverse iteration (subspace iteration, each step's block orthonormalized) from the body's
    weight along x and along y. The first step is Rayleigh's method, the static sag under
    gravity as the fundamental mode's shape (Rayleigh, Theory of Sound, 1877, sec. 88); a
    Ritz value bounds its eigenvalue from above (Courant-Fischer; Parlett, The Symmetric
    Eigenvalue Problem, 1998, secs. 11.5 and 14.4). With X = K^-1 M Q, X^T K X is X^T M Q
    (no product with K). The unknowns are numbered node by node, x then y (scikit-fem's
    vector elements), so the even and the odd ones are the two directions; another numbering
    starts worse, and the bound still holds. A bound above ``cutoff_hz`` ends the iteration:
    it only says that the lowest mode is to be found alone. ``solve``: K^-1 on a block of
    right-hand sides. The estimate sizes ARPACK's batch only."""
    n_disp = len(idx)
    block = np.zeros((n_disp, 2))
    block[0::2, 0] = 1.0
    block[1::2, 1] = 1.0
    block = block[:, block.any(axis=0)]
    rhs = np.zeros((n_all, block.shape[1]))
    estimate = np.inf
    for _ in range(ESTIMATE_STEPS):
        basis = np.linalg.qr(block)[0]
        weighted = M_uu @ basis
        rhs[idx] = weighted
        block = solve(rhs)[idx]
        gram_k = block.T @ weighted
        gram_m = block.T @ (M_uu @ block)
        try:
            lowest = scipy.linalg.eigh(0.5 * (gram_k + gram_k.T), 0.5 * (gram_m + gram_m.T),
                                       eigvals_only=True)[0]
        except np.linalg.LinAlgError:
            return np.inf
        estimate = float(np.sqrt(lowest) / (2 * np.pi)) if lowest > 0 else np.inf
        if estimate > cutoff_hz:
            break
    return estimate


def craig_bampton(M, D, K, boundary: np.ndarray, displacement: np.ndarray,
                  cutoff_hz: float, rayleigh: tuple[float, float] | None = None
                  ) -> ReducedSystem:
    """Craig-Bampton reduction of M a + D v + K u = f with f on ``boundary``; ``displacement``
    marks the unknowns with mass (the others are the body's pressures). Fixed-interface modes
    up to ``cutoff_hz`` are kept; each is scaled to a largest displacement of 1 so that the
    modal coordinates are lengths like the boundary's (the step's error estimate mixes both).

    ``rayleigh``: (alpha, beta) where D = alpha M + beta K_uu, K_uu the displacement block of K
    (the mixed body's Rayleigh damping, reduced_model.fem.body.ElasticBody.damping_matrix):
    V^T D V then comes from the projections of M and K (:func:`_displacement_block`) instead
    of a product of its own; ValueError if D is not that."""
    if not (np.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise InputError(f"the reduction's cutoff must be > 0 Hz, got {cutoff_hz}")
    if rayleigh is not None:
        _check_rayleigh(M, D, K, displacement, *rayleigh)
    # Numba: when one is computed
    from reduced_model.dynamics.block_product import sparse_times_block, symmetric_projection
    from reduced_model.dynamics.factor_solve import Factor
    n = K.shape[0]
    boundary = np.asarray(boundary)
    interior = np.setdiff1d(np.arange(n), boundary)
    K = sp.csr_matrix(K)
    K_II = K[interior][:, interior].tocsc()
    K_IR = K[interior][:, boundary]
    # quasi-definite: factored without pivoting (reduced_model.fem.factorization)
    lu = factor_quasi_definite(K_II)
    factor = Factor(lu)
    psi = factor.solve(K_IR.toarray())
    np.negative(psi, out=psi)
    phi, freqs, dropped = _fixed_interface_modes(
        sp.csr_matrix(M)[interior][:, interior], np.asarray(displacement)[interior],
        cutoff_hz, lu.solve, factor.solve)
    disp_rows = np.asarray(displacement)[interior]
    if phi.shape[1]:
        phi /= np.abs(phi[disp_rows]).max(axis=0)
    nb, nm = len(boundary), phi.shape[1]
    basis = np.zeros((n, nb + nm))
    basis[boundary, np.arange(nb)] = 1.0
    # rows by index, columns by slice: numpy's fast path (np.ix_'s takes 15 times as long)
    basis[interior, :nb] = psi
    basis[interior, nb:] = phi
    # V^T K V is block diagonal: K V = [[S, K_RI Phi], [0, K_II Phi]] with S = K_RR + K_RI Psi
    # the Schur complement (K_IR + K_II Psi = 0), and Psi^T K_II Phi = -K_RI Phi.
    K_R = K[boundary]
    Kr = np.zeros((nb + nm, nb + nm))
    Kr[:nb, :nb] = K_R[:, boundary].toarray() + K_R[:, interior] @ psi
    Kr[nb:, nb:] = phi.T @ (K_II @ phi)
    # M and D act on the displacement unknowns only.
    moving = np.flatnonzero(displacement)
    V = basis[moving]

    def project(A):
        return symmetric_projection(V, sparse_times_block(sp.csr_matrix(A)[moving][:, moving], V))

    Mr = project(M)
    Kr = 0.5 * (Kr + Kr.T)
    if rayleigh is None:
        Dr = project(D)
    else:
        alpha, beta = rayleigh
        pressure = np.flatnonzero(~np.asarray(displacement, dtype=bool))
        Dr = alpha * Mr + beta * _displacement_block(K, Kr, V, basis[pressure], displacement)
    return ReducedSystem(M=Mr, D=0.5 * (Dr + Dr.T), K=Kr,
                         basis=basis, boundary=boundary, mode_frequencies_hz=freqs,
                         first_dropped_hz=dropped, cutoff_hz=float(cutoff_hz))


def _displacement_block(K, Kr: np.ndarray, V_u: np.ndarray, V_p: np.ndarray,
                        displacement: np.ndarray) -> np.ndarray:
    """V_u^T K_uu V_u, the basis' projection of K's displacement block, from its projection
    of the whole Kr = V^T K V: with V = [V_u; V_p] (its displacement and pressure rows),

        V_u^T K_uu V_u = Kr - X - X^T - V_p^T K_pp V_p,   X = V_p^T K_pu V_u,

    products over the few pressure rows where V_u^T (K_uu V_u) is one over all displacement
    rows (the same to round-off: 7e-10 of its largest entry on the baseline velum,
    tests/test_reduction.py)."""
    moving = np.asarray(displacement, dtype=bool)
    u, p = np.flatnonzero(moving), np.flatnonzero(~moving)
    from reduced_model.dynamics.block_product import sparse_times_block, symmetric_projection

    K_p = sp.csr_matrix(K)[p]
    X = V_p.T @ sparse_times_block(K_p[:, u], V_u)
    return Kr - X - X.T - symmetric_projection(V_p, sparse_times_block(K_p[:, p], V_p))


def _check_rayleigh(M, D, K, displacement, alpha: float, beta: float) -> None:
    """ValueError unless D = alpha M + beta K_uu (on a probe vector, to 1e-10 of D's size)."""
    n = K.shape[0]
    # a probe with no structure of the mesh's (0.7 rad: no period in the numbering)
    probe = np.cos(np.arange(n) * 0.7) * np.asarray(displacement, dtype=float)
    K_probe = sp.csr_matrix(K) @ probe
    want = alpha * (M @ probe) + beta * K_probe * displacement
    got = D @ probe
    if not np.allclose(got, want, rtol=0, atol=1e-10 * np.abs(got).max(initial=1e-300)):
        raise ValueError(f"D is not alpha M + beta K_uu with (alpha, beta) = ({alpha:g}, "
                         f"{beta:g}): the damping's Rayleigh coefficients do not match it")
