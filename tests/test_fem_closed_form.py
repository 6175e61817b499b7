"""ElasticBody against closed-form plane-strain solutions, including nearly incompressible ones."""

import numpy as np
import pytest
from skfem import (Basis, ElementTriP1, ElementVector, FacetBasis, LinearForm, asm, condense,
                   solve)
from skfem.models.elasticity import lame_parameters, linear_elasticity

from reduced_model.fem import (Clamped, Displacement, ElasticBody, Pressure, Roller, Traction,
                               plane_strain_lame)

from verification.fem_report import (POISSON_RATIOS, cantilever, cantilever_tip_error,
                                           cylinder_radial_error, relative_l2_error,
                                           solve_cantilever, solve_thick_cylinder, thick_cylinder)

# POISSON_RATIOS: 0.49 and 0.4999 are the nearly incompressible values, 0.3 a control.


@pytest.mark.parametrize("nu", POISSON_RATIOS)
def test_timoshenko_cantilever_tip_deflection(nu):
    case = cantilever(nu)
    body, solution = solve_cantilever(case, mesh_size=2.0)
    error = cantilever_tip_error(case, solution)
    # The bar is 1 % at a reasonable mesh; 2 mm is 6 elements through the depth.
    assert error < 1e-3, f"nu={nu}: tip deflection error {error:.2e}"
    assert relative_l2_error(body, solution, case.displacement) < 1e-3


def test_timoshenko_cantilever_at_zero_poisson_ratio():
    """nu = 0 (lambda = 0: no pressure) is inside the case range and must run: the limit of
    the mixed form matches the closed form as well as the other ratios."""
    case = cantilever(0.0)
    body, solution = solve_cantilever(case, mesh_size=2.0)
    assert cantilever_tip_error(case, solution) < 1e-3
    assert relative_l2_error(body, solution, case.displacement) < 1e-3
    assert np.max(np.abs(solution.p)) < 1e-9 * case.youngs_modulus


@pytest.mark.parametrize("nu", [0.3, 0.4999])
def test_cantilever_mesh_convergence_order(nu):
    """P2 displacements converge as h^3 in L2 (Brenner & Scott, 2008, thm. 5.4.8 with
    Aubin-Nitsche); Taylor-Hood keeps that order as nu -> 1/2."""
    case = cantilever(nu)
    sizes = [6.0, 3.0, 1.5]
    errors = [relative_l2_error(*solve_cantilever(case, h), case.displacement) for h in sizes]
    orders = np.log(np.array(errors[:-1]) / np.array(errors[1:])) / np.log(2.0)
    # Unstructured meshes do not halve h exactly; 2.5 leaves room below the asymptotic 3.
    assert np.all(orders > 2.5), f"nu={nu}: errors {errors}, observed orders {orders}"


def test_plain_p1_locks_where_taylor_hood_does_not():
    """The locking the mixed formulation avoids: pure-displacement P1 on the same mesh at
    nu = 0.4999 is far too stiff."""
    case = cantilever(0.4999)
    body, mixed = solve_cantilever(case, mesh_size=2.0)
    mesh = body.mesh
    basis = Basis(mesh, ElementVector(ElementTriP1()))
    lam, mu = lame_parameters(case.youngs_modulus, case.poisson_ratio)
    K = asm(linear_elasticity(lam, mu), basis)
    left = basis.get_dofs(lambda x: np.isclose(x[0], 0.0)).all()
    fb = FacetBasis(mesh, basis.elem, facets=body.edge_facets(1))
    f = asm(LinearForm(lambda v, w: case.end_shear(*w.x) * v[1]), fb)
    x_left = basis.doflocs[:, left]
    u_left = case.displacement(*x_left)
    comp = np.arange(len(left)) % 2
    values = np.where(comp == 0, u_left[0], u_left[1])
    u = np.zeros(basis.N)
    u[left] = values
    u = solve(*condense(K, f, x=u, D=left))
    tip_p1 = basis.probes(np.array([[case.length], [0.0]])) @ u
    exact_tip = case.displacement(case.length, 0.0)[1]
    p1_error = abs(tip_p1[1] - exact_tip) / abs(exact_tip)
    mixed_error = cantilever_tip_error(case, mixed)
    assert p1_error > 0.5, f"P1 error {p1_error:.2f}: expected locking"
    assert mixed_error < 1e-3


@pytest.mark.parametrize("nu", POISSON_RATIOS)
def test_thick_cylinder_internal_pressure(nu):
    case = thick_cylinder(nu)
    # 64 segments per quarter: the polygon's radius error is 1 - cos(pi/256) = 7.5e-5.
    _, solution = solve_thick_cylinder(case, mesh_size=0.1, segments=64)
    # 0.5 %: the polygonal arcs and the stress concentration at the inner wall.
    assert cylinder_radial_error(case, solution, segments=64) < 5e-3


@pytest.mark.parametrize("nu", POISSON_RATIOS)
def test_patch_uniform_stress_is_exact(nu):
    """An irregular pentagon under the tractions of a uniform stress, held by the exact linear
    displacement on one edge, reproduces that linear field to round-off."""
    E = 7.0
    lam, mu = plane_strain_lame(E, nu)
    strain = np.array([[2e-3, 5e-4], [5e-4, -1e-3]])
    stress = 2 * mu * strain + lam * np.trace(strain) * np.eye(2)
    outline = np.array([[0.0, 0.0], [3.0, -0.4], [3.6, 2.0], [1.5, 3.1], [-0.5, 1.6]])
    body = ElasticBody(outline, youngs_modulus=E, poisson_ratio=nu, mesh_size=0.6)
    conditions = {0: Displacement(lambda x, y: strain[0, 0] * x + strain[0, 1] * y,
                                  lambda x, y: strain[1, 0] * x + strain[1, 1] * y)}
    for edge in range(1, 5):
        t = stress @ body.edge_normals[edge]
        conditions[edge] = Traction(float(t[0]), float(t[1]))
    solution = body.solve_static(conditions)
    points = np.array([[1.0, 1.0], [2.5, 1.5], [0.2, 1.2], [3.3, 1.2]])
    assert np.allclose(solution.displacement(points), points @ strain.T, rtol=0, atol=1e-10)
    # p = -lambda div u, exact for a uniform state; scale by 2 mu for nu = 0.3.
    assert np.allclose(solution.pressure(points), -lam * np.trace(strain), atol=1e-8 * 2 * mu)


@pytest.mark.parametrize("nu", POISSON_RATIOS)
def test_patch_hydrostatic_pressure_on_rollers(nu):
    """Uniform pressure p on the free edges of a square on two rollers: sigma = -p I, so
    u = -p (1+nu)(1-2nu)/E x in plane strain."""
    E, p = 3.0, 0.2
    body = ElasticBody([[0, 0], [1, 0], [1, 1], [0, 1]], youngs_modulus=E, poisson_ratio=nu,
                       mesh_size=0.25)
    solution = body.solve_static({0: Roller(), 3: Roller(), 1: Pressure(p), 2: Pressure(p)})
    points = np.array([[0.3, 0.7], [1.0, 1.0], [0.5, 0.0]])
    expected = -p * (1 + nu) * (1 - 2 * nu) / E * points
    assert np.allclose(solution.displacement(points), expected, rtol=0,
                       atol=1e-10 * max(abs(p * (1 + nu) / E), 1e-12))


def test_clamped_and_slanted_roller_fields_obey_constraints():
    """Roller on a slanted edge keeps u.n = 0 exactly; clamped edges stay still."""
    outline = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [1.0, 2.0]])
    body = ElasticBody(outline, youngs_modulus=1.0, poisson_ratio=0.45, mesh_size=0.3)
    solution = body.solve_static({0: Clamped(), 2: Roller(), 1: Traction(-0.01, 0.02)})
    n2 = body.edge_normals[2]
    along = outline[2] + np.linspace(0.05, 0.95, 7)[:, None] * (outline[3] - outline[2])
    assert np.allclose(solution.displacement(along) @ n2, 0.0, atol=1e-12)
    bottom = np.column_stack([np.linspace(0, 4, 9), np.zeros(9)])
    assert np.allclose(solution.displacement(bottom), 0.0, atol=1e-14)
    assert np.abs(solution.displacement(along)).max() > 1e-3
