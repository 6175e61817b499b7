"""A sparse matrix times a dense block in compiled code (reduced_model.dynamics.block_product)
against scipy's product: the same additions in the same order, so the same bits; and the
symmetric projection V^T (A V) from the blocks on and below its diagonal."""

import numpy as np
import pytest
import scipy.sparse as sp

from reduced_model.dynamics.block_product import sparse_times_block, symmetric_projection


@pytest.mark.parametrize("index_dtype", [np.int32, np.int64])
def test_the_product_is_scipys_bit_for_bit(index_dtype):
    rng = np.random.default_rng(3)
    A = sp.random(300, 200, density=0.05, random_state=4, format="csr")
    A.indices, A.indptr = A.indices.astype(index_dtype), A.indptr.astype(index_dtype)
    block = rng.standard_normal((200, 37))
    assert np.array_equal(sparse_times_block(A, block), A @ block)


def test_unsorted_and_repeated_entries_add_in_their_stored_order():
    # a CSR matrix as assembled: columns out of order and one entry twice (scipy adds both)
    A = sp.csr_matrix((np.array([0.1, 3.0, 0.7, 2.0, 1e-17]), np.array([2, 0, 2, 1, 1]),
                       np.array([0, 3, 3, 5])), shape=(3, 3))
    block = np.random.default_rng(5).standard_normal((3, 4))
    assert np.array_equal(sparse_times_block(A, block), A @ block)


def test_a_strided_block_and_other_formats_give_the_same_product():
    rng = np.random.default_rng(6)
    A = sp.random(50, 40, density=0.2, random_state=7, format="csc")
    block = rng.standard_normal((80, 9))[::2]
    np.testing.assert_allclose(sparse_times_block(A, block), A @ block, rtol=1e-14,
                               atol=1e-14)


def test_a_block_of_the_wrong_shape_is_refused():
    with pytest.raises(ValueError, match=r"expected \(40, w\)"):
        sparse_times_block(sp.identity(40, format="csr"), np.ones((39, 2)))


@pytest.mark.parametrize("width", [1, 3, 37, 275])
def test_the_symmetric_projection_is_the_product_to_round_off_and_exactly_symmetric(width):
    # Each entry on and below the diagonal is a dot product V_i . W_j as in V.T @ W, within
    # gamma_n |V|^T |W| of the exact one (Higham, Accuracy and Stability of Numerical
    # Algorithms, 2002, sec. 3.1; gamma_n = n u / (1 - n u)); the upper triangle is their
    # mirror, off V.T @ W's own upper entries by the asymmetry that W = A V's rounding
    # leaves, within gamma_k |V|^T |A| |V| (k: the most entries in a row of A).
    rng = np.random.default_rng(8)
    n = 400
    A = sp.random(n, n, density=0.03, random_state=9, format="csr")
    A = (A + A.T).tocsr()
    V = rng.standard_normal((n, width))
    W = sparse_times_block(A, V)
    projection = symmetric_projection(V, W)
    assert np.array_equal(projection, projection.T)

    def gamma(k):
        u = np.finfo(float).eps / 2
        return k * u / (1 - k * u)

    k = int(np.diff(A.indptr).max())
    bound = 2 * gamma(n) * (np.abs(V).T @ np.abs(W)) \
        + 2 * gamma(k) * (np.abs(V).T @ (abs(A) @ np.abs(V)))
    assert np.all(np.abs(projection - V.T @ W) <= bound)


def test_a_projection_of_blocks_of_two_shapes_is_refused():
    with pytest.raises(ValueError, match="expected the same"):
        symmetric_projection(np.ones((5, 2)), np.ones((5, 3)))
