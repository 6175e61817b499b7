"""The unit operators of Taylor-Hood P2-P1 on straight triangles, integrated in closed form.

On a straight triangle T the barycentric coordinates have constant gradients G_k, and every
integrand of :class:`reduced_model.fem.body.UnitOperators` is a polynomial in them, whose
integral is exact (Eisenberg & Malvern 1973, Int. J. Numer. Meth. Eng. 7:574):

    int_T l_0^a l_1^b l_2^c = 2 |T| a! b! c! / (a + b + c + 2)!.

The P2 shape functions (scikit-fem's ElementTriP2: vertices 0, 1, 2, then the edges (0, 1),
(1, 2), (0, 2)) are phi_i = l_i (2 l_i - 1) and phi_ij = 4 l_i l_j, with gradients
sum_k c_ik(l) G_k, c linear in l; so each element matrix is |T| times fixed rational tensors
contracted with the G_k: for example int d_a phi_i d_b phi_j = |T| sum_kl G_ka G_lb R_ikjl.
These are the bilinear forms scikit-fem integrates by quadrature (its assembly is the
reference: tests/test_shape_memory.py) without its basis evaluations at quadrature points,
the vector blocks interleaved as they are assembled: a new velum's operators in a fraction
of the quadrature's time (benchmarks/fem_static.py times the assembly).
"""

from __future__ import annotations

from itertools import product
from math import factorial

import numpy as np
import scipy.sparse as sp
from skfem import ElementTriP2
from skfem.assembly import Dofs

#: The P2 element's edges, in scikit-fem's local order (its dofs 3, 4, 5).
P2_EDGES = ((0, 1), (1, 2), (0, 2))


#: The moments below are integers times 1/MOMENT_SCALE (degree 2: 2 a! b! c! / 4!; degree 4:
#: 2 a! b! c! / 6!), so that every tensor is summed exactly in integers and divided once.
MOMENT_SCALE = 720


def _moments(degree: int) -> np.ndarray:
    """MOMENT_SCALE int_T prod_k l_(m_k) / |T| over every index tuple (m_1, ..., m_degree) in
    {0, 1, 2}: the barycentric moment formula, as integers."""
    table = np.empty((3,) * degree, dtype=np.int64)
    for index in product(range(3), repeat=degree):
        a, b, c = (index.count(k) for k in range(3))
        table[index] = 2 * MOMENT_SCALE * factorial(a) * factorial(b) * factorial(c) \
            // factorial(degree + 2)
    return table


def _gradient_coefficients() -> np.ndarray:
    """C[i, k, m]: grad phi_i = sum_k (sum_m C_ikm l_m) G_k, the constant 1 written as
    l_0 + l_1 + l_2 (so that every coefficient is homogeneous linear), integers."""
    C = np.zeros((6, 3, 3), dtype=np.int64)
    for i in range(3):
        C[i, i] = 4 * (np.arange(3) == i) - 1  # (4 l_i - 1) G_i
    for e, (a, b) in enumerate(P2_EDGES):
        C[3 + e, a, b] += 4  # 4 l_b G_a
        C[3 + e, b, a] += 4  # 4 l_a G_b
    return C


def _shape_coefficients() -> np.ndarray:
    """Q[i, m, n]: 2 phi_i = sum_mn Q_imn l_m l_n (symmetric in m, n), homogeneous quadratic,
    integers (twice the shape functions: l_i (2 l_i - 1) = 2 l_i^2 - l_i (l_0 + l_1 + l_2))."""
    Q = np.zeros((6, 3, 3), dtype=np.int64)
    for i in range(3):
        Q[i, i, i] += 4
        Q[i, i, :] -= 1
        Q[i, :, i] -= 1
    for e, (a, b) in enumerate(P2_EDGES):
        Q[3 + e, a, b] += 4
        Q[3 + e, b, a] += 4
    return Q


def _reference_tensors():
    """The element matrices' fixed parts, over |T|: gradient R[i, k, j, l] = int c_ik c_jl,
    divergence P[m, j, k] = int l_m c_jk, P2 mass int phi_i phi_j and P1 mass int l_m l_n;
    summed exactly in integers, each divided once (so each is its rational value correctly
    rounded, and an exact zero is 0)."""
    C, Q = _gradient_coefficients(), _shape_coefficients()
    pair, quartic = _moments(2), _moments(4)
    R = np.einsum("ikm,jln,mn->ikjl", C, C, pair)
    P = np.einsum("jkn,mn->mjk", C, pair)
    mass = np.einsum("imn,jpq,mnpq->ij", Q, Q, quartic)
    return (R / MOMENT_SCALE, P / MOMENT_SCALE, mass / (4 * MOMENT_SCALE),
            pair / MOMENT_SCALE)


GRADIENT_PAIRS, DIVERGENCE, P2_MASS, P1_MASS = _reference_tensors()


def barycentric_gradients(mesh) -> tuple[np.ndarray, np.ndarray]:
    """(G (n_elements, 3, 2) the gradients of l_0, l_1, l_2; |T| (n_elements,))."""
    p = mesh.p[:, mesh.t]  # (2, 3, n_elements)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    det = e1[0] * e2[1] - e1[1] * e2[0]
    G = np.empty((mesh.t.shape[1], 3, 2))
    # grad l_1 = J^-T e_1, grad l_2 = J^-T e_2 with J = [e1 e2]; grad l_0 = -(both)
    G[:, 1, 0], G[:, 1, 1] = e2[1] / det, -e2[0] / det
    G[:, 2, 0], G[:, 2, 1] = -e1[1] / det, e1[0] / det
    G[:, 0] = -(G[:, 1] + G[:, 2])
    return G, 0.5 * np.abs(det)


def _assembled(rows: np.ndarray, cols: np.ndarray, values: np.ndarray, shape) -> sp.csr_matrix:
    """The sum of the element matrices ``values`` (n_elements, r, c) at global ``rows``
    (n_elements, r) and ``cols`` (n_elements, c): every pair of an element's dofs is stored,
    zero or not (the pattern is the mesh's, not the round-off's)."""
    n, r, c = values.shape
    i = np.broadcast_to(rows[:, :, None], (n, r, c))
    j = np.broadcast_to(cols[:, None, :], (n, r, c))
    matrix = sp.coo_matrix((values.ravel(), (i.ravel(), j.ravel())), shape=shape).tocsr()
    matrix.sum_duplicates()
    return matrix


def gradient_pairs(G: np.ndarray, area: np.ndarray) -> np.ndarray:
    """H[e, a, b, i, j] = int_T d_a phi_i d_b phi_j = |T| sum_kl G_ka G_lb R_ikjl."""
    return np.einsum("e,eka,elb,ikjl->eabij", area, G, G, GRADIENT_PAIRS, optimize=True)


def unit_operators(mesh) -> tuple[sp.csr_matrix, ...]:
    """(shear, divergence, pressure_mass, mass) of :class:`reduced_model.fem.body.UnitOperators`
    on ``mesh`` (straight triangles), vector P2 dof 2 j + c for component c of scalar dof j
    (scikit-fem's ElementVector), the mass over [u; p] with a zero pressure block:

        shear[2i+d, 2j+c] = int delta_cd grad phi_i . grad phi_j + d_c phi_i d_d phi_j,
        divergence[m, 2j+c] = int l_m d_c phi_j,   pressure_mass[m, n] = int l_m l_n,
        mass[2i+d, 2j+c] = delta_cd int phi_i phi_j."""
    G, area = barycentric_gradients(mesh)
    n_elements = len(area)
    p2 = Dofs(mesh, ElementTriP2())  # scikit-fem numbers the unknowns
    scalar = p2.element_dofs.T  # (E, 6)
    vertices = mesh.t.T  # (E, 3): the P1 pressure dofs
    n_u, n_p = 2 * p2.N, mesh.nvertices
    vector = (2 * scalar[:, :, None] + np.arange(2)).reshape(n_elements, 12)
    H = gradient_pairs(G, area)
    laplace = H[:, 0, 0] + H[:, 1, 1]
    shear = np.empty((n_elements, 6, 2, 6, 2))  # (E, i, d, j, c)
    for d, c in product(range(2), repeat=2):
        shear[:, :, d, :, c] = H[:, c, d] + laplace if c == d else H[:, c, d]
    divergence = np.einsum("mjk,ekc,e->emjc", DIVERGENCE, G, area)  # (E, m, j, c)
    scalar_mass = area[:, None, None] * P2_MASS
    return (_assembled(vector, vector, shear.reshape(n_elements, 12, 12), (n_u, n_u)),
            _assembled(vertices, vector, divergence.reshape(n_elements, 3, 12), (n_p, n_u)),
            _assembled(vertices, vertices, area[:, None, None] * P1_MASS, (n_p, n_p)),
            _mass_matrix(scalar, scalar_mass, n_u + n_p))


def _mass_matrix(scalar: np.ndarray, scalar_mass: np.ndarray, n: int) -> sp.csr_matrix:
    """The vector mass delta_cd int phi_i phi_j on [u; p] (n unknowns): its two component
    blocks, each element's scalar mass at both components' dofs."""
    components = np.concatenate([2 * scalar, 2 * scalar + 1])
    return _assembled(components, components, np.concatenate([scalar_mass, scalar_mass]),
                      (n, n))
