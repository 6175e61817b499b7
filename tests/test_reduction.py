"""The Craig-Bampton reduction (reduced_model.dynamics.reduction) against closed forms, the static
limit and the full FE velum, and the reduced-order velum against the full one in time."""

import numpy as np
import pytest
import scipy.sparse as sp

from reduced_model.io.case import CaseError, load_case
from reduced_model.dynamics.coupling import CoupledModel, Drive
from reduced_model.dynamics.reduction import ReductionError, craig_bampton
from reduced_model.fem.factorization import backward_error, factor_quasi_definite
from reduced_model.runner import build_geometry, build_parameters, run_case

CASES = "cases/paper"


def chain(n: int, stiffness: float = 1.0, mass: float = 1.0):
    """n equal masses in a line, joined by equal springs, the first one tied to the ground."""
    main = np.full(n, 2 * stiffness)
    main[-1] = stiffness
    K = sp.diags([main, -stiffness * np.ones(n - 1), -stiffness * np.ones(n - 1)], [0, 1, -1])
    return mass * sp.identity(n), K.tocsr()


def test_fixed_interface_modes_of_a_chain_are_the_fixed_fixed_chain():
    # Holding the free end of a fixed-free chain of n masses leaves a fixed-fixed chain of
    # n - 1: omega_j = 2 sqrt(k/m) sin(j pi / (2 n)) (Meirovitch, Elements of Vibration
    # Analysis, 1986, sec. 4.5).
    n = 40
    M, K = chain(n)
    cutoff = 0.2  # Hz: keeps the lowest few modes
    system = craig_bampton(M, 0 * M, K, np.array([n - 1]), np.ones(n, bool), cutoff)
    j = np.arange(1, len(system.mode_frequencies_hz) + 1)
    exact = 2 * np.sin(j * np.pi / (2 * n)) / (2 * np.pi)
    assert len(j) >= 3
    assert np.allclose(system.mode_frequencies_hz, exact, rtol=1e-9)
    assert system.first_dropped_hz > cutoff


def test_a_cutoff_below_the_lowest_mode_computes_that_mode_alone(monkeypatch):
    # the fixed-fixed chain's lowest mode, 2 sin(pi / (2 n)) / (2 pi) Hz (Meirovitch, sec.
    # 4.5), is the first one left out; a stiff velum's reduction needs no other
    from reduced_model.dynamics import reduction

    asked = []
    eigsh = reduction.spla.eigsh
    monkeypatch.setattr(reduction.spla, "eigsh",
                        lambda *a, **k: asked.append(k["k"]) or eigsh(*a, **k))
    n = 40
    M, K = chain(n)
    lowest_hz = 2 * np.sin(np.pi / (2 * n)) / (2 * np.pi)
    system = craig_bampton(M, 0 * M, K, np.array([n - 1]), np.ones(n, bool), 0.5 * lowest_hz)
    assert asked == [1] and len(system.mode_frequencies_hz) == 0
    assert system.first_dropped_hz == pytest.approx(lowest_hz, rel=1e-9)
    asked.clear()
    # below the cutoff: one batch from Weyl's law, (cutoff / f1)^2 WEYL_FACTOR + WEYL_SPARE,
    # f1 the estimate (here 2e-5 above the lowest: the same batch); the chain is 1D,
    # its count grows as f, so one batch holds them: a regression lock
    system = craig_bampton(M, 0 * M, K, np.array([n - 1]), np.ones(n, bool), 2.5 * lowest_hz)
    assert asked == [int(np.ceil(2.5**2 * reduction.WEYL_FACTOR)) + reduction.WEYL_SPARE]
    assert len(system.mode_frequencies_hz) == 2  # sin(j x) < 2.5 sin(x) for j = 1, 2 only


def _interior_pencil(M, K, boundary, displacement):
    """(M_uu, idx, n_all, solve) of the fixed-interface problem, as the reduction sets it."""
    interior = np.setdiff1d(np.arange(K.shape[0]), boundary)
    K_II = sp.csr_matrix(K)[interior][:, interior].tocsc()
    idx = np.flatnonzero(np.asarray(displacement)[interior])
    M_uu = sp.csr_matrix(M)[interior][:, interior][idx][:, idx].tocsc()
    return M_uu, idx, len(interior), factor_quasi_definite(K_II).solve


def test_the_lowest_modes_estimate_is_an_upper_bound_close_to_it(velum):
    # A Ritz value bounds its eigenvalue from above (Courant-Fischer). The closeness (1e-2)
    # is what the batch's size needs: (cutoff / f1)^2 moves by twice the estimate's error
    # (measured: 2e-5 on the chain; 1.3e-3 to 1.7e-3 on the velum at nu 0.45 to 0.499,
    # 1.3e-3 on the baseline).
    from reduced_model.dynamics.reduction import _lowest_estimate

    n = 40
    M, K = chain(n)
    lowest_hz = 2 * np.sin(np.pi / (2 * n)) / (2 * np.pi)  # Meirovitch, sec. 4.5
    M_uu, idx, n_all, solve = _interior_pencil(M, K, np.array([n - 1]), np.ones(n, bool))
    estimate = _lowest_estimate(M_uu, idx, n_all, solve)
    assert lowest_hz * (1 - 1e-12) <= estimate <= lowest_hz * (1 + 1e-2)
    M, _, K, mask = velum.solid.matrices(velum.params.density_kg_m3, 0.0)
    system = velum.reduced_system()
    M_uu, idx, n_all, solve = _interior_pencil(M, K, system.boundary, mask)
    lowest = system.mode_frequencies_hz[0]
    estimate = _lowest_estimate(M_uu, idx, n_all, solve)
    assert lowest * (1 - 1e-12) <= estimate <= lowest * (1 + 1e-2)


@pytest.mark.parametrize("estimate", [np.inf, 0.5, 2.0], ids=["none", "low", "high"])
def test_the_kept_modes_do_not_depend_on_the_estimate(monkeypatch, velum, estimate):
    # The estimate sizes ARPACK's batch only: none (the lowest mode alone first), one half
    # the lowest (a batch four times too large) or twice it (one a quarter the size, then
    # doubled) keep the same modes, the same first one left out, to ARPACK's round-off.
    from reduced_model.dynamics import reduction

    M, D, K, mask = velum.solid.matrices(velum.params.density_kg_m3,
                                         velum.params.damping_ratio)
    shipped = velum.reduced_system()
    boundary, cutoff_hz = shipped.boundary, shipped.cutoff_hz
    reference = craig_bampton(M, D, K, boundary, mask, cutoff_hz)
    lowest = reference.mode_frequencies_hz[0]
    monkeypatch.setattr(reduction, "_lowest_estimate", lambda *a: estimate * lowest)
    system = craig_bampton(M, D, K, boundary, mask, cutoff_hz)
    np.testing.assert_allclose(system.mode_frequencies_hz, reference.mode_frequencies_hz,
                               rtol=1e-10)
    assert system.first_dropped_hz == pytest.approx(reference.first_dropped_hz, rel=1e-10)
    np.testing.assert_allclose(system.K, reference.K, rtol=0,
                               atol=1e-8 * np.abs(reference.K).max())


def test_reduced_chain_frequencies_are_upper_bounds_that_converge_with_the_cutoff():
    # Fixed-free chain: omega_k = 2 sqrt(k/m) sin((2k - 1) pi / (2 (2n + 1))) (Meirovitch,
    # sec. 4.5). A Ritz basis bounds each frequency from above, and more interior modes
    # tighten it.
    n = 40
    M, K = chain(n)
    exact = 2 * np.sin((2 * np.arange(1, 4) - 1) * np.pi / (2 * (2 * n + 1))) / (2 * np.pi)
    errors = []
    for cutoff in (0.05, 0.1, 0.2):
        s = craig_bampton(M, 0 * M, K, np.array([n - 1]), np.ones(n, bool), cutoff)
        values = np.sort(np.sqrt(np.abs(np.linalg.eigvals(np.linalg.solve(s.M, s.K)))))
        found = values[:3] / (2 * np.pi)
        assert np.all(found >= exact * (1 - 1e-10))
        errors.append(float(np.max(found / exact - 1)))
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 1e-3


@pytest.fixture(scope="module")
def velum():
    case = load_case(f"{CASES}/baseline.yaml")
    return CoupledModel(build_geometry(case), build_parameters(case))


def test_the_reduced_velum_answers_a_static_face_load_exactly(velum):
    # Guyan's condensation is exact in statics on the boundary (the constraint modes carry the
    # interior's static answer): a face load on the mid-edge unknowns too reaches the vertices
    # exactly.
    solid = velum.solid
    M, D, K, _ = solid.matrices(1000.0, 0.1)
    face = solid.face_operators()
    system = velum.reduced_system()
    rng = np.random.default_rng(0)
    f = np.zeros(K.shape[0])
    f[face.R] = rng.normal(size=len(face.R))
    full = sp.linalg.spsolve(K.tocsc(), f)
    z = np.linalg.solve(system.K, system.basis.T @ f)
    boundary = system.boundary
    assert np.allclose(z[: system.n_boundary], full[boundary],
                       atol=1e-9 * np.abs(full[boundary]).max())


def test_the_rayleigh_damping_projects_as_its_own_product_does(velum):
    """V^T D V from the projections of M and K (the production path, D = alpha M + beta K_uu)
    against the product itself: the same to round-off. 1e-8 of its largest entry: the
    constraint modes' own round-off between two sparse orderings of K_II (2e-8, measured)
    bounds what either product can claim; measured 7e-10."""
    solid = velum.solid
    M, D, K, mask = solid.matrices(1000.0, 0.1)
    boundary = solid.face_operators().R
    rayleigh = solid.damping_coefficients(0.1)
    fast = craig_bampton(M, D, K, boundary, mask, 300.0, rayleigh=rayleigh)
    product = craig_bampton(M, D, K, boundary, mask, 300.0)
    np.testing.assert_array_equal(fast.M, product.M)
    np.testing.assert_array_equal(fast.K, product.K)
    np.testing.assert_allclose(fast.D, product.D, rtol=0, atol=1e-8 * np.abs(product.D).max())
    alpha, beta = rayleigh
    with pytest.raises(ValueError, match="Rayleigh"):
        craig_bampton(M, D, K, boundary, mask, 300.0, rayleigh=(alpha, 1.01 * beta))


def test_the_backward_error_of_a_diagonal_system_is_oettli_pragers():
    # a_i x_i = b_i solved as x_i (1 + e_i): the entries a_i (1 - w), b_i (1 + w) make it
    # exact for w = e_i / (2 + e_i) (Oettli & Prager 1964), the largest over the rows.
    a, x = np.array([3.0, -2.0, 5.0]), np.array([2.0, 1.0, -4.0])
    errors = np.array([1e-3, -4e-6, 0.0])
    got = backward_error(sp.diags(a), x * (1 + errors), a * x)
    assert got == pytest.approx(1e-3 / (2 + 1e-3), rel=1e-12)
    assert backward_error(sp.diags(a), x, a * x) == 0.0


def _interior(velum):
    _, _, K, _ = velum.solid.matrices(1000.0, 0.1)
    boundary = velum.solid.face_operators().R
    interior = np.setdiff1d(np.arange(K.shape[0]), boundary)
    K = sp.csr_matrix(K)
    return K[interior][:, interior].tocsc(), K[interior][:, boundary].toarray()


def test_the_velums_constraint_modes_are_exact_to_round_off(velum):
    """K_II is symmetric quasi-definite and factored without pivoting: the constraint modes
    carry a componentwise backward error of a few eps, and a step of iterative refinement
    leaves them where they are (SuperLU's pivoted factors leave 2e-5 and move by 1e-8)."""
    from reduced_model.dynamics.factor_solve import Factor

    K_II, K_IR = _interior(velum)
    lu = factor_quasi_definite(K_II)
    np.testing.assert_array_equal(lu.perm_r, lu.perm_c)  # a symmetric ordering, no pivot
    factor = Factor(lu)
    psi = -factor.solve(K_IR)
    # 1e-13: a few hundred eps (measured 5e-15)
    assert backward_error(K_II, psi, -K_IR) <= 1e-13
    refined = psi - factor.solve(K_II @ psi + K_IR)
    interior = np.setdiff1d(np.arange(K_II.shape[0] + K_IR.shape[1]),
                            velum.solid.face_operators().R)
    displacement = np.asarray(velum.solid.matrices(1000.0, 0.1)[3])[interior]
    for rows in (displacement, ~displacement):  # displacements and pressures, apart
        change = np.abs(refined[rows] - psi[rows]).max() / np.abs(psi[rows]).max()
        assert change <= 1e-12  # measured 1e-15


def test_the_static_response_is_linear_in_its_load_to_round_off(velum):
    """The full body's static solve (the one-way response check's) through the same
    factorization: s times a load gives s times the displacement, to round-off (the pivoted
    factors' solves move by 1e-8 with the load's rounding)."""
    load = velum.solid.face_load.assemble_pressure(
        np.cos(np.arange(velum.solid.face_load.n) * 0.7))
    once = velum.static_response(load)
    for scale in (0.8, 1.1, 3.0):
        # 1e-13: the rounding of a solve through pivot-free factors (measured 1e-16)
        np.testing.assert_allclose(velum.static_response(scale * load), scale * once,
                                   rtol=0, atol=1e-13 * np.abs(scale * once).max())


@pytest.mark.parametrize("matrix, pivoted", [
    # a tiny pivot wherever the elimination starts: growth 1e20, so the check refuses it
    ([[1e-20, 1.0], [1.0, 1e-20]], True),
    # a zero diagonal: SuperLU takes an off-diagonal pivot itself, and the check passes
    ([[0.0, 1.0, 0.0], [1.0, 0.0, 2.0], [0.0, 2.0, 5.0]], False),
])
def test_matrices_that_are_not_quasi_definite_are_still_solved(monkeypatch, matrix, pivoted):
    from reduced_model.fem import factorization

    calls = []
    splu = factorization.spla.splu
    monkeypatch.setattr(factorization.spla, "splu",
                        lambda *a, **k: calls.append(k) or splu(*a, **k))
    A = sp.csc_matrix(np.array(matrix))
    rhs = np.arange(1.0, 2 * A.shape[0] + 1).reshape(A.shape[0], 2)
    lu = factor_quasi_definite(A)
    # the second factorization: SuperLU's default, threshold pivoting
    assert (len(calls) == 2 and calls[1] == {}) == pivoted
    np.testing.assert_allclose(lu.solve(rhs), np.linalg.solve(A.toarray(), rhs), rtol=1e-14,
                               atol=1e-14)


def test_the_clamps_restriction_is_the_triple_product(velum):
    solid = velum.solid
    for A in (solid.body.stiffness_matrix, solid.body.mass_matrix(1000.0)):
        product = (solid.T.T @ A @ solid.T).tocsr()
        taken = solid.restricted(A)
        assert taken.shape == product.shape
        assert abs(taken - product).max() == 0.0


def test_the_reduced_velum_keeps_the_full_models_lowest_frequencies(velum):
    # The velum's four lowest modes (4.7-37.5 Hz) from the full FE body; the reduction's are
    # Ritz upper bounds that tighten with the cutoff, within 0.3 % at the default 300 Hz
    # (measured: 0.006, 0.07, 0.24, 0.11 %).
    from reduced_model.fem import Clamped

    body = velum.body
    exact, _ = body.natural_modes({tuple(velum.geometry.attached_edges): Clamped()}, 1000.0, 4)
    errors = {}
    for cutoff in (1.0, 150.0, 300.0):
        system = velum.reduced_system(cutoff)
        values = np.sort(np.abs(np.linalg.eigvals(np.linalg.solve(system.M, system.K))).real)
        found = np.sqrt(values[:4]) / (2 * np.pi)
        assert np.all(found >= exact * (1 - 1e-9))
        errors[cutoff] = found / exact - 1
    assert np.all(errors[1.0] > errors[150.0]) and np.all(errors[150.0] > errors[300.0])
    assert np.all(errors[300.0] < 3e-3)


def _sampled(run, model, times):
    tip = int(np.argmax(model.face_points[:, 0]))
    t = np.array([r.t_s for r in run.records])
    index = [int(np.argmin(np.abs(t - x))) for x in times]
    assert np.allclose(t[index], times, atol=1e-12)
    flow = np.array([run.records[i].flow.flow_m3s for i in index])
    u_tip = np.array([run.records[i].dofs_at(model.face_dofs[tip]) for i in index])
    return flow, u_tip


@pytest.mark.slow  # a long solve: make test runs it, make check does not
@pytest.mark.parametrize("youngs_modulus_pa", [1e4, 3e4, 1e5, 3e5, 1e6, 3e6])
def test_the_reduced_velum_follows_the_full_one_on_the_stiffness_sweep(youngs_modulus_pa):
    # Issue #12's bar: tip displacement and flow within 1 % of their peaks, same verdict, on
    # the baseline (1e4) and every run of cases/paper/stiffness_sweep.yaml. Both solvers step
    # on the same 1 ms samples, at rtol 1e-4: the comparison then measures the reduction, not
    # two step sequences (at the production 1e-3 each solver alone is 0.9-2.6 % of the peak
    # flow off its time-converged answer, and the difference between them, 0.55-0.94 % on the
    # baseline with one BLAS thread, moved to 1.3 % with two: the impacts' timing). Measured
    # (benchmarks/reduction_accuracy.py, with the load predictor): flow 0.40, 0.37, 0.13,
    # 0.28, 0.00, 0.00 %, tip at most 0.43 % (the baseline's 0.33-0.73 % before it, as
    # round-off moved its impacts). The verdicts are compared at the production settings.
    overrides = [f"velum.youngs_modulus_pa={youngs_modulus_pa}"]
    case = load_case(f"{CASES}/baseline.yaml", overrides=overrides)
    model = CoupledModel(build_geometry(case), build_parameters(case))
    drive = Drive(case.get("drive.pmax_pa"), case.get("drive.frequency_hz"))
    samples = np.round(np.arange(1, 250) * 1e-3, 12)
    runs = {name: model.run(drive, 0.25, output_times=samples, reduction=name, rtol=1e-4)
            for name in ("none", "craig_bampton")}
    (q_full, u_full), (q_red, u_red) = (_sampled(runs[k], model, samples)
                                        for k in ("none", "craig_bampton"))
    assert np.abs(q_red - q_full).max() <= 0.01 * np.abs(q_full).max()
    assert np.abs(u_red - u_full).max() <= 0.01 * np.linalg.norm(u_full, axis=1).max()
    verdicts = {name: run_case(load_case(f"{CASES}/baseline.yaml", overrides=overrides + [
        f"solver.reduction={name}"])).classification for name in ("none", "craig_bampton")}
    assert verdicts["none"] == verdicts["craig_bampton"]


def test_a_cutoff_asking_for_too_many_modes_is_refused_before_any_step(tmp_path):
    case = load_case(f"{CASES}/baseline.yaml",
                     overrides=["solver.reduction_cutoff_hz=1e5"])
    with pytest.raises(CaseError, match="solver.reduction_cutoff_hz"):
        run_case(case)
    with pytest.raises(CaseError, match="solver.reduction"):
        load_case(f"{CASES}/baseline.yaml", overrides=["solver.reduction=modal"])
    assert issubclass(ReductionError, Exception)
