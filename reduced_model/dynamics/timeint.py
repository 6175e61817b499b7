"""Adaptive generalized-alpha integration of M a + D v + K u = f(t, u) with unilateral contact.

Generalized-alpha (Chung & Hulbert 1993, J. Appl. Mech. 60:371) is second order and
unconditionally stable, and with a spectral radius rho_inf < 1 it damps the stiff high modes of
the FE body (up to ~48 kHz, NOTES.md) and the chatter of contact, which trapezoidal Newmark
(rho_inf = 1) would keep. The step is controlled by the local error estimate of Zienkiewicz &
Xie (1991, Earthquake Eng. Struct. Dyn. 20:871), e = (beta - 1/6) dt^2 (a_{n+1} - a_n), with
steps dt_max / 2^k so that only a few matrices are ever factorized.

The load f(t, u) is taken to act on, and depend on, a subset R of the unknowns only (the
velum's airway face): with W = A^-1 E_R (one multi-right-hand-side solve per step size), each
fixed-point iterate of the load costs a product with the small dense S = W[R] instead of a
solve, and a step costs one sparse solve whatever the number of iterates (static condensation
onto R, exact).
Contact is a set of candidate points with gap g(u) >= 0, linearized as g0 + (-s u_x + u_y);
active ones are held at g = 0 exactly through Lagrange multipliers, by a Woodbury update of the
cached factorization (no refactorization when the active set changes). A point is released
when its multiplier would pull.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from reduced_model.fem.factorization import factor_quasi_definite


@dataclass
class ContactPoints:
    """Candidates for contact: ``dofs`` (m, 2) the x and y unknowns of each point, and
    ``gap_fn(u) -> (gap (m,), slope (m,))`` their gap and the obstacle's slope dy/dx there."""

    dofs: np.ndarray
    gap_fn: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass
class VolumeConstraint:
    """An enclosed incompressible fluid: the area ``area(z_R) -> float`` of a cavity held at
    ``target``, by a uniform follower pressure on its faces whose load (on the load subset) is
    ``pressure * load_per_pressure(z_R)``: by virtual work (p dA) also the area's derivative,
    its linearization."""

    area: Callable[[np.ndarray], float]
    load_per_pressure: Callable[[np.ndarray], np.ndarray]
    target: float


@dataclass
class IntegratorStats:
    accepted: int = 0
    rejected: int = 0
    factorizations: int = 0
    solves: int = 0
    fixed_point_iterations: int = 0
    smallest_step_s: float = np.inf
    stopped: bool = False
    warnings: list[str] = field(default_factory=list)


def alpha_parameters(rho_inf: float) -> tuple[float, float, float, float]:
    """(alpha_m, alpha_f, beta, gamma) of Chung & Hulbert (1993) for spectral radius rho_inf."""
    alpha_m = (2 * rho_inf - 1) / (rho_inf + 1)
    alpha_f = rho_inf / (rho_inf + 1)
    gamma = 0.5 - alpha_m + alpha_f
    return alpha_m, alpha_f, 0.25 * (1 - alpha_m + alpha_f) ** 2, gamma


#: The warning of a step whose contact active set did not settle.
CONTACT_UNSETTLED = "contact active set did not settle in one step"


def unconverged_load_warning(t_end: float, dt: float, change: float) -> str:
    """The warning of a step accepted at the smallest step with its load unconverged."""
    return (f"load iteration unconverged at t = {t_end:.6g} s with the smallest step "
            f"{dt:.3g} s (last change {change:.2g} x the error scale); step accepted")


#: Steps taken with one step size before its full condensation W = A^-1 E_R is built: W costs
#: |R| solves and saves about one solve per step, so it pays off only for a step size in use.
CONDENSE_AFTER_STEPS = 24
#: Load subsets larger than this are never condensed (W = A^-1 E_R would be a dense n x |R|
#: matrix: a ring's faces, most of its unknowns); each iterate is then one sparse solve.
MAX_CONDENSED = 1000


@dataclass
class StepResult:
    """The state after one step: displacement, velocity and acceleration (all unknowns), the
    load on the load subset, the active contact points and their multipliers (the wall's
    reaction along the contact constraint), and the local error over its tolerance."""

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    load: np.ndarray
    active: np.ndarray
    contact_multipliers: np.ndarray
    error: float
    #: the increment of the volume constraint's pressure over the step (Pa)
    volume_pressure_increment: float = 0.0


class StepSizeController:
    """Steps dt_max / 2^level: a rejected step refines by as many levels as its error asks
    (at least one), a step whose error is below 1/8 of the tolerance coarsens by one (the local
    error ~ dt^3 then stays within it); levels run from 0 to the one of dt_min."""

    def __init__(self, dt_max: float, dt_min: float, dt0: float):
        self.dt_max = dt_max
        self.max_level = int(np.ceil(np.log2(dt_max / dt_min)))
        self.level = max(0, int(np.ceil(np.log2(dt_max / min(dt0, dt_max)))))

    @property
    def dt(self) -> float:
        return self.dt_max / 2**self.level

    @property
    def at_floor(self) -> bool:
        return self.level >= self.max_level

    def fit(self, remaining: float) -> None:
        """Refine until a step fits in ``remaining`` (to land on an output time)."""
        while self.dt > remaining * (1 + 1e-6) and not self.at_floor:
            self.level += 1

    def reject(self, error: float | None) -> None:
        """``error`` over tolerance of the rejected step, None if its load iteration failed."""
        extra = 1 if error is None else int(np.ceil(np.log2(error) / 3))
        self.level = min(self.max_level, self.level + max(1, extra))

    def accept(self, error: float, t: float | None = None) -> None:
        """After an accepted step ending at ``t``: coarsen by one level if the error allows it
        and (when ``t`` is given) ``t`` lies on the coarser step's grid, so that steps stay
        aligned with the multiples of dt_max (the output times) and never need refining to
        land on one."""
        if error < 0.125 and self.level > 0:
            coarser = 2 * self.dt
            if t is None or abs(t / coarser - round(t / coarser)) < 1e-6:
                self.level -= 1


class _Level:
    """Factorization of one step size; columns of W = A^-1 E_R on demand, all of them (and
    S = W[R]) once :meth:`condense` has been called."""

    def __init__(self, matrix, load_dofs, stats, symmetric=False):
        # ``symmetric``: a symmetric quasi-definite matrix (SPD displacement block, negative
        # definite pressure Schur complement), factored without pivoting
        # (reduced_model.fem.factorization)
        self.lu = factor_quasi_definite(matrix) if symmetric else spla.splu(matrix.tocsc())
        self.n = matrix.shape[0]
        self.R = load_dofs
        self.stats = stats
        self.steps = 0
        self.W = None
        self.S = None
        self._columns: dict[int, np.ndarray] = {}
        self.contact_operators: dict[bytes, tuple] = {}
        stats.factorizations += 1

    def solve(self, rhs):
        self.stats.solves += 1
        return self.lu.solve(rhs)

    @property
    def condensed(self) -> bool:
        return self.W is not None

    def condense(self) -> None:
        """Build W = A^-1 E_R (|R| solves) and S = W[R]."""
        if self.W is None:
            selector = np.zeros((self.n, len(self.R)))
            selector[self.R, np.arange(len(self.R))] = 1.0
            self.W = self.solve(selector)
            self.S = np.ascontiguousarray(self.W[self.R])
            self._columns.clear()

    def columns(self, j: np.ndarray) -> np.ndarray:
        """W[:, j] (n, len(j)) for positions j in R."""
        if self.W is not None:
            return self.W[:, j]
        missing = [int(k) for k in j if int(k) not in self._columns]
        if missing:
            selector = np.zeros((self.n, len(missing)))
            selector[self.R[missing], np.arange(len(missing))] = 1.0
            solved = self.solve(selector)
            for k, col in zip(missing, solved.T):
                self._columns[k] = col
        return np.column_stack([self._columns[int(k)] for k in j]) if len(j) else \
            np.zeros((self.n, 0))


def dense_inverse(matrix: np.ndarray) -> np.ndarray:
    """A^-1 of a dense level's matrix. A = c_m M + c_d D + c_k K is symmetric positive
    definite wherever M, D, K are (a Craig-Bampton model: the reduced mass, damping and
    pressure-eliminated stiffness): then from its Cholesky factor (LAPACK dpotrf, dpotri;
    n^3/3 + n^3/3 flops against 2 n^3 for LU's, half the time on the baseline's 275
    unknowns), otherwise by LU (numpy.linalg.inv)."""
    from scipy.linalg import lapack

    factor, info = lapack.dpotrf(matrix, lower=True, clean=False)
    if info == 0:
        inverse, info = lapack.dpotri(factor, lower=True)
        if info == 0:
            # dpotri fills the lower triangle only: mirrored, copies exactly, in one compiled
            # pass (numpy's triangles and their sum take six times as long)
            from reduced_model.dynamics.step_kernel import symmetric_from_lower

            return symmetric_from_lower(inverse)
    return np.linalg.inv(matrix)


class _DenseLevel:
    """The same for a small dense system (a reduced-order model): the inverse itself, so a
    solve is a product and W, S come with the factorization."""

    def __init__(self, matrix, load_dofs, stats, inverse: np.ndarray | None = None):
        """``inverse``: A^-1 found in a level store (then ``matrix`` is not needed and the
        level counts no factorization)."""
        self.inverse = dense_inverse(matrix) if inverse is None else inverse
        self.R = load_dofs
        self.stats = stats
        self.steps = 0
        self.contact_operators: dict[bytes, tuple] = {}
        if inverse is None:
            stats.factorizations += 1

    @cached_property
    def W(self) -> np.ndarray:
        return np.ascontiguousarray(self.inverse[:, self.R])

    @cached_property
    def S(self) -> np.ndarray:
        return np.ascontiguousarray(self.W[self.R])

    @cached_property
    def symmetric(self) -> bool:
        """Whether A^-1 is exactly symmetric (dense_inverse's Cholesky route mirrors it; its
        LU fallback need not be): what the compiled step asks of it."""
        from reduced_model.dynamics.step_kernel import is_symmetric

        return is_symmetric(self.inverse)

    def solve(self, rhs):
        self.stats.solves += 1
        return self.inverse @ rhs

    condensed = True

    def condense(self) -> None:
        pass

    def columns(self, j: np.ndarray) -> np.ndarray:
        return self.W[:, j]


class GeneralizedAlpha:
    """Adaptive generalized-alpha for sparse M, D, K (M, D may vanish on algebraic unknowns,
    which ``error_mask`` then leaves out of the error estimate), or dense ones (a reduced-order
    model), with the load acting on the unknowns ``load_dofs`` (all of them by default).
    Each step's load fixed point starts from the step's dynamics under the load extrapolated
    from the last two steps (``load_predictor``; off: from Newmark's u_hat): the baseline's
    breath then takes 817 load iterations where u_hat took 1,145."""

    def __init__(self, M, D, K, error_mask: np.ndarray, load_dofs: np.ndarray | None = None,
                 rtol: float = 1e-3, atol: float = 1e-6, dt_min: float = 1e-7,
                 dt_max: float = 1e-2, rho_inf: float = 0.8, max_fixed_point: int = 25,
                 fixed_point_tol: float = 0.1,
                 condense_after_steps: int = CONDENSE_AFTER_STEPS,
                 max_steps: int | None = None, load_predictor: bool = True,
                 level_store=None):
        self.dense = isinstance(K, np.ndarray)
        #: where dense levels' inverses are kept between runs
        #: (reduced_model.dynamics.reduction_cache.LevelStore; None: none)
        self.level_store = level_store if self.dense else None
        if self.dense:
            self.M, self.D, self.K = (np.ascontiguousarray(X) for X in (M, D, K))
        else:
            self.M, self.D, self.K = M.tocsr(), D.tocsr(), K.tocsr()
        self.mask = np.asarray(error_mask, dtype=bool)
        n = self.K.shape[0]
        self.load_dofs = np.arange(n) if load_dofs is None else np.asarray(load_dofs)
        #: The load subset as a slice where it is one (a view, not a copy, at every use).
        self._R = slice(int(self.load_dofs[0]), int(self.load_dofs[-1]) + 1) if (
            len(self.load_dofs) and np.array_equal(
                self.load_dofs, np.arange(self.load_dofs[0], self.load_dofs[-1] + 1))
        ) else self.load_dofs
        self.rtol, self.atol = rtol, atol
        self.dt_min, self.dt_max = dt_min, dt_max
        self.alpha_m, self.alpha_f, self.beta, self.gamma = alpha_parameters(rho_inf)
        self.max_fixed_point = max_fixed_point
        self.fixed_point_tol = fixed_point_tol
        self.condense_after_steps = condense_after_steps
        self.max_steps = max_steps
        self.stats = IntegratorStats()
        self._levels: dict[float, _Level] = {}
        #: VolumeConstraint (NewtonGeneralizedAlpha only) and its pressure so far (Pa)
        self.volume = None
        self.volume_pressure = 0.0
        #: (time, load) of the accepted step before the current one (the load predictor's)
        self._previous_load = None
        self.load_predictor = load_predictor
        #: A compiled step for dense levels (reduced_model.dynamics.compiled_step.CompiledStep
        #: .step), taking over :meth:`step` there with the same answer; None: this class's.
        self.step_kernel = None

    def _level(self, dt: float) -> _Level:
        level = self._levels.get(dt)
        if level is None:
            am, af, b, g = self.alpha_m, self.alpha_f, self.beta, self.gamma

            def matrix():
                return (1 - am) / (b * dt**2) * self.M + (1 - af) * g / (b * dt) * self.D \
                    + (1 - af) * self.K

            if self.level_store is not None:
                # a level of the step control (dt_max / 2^k) recurs in later runs; a step cut
                # short to meet an output time need not
                ratio = self.dt_max / dt
                regular = ratio >= 1 and float(2 ** round(np.log2(ratio))) == ratio
                inverse, computed = self.level_store.inverse(
                    (dt, am, af, b, g), self.K.shape[0], lambda: dense_inverse(matrix()),
                    keep=regular)
                level = _DenseLevel(None, self.load_dofs, self.stats, inverse)
                self.stats.factorizations += int(computed)
            else:
                kind = _DenseLevel if self.dense else _Level
                level = kind(matrix(), self.load_dofs, self.stats)
            self._levels[dt] = level
        return level

    def _scale(self, u):
        return self.atol + self.rtol * np.max(np.abs(u), initial=0.0)

    def _contact(self, level, x, guess, contact, active, frozen=False, warn=True):
        """Hold the active contact points of the load-subset iterate x at zero gap: x + Z lam
        with Z = W[R] G, G^T (x + Z lam) = r. Returns (x, active, lam, Z columns of W used).
        ``frozen``: the active set as given, none entering or leaving; ``warn``: say so in the
        stats when the active set does not settle."""
        if contact is None:
            return x, active, np.zeros(0), None
        base = x
        at_guess = None
        for _ in range(2 * len(contact.dofs) + 1):
            x, lam, WG = base, np.zeros(0), None
            idx = np.flatnonzero(active)
            if idx.size:
                if at_guess is None:
                    at_guess = contact.gap_fn(guess)
                gap, slope = at_guess
                dx, dy, s = contact.dofs[idx, 0], contact.dofs[idx, 1], slope[idx]
                WG, Z, inverse = self._contact_operators(level, idx, dx, dy, s)
                # g_lin(x) = gap(guess) + (-s, 1).(x - guess) = 0 on the active points
                target = guess[dy] - s * guess[dx] - gap[idx]
                lam = inverse @ (target - (x[dy] - s * x[dx]))
                x = base + Z @ lam
            if frozen:
                return x, active, lam, WG
            gap_new, _ = contact.gap_fn(x)
            entering = gap_new < -1e-12 * (1 + np.abs(gap_new).max())
            if not idx.size and not entering.any():
                return x, active, lam, WG
            new_active = active | entering
            if idx.size:
                new_active[idx[lam < 0]] = False
            if np.array_equal(new_active, active):
                return x, active, lam, WG
            active = new_active
        if warn:
            self.stats.warnings.append(CONTACT_UNSETTLED)
        return x, active, lam, WG

    #: Bytes of contact operators a level keeps before it starts afresh: the baseline's
    #: breath meets 6-35 active sets a step size, 6 MB in all reduced and 38 MB for the full
    #: model (55 MB at 4,377 unknowns); a longer run or finer mesh stays bounded.
    CONTACT_OPERATORS_BYTES = 32e6

    def _contact_operators(self, level, idx, dx, dy, s):
        """For the active points ``idx`` (unknowns ``dx``, ``dy``, wall slopes ``s``) on this
        step size: WG = W[:, dy] - W[:, dx] s (n, k), Z = WG[R] and the inverse of the
        active points' compliance G^T Z (k, k): the Woodbury correction's pieces, kept on the
        level for the next iterate and step with the same set and slopes."""
        key = idx.tobytes() + s.tobytes()
        found = level.contact_operators.get(key)
        if found is None:
            WG = level.columns(dy) - level.columns(dx) * s if np.any(s) else level.columns(dy)
            Z = WG[self._R]
            found = (WG, Z, np.linalg.inv(Z[dy] - s[:, None] * Z[dx]))
            kept = level.contact_operators
            if sum(a.nbytes for v in kept.values() for a in v) > self.CONTACT_OPERATORS_BYTES:
                kept.clear()
            kept[key] = found
        return found

    def _predicted_load(self, t, dt, f_n):
        """The load at t + dt extrapolated linearly from f_n (at t) and the previous accepted
        step's (``_previous_load``, (time, load)); f_n itself without one."""
        if self._previous_load is None:
            return f_n
        t_prev, f_prev = self._previous_load
        return f_n + (f_n - f_prev) * (dt / (t - t_prev))

    def step(self, t, dt, u, v, a, f_n, forcing_fn, contact, active,
             force=False) -> StepResult | None:
        """One step; None if the load iteration did not converge (with ``force``, its last
        iterate instead, and a warning). ``f_n`` and the forcing live on the load subset."""
        level = self._level(dt)
        if self.step_kernel is not None and self.dense and contact is not None \
                and level.symmetric:
            return self.step_kernel(self, level, t, dt, u, v, a, f_n, active, force)
        am, af, b, g = self.alpha_m, self.alpha_f, self.beta, self.gamma
        R = self._R
        u_hat = u + dt * v + dt**2 * (0.5 - b) * a
        v_hat = v + dt * (1 - g) * a
        history = self.M @ ((1 - am) / (b * dt**2) * u_hat - am * a) \
            + self.D @ ((1 - af) * (g / (b * dt) * u_hat - v_hat) - af * v) \
            - af * (self.K @ u)
        history[R] += af * f_n
        level.steps += 1
        if level.steps >= self.condense_after_steps and len(self.load_dofs) <= MAX_CONDENSED:
            level.condense()
        condensed = level.condensed
        if condensed:
            y0 = level.solve(history)
            y0_sub = y0[R]

        def response(load):
            """The step's state under ``load`` on the load subset: (its subset, the whole
            state, None when condensed)."""
            if condensed:
                return y0_sub + (1 - af) * (level.S @ load), None
            rhs = history.copy()
            rhs[R] += (1 - af) * load
            whole = level.solve(rhs)
            return whole[R], whole

        if self.load_predictor:
            # The first iterate: the step's own dynamics under the load extrapolated from the
            # last two accepted steps (a second-order predictor of the interface load), on
            # the wall where it would cross it, the active set starting from its one.
            guess = response(self._predicted_load(t, dt, f_n))[0]
            if contact is not None:
                guess, active = self._contact(level, guess, guess, contact, active,
                                              warn=False)[:2]
        else:
            guess = u_hat[R]  # Newmark's predictor: the load's change over the step left out
        omega, residual = 1.0, None
        seen, frozen = [active], False
        for _ in range(self.max_fixed_point):
            self.stats.fixed_point_iterations += 1
            f_new = forcing_fn(t + dt, guess)
            trial, full = response(f_new)
            new, active_new, lam, WG, frozen, settled = self._contact_of_iterate(
                level, trial, guess, contact, active, frozen, seen)
            change = np.max(np.abs(new - guess), initial=0.0) / self._scale(new)
            if change < self.fixed_point_tol and settled:
                guess, active = new, active_new
                break
            # Aitken's dynamic relaxation of the fixed point (Kuttler & Wall 2008,
            # Comput. Mech. 43:61), restarted when the contact set changes.
            r_new = new - guess
            if residual is not None and settled:
                dr = r_new - residual
                denom = float(dr @ dr)
                if denom > 0:
                    omega = float(np.clip(-omega * (residual @ dr) / denom, 0.05, 1.5))
            else:
                omega = 1.0
            residual = r_new
            guess, active = guess + omega * r_new, active_new
        else:
            # Not within fixed_point_tol: a change below the local error tolerance itself is
            # still accepted (a load with kinks, such as a jumping throat, can stall there).
            if change >= 1.0 and not force:
                return None
            if change >= 1.0:
                self.stats.warnings.append(unconverged_load_warning(t + dt, dt, change))
        if condensed:
            u_new = y0 + level.W @ ((1 - af) * f_new)
        else:
            u_new = full
        if WG is not None:
            u_new = u_new + WG @ lam
        return self._result(t, dt, u_new, u_hat, v_hat, a, forcing_fn, active, lam)

    def _contact_of_iterate(self, level, trial, guess, contact, active, frozen, seen):
        """:meth:`_contact` of an iterate, and (new, active, lam, WG, frozen, settled). When
        the load and the contact set chase each other (a point whose contact changes the flow
        enough to release it, and back: a set already ``seen`` this step), every point of the
        cycle is held at the wall for the rest of this step's iteration; the next step
        revisits."""
        new, active_new, lam, WG = self._contact(level, trial, guess, contact, active, frozen)
        settled = active_new is active or np.array_equal(active_new, active)
        if not settled and any(np.array_equal(active_new, s) for s in seen):
            active_new = active | active_new
            new, active_new, lam, WG = self._contact(level, trial, guess, contact, active_new,
                                                     frozen=True)
            frozen = True
        seen.append(active_new)
        settled = active_new is active or np.array_equal(active_new, active)
        return new, active_new, lam, WG, frozen, settled

    def _result(self, t, dt, u_new, u_hat, v_hat, a, forcing_fn, active, lam) -> StepResult:
        """The step's velocity, acceleration and local error (Zienkiewicz & Xie) from its
        displacement ``u_new``."""
        b, g = self.beta, self.gamma
        a_new = (u_new - u_hat) / (b * dt**2)
        v_new = v_hat + g * dt * a_new
        error = (b - 1 / 6) * dt**2 * (a_new - a)
        scale = self.atol + self.rtol * np.max(np.abs(u_new[self.mask]), initial=0.0)
        err = float(np.max(np.abs(error[self.mask]), initial=0.0) / scale)
        return StepResult(u=u_new, v=v_new, a=a_new, load=forcing_fn(t + dt, u_new[self._R]),
                          active=active, contact_multipliers=lam, error=err)

    def run(self, u0: np.ndarray, t0: float, t_end: float, dt0: float,
            forcing_fn: Callable[[float, np.ndarray], np.ndarray],
            on_step: Callable[[float, np.ndarray, np.ndarray, StepResult | None], None],
            output_times=(), contact: ContactPoints | None = None,
            progress: Callable[[float], None] | None = None) -> None:
        """Integrate from rest at u0 (t0) to t_end, calling ``on_step(t, u, active, result)`` at
        t0 (``result`` None) and after each accepted step (``result`` its
        :class:`StepResult`); each time in
        ``output_times`` is stepped on exactly. ``forcing_fn(t, u[load_dofs])`` returns the
        load on ``load_dofs``; ``contact.dofs`` index that subset too. Step sizes follow
        :class:`StepSizeController`.
        """
        u, v, a = u0.copy(), np.zeros_like(u0), np.zeros_like(u0)
        f_n = forcing_fn(t0, u[self.load_dofs])
        self._previous_load = None
        active = np.zeros(0 if contact is None else len(contact.dofs), dtype=bool)
        t = t0
        control = StepSizeController(self.dt_max, self.dt_min, dt0)
        targets = sorted(float(x) for x in output_times if t0 < x < t_end) + [t_end]
        next_target = 0  # the first target past t (t only grows)
        on_step(t, u, active, None)
        while t < t_end - 1e-9 * self.dt_max:
            if self.max_steps is not None and \
                    self.stats.accepted + self.stats.rejected >= self.max_steps:
                self.stats.stopped = True
                self.stats.warnings.append(
                    f"stopped at t = {t:.6g} s after {self.max_steps} steps (solver.max_steps)")
                break
            while targets[next_target] <= t + 1e-9 * self.dt_max:
                next_target += 1
            target = targets[next_target]
            remaining = target - t
            control.fit(remaining)  # land on the target with the steps already in use
            h = dt = control.dt
            if remaining < dt * (1 - 1e-6):
                h = remaining  # a target off the power-of-two grid: one step of its own
            result = self.step(t, h, u, v, a, f_n, forcing_fn, contact, active)
            if result is None or result.error > 1.0:
                self.stats.rejected += 1
                if not control.at_floor:
                    control.reject(None if result is None else result.error)
                    continue
                if result is None:
                    result = self.step(t, h, u, v, a, f_n, forcing_fn, contact, active,
                                       force=True)
                    if result is None:
                        self.stats.stopped = True
                        self.stats.warnings.append(
                            f"stopped at t = {t:.6g} s: no step down to {h:.3g} s converges"
                            + (f" ({self.failure})" if getattr(self, "failure", None) else ""))
                        break
                else:
                    self.stats.warnings.append(
                        f"error {result.error:.2g} x tolerance at t = {t:.6g} s with the "
                        f"smallest step {h:.3g} s")
            self._previous_load = (t, f_n)
            u, v, a, f_n, active = result.u, result.v, result.a, result.load, result.active
            self.volume_pressure += result.volume_pressure_increment
            t = target if abs(h - remaining) <= 1e-6 * dt else t + h
            if h != dt:
                self._levels.pop(h, None)
            self.stats.accepted += 1
            self.stats.smallest_step_s = min(self.stats.smallest_step_s, h)
            on_step(t, u, active, result)
            if progress is not None:
                progress(t)
            control.accept(result.error)


class NewtonGeneralizedAlpha(GeneralizedAlpha):
    """Generalized-alpha for M a + D v + f_int(u) = f(t, u) with a nonlinear internal force
    (the finite-strain velum): at every step, Newton's method on

        r(u1) = M a_(1-am) + D v_(1-af) + (1 - af) f_int(u1) + af f_int(u0)
                - (1 - af) f(t1, u1) - af f(t0, u0) = 0,

    the internal force interpolated like the load (so that for f_int = K u it is the linear
    scheme, same error estimate and step control). The Jacobian is
    (1 - am) / (beta dt^2) M + (1 - af) gamma / (beta dt) D + (1 - af) K_t(u): the tangent of
    the internal force, the load's dependence on u left to the iteration (a modified Newton
    method for the coupled residual, as the fixed point of the linear scheme). The factorized
    Jacobian is kept from step to step while its iterations converge in at most
    ``reuse_iterations``, and refreshed when the step size changes, when an iteration stops
    contracting, or after a step that needed more; contact is held exactly on each update
    (the Woodbury correction of the linear scheme, on this factorization). A step whose
    Newton iteration does not settle, or whose state turns an element inside out
    (``internal_force`` raising ``failure_types``), is rejected and retried smaller.
    ``stats.newton_iterations`` counts the iterations, ``stats.jacobians`` the
    factorizations."""

    def __init__(self, M, D, internal_force, tangent, error_mask, load_dofs=None,
                 failure_types: tuple = (), reuse_iterations: int = 4, **kwargs):
        zero = sp.csr_matrix(M.shape)
        super().__init__(M, D, zero, error_mask, load_dofs=load_dofs, **kwargs)
        self.internal_force, self.tangent = internal_force, tangent
        self.failure_types = tuple(failure_types)
        self.reuse_iterations = reuse_iterations
        self._jacobians: dict[float, _Level] = {}
        self._refresh = True
        self._f_int_cache = (None, None)
        self.failure = None
        self.stats.newton_iterations = 0
        self.stats.jacobians = 0

    def _f_int(self, u):
        if self._f_int_cache[0] is u:
            return self._f_int_cache[1]
        f = self.internal_force(u)
        self._f_int_cache = (u, f)
        return f

    def _newton_level(self, dt, x):
        am, af, b, g = self.alpha_m, self.alpha_f, self.beta, self.gamma
        A = (1 - am) / (b * dt**2) * self.M + (1 - af) * g / (b * dt) * self.D \
            + (1 - af) * self.tangent(x)
        level = self._jacobians[dt] = _Level(A, self.load_dofs, self.stats, symmetric=True)
        self._refresh = False
        self.stats.jacobians += 1
        return level

    def step(self, t, dt, u, v, a, f_n, forcing_fn, contact, active,
             force=False) -> StepResult | None:
        try:
            return self._step(t, dt, u, v, a, f_n, forcing_fn, contact, active, force)
        except self.failure_types as exc:
            self.failure = str(exc)
            self._refresh = True
            return None

    def _step(self, t, dt, u, v, a, f_n, forcing_fn, contact, active, force):
        am, af, b, g = self.alpha_m, self.alpha_f, self.beta, self.gamma
        R = self._R
        u_hat = u + dt * v + dt**2 * (0.5 - b) * a
        v_hat = v + dt * (1 - g) * a
        # the residual's part fixed during the step
        history = self.M @ (am * a - (1 - am) / (b * dt**2) * u_hat) \
            + self.D @ (af * v + (1 - af) * (v_hat - g / (b * dt) * u_hat)) \
            + af * self._f_int(u)
        history[R] -= af * f_n
        c_m, c_d = (1 - am) / (b * dt**2), (1 - af) * g / (b * dt)
        level = self._jacobians.get(dt)
        if self._refresh or level is None:
            if self._refresh:
                self._jacobians.clear()
            level = self._newton_level(dt, u_hat)
        x = u_hat.copy()
        seen, frozen, previous_change, change = [active], False, np.inf, np.inf
        volume, increment = self.volume, 0.0
        if volume is not None:
            forcing_fn = self._with_volume_pressure(forcing_fn)
        for iteration in range(1, self.max_fixed_point + 1):
            self.stats.newton_iterations += 1
            self.stats.fixed_point_iterations += 1
            f_new = forcing_fn(t + dt, x[R])
            r = history + c_m * (self.M @ x) + c_d * (self.D @ x) + (1 - af) * self._f_int(x)
            r[R] -= (1 - af) * f_new
            full = x - level.solve(r)
            if volume is not None:
                full, increment = self._hold_volume(level, full, x[R], af)
            _, active_new, lam, WG, frozen, settled = self._contact_of_iterate(
                level, full[R], x[R], contact, active, frozen, seen)
            if WG is not None:
                full = full + WG @ lam
            change = np.max(np.abs(full - x)[self.mask], initial=0.0) / \
                self._scale(full[self.mask])
            x, active = full, active_new
            if change < self.fixed_point_tol and settled:
                break
            if change > 0.5 * previous_change and iteration > 1:
                level = self._newton_level(dt, x)  # not contracting: a fresh Jacobian
            previous_change = change
        else:
            self._refresh = True
            if change >= 1.0 or not force:
                self.failure = (f"Newton's method did not settle in {self.max_fixed_point} "
                                f"iterations (last change {change:.2g} x the error scale)")
                return None
            self.stats.warnings.append(
                f"Newton iteration unconverged at t = {t + dt:.6g} s with the smallest step "
                f"{dt:.3g} s (last change {change:.2g} x the error scale); step accepted")
        if iteration > self.reuse_iterations:
            self._refresh = True
        result = self._result(t, dt, x, u_hat, v_hat, a, forcing_fn, active, lam)
        if volume is not None:
            result.load = result.load + increment * volume.load_per_pressure(x[R])
            result.volume_pressure_increment = increment
        return result

    def _with_volume_pressure(self, forcing_fn):
        """The load with the volume constraint's pressure so far on the cavity's faces."""
        volume, pressure = self.volume, self.volume_pressure

        def forcing(t, z):
            return forcing_fn(t, z) + pressure * volume.load_per_pressure(z)

        return forcing

    def _hold_volume(self, level, full, guess, af):
        """The iterate ``full`` moved along A^-1 of the cavity's load per unit pressure (at
        the iterate ``guess`` it came from) to the target area, linearized: (moved iterate,
        the pressure increment over the step's start)."""
        volume, R = self.volume, self._R
        direction = np.zeros(len(full))
        direction[R] = (1 - af) * volume.load_per_pressure(guess)
        y = level.solve(direction)
        slope = float(volume.load_per_pressure(full[R]) @ y[R])
        increment = (volume.target - volume.area(full[R])) / slope
        return full + increment * y, increment
