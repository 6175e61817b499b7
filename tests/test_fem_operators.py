"""Operators the dynamics use: mass, natural modes, Rayleigh damping, loads varying along edges."""

import numpy as np
import pytest
import scipy.sparse as sp

from reduced_model.fem import Clamped, ElasticBody, rayleigh_coefficients

L, D = 0.3, 0.01  # slender cantilever, L/D = 30, so Euler-Bernoulli theory applies


@pytest.fixture(scope="module")
def rectangle():
    return ElasticBody([[0, 0], [0.03, 0], [0.03, 0.005], [0, 0.005]], youngs_modulus=10e3,
                       poisson_ratio=0.49, mesh_size=0.6e-3)


def test_mass_matrix_total_mass(rectangle):
    """Rigid translation r: r^T M r = rho * area (per unit depth), for each direction."""
    M = rectangle.mass_matrix(1000.0)
    ub = rectangle.displacement_basis
    for component in (0, 1):
        r = np.zeros(rectangle.n_dofs)
        r[ub.nodal_dofs[component]] = 1.0
        r[ub.facet_dofs[component]] = 1.0
        assert r @ M @ r == pytest.approx(1000.0 * 0.03 * 0.005, rel=1e-12)


@pytest.mark.parametrize("nu", [0.3, 0.49])
def test_cantilever_natural_frequencies_euler_bernoulli(nu):
    """f_n = beta_n^2 / (2 pi) sqrt(E' I / (rho A L^4)), beta_1 = 1.8751, beta_2 = 4.6941
    (Rao, Vibration of Continuous Systems, 2007, table 11.1), E' = E / (1 - nu^2)."""
    E, rho = 1e6, 1000.0
    body = ElasticBody([[0, 0], [L, 0], [L, D], [0, D]], youngs_modulus=E, poisson_ratio=nu,
                       mesh_size=D / 3)
    frequencies, shapes = body.natural_modes({3: Clamped()}, density=rho, count=3)
    stiffness = E / (1 - nu**2) * D**3 / 12
    expected = np.array([1.8751, 4.6941]) ** 2 / (2 * np.pi) * np.sqrt(stiffness / (rho * D * L**4))
    # Shear and rotary inertia lower f_n by about (beta_n^2 / 2)(1 + E'/(kappa G))(D/L)^2 / 12
    # (Timoshenko beam): 0.07 % for mode 1, 0.5 % for mode 2 at L/D = 30.
    assert frequencies[0] == pytest.approx(expected[0], rel=3e-3)
    assert frequencies[1] == pytest.approx(expected[1], rel=1e-2)
    assert frequencies[1] < expected[1]
    assert shapes.shape == (body.n_dofs, 3)


def test_rayleigh_coefficients_give_the_ratio_at_both_frequencies():
    alpha, beta = rayleigh_coefficients(0.1, 2.0, 40.0)
    for f in (2.0, 40.0):
        omega = 2 * np.pi * f
        assert alpha / (2 * omega) + beta * omega / 2 == pytest.approx(0.1, rel=1e-12)


def test_damping_matrix_defaults(rectangle):
    D_ = rectangle.damping_matrix(1000.0)
    alpha, beta = rayleigh_coefficients(0.1, 2.0, 40.0)
    shear = sp.block_diag([rectangle.shear_stiffness, sp.csr_matrix((rectangle.n_p,) * 2)])
    expected = alpha * rectangle.mass_matrix(1000.0) + beta * shear
    assert abs(D_ - expected).max() < 1e-12 * abs(expected).max()


def test_edge_load_of_a_linear_pressure(rectangle):
    """p(x) = a + b x on the bottom edge (outward normal -y) pushes up with total force
    a L + b L^2 / 2 and moment about x = 0 of a L^2 / 2 + b L^3 / 3."""
    a, b, length = 50.0, 2000.0, 0.03
    load = rectangle.edge_load(0)
    f = load.assemble_pressure(a + b * load.points[0])
    ub = rectangle.displacement_basis
    fy = np.zeros(rectangle.n_dofs)
    fy[ub.nodal_dofs[1]] = 1.0
    fy[ub.facet_dofs[1]] = 1.0
    assert f @ fy == pytest.approx(a * length + b * length**2 / 2, rel=1e-12)
    x_of_dof = np.zeros(rectangle.n_dofs)
    x_of_dof[: rectangle.n_u] = ub.doflocs[0]
    assert np.sum(f * fy * x_of_dof) == pytest.approx(a * length**2 / 2 + b * length**3 / 3,
                                                      rel=1e-12)


def test_edge_load_interpolates_displacement(rectangle):
    ub = rectangle.displacement_basis
    u = np.zeros(rectangle.n_dofs)
    x, y = ub.doflocs
    u[ub.nodal_dofs[0]] = (x * y)[ub.nodal_dofs[0]]
    u[ub.facet_dofs[0]] = (x * y)[ub.facet_dofs[0]]
    load = rectangle.edge_load([0, 1, 2])
    px, py = load.points
    assert np.allclose(load.interpolate(u), [px * py, 0 * px], atol=1e-15)


def test_edge_nodes_follow_the_outline(rectangle):
    vertices, normals = rectangle.edge_nodes([1, 2])
    xy = rectangle.mesh.p[:, vertices].T
    assert np.allclose(xy[0], [0.03, 0.0]) and np.allclose(xy[-1], [0.0, 0.005])
    corner = np.flatnonzero(np.all(np.isclose(xy, [0.03, 0.005]), axis=1))
    assert len(corner) == 1
    assert np.allclose(normals[corner[0]], np.array([1.0, 1.0]) / np.sqrt(2))
    on_right = xy[: corner[0]]
    assert np.all(np.diff(on_right[:, 1]) > 0) and np.allclose(on_right[:, 0], 0.03)
    assert np.all(np.diff(xy[corner[0]:, 0]) < 0)


def test_meshing_leaves_the_stack_limit_as_it_found_it():
    """gmsh.initialize lifts RLIMIT_STACK to unlimited; programs started afterwards inherit it
    and their threads get small default stacks (OpenBLAS crashed in a Snakemake job started
    after a test had meshed). mesh_polygon puts the limit back."""
    import resource

    from reduced_model.fem.mesh import mesh_polygon

    before = resource.getrlimit(resource.RLIMIT_STACK)
    mesh_polygon(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]), 0.5)
    assert resource.getrlimit(resource.RLIMIT_STACK) == before


def test_probing_at_vertices_takes_their_nodal_values(rectangle):
    """A Lagrange basis is 1 at its own vertex and 0 at every other node, so the probe of a
    vertex is its nodal dof; it must equal the located evaluation of the shape functions
    there, for the P2 displacement and the P1 pressure, and a point off the vertices still
    goes through the located path."""
    rng = np.random.default_rng(3)
    field = rng.standard_normal(rectangle.n_dofs)
    vertices = rectangle.mesh.p.T[rng.choice(rectangle.mesh.p.shape[1], 25, replace=False)]
    for basis, values in ((rectangle.displacement_basis, field[: rectangle.n_u]),
                          (rectangle.pressure_basis, field[rectangle.n_u:])):
        fast = rectangle.probe_matrix(basis, vertices)
        located = rectangle.located_probe_matrix(basis, vertices)
        assert fast.nnz == fast.shape[0]  # one nodal dof a row: the vertex path was taken
        assert np.abs(fast @ values - located @ values).max() <= 1e-12 * np.abs(values).max()
    mixed = np.vstack([vertices[:3], [[0.0101, 0.0023]]])
    probe = rectangle.probe_matrix(rectangle.displacement_basis, mixed)
    assert probe.nnz > probe.shape[0]
    assert np.allclose(probe.toarray(),
                       rectangle.located_probe_matrix(rectangle.displacement_basis,
                                                      mixed).toarray(), atol=1e-12)
