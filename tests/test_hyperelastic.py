"""Finite-strain neo-Hookean velum (reduced_model.fem.hyperelastic): the operators against
scikit-fem's weak forms and finite differences, the linear limit, the patch test, the cantilever
elastica (exact), a pressurized thick tube (exact, follower load), incompressibility, bad input."""

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp
from scipy.optimize import brentq
from skfem import BilinearForm, LinearForm, asm

from reduced_model.errors import InputError
from reduced_model.fem import Clamped, Displacement, ElasticBody, Pressure, Roller, Traction, forms
from reduced_model.fem.hyperelastic import InvertedElementError, NewtonError


def smooth_state(body, scale=1.0, seed=0):
    """A smooth, non-trivial [u; p] (gradients of order 0.1 scale)."""
    X = body.displacement_basis.doflocs
    is_x = np.arange(body.n_u) % 2 == 0
    u = scale * np.where(is_x, 0.1 * np.sin(2 * X[0]) * X[1], 0.2 * X[0] ** 2 + 0.05 * X[1])
    p = np.random.default_rng(seed).normal(size=body.n_p) * 0.01 * body.lame_mu
    return np.concatenate([u, p])


@pytest.fixture(scope="module")
def block():
    return ElasticBody([[0, 0], [1, 0], [1, 0.3], [0, 0.3]], 1e3, 0.3, 0.1,
                       material="neo_hookean")


def test_operators_equal_the_weak_forms(block):
    """The quadrature-point operators assemble exactly scikit-fem's forms (round-off)."""
    body, x = block, smooth_state(block)
    ub, pb = body.displacement_basis, body.pressure_basis
    u_field, p_field = ub.interpolate(x[: body.n_u]), pb.interpolate(x[body.n_u:])
    w = dict(u=u_field, p=p_field, mu=body.lame_mu, lam=body.lame_lambda)
    r_u = asm(LinearForm(forms.neo_hookean_residual_u), ub, **w)
    r_p = asm(LinearForm(forms.neo_hookean_residual_p), pb, **w)
    K_uu = asm(BilinearForm(forms.neo_hookean_tangent_uu), ub, **w)
    K_pu = asm(BilinearForm(forms.neo_hookean_tangent_pu), ub, pb, u=u_field)
    f, K = body.internal_force(x), body.tangent_matrix(x)
    assert np.abs(f[: body.n_u] - r_u).max() <= 1e-12 * np.abs(r_u).max()
    assert np.abs(f[body.n_u:] - r_p).max() <= 1e-12 * np.abs(r_p).max()
    assert abs(K[: body.n_u, : body.n_u] - K_uu).max() <= 1e-12 * abs(K_uu).max()
    assert abs(K[body.n_u:, : body.n_u] - K_pu).max() <= 1e-12 * abs(K_pu).max()
    assert abs(K - K.T).max() <= 1e-12 * abs(K).max()


def test_tangent_is_the_derivative_of_the_internal_force(block):
    """Central differences of the residual, error O(eps^2): 1e-6 relative at eps = 1e-6."""
    body, x = block, smooth_state(block)
    d = np.random.default_rng(1).normal(size=body.n_dofs)
    d[: body.n_u] *= 0.1
    eps = 1e-6
    fd = (body.internal_force(x + eps * d) - body.internal_force(x - eps * d)) / (2 * eps)
    exact = body.tangent_matrix(x) @ d
    assert np.abs(fd - exact).max() <= 1e-6 * np.abs(exact).max()


def test_linearization_at_rest_is_linear_elasticity(block):
    linear = ElasticBody(block.outline, 1e3, 0.3, 0.1)
    K0, K = block.tangent_matrix(np.zeros(block.n_dofs)), linear.stiffness_matrix
    assert abs(K0 - K).max() <= 1e-12 * abs(K).max()
    assert np.allclose(block.internal_force(np.zeros(block.n_dofs)), 0.0)


def test_patch_test_homogeneous_deformation_is_exact():
    """u = (F - I) X prescribed on the whole boundary of a distorted quadrilateral: the P2-P1
    solution is that homogeneous field everywhere, with p = -lambda ln det F."""
    F = np.array([[1.3, 0.2], [-0.1, 0.8]])
    G = F - np.eye(2)
    body = ElasticBody([[0, 0], [1, 0], [1.2, 1], [0.1, 0.8]], 1e3, 0.45, 0.2,
                       material="neo_hookean")
    bc = {(0, 1, 2, 3): Displacement(lambda x, y: G[0, 0] * x + G[0, 1] * y,
                                     lambda x, y: G[1, 0] * x + G[1, 1] * y)}
    solution = body.solve_static(bc, load_steps=2)
    points = np.array([[0.5, 0.4], [0.3, 0.2], [0.9, 0.7], [0.6, 0.05]])
    assert np.abs(solution.displacement(points) - points @ G.T).max() <= 1e-10
    expected_p = -body.lame_lambda * np.log(np.linalg.det(F))
    assert np.allclose(solution.pressure(points), expected_p, rtol=1e-9)


def test_small_loads_give_the_linear_answer():
    """Issue #13: within 0.1 % of the linear solution; the difference is O(load), 1e-4 here."""
    outline = [[0, 0], [1, 0], [1, 0.1], [0, 0.1]]
    bc = {3: Clamped(), 1: Traction(0.0, -1e-3), 2: Pressure(2e-3)}
    linear = ElasticBody(outline, 1e4, 0.49, 0.025).solve_static(bc)
    nonlinear = ElasticBody(outline, 1e4, 0.49, 0.025,
                            material="neo_hookean").solve_static(bc)
    points = np.array([[1.0, 0.05], [0.5, 0.1], [0.25, 0.0]])
    du_lin, du_nh = linear.displacement(points), nonlinear.displacement(points)
    assert np.abs(du_nh - du_lin).max() <= 1e-3 * np.abs(du_lin).max()


def elastica_tip(alpha):
    """Tip deflection (down, shortening) / L of the inextensible cantilever elastica under a
    dead end load P, alpha = P L^2 / EI: EI theta'' = P cos theta, theta(0) = 0,
    theta'(L) = 0 (Bisshopp & Drucker 1945, Q. Appl. Math. 3:272), by shooting to 1e-12."""
    def ends(k):
        sol = solve_ivp(lambda s, y: [y[1], alpha * np.cos(y[0]), np.cos(y[0]) - 1,
                                      np.sin(y[0])], (0, 1), [0, k, 0, 0], rtol=1e-12,
                        atol=1e-13)
        return sol.y[:, -1]
    k = brentq(lambda k: ends(k)[1], -alpha, 0.0)
    y = ends(k)
    return -y[3], -y[2]


def test_elastica_shooting_matches_the_published_table():
    """Mattiasson (1981, Int. J. Numer. Meth. Eng. 17:145), Table I: v/L, u/L at
    PL^2/EI = 1, 5, 10 (5 digits)."""
    for alpha, v, u in ((1, 0.30172, 0.05643), (5, 0.71379, 0.38763), (10, 0.81061, 0.55500)):
        assert elastica_tip(alpha) == pytest.approx((v, u), abs=1e-5)


def cantilever_tip(alpha, mesh_size, length=1.0, thickness=0.02, youngs=1e6, nu=0.3):
    """Tip displacement / L of a plane-strain cantilever under a dead end traction of total
    P = alpha EI / L^2, EI = E / (1 - nu^2) h^3 / 12 (plane strain)."""
    body = ElasticBody([[0, 0], [length, 0], [length, thickness], [0, thickness]], youngs, nu,
                       mesh_size, material="neo_hookean")
    load = alpha * youngs / (1 - nu**2) * thickness**3 / 12 / length**2
    solution = body.solve_static({3: Clamped(), 1: Traction(0.0, -load / thickness)},
                                 load_steps=int(2 * alpha))
    d = solution.displacement([[length, thickness / 2]])[0] / length
    return -d[1], -d[0]


@pytest.mark.parametrize("alpha", [1, 5, 10])
def test_cantilever_elastica_within_one_percent(alpha):
    """Issue #13's bar: within 1 % well into large rotation (tip rotation 34, 69, 79 deg);
    measured 0.05-0.12 % (v) and 0.03-0.2 % (u) at mesh size h / 2 = L / 100, the rest the
    continuum's thickness effects, O((h / L)^2)."""
    v, u = cantilever_tip(alpha, 0.01)
    v_exact, u_exact = elastica_tip(alpha)
    assert v == pytest.approx(v_exact, rel=1e-2)
    assert u == pytest.approx(u_exact, rel=1e-2)


def test_cantilever_mesh_convergence():
    """The discretization error of the tip deflection at alpha = 5 falls as h^1.5 or faster:
    successive differences over meshes halving h shrink by >= 2.5. P2 would give h^2 on a
    smooth solution; the clamp's corners are stress singularities (Williams 1952, J. Appl.
    Mech. 19:526) that lower it (measured ratios 2.7 at h = 0.04, 0.02, 0.01 and 2.9 with
    0.005 added)."""
    v = [cantilever_tip(5, h, thickness=0.04)[0] for h in (0.04, 0.02, 0.01)]
    assert abs(v[1] - v[2]) <= abs(v[0] - v[1]) / 2.5
    assert abs(v[2] - elastica_tip(5)[0]) <= 1e-2 * elastica_tip(5)[0]


def test_volume_is_kept_at_nu_04999_under_large_deformation():
    """Issue #13: within 0.5 % (measured 3e-6) at a tip rotation of 69 deg."""
    body = ElasticBody([[0, 0], [1, 0], [1, 0.1], [0, 0.1]], 1e6, 0.4999, 0.025,
                       material="neo_hookean")
    load = 5 * 1e6 / (1 - 0.4999**2) * 0.1**3 / 12
    solution = body.solve_static({3: Clamped(), 1: Traction(0.0, -load / 0.1)}, load_steps=10)
    assert abs(solution.displacement([[1.0, 0.05]])[0, 1]) > 0.5
    assert abs(body.volume(solution.dofs) / body.volume() - 1) <= 5e-3


def quarter_annulus(inner, outer, segments):
    angles = np.linspace(0, np.pi / 2, segments + 1)
    outer_arc = np.column_stack([outer * np.cos(angles), outer * np.sin(angles)])
    inner_arc = np.column_stack([inner * np.cos(angles), inner * np.sin(angles)])[::-1]
    return np.vstack([outer_arc, inner_arc])


@pytest.mark.slow  # a long solve: make test runs it, make check does not
def test_pressurized_thick_tube_follower_pressure():
    """An incompressible neo-Hookean tube, plane strain, inner radius A -> a, outer B -> b
    (b^2 = a^2 + B^2 - A^2), needs the inner pressure p = mu int_a^b (l^2 - l^-2) dr / r,
    l = r / R(r) (Ogden, Non-linear Elastic Deformations, 1984, 5.3.2). A quarter of it,
    rollers on its symmetry lines, the pressure following the inflating face, nu = 0.4999:
    the inner radius within 0.5 % of a at a 40 % inflation (polygonal arcs of 24 segments
    per quarter: radius error ~ (pi / 96)^2 / 2 = 5e-4)."""
    A, B, a = 1.0, 2.0, 1.4
    mu = 1.0 / (2 * 1.4999)

    def stretch(r):
        return r / np.sqrt(r**2 - a**2 + A**2)

    b = np.sqrt(a**2 + B**2 - A**2)
    p_inner = mu * quad(lambda r: (stretch(r) ** 2 - stretch(r) ** -2) / r, a, b)[0]
    n = 24
    outline = quarter_annulus(A, B, n)
    body = ElasticBody(outline, 1.0, 0.4999, 0.12, material="neo_hookean")
    bc = {tuple(range(n + 1, 2 * n + 1)): Pressure(p_inner), n: Roller(), 2 * n + 1: Roller()}
    solution = body.solve_static(bc, load_steps=8)
    points = A * np.column_stack([np.cos([0.2, 0.7, 1.2]), np.sin([0.2, 0.7, 1.2])])
    deformed = points + solution.displacement(points)
    assert np.linalg.norm(deformed, axis=1) == pytest.approx(a, rel=5e-3)


def test_bad_input_is_refused():
    outline = [[0, 0], [1, 0], [1, 0.1], [0, 0.1]]
    with pytest.raises(InputError, match="material must be one of linear, neo_hookean"):
        ElasticBody(outline, 1e3, 0.3, 0.05, material="mooney")
    body = ElasticBody(outline, 1e3, 0.3, 0.05, material="neo_hookean")
    for steps in (0, -2, 1.5, True):
        with pytest.raises(InputError, match="load_steps must be an integer >= 1"):
            body.solve_static({3: Clamped()}, load_steps=steps)
    # a compressive end load far past what the bar can take in one step
    with pytest.raises((NewtonError, InvertedElementError), match="load step 1 of 1"):
        body.solve_static({3: Clamped(), 1: Traction(-1e4, 0.0)}, load_steps=1)
    x = np.zeros(body.n_dofs)
    x[: body.n_u][body.displacement_basis.nodal_dofs[0]] = -2 * body.mesh.p[0]
    with pytest.raises(InvertedElementError, match=r"J = det F"):
        body.internal_force(x)
