"""Newton's method with continuation for the discretized steady Navier–Stokes equations
(:class:`.discrete.SteadyFlow`).

The drive (the prescribed inflow's size, or the inlet's total pressure) is scaled by s, from a
Stokes solution up to s = 1. Natural-parameter continuation first: each step a Newton solve
at a given s with the exact Jacobian and a sparse direct solve, from the secant predictor,
the step doubled after a quick convergence and halved after a failure. Where it fails twice
running, the steady branch may turn back in s (a fold, where the Jacobian is singular and
no solution exists just beyond it): the run goes on by Keller's pseudo-arclength
continuation (Keller 1977; Seydel, *Practical Bifurcation and Stability Analysis*, 2010,
§4.5), which follows the branch by its length in (x, s), passes folds, and stops where the
branch crosses s = 1 (a last Newton solve at exactly s = 1). A solve has converged when the
residual's norm (over the free unknowns) falls below ``tolerance`` times that of the zero
field at the same drive (the Stokes problem's size); the run is ``steady`` when s = 1 has
converged, ``not_converged`` when the step falls below its floor or the Newton budget is
spent (the last converged state kept and said).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, NamedTuple

import numpy as np
from scipy import sparse

from pipeline.fe_cfd.discrete import SteadyFlow, sparse_solve


@dataclass
class NewtonReport:
    status: str                    # steady | not_converged | diverged
    newton_steps: int = 0          # Newton iterations over all continuation steps
    chord_steps: int = 0           # chord steps on a kept factorization (:func:`newton`)
    picard_steps: int = 0          # Picard steps where Newton's direction failed
    continuation_steps: int = 0    # drive values solved
    drive_reached: float = 0.0     # the last s solved (1 when steady)
    residual: float | None = None  # the last solve's relative residual
    turning_points: list = field(default_factory=list)  # s where the branch turned back
    stall_point: tuple | None = None  # where a stalled branch's tangent peaks (tangent_peak)
    wall_time_s: float = 0.0
    message: str = ""
    history: list = field(default_factory=list)  # (s, Newton iterations, relative residual)



#: The backtracking line search's smallest step fraction, and Armijo's sufficient decrease:
#: a Newton step x + λδ is accepted when ‖R‖ falls by at least a fraction 10⁻⁴ λ of itself
#: (Dennis & Schnabel 1996, §6.3; Kelley 2003, §1.6), λ halved from 1 down to this floor.
MIN_STEP_FRACTION = 1.0 / 64
SUFFICIENT_DECREASE = 1e-4


#: A chord step (the last factorization reused, Kelley 2003, §2.3: Shamanskii's method) is
#: kept when it cuts the residual to at most this fraction; otherwise a fresh Jacobian is
#: cheaper than more chord steps. Chord steps start once a full Newton step (λ = 1) has been
#: taken, inside Newton's basin.
CHORD_CONTRACTION = 0.25


#: Deuflhard's restricted monotonicity test (Deuflhard, *Newton Methods for Nonlinear
#: Problems*, 2004, §3.3.3, the test of his NLEQ-ERR): a damped step x + λδ is accepted when
#: the simplified Newton correction there, δ̄ = −J(x)⁻¹R(x + λδ) (a back-substitution on the
#: step's own factorization), is at most 1 − λ/4 of ‖δ‖. Affine covariant: it measures the
#: error, not the residual, whose norm mixes momentum and continuity rows and is ruled by
#: the few cells of the shear layer. Measured from the coarser level's solution on the
#: Re 300 cosine bump at level medium: 9 Newton steps to the full drive, against 40 (24 of
#: them in two failed homotopy steps) with Armijo's test on ‖R‖; from Stokes flow at level
#: small, along the continuation, 161 against 139, so the continuation keeps ‖R‖.
RESTRICTED_MONOTONICITY = 0.25


class NewtonSolve(NamedTuple):
    converged: bool
    state: np.ndarray
    iterations: int     # Jacobians factorized (and a Picard matrix where it steps)
    relative: float     # the last relative residual
    chord_steps: int    # back-substitutions on a kept factorization
    picard_steps: int   # of the iterations, Picard's (Newton's direction failed)


def newton(flow: SteadyFlow, x: np.ndarray, s: float, tolerance: float, max_iterations: int,
           monotonicity: str = "residual") -> NewtonSolve:
    """Newton's method at drive s from ``x``, damped by backtracking (the step x + λδ with
    the largest λ = 1, ½, ¼, … down to :data:`MIN_STEP_FRACTION` that passes the
    ``monotonicity`` test): ``residual``, Armijo's decrease of ‖R‖
    (:data:`SUFFICIENT_DECREASE`); ``error``, Deuflhard's restricted monotonicity test
    (:data:`RESTRICTED_MONOTONICITY`). Where no λ passes (far from the solution, where the
    step is long and the convective term's curvature rules), Picard's step
    (:meth:`.SteadyFlow.picard_matrix`) under the same test instead: its iteration
    converges from much farther away, and once near, Newton's steps take over again. Where
    that fails too it gives up (a shorter continuation step is cheaper than more
    iterations). After a full Newton step, chord steps on the same factorization while they
    contract the residual (:data:`CHORD_CONTRACTION`); near the solution the convergence is
    that of Newton's method at a fraction of its cost."""
    if monotonicity not in ("residual", "error"):
        raise ValueError(f"monotonicity {monotonicity!r}: residual or error")
    x = flow.with_prescribed(x, s)
    scale = flow.reference_norm(s)
    chords = picards = 0

    def relative_norm(state):
        r = flow.residual(state, s)
        return r, float(np.linalg.norm(r[flow.free])) / scale

    def line_search(step):
        """(λ, R(x + λδ), its relative norm, the simplified correction −J⁻¹R(x + λδ) where
        the test computed it), or None."""
        size = float(np.linalg.norm(step[flow.free]))
        fraction = 1.0
        while fraction >= MIN_STEP_FRACTION:
            r_try, relative_try = relative_norm(x + fraction * step)
            if np.isfinite(relative_try):
                if monotonicity == "residual":
                    if relative_try <= (1 - SUFFICIENT_DECREASE * fraction) * relative:
                        return fraction, r_try, relative_try, None
                else:
                    simplified = flow.solve_factorized(-r_try)
                    if np.linalg.norm(simplified[flow.free]) <= \
                            (1 - RESTRICTED_MONOTONICITY * fraction) * size:
                        return fraction, r_try, relative_try, simplified
            fraction *= 0.5
        return None

    r, relative = relative_norm(x)
    for iteration in range(1, max_iterations + 1):
        step = flow.solve_free(flow.jacobian(x), -r)
        accepted, newton_direction = line_search(step), True
        if accepted is None:
            step = flow.solve_free(flow.picard_matrix(x), -r)
            accepted, newton_direction = line_search(step), False
            if accepted is None:
                return NewtonSolve(False, x, iteration, relative, chords, picards)
            picards += 1
        fraction, r, relative, chord = accepted
        x = x + fraction * step
        while newton_direction and fraction == 1.0 and relative > tolerance:
            trial = x + (chord if chord is not None else flow.solve_factorized(-r))
            chord = None
            r_try, relative_try = relative_norm(trial)
            if not relative_try <= CHORD_CONTRACTION * relative:
                break
            x, r, relative = trial, r_try, relative_try
            chords += 1
        if relative <= tolerance:
            return NewtonSolve(True, x, iteration, relative, chords, picards)
    return NewtonSolve(False, x, max_iterations, relative, chords, picards)

def distance(dx: np.ndarray, ds: float) -> float:
    """The arclength metric: ‖(δx, δs)‖ = √(|δx|²/N + δs²), N the number of unknowns
    (velocities of order 1 in these units, so the state and the drive weigh alike)."""
    return float(np.sqrt(dx @ dx / dx.size + ds * ds))

def bordered_step(flow: SteadyFlow, jacobian: sparse.csr_matrix, column: np.ndarray,
                  row: np.ndarray, corner: float, r: np.ndarray, arc: float
                  ) -> tuple[np.ndarray, float]:
    """(δx, δs) of [[A, c], [bᵀ, d]] (δx, δs) = −(r, a), A the free system of ``jacobian``:
    by Keller's block elimination, δx = z₁ + δs z₂ with A z₁ = −r, A z₂ = −c, and
    δs = −(a + b·z₁) / (d + b·z₂), two back-substitutions on A's factorization (its pattern's
    analysis kept); the whole bordered matrix solved instead where that elimination breaks
    down (A singular to working precision at a fold, or a small denominator)."""
    matrix = flow.free_system(jacobian)
    try:
        flow.linear_solver.factorize(matrix)
        z = flow.linear_solver.solve(np.column_stack([-r, -column]))
        denominator = corner + row @ z[:, 1]
        ds = -(arc + row @ z[:, 0]) / denominator
        if np.all(np.isfinite(z)) and abs(denominator) > 1e-8 * (abs(corner) + np.abs(
                row) @ np.abs(z[:, 1])):
            return z[:, 0] + ds * z[:, 1], float(ds)
    except Exception:  # noqa: BLE001 - a singular A: the bordered solve below
        pass
    bordered = sparse.bmat([[matrix, column[:, None]], [row[None, :], np.array([[corner]])]],
                           format="csr")
    step = sparse_solve(bordered, -np.append(r, arc))
    return step[:-1], float(step[-1])


def _fixed_drive(flow: SteadyFlow) -> tuple[np.ndarray, np.ndarray]:
    """(g, rows): the prescribed values at a drive of 1 (x_f = s g) and the mask of their
    rows."""
    g = np.zeros(flow.n_u + flow.n_p)
    g[flow.fixed] = flow.fixed_values
    rows = np.zeros(g.size, dtype=bool)
    rows[flow.fixed] = True
    return g, rows


def _drive_column(flow: SteadyFlow, x: np.ndarray) -> np.ndarray:
    """∂/∂s of the extended residual (the fixed rows x_f − s g) at x."""
    g, rows = _fixed_drive(flow)
    column = flow.drive_derivative(x)
    column[rows] = -g[rows]
    return column


def keller_tangent(flow: SteadyFlow, x: np.ndarray, previous: tuple[float, np.ndarray]
                   ) -> tuple[float, np.ndarray]:
    """The branch's unit tangent (ṫₛ, ṫₓ) at a solution x (Keller 1977; Seydel 2010,
    §4.5): ∂R/∂x ṫₓ + ∂R/∂s ṫₛ = 0, of unit length in :func:`distance`'s metric, oriented as
    ``previous`` (ṫₓ_prev·ṫₓ/N + ṫₛ_prev ṫₛ = 1 > 0), from the bordered system with that row,
    which is regular at a fold where ∂R/∂x is singular. Near a fold it turns toward the
    null vector of ∂R/∂x as the branch does, where a secant through the last two solutions
    lags a step behind."""
    ts_prev, tx_prev = previous
    n = x.size
    dx, ds = bordered_step(flow, flow.jacobian(x), _drive_column(flow, x), tx_prev / n,
                           ts_prev, np.zeros(n), -1.0)
    size = distance(dx, ds)
    return ds / size, dx / size


def tangent_peak(flow: SteadyFlow, tx: np.ndarray) -> tuple[float, float]:
    """The point (nondimensional x, y) of the velocity unknown where a branch's tangent ṫₓ is
    largest: where a stalled continuation's branch changes. A fold of the flow moves a region
    (a shear layer, a recirculation); a tangent peaked on one line of nodes where the cells
    are coarse is the mark of a grid-scale mode of the discretization instead."""
    k = int(np.argmax(np.abs(tx[:flow.n_u])))
    x, y = flow.u_basis.doflocs[:, k]
    return float(x), float(y)


def arclength_newton(flow: SteadyFlow, x: np.ndarray, s: float, anchor: tuple[float, np.ndarray],
                     tangent: tuple[float, np.ndarray], length: float, tolerance: float,
                     max_iterations: int) -> tuple[bool, np.ndarray, float, int, float]:
    """Newton's method on the extended system R(x, s) = 0 (the prescribed values
    x_f = s g on the fixed rows) and ṫₓ·(x − x₀)/N + ṫₛ (s − s₀) = ``length``, from
    (x, s): (converged, x, s, iterations, relative residual). The bordered matrix
    [[∂R/∂x, ∂R/∂s], [ṫₓᵀ/N, ṫₛ]] stays regular at a fold, where ∂R/∂x is singular. Damped
    as :func:`newton` is, on the norm of (relative residual, arclength equation over the
    step's length)."""
    (s0, x0), (ts, tx) = anchor, tangent
    n = x.size
    g, fixed_rows = _fixed_drive(flow)
    x = x.copy()

    def extended(x, s):
        r = flow.residual(x, s)
        r[fixed_rows] = x[fixed_rows] - s * g[fixed_rows]
        return r, float(tx @ (x - x0) / n + ts * (s - s0) - length)

    def merit(x, s):
        r, arc = extended(x, s)
        relative = float(np.linalg.norm(r[flow.free])) / flow.reference_norm(s)
        return r, arc, relative, float(np.hypot(relative, arc / length))

    r, arc, relative, size = merit(x, s)
    for iteration in range(1, max_iterations + 1):
        dx, ds = bordered_step(flow, flow.jacobian(x), _drive_column(flow, x), tx / n, ts, r,
                               arc)
        fraction = 1.0
        while True:
            trial = merit(x + fraction * dx, s + fraction * ds)
            if np.isfinite(trial[3]) and trial[3] <= (1 - SUFFICIENT_DECREASE * fraction) * size:
                break
            fraction *= 0.5
            if fraction < MIN_STEP_FRACTION:
                return False, x, s, iteration, relative
        x, s = x + fraction * dx, s + fraction * ds
        r, arc, relative, size = trial
        if relative <= tolerance and np.max(np.abs(r[fixed_rows]), initial=0.0) <= 1e-12:
            return True, x, s, iteration, relative
    return False, x, s, max_iterations, relative

def arclength(flow: SteadyFlow, points: list, report: NewtonReport, tolerance: float,
               max_iterations: int, min_length: float, max_newton_steps: int,
               progress) -> tuple[float, np.ndarray]:
    """Pseudo-arclength continuation from the last two converged ``points`` [(s, x), …]
    until the branch crosses s = 1 (returns (1, x)) or the step or the budget runs out
    (returns the last converged (s, x), s < 1); each step's predictor and hyperplane along
    the branch's tangent at the last solution (:func:`keller_tangent`, the first one
    oriented by the secant through the two points)."""
    (s_a, x_a), (s_b, x_b) = points[-2:]
    length = distance(x_b - x_a, s_b - s_a)
    tangent = keller_tangent(flow, x_b, ((s_b - s_a) / length, (x_b - x_a) / length))
    while report.newton_steps < max_newton_steps:
        (s_a, x_a), (s_b, x_b) = points[-2:]
        guess_s, guess_x = s_b + length * tangent[0], x_b + length * tangent[1]
        ok, x, s, iterations, relative = arclength_newton(
            flow, guess_x, guess_s, (s_b, x_b), tangent, length, tolerance, max_iterations)
        report.newton_steps += iterations
        report.history.append((s, iterations, relative))
        if progress:
            progress(f"arclength {length:.3g}: s = {s:.5g} "
                     f"{'converged' if ok else 'failed'} in {iterations} Newton steps, "
                     f"residual {relative:.2e}")
        if ok and (s - s_b) * (s_b - s_a) < 0 and s_b not in report.turning_points[-1:]:
            report.turning_points.append(s_b)
        if ok and s >= 1.0:
            guess = x_b + (x - x_b) * (1.0 - s_b) / (s - s_b)
            ok_end, x_end, iterations, relative, chords, picards = newton(
                flow, guess, 1.0, tolerance, max_iterations)
            report.newton_steps += iterations
            report.chord_steps += chords
            report.picard_steps += picards
            report.history.append((1.0, iterations, relative))
            if ok_end:
                report.continuation_steps += 1
                report.residual = relative
                return 1.0, x_end
            ok = False
        if ok:
            points.append((s, x))
            del points[:-2]
            tangent = keller_tangent(flow, x, tangent)
            report.continuation_steps += 1
            report.residual = relative
            if iterations <= 4:
                length *= 2.0
        else:
            length *= 0.5
            if length < min_length:
                report.message = (f"the arclength continuation stalled at s = {s_b:.4g} "
                                  f"of the drive (step below {min_length:g})")
                report.stall_point = tangent_peak(flow, tangent[1])
                return points[-1]
    report.message = (f"{report.newton_steps} Newton steps spent before the full drive "
                      f"(reached s = {points[-1][0]:.4g})")
    return points[-1]

class _Homotopy:
    """The Newton homotopy H(x, t) = R(x) − (1 − t) R(x₀) at the full drive, posed as a
    :class:`.SteadyFlow` for :func:`newton` (its drive argument is t): x₀ solves it at
    t = 0, the flow's own problem is t = 1 (Allgower & Georg, *Introduction to Numerical
    Continuation Methods*, 2003, §1.3: the global Newton method). Its Jacobian in x is the
    flow's."""

    def __init__(self, flow: SteadyFlow, start: np.ndarray):
        self.flow, self.free = flow, flow.free
        self.start_residual = flow.residual(flow.with_prescribed(start, 1.0), 1.0)
        self.scale = flow.reference_norm(1.0)

    def with_prescribed(self, x, t):
        return self.flow.with_prescribed(x, 1.0)

    def reference_norm(self, t):
        return self.scale

    def residual(self, x, t):
        return self.flow.residual(x, 1.0) - (1.0 - t) * self.start_residual

    def __getattr__(self, name):  # jacobian, picard_matrix, solve_free, solve_factorized
        return getattr(self.flow, name)


def homotopy(flow: SteadyFlow, start: np.ndarray, report: NewtonReport, tolerance: float,
             max_iterations: int, min_step: float, max_newton_steps: int,
             progress) -> tuple[np.ndarray, float] | None:
    """The full drive's solution and its relative residual from ``start`` (a coarser
    level's solution, close but not in Newton's basin) along the Newton homotopy
    (:class:`_Homotopy`), t from 0 to 1 by natural steps (doubled after a quick
    convergence, halved after a failure, the secant predictor), the first step t = 1
    (Newton's method on the flow's own problem from ``start``); None where a step falls
    below ``min_step`` or the budget is spent."""
    problem = _Homotopy(flow, start)
    points = [(0.0, flow.with_prescribed(start, 1.0))]
    step = 1.0
    while report.newton_steps < max_newton_steps:
        t_done, x_done = points[-1]
        t_try = min(1.0, t_done + step)
        guess = x_done if len(points) < 2 else x_done + (x_done - points[-2][1]) * (
            (t_try - t_done) / (t_done - points[-2][0]))
        ok, x, iterations, relative, chords, picards = newton(
            problem, guess, t_try, tolerance, max_iterations, monotonicity="error")
        report.newton_steps += iterations
        report.chord_steps += chords
        report.picard_steps += picards
        report.history.append((1.0, iterations, relative))
        if progress:
            progress(f"from the coarser solution, homotopy t = {t_try:.4g}: "
                     f"{'converged' if ok else 'failed'} in {iterations} Newton steps, "
                     f"residual {relative:.2e}")
        if ok:
            report.continuation_steps += 1
            if t_try >= 1.0:
                return x, relative
            points = [points[-1], (t_try, x)]
            if iterations <= 4:
                step *= 2.0
        else:
            step *= 0.5
            if step < min_step:
                return None
    return None


def solve(flow: SteadyFlow, tolerance: float = 1e-10, max_iterations: int = 12,
          first_step: float = 1.0, min_step: float = 1.0 / 1024,
          max_newton_steps: int = 300, min_arclength: float = 1e-5,
          progress: Callable[[str], None] | None = None, initial: np.ndarray | None = None
          ) -> tuple[np.ndarray, NewtonReport]:
    """Continuation in the drive from Stokes flow to s = 1 (the module docstring), its
    first step ``first_step``; each natural step's initial guess the secant extrapolation
    of the last two converged states (the rest state at s = 0 the first of them: a flow
    scaled with its drive, the prescribed inflow's values already in place). With
    ``initial`` (a coarser mesh's solution carried over, :mod:`.transfer`), first Newton's
    method at s = 1 from it, along the Newton homotopy (:func:`homotopy`) where it fails
    alone; the continuation from Stokes flow only where that fails too."""
    start = time.perf_counter()
    report = NewtonReport(status="not_converged")
    if initial is not None:
        found = homotopy(flow, initial, report, tolerance, max_iterations, min_step,
                         max_newton_steps // 2, progress)
        if found is not None:
            x, report.residual = found
            report.status, report.drive_reached = "steady", 1.0
            report.message = ("from the coarser level's solution (Newton's method, along "
                              "the Newton homotopy where that alone failed)")
            report.wall_time_s = time.perf_counter() - start
            return x, report
        if progress:
            progress("the homotopy from the coarser solution failed; continuation from "
                     "Stokes flow")
    s_done, step, x_done, previous = 0.0, min(1.0, first_step), None, None
    failures = 0
    while s_done < 1.0:
        if failures >= 2 and x_done is not None:
            s_done, x_done = arclength(flow, [previous, (s_done, x_done)], report, tolerance,
                                       max_iterations, min_arclength, max_newton_steps,
                                       progress)
            break
        s_try = min(1.0, s_done + step)
        if x_done is None:
            guess = flow.stokes_solution(s_try)
        else:
            s_prev, x_prev = previous
            guess = x_done + (x_done - x_prev) * (s_try - s_done) / (s_done - s_prev)
        ok, x, iterations, relative, chords, picards = newton(flow, guess, s_try, tolerance,
                                                              max_iterations)
        report.newton_steps += iterations
        report.chord_steps += chords
        report.picard_steps += picards
        report.history.append((s_try, iterations, relative))
        if progress:
            progress(f"s = {s_try:.4g}: {'converged' if ok else 'failed'} in {iterations} "
                     f"Newton steps, residual {relative:.2e}")
        if ok:
            previous = (s_done, x_done if x_done is not None else
                        flow.with_prescribed(np.zeros_like(x), 0.0))
            s_done, x_done, report.residual = s_try, x, relative
            report.continuation_steps += 1
            failures = 0
            if iterations <= 4:
                step *= 2.0
        else:
            failures += 1
            step *= 0.5
            if step < min_step:
                report.message = (f"the continuation stalled at s = {s_done:.4g} of the "
                                  f"drive: Newton failed at s = {s_try:.4g} with steps "
                                  f"down to {min_step:g}")
                break
        if report.newton_steps >= max_newton_steps and s_done < 1.0:
            report.message = (f"{report.newton_steps} Newton steps spent before the full "
                              f"drive (reached s = {s_done:.4g})")
            break
    report.drive_reached = s_done
    if s_done >= 1.0:
        report.status = "steady"
    elif x_done is None:
        report.status = "diverged"
        report.message = report.message or "no drive value converged"
    report.wall_time_s = time.perf_counter() - start
    return (x_done if x_done is not None else flow.with_prescribed(
        np.zeros(flow.n_u + flow.n_p), 0.0)), report
