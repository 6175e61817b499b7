"""Many right-hand sides through SuperLU's factors (reduced_model.dynamics.factor_solve)
against SuperLU's own solve and the matrix itself."""

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from reduced_model.dynamics.factor_solve import Factor, solve_many


def _matrix(n: int, seed: int, symmetric: bool) -> sp.csc_matrix:
    """A sparse, diagonally dominant matrix with a zero-free but small diagonal share, so
    that SuperLU's threshold pivoting leaves the diagonal in places (both permutations
    exercised)."""
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=8 / n, random_state=rng, format="csr")
    if symmetric:
        A = A + A.T
    A = A + sp.diags(0.1 + np.abs(A).sum(axis=1).A1 * rng.uniform(0.05, 2.0, n))
    return A.tocsc()


@pytest.mark.parametrize("seed, symmetric", [(0, False), (1, False), (2, True)])
def test_a_block_of_solves_is_superlus(seed, symmetric):
    A = _matrix(300, seed, symmetric)
    lu = spla.splu(A)
    assert not np.array_equal(lu.perm_r, np.arange(300))
    rhs = np.random.default_rng(seed + 10).normal(size=(300, 37))
    got = solve_many(lu, rhs)
    # 1e-12: a few hundred roundings on a matrix of condition ~10-100 (diagonally dominant)
    np.testing.assert_allclose(got, lu.solve(rhs), rtol=0, atol=1e-12 * np.abs(got).max())
    np.testing.assert_allclose(A @ got, rhs, rtol=0, atol=1e-12 * np.abs(rhs).max())


def test_the_velums_constraint_modes_are_superlus():
    """The production block: the baseline velum's interior and its 264 face unknowns."""
    from reduced_model.dynamics.coupling import CoupledModel
    from reduced_model.io.case import load_case
    from reduced_model.runner import build_geometry, build_parameters

    case = load_case("cases/paper/baseline.yaml")
    model = CoupledModel(build_geometry(case), build_parameters(case))
    _, _, K, _ = model.solid.matrices(1000.0, 0.1)
    boundary = model.solid.face_operators().R
    interior = np.setdiff1d(np.arange(K.shape[0]), boundary)
    K = sp.csr_matrix(K)
    lu = spla.splu(K[interior][:, interior].tocsc())
    rhs = K[interior][:, boundary].toarray()
    got, want = solve_many(lu, rhs), lu.solve(rhs)
    # 1e-7: the mixed body's interior solve is good to ~1e-8 of its largest entry either way
    # (its pressures and displacements differ by 16 orders in scale; both solves agree with
    # one another to 1e-8, measured, and each with an iteratively refined solve to 1e-8)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-7 * np.abs(want).max())


def test_a_block_of_the_wrong_height_is_refused():
    lu = spla.splu(_matrix(20, 0, False))
    with pytest.raises(ValueError, match=r"\(20, m\)"):
        solve_many(lu, np.ones((19, 3)))
    with pytest.raises(ValueError, match=r"\(20, m\)"):
        solve_many(lu, np.ones(20))


def test_a_block_given_on_some_rows_is_the_block_zero_elsewhere():
    A = _matrix(120, 3, False)
    lu = spla.splu(A)
    rows = np.sort(np.random.default_rng(4).choice(120, 70, replace=False))
    part = np.random.default_rng(5).normal(size=(70, 5))
    whole = np.zeros((120, 5))
    whole[rows] = part
    np.testing.assert_array_equal(Factor(lu).solve(part, rows=rows), solve_many(lu, whole))
    with pytest.raises(ValueError, match=r"\(70, m\)"):
        Factor(lu).solve(whole, rows=rows)
