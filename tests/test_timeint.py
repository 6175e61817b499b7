"""The adaptive generalized-alpha integrator against the forced undamped oscillator."""

import numpy as np
import pytest
import scipy.sparse as sp

from reduced_model.dynamics.timeint import ContactPoints, GeneralizedAlpha, alpha_parameters

MASS, STIFFNESS, FORCE, DRIVE_RAD_S = 2.0, 800.0, 3.0, 2 * np.pi * 2.0  # omega = 20 rad/s
OMEGA = np.sqrt(STIFFNESS / MASS)


def exact(t):
    """m u'' + k u = F sin(W t) from rest: u = F / (k - m W^2) (sin W t - W / omega sin omega t)."""
    return FORCE / (STIFFNESS - MASS * DRIVE_RAD_S**2) * (
        np.sin(DRIVE_RAD_S * t) - DRIVE_RAD_S / OMEGA * np.sin(OMEGA * t))


def integrate(rtol, dt_max, t_end=0.5, rho_inf=0.5):
    M, D, K = (sp.csr_matrix([[v]]) for v in (MASS, 0.0, STIFFNESS))
    integrator = GeneralizedAlpha(M, D, K, error_mask=np.array([True]), rtol=rtol, atol=1e-9,
                                  dt_max=dt_max, dt_min=1e-9, rho_inf=rho_inf)
    times, values = [], []
    integrator.run(np.zeros(1), 0.0, t_end, dt_max,
                   lambda t, u: np.array([FORCE * np.sin(DRIVE_RAD_S * t)]),
                   lambda t, u, active, result: (times.append(t), values.append(u[0])))
    return np.array(times), np.array(values), integrator.stats


@pytest.mark.parametrize("rho_inf", [1.0, 0.5, 0.0])
def test_fixed_step_second_order(rho_inf):
    """With a tolerance too loose to act, steps stay at dt_max: generalized-alpha is second
    order for every spectral radius (Chung & Hulbert 1993)."""
    errors = []
    for dt in [4e-3, 2e-3, 1e-3]:
        t, u, _ = integrate(rtol=1e6, dt_max=dt, rho_inf=rho_inf)
        errors.append(abs(u[-1] - exact(t[-1])))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.2), (errors, orders)


def test_adaptive_global_error_converges_as_rtol_to_the_two_thirds():
    """Controlling a local error ~ dt^3 to rtol gives dt ~ rtol^(1/3) and a global error
    ~ dt^2 ~ rtol^(2/3): a decade of rtol buys a factor 10^(2/3) = 4.6."""
    tolerances = np.array([1e-2, 1e-3, 1e-4, 1e-5])
    runs = [integrate(rtol=r, dt_max=0.05) for r in tolerances]
    steps = [s.accepted for _, _, s in runs]
    errors = np.array([np.max(np.abs(u - exact(t))) for t, u, _ in runs])
    exponent = np.polyfit(np.log10(tolerances), np.log10(errors), 1)[0]
    assert 0.5 < exponent < 0.8, (errors, exponent)
    assert np.all(np.diff(steps) > 0) and np.all(np.diff(errors) < 0)
    assert all(t[-1] == pytest.approx(0.5) for t, _, _ in runs)


def test_output_times_are_hit():
    M, D, K = (sp.csr_matrix([[v]]) for v in (MASS, 0.0, STIFFNESS))
    integrator = GeneralizedAlpha(M, D, K, error_mask=np.array([True]), rtol=1e-3,
                                  dt_max=0.03)
    times = []
    integrator.run(np.zeros(1), 0.0, 0.25, 0.03, lambda t, u: np.array([np.sin(t)]),
                   lambda t, u, active, result: times.append(t), output_times=[0.025, 0.1, 0.125])
    for target in (0.025, 0.1, 0.125, 0.25):
        assert np.min(np.abs(np.array(times) - target)) < 1e-12


def test_spectral_radius_parameters():
    """Chung & Hulbert (1993), eq. 25: rho_inf = 1 is the trapezoidal rule."""
    assert alpha_parameters(1.0) == pytest.approx((0.5, 0.5, 0.25, 0.5))
    am, af, beta, gamma = alpha_parameters(0.5)
    assert (am, af) == pytest.approx((0.0, 1 / 3))
    assert gamma == pytest.approx(0.5 - am + af) and beta == pytest.approx((1 - am + af) ** 2 / 4)


def test_contact_holds_a_mass_on_a_wall():
    """A unit mass on a spring pushed by a constant force F toward a wall at gap g0 stops on the
    wall: u = -g0 exactly, from the first contact on, with the wall's reaction -k g0 - F."""
    k, force, g0 = 100.0, -50.0, 0.1  # free equilibrium -0.5 lies beyond the wall at -0.1
    M, D, K = sp.csr_matrix([[0.0, 0.0], [0.0, 1.0]]), sp.csr_matrix((2, 2)), \
        sp.csr_matrix([[k, 0.0], [0.0, k]])
    integrator = GeneralizedAlpha(M, D, K, error_mask=np.array([True, True]), rtol=1e-3,
                                  atol=1e-6, dt_max=0.01, rho_inf=0.5)
    trace = []
    contact = ContactPoints(dofs=np.array([[0, 1]]),
                            gap_fn=lambda u: (np.array([g0 + u[1]]), np.array([0.0])))
    integrator.run(np.zeros(2), 0.0, 1.0, 0.01, lambda t, u: np.array([0.0, force]),
                   lambda t, u, active, result: trace.append(
                       (t, u[1], bool(active[0]), result)),
                   contact=contact)
    t, y, touching, results = zip(*trace)
    t, y, touching = map(np.array, (t, y, touching))
    assert np.all(y >= -g0 - 1e-12)
    assert touching[-1] and y[-1] == pytest.approx(-g0, abs=1e-12)
    # Before contact the motion is free: y = F/k (1 - cos(sqrt(k) t)) until y = -g0.
    t_hit = np.arccos(1 - g0 * k / -force) / np.sqrt(k)
    free = t < 0.9 * t_hit
    assert np.allclose(y[free], force / k * (1 - np.cos(np.sqrt(k) * t[free])), atol=2e-4)
    # Once the mass rests on the wall (v = a = 0), the wall holds it: K u = F + R at
    # u = -g0 gives the reaction R = -k g0 - F = 40 (pushing away from the wall), the
    # multiplier of the step's contact constraint.
    last = results[-1]
    assert last.contact_multipliers.shape == (1,)
    assert last.contact_multipliers[0] == pytest.approx(-k * g0 - force, rel=1e-6)


def test_kept_contact_operators_change_nothing(monkeypatch):
    """The Woodbury pieces of an active set are kept on a step size's level for its next
    iterate and step: a string of masses pushed onto a wall and pulled off it again (points
    touching and leaving one by one, many active sets) moves exactly as when nothing is kept."""
    n = 10  # unknown 0: a massless, stiff x (the wall is flat); 1..n: the string's y
    K = np.zeros((n + 1, n + 1))
    K[0, 0] = 1e6
    for i in range(1, n + 1):
        K[i, i] += 2 * 400.0
        if i > 1:
            K[i, i - 1] = K[i - 1, i] = -400.0
    M = np.diag([0.0] + [0.05] * n)
    D = 0.002 * K
    g0 = 0.01
    points = np.arange(1, n + 1)
    contact = ContactPoints(dofs=np.column_stack([np.zeros(n, int), points]),
                            gap_fn=lambda u: (g0 + u[points], np.zeros(n)))

    def forcing(t, u):
        f = np.zeros(n + 1)
        f[points] = -12.0 * np.sin(2 * np.pi * 2 * t) * np.sin(np.pi * points / (n + 1))
        return f

    keeping = GeneralizedAlpha._contact_operators

    def afresh(self, level, *args):
        level.contact_operators.clear()
        return keeping(self, level, *args)

    histories = []
    for operators in (keeping, afresh):
        monkeypatch.setattr(GeneralizedAlpha, "_contact_operators", operators)
        integrator = GeneralizedAlpha(M, D, K, error_mask=np.r_[False, np.ones(n, bool)],
                                      rtol=1e-4, atol=1e-9, dt_max=0.005, rho_inf=0.5)
        trace = []
        integrator.run(np.zeros(n + 1), 0.0, 0.5, 0.005, forcing,
                       lambda t, u, active, result: trace.append(
                           np.concatenate([[t], u, active])), contact=contact)
        histories.append(np.array(trace))
    sets = {tuple(row[-n:]) for row in histories[0]}
    assert len(sets) > 4  # the points touch and leave at different times
    assert histories[0].shape == histories[1].shape
    assert np.array_equal(histories[0], histories[1])


def _pressed_string(load_predictor: bool, rtol: float, with_contact: bool):
    """A string of 10 masses under a load that grows as its gap to a wall closes (a pressure
    that depends on the state, as the flow's does), pushed onto the wall and pulled off: its
    state at 50 output times and the integrator's stats."""
    n, g0 = 10, 0.01
    K = np.zeros((n + 1, n + 1))
    K[0, 0] = 1e6  # unknown 0: a massless, stiff x (the wall is flat); 1..n: the string's y
    for i in range(1, n + 1):
        K[i, i] += 2 * 400.0
        if i > 1:
            K[i, i - 1] = K[i - 1, i] = -400.0
    M, D = np.diag([0.0] + [0.05] * n), 0.002 * K
    points = np.arange(1, n + 1)
    contact = ContactPoints(dofs=np.column_stack([np.zeros(n, int), points]),
                            gap_fn=lambda u: (g0 + u[points], np.zeros(n)))

    def forcing(t, u):
        gap = np.maximum(g0 + u[points], 0.0)
        f = np.zeros(n + 1)
        f[points] = -12.0 * np.sin(4 * np.pi * t) * np.sin(np.pi * points / (n + 1)) * (
            1 + 0.5 * g0 / (gap + 0.5 * g0))
        return f

    times = np.linspace(0.01, 0.5, 50)
    integrator = GeneralizedAlpha(M, D, K, error_mask=np.r_[False, np.ones(n, bool)],
                                  rtol=rtol, atol=1e-9, dt_max=0.005, rho_inf=0.5,
                                  load_predictor=load_predictor)
    states = {}
    integrator.run(np.zeros(n + 1), 0.0, 0.5, 0.005, forcing,
                   lambda t, u, active, result: states.__setitem__(round(t, 12), u[1:]),
                   output_times=times, contact=contact if with_contact else None)
    return np.array([states[round(x, 12)] for x in times]), integrator.stats


@pytest.mark.parametrize("with_contact", [False, True])
def test_the_load_predictor_saves_load_iterations_not_accuracy(with_contact):
    """Each step's load fixed point starts from the step's dynamics under the extrapolated
    load: about one load evaluation a step where Newmark's u_hat needs two, and the same error
    against a run at rtol 1e-6. Without contact the steps are the same ones; with it (points
    touching and leaving one by one) the impacts' timing moves the step sequence."""
    reference, _ = _pressed_string(False, 1e-6, with_contact)
    runs = {}
    for predictor in (False, True):
        states, stats = _pressed_string(predictor, 1e-4, with_contact)
        scale = np.abs(reference).max()
        runs[predictor] = (np.abs(states - reference).max() / scale,
                           stats.fixed_point_iterations / (stats.accepted + stats.rejected),
                           stats.accepted)
    (error_hat, per_step_hat, steps_hat), (error, per_step, steps) = runs[False], runs[True]
    # measured: 1.99 and 1.09 iterations a step without contact, 1.79 and 1.03 with it
    assert per_step_hat > 1.7 and per_step < 0.65 * per_step_hat, runs
    if with_contact:  # measured 8.6e-3 against u_hat's 8.0e-3: the impacts' timing
        assert error < 1.25 * error_hat, runs
    else:  # the same steps and, to the fixed point's tolerance, the same states (2.25e-3)
        assert steps == steps_hat and error == pytest.approx(error_hat, rel=0.01), runs


def test_condensed_solve_equals_the_full_solve():
    """Static condensation onto the load subset (W = A^-1 E_R, S = W[R]) is exact: a chain of
    springs and masses loaded on two of its unknowns, integrated once condensing from the
    first step and once never, gives the same history to round-off."""
    n = 12
    main = np.full(n, 2.0)
    K = sp.diags([main, -np.ones(n - 1), -np.ones(n - 1)], [0, 1, -1]).tocsr() * 400.0
    M = sp.identity(n, format="csr") * 0.5
    D = 0.01 * K
    R = np.array([3, 8])

    def forcing(t, u_sub):  # depends on the loaded unknowns, so the fixed point iterates
        return np.array([np.sin(8 * t), np.cos(5 * t)]) - 20.0 * u_sub**2

    histories = []
    for after in (0, 10**9):
        integrator = GeneralizedAlpha(M, D, K, error_mask=np.ones(n, bool), load_dofs=R,
                                      rtol=1e-4, atol=1e-9, dt_max=0.01, rho_inf=0.5,
                                      condense_after_steps=after)
        trace = []
        integrator.run(np.zeros(n), 0.0, 0.5, 0.01, forcing,
                       lambda t, u, active, result: trace.append(np.concatenate([[t], u])))
        histories.append(np.array(trace))
        condensed = [level.condensed for level in integrator._levels.values()]
        assert all(condensed) if after == 0 else not any(condensed)
    assert histories[0].shape == histories[1].shape
    scale = np.abs(histories[1][:, 1:]).max()
    assert np.max(np.abs(histories[0] - histories[1])) <= 1e-10 * scale


# -- Newton's method within the step (the finite-strain velum's integrator) ----------------

K3 = 8e6  # cubic spring: k3 u^2 = k at u = 0.01, the forced amplitude's order


def duffing_reference(t_end):
    """m u'' + k u + k3 u^3 = F sin(W t) from rest, by an implicit Runge-Kutta at 1e-12."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(lambda t, y: [y[1], (FORCE * np.sin(DRIVE_RAD_S * t) - STIFFNESS * y[0]
                                          - K3 * y[0] ** 3) / MASS], (0, t_end), [0.0, 0.0],
                    method="Radau", rtol=1e-12, atol=1e-14, dense_output=True)
    return sol.sol


def integrate_newton(rtol, dt_max, t_end=0.5, cubic=K3, **kwargs):
    from reduced_model.dynamics.timeint import NewtonGeneralizedAlpha

    M, D = sp.csr_matrix([[MASS]]), sp.csr_matrix([[0.0]])
    integrator = NewtonGeneralizedAlpha(
        M, D, lambda u: STIFFNESS * u + cubic * u**3,
        lambda u: sp.csr_matrix([[STIFFNESS + 3 * cubic * u[0] ** 2]]),
        error_mask=np.array([True]), rtol=rtol, atol=1e-9, dt_max=dt_max, dt_min=1e-9,
        rho_inf=0.5, **kwargs)
    times, values = [], []
    integrator.run(np.zeros(1), 0.0, t_end, dt_max,
                   lambda t, u: np.array([FORCE * np.sin(DRIVE_RAD_S * t)]),
                   lambda t, u, active, result: (times.append(t), values.append(u[0])))
    return np.array(times), np.array(values), integrator.stats


def test_newton_step_with_a_linear_force_is_the_linear_scheme():
    t_lin, u_lin, _ = integrate(rtol=1e-4, dt_max=0.05)
    t_nl, u_nl, stats = integrate_newton(rtol=1e-4, dt_max=0.05, cubic=0.0)
    assert np.array_equal(t_lin, t_nl)
    assert np.allclose(u_nl, u_lin, rtol=0, atol=1e-9 * np.abs(u_lin).max())
    assert stats.newton_iterations >= stats.accepted


def test_newton_step_is_second_order_on_a_duffing_oscillator():
    """Fixed steps (a tolerance too loose to act): the global error of the nonlinear
    oscillator falls as dt^2 (generalized-alpha's order; Newton converged within a tenth of
    the local error scale)."""
    reference = duffing_reference(0.5)
    errors = []
    for dt in [4e-3, 2e-3, 1e-3]:
        t, u, stats = integrate_newton(rtol=1e6, dt_max=dt)
        errors.append(np.max(np.abs(u - reference(t)[0])))
    grid = np.linspace(0, 0.5, 200)
    nonlinear = reference(grid)[0]
    # the nonlinear regime: the cubic spring changes the motion by more than a tenth
    assert np.abs(nonlinear - exact(grid)).max() > 0.1 * np.abs(nonlinear).max()
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 2.0) < 0.25), (errors, orders)


def test_newton_adaptive_error_follows_the_tolerance():
    reference = duffing_reference(0.5)
    errors = [np.max(np.abs(u - reference(t)[0]))
              for t, u, _ in (integrate_newton(rtol=r, dt_max=0.05) for r in (1e-3, 1e-4, 1e-5))]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3 * 0.01  # a thousandth of the amplitude (~0.01) at rtol 1e-5


def test_a_step_that_breaks_the_body_stops_the_run_flagged():
    """An internal force that fails past |u| = 0.01 (as an inverted element does): every
    step down to dt_min is rejected, the run stops with its reason, no state past it."""
    from reduced_model.fem.hyperelastic import InvertedElementError
    from reduced_model.dynamics.timeint import NewtonGeneralizedAlpha

    def internal(u):
        if abs(u[0]) > 0.01:
            raise InvertedElementError("the deformation inverts element 0 (J = -0.1 <= 0)")
        return STIFFNESS * u

    integrator = NewtonGeneralizedAlpha(
        sp.csr_matrix([[MASS]]), sp.csr_matrix([[0.0]]), internal,
        lambda u: sp.csr_matrix([[STIFFNESS]]), error_mask=np.array([True]), rtol=1e-3,
        atol=1e-9, dt_max=0.01, dt_min=1e-6, failure_types=(InvertedElementError,))
    values = []
    integrator.run(np.zeros(1), 0.0, 0.5, 0.01, lambda t, u: np.array([10.0]),  # u_st 0.0125
                   lambda t, u, active, result: values.append(u[0]))
    assert integrator.stats.stopped
    assert "inverts element 0" in integrator.stats.warnings[-1]
    assert np.all(np.abs(values) <= 0.01) and np.all(np.isfinite(values))


def test_dense_inverse_by_cholesky_where_positive_definite_else_by_lu():
    """A dense level's inverse: Cholesky's for a symmetric positive definite matrix (every
    Craig-Bampton level), LU's otherwise; both A^-1 to round-off, the first exactly
    symmetric."""
    from reduced_model.dynamics.timeint import dense_inverse

    rng = np.random.default_rng(3)
    X = rng.standard_normal((60, 60))
    spd = X @ X.T + 60 * np.eye(60)
    indefinite = X + X.T
    for A in (spd, indefinite):
        inverse = dense_inverse(A)
        # a backward-stable inverse: ||A A^-1 - I|| of order cond(A) * machine epsilon
        bound = 100 * np.linalg.cond(A) * np.finfo(float).eps
        assert np.abs(A @ inverse - np.eye(60)).max() < bound
    assert np.array_equal(dense_inverse(spd), dense_inverse(spd).T)


def test_the_dense_inverse_mirrors_dpotris_triangle_exactly():
    """The level inverse's upper triangle is its lower one's copy, whatever dpotri left
    there, and the lower one is dpotri's, bit for bit; C-ordered, as the step kernel takes
    it."""
    from scipy.linalg import lapack

    from reduced_model.dynamics.timeint import dense_inverse

    X = np.random.default_rng(4).standard_normal((40, 40))
    spd = X @ X.T + 40 * np.eye(40)
    factor, _ = lapack.dpotrf(spd, lower=True, clean=False)
    lower, _ = lapack.dpotri(factor, lower=True)
    inverse = dense_inverse(spd)
    assert inverse.flags.c_contiguous
    assert np.array_equal(np.tril(inverse), np.tril(lower))
    assert np.array_equal(inverse, inverse.T)


@pytest.mark.parametrize("n, leading", [(1, 1), (3, 3), (4, 4), (7, 5), (13, 13), (275, 264)])
def test_the_symmetric_product_is_the_full_one_from_the_lower_triangle_alone(n, leading):
    """The step kernel's y += A[:m, :m] x of a symmetric A (step_kernel.add_symmetric_product,
    four rows at a time, a remainder of 0-3 rows and the leading block a Craig-Bampton level
    reads as S = A^-1[R, R]): A @ x to round-off, with NaN in A's strict upper triangle
    never read."""
    from reduced_model.dynamics import step_kernel

    rng = np.random.default_rng(n)
    X = rng.standard_normal((n, n))
    A = X + X.T
    x = rng.standard_normal(leading)
    y0 = rng.standard_normal(leading)
    want = y0 + A[:leading, :leading] @ x
    A[np.triu_indices(n, 1)] = np.nan
    y = y0.copy()
    step_kernel.add_symmetric_product(A, leading, x, y)
    # reassociated sums of `leading` products: within a few ulps of sum |a_ij x_j|, summed
    # in any order (Higham, Accuracy and Stability, eq. 3.5: |error| <= gamma_n |A| |x|)
    magnitude = np.abs(y0) + np.abs(np.where(np.isnan(A), A.T, A)[:leading, :leading]) @ np.abs(x)
    assert np.all(np.abs(y - want) <= leading * np.finfo(float).eps * magnitude)


def test_a_level_whose_inverse_is_not_exactly_symmetric_takes_the_interpreted_step(
        monkeypatch):
    """The compiled step reads the level inverse's lower triangle only: a level whose inverse
    is not its own transpose to the bit (dense_inverse's LU fallback) is not handed to it,
    and the interpreted step takes it; a Cholesky level is."""
    from reduced_model.dynamics import timeint

    rng = np.random.default_rng(5)
    X = rng.standard_normal((12, 12))
    K = X @ X.T + 12 * np.eye(12)
    M, D = np.eye(12), 0.1 * np.eye(12)
    contact = timeint.ContactPoints(dofs=np.array([[0, 1]]),
                                    gap_fn=lambda z: (1.0 + z[[1]], np.zeros(1)))
    for perturbed in (False, True):
        calls = []
        if perturbed:
            def lu_inverse(A):
                inverse = np.linalg.inv(A)
                inverse[0, 5] = np.nextafter(inverse[5, 0], np.inf)
                return inverse

            monkeypatch.setattr(timeint, "dense_inverse", lu_inverse)
        integrator = timeint.GeneralizedAlpha(M, D, K, np.ones(12, bool), np.arange(8))
        integrator.step_kernel = lambda *args: calls.append(args) or "compiled"
        result = integrator.step(0.0, 1e-3, np.zeros(12), np.zeros(12), np.zeros(12),
                                 np.zeros(8), lambda t, z: np.full(8, 1e-3), contact,
                                 np.zeros(1, bool))
        level = integrator._levels[1e-3]
        assert level.symmetric is not perturbed
        if perturbed:
            assert calls == [] and isinstance(result, timeint.StepResult)
        else:
            assert result == "compiled" and len(calls) == 1
