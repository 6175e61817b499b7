"""A body's mesh and material-free operators, made once per shape (reduced_model.fem.mesh,
reduced_model.fem.body): a translate of a polygon gets the same triangles, a body's answers
do not depend on whether its shape was in memory, and a sweep's worker uses one BLAS thread."""

import ast
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from reduced_model.bodies.velum import default_velum
from reduced_model.fem import ElasticBody
from reduced_model.fem import body as body_module
from reduced_model.fem import mesh as mesh_module
from reduced_model.io.case import load_case
from reduced_model.runner import run_case
from reduced_model.studies.sweep import SERIES
from reduced_model.io.output import max_face_displacement_m, timeseries_rows

PAPER = Path(__file__).resolve().parents[1] / "cases" / "paper"

OUTLINE = default_velum().outline


def test_a_translate_gets_the_same_triangles():
    """The sweep's gaps move the velum; its mesh moves with it, triangle for triangle."""
    shift = np.array([0.0, 3.7e-3])
    here = mesh_module.mesh_polygon(OUTLINE, 1e-3)
    there = mesh_module.mesh_polygon(OUTLINE + shift, 1e-3)
    assert mesh_module.polygon_shape(OUTLINE, 1e-3).key == \
        mesh_module.polygon_shape(OUTLINE + shift, 1e-3).key
    np.testing.assert_array_equal(here.t, there.t)
    # 1e-15 m: the round-off of coordinates of order 1e-2 m
    np.testing.assert_allclose(there.p, here.p + shift[:, None], rtol=0, atol=1e-15)
    assert set(here.boundaries) == set(there.boundaries)
    for name, facets in here.boundaries.items():
        np.testing.assert_array_equal(there.boundaries[name], facets)


def test_the_mesh_stands_on_the_outline_within_half_a_grid_step():
    mesh = mesh_module.mesh_polygon(OUTLINE, 1e-3)
    step = float(np.ptp(OUTLINE, axis=0).max()) * mesh_module.SHAPE_GRID
    nearest = np.min(np.linalg.norm(mesh.p.T[None, :, :] - OUTLINE[:, None, :], axis=2), axis=1)
    assert nearest.max() <= np.sqrt(2) * step / 2


def test_other_shapes_and_sizes_are_other_keys():
    key = mesh_module.polygon_shape(OUTLINE, 1e-3).key
    assert mesh_module.polygon_shape(OUTLINE, 1.1e-3).key != key
    stretched = OUTLINE * np.array([1.0, 1.01])
    assert mesh_module.polygon_shape(stretched, 1e-3).key != key


def test_each_edge_holds_its_facets_in_order_along_it():
    """The facets found on each outline edge by where they lie: on that edge, from its first
    vertex to its second, every boundary facet on exactly one edge."""
    mesh = mesh_module.mesh_polygon(OUTLINE, 1e-3)
    ends = np.roll(OUTLINE, -1, axis=0)
    found = []
    for i, (start, end) in enumerate(zip(OUTLINE, ends)):
        facets = mesh.boundaries[mesh_module.edge_boundary_name(i)]
        assert len(facets)
        middle = mesh.p[:, mesh.facets[:, facets]].mean(axis=1).T
        along = (middle - start) @ (end - start) / np.dot(end - start, end - start)
        normal = np.array([-(end - start)[1], (end - start)[0]]) / np.linalg.norm(end - start)
        # 1e-9 of the 31 mm velum: coordinates on a 2^-40 grid, far below it
        assert np.abs((middle - start) @ normal).max() < 1e-9 * 0.031
        assert np.all((0 < along) & (along < 1)) and np.all(np.diff(along) > 0)
        found.extend(facets)
    assert sorted(found) == sorted(mesh.boundary_facets())


def test_the_closed_form_operators_are_the_vector_forms():
    """The unit operators integrated in closed form (reduced_model.fem.affine_forms) against
    scikit-fem's quadrature of the vector forms (reduced_model.fem.forms, exact for these
    polynomials at INTORDER 4): every entry to round-off (measured 2.4e-15 to 3.9e-15 of the
    largest on this mesh and at half its size: a few roundings of each element's sum, in
    either; 1e-14 allows a few more), and every entry scikit-fem stores is
    stored (it leaves out sums that are exactly zero; the closed form stores each element
    pair)."""
    from skfem import Basis, BilinearForm, ElementTriP1, ElementTriP2, ElementVector, asm

    from reduced_model.fem import forms

    shape = mesh_module.polygon_shape(OUTLINE, 2e-3)
    mesh = mesh_module.shape_mesh(shape)
    u_basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=body_module.INTORDER)
    p_basis = Basis(mesh, ElementTriP1(), intorder=body_module.INTORDER)
    vector = {"shear": asm(BilinearForm(forms.shear_stiffness), u_basis, mu=1.0),
              "divergence": asm(BilinearForm(forms.divergence), u_basis, p_basis),
              "pressure_mass": asm(BilinearForm(forms.pressure_mass), p_basis),
              "mass": asm(BilinearForm(forms.mass), u_basis, density=1.0)}
    closed = body_module._assembled_unit_operators(shape)
    for name, want in vector.items():
        got = getattr(closed, name)[: want.shape[0], : want.shape[1]].tocsr()
        want = want.tocsr()
        difference = abs(got - want).max()
        assert difference <= 1e-14 * abs(want).max(), name
        stored = got.copy()
        stored.data[:] = 1.0
        assert stored[want.nonzero()].min() == 1.0, name
    n_u = u_basis.N
    assert abs(closed.mass[n_u:]).max() == 0.0 and closed.mass.shape == (n_u + p_basis.N,) * 2


def test_the_closed_form_integrates_the_reference_triangle():
    """On the triangle (0, 0), (1, 0), (0, 1) (area 1/2): the P2 mass sums to the area
    (the shape functions sum to one) and is the quadratic triangle's, the P1 mass is
    |T| (1 + delta_mn) / 12 = (1 + delta_mn) / 24 (the linear triangle's consistent mass),
    and the gradient pairs of the P2 basis give the stiffness of the Laplacian with the
    rigid mode u = 1 in its null space and int |grad x|^2 = 1/2 for u = x."""
    from skfem import MeshTri

    from reduced_model.fem import affine_forms

    mesh = MeshTri(np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]), np.array([[0], [1], [2]]))
    G, area = affine_forms.barycentric_gradients(mesh)
    assert area[0] == 0.5
    np.testing.assert_allclose(area[0] * affine_forms.P2_MASS.sum(), 0.5, rtol=1e-15)
    np.testing.assert_allclose(area[0] * affine_forms.P1_MASS,
                               (np.ones((3, 3)) + np.eye(3)) / 24, rtol=1e-15)
    # the quadratic triangle's consistent mass, |T| / 180 times: 6 on a vertex, 32 on an
    # edge, -1 between vertices, -4 between a vertex and the edge opposite it, 0 between a
    # vertex and its own edges, 16 between edges (by hand from the moment formula, e.g.
    # int (4 l_0 l_1)^2 = 16 * 2 * 2! 2! / 6! |T| = 32/180 |T|); edges (0,1), (1,2), (0,2)
    vertex_edge = np.array([[0, -4, 0], [0, 0, -4], [-4, 0, 0]])
    textbook = np.block([[7 * np.eye(3) - np.ones((3, 3)), vertex_edge],
                         [vertex_edge.T, 16 * np.eye(3) + 16 * np.ones((3, 3))]]) / 180
    np.testing.assert_array_equal(affine_forms.P2_MASS, textbook)
    H = affine_forms.gradient_pairs(G, area)[0]
    laplace = H[0, 0] + H[1, 1]
    # P2 interpolants: u = 1 (all dofs 1) and u = x (its value at the vertices and midpoints)
    one = np.ones(6)
    x = np.array([0.0, 1.0, 0.0, 0.5, 0.5, 0.0])
    np.testing.assert_allclose(laplace @ one, 0.0, atol=1e-14)
    np.testing.assert_allclose(x @ laplace @ x, 0.5, rtol=1e-14)
    np.testing.assert_allclose(x @ H[0, 0] @ x, 0.5, rtol=1e-14)
    np.testing.assert_allclose(x @ H[1, 1] @ x, 0.0, atol=1e-14)


def test_the_memory_keeps_the_last_shapes_only():
    body_module.forget_shapes()
    sizes = 2e-3 * (1 + 0.01 * np.arange(mesh_module.SHAPE_MEMORY + 1))
    for size in sizes:
        mesh_module.mesh_polygon(OUTLINE, float(size))
    assert len(mesh_module._SHAPE_MESHES) == mesh_module.SHAPE_MEMORY
    assert mesh_module.polygon_shape(OUTLINE, float(sizes[0])).key \
        not in mesh_module._SHAPE_MESHES


def test_a_body_is_the_same_from_memory_and_anew():
    """Its matrices bit for bit, whether its shape was meshed and assembled before or not;
    the shape's operators read-only, so that no body changes another's."""
    def matrices(body):
        return [body.stiffness_matrix, body.mass_matrix(1000.0),
                body.damping_matrix(1000.0, 0.3, 1e-4)]

    body_module.forget_shapes()
    anew = matrices(ElasticBody(OUTLINE, 1e4, 0.495, 1e-3))
    again = matrices(ElasticBody(OUTLINE, 1e4, 0.495, 1e-3))
    for a, b in zip(anew, again):
        assert (a != b).nnz == 0
    unit = body_module.unit_operators(mesh_module.polygon_shape(OUTLINE, 1e-3))
    with pytest.raises(ValueError):
        unit.shear.data[0] = 0.0


def test_the_shape_operators_scale_to_the_material():
    """mu times the unit shear form is the shear form of mu: a(u, u) for a rotation-free
    field, against the same form assembled at that mu (1e-12: round-off of the sums)."""
    from skfem import BilinearForm, asm

    from reduced_model.fem import forms

    body = ElasticBody(OUTLINE, 2.5e4, 0.45, 1e-3)
    direct = asm(BilinearForm(forms.shear_stiffness), body.displacement_basis,
                 mu=body.lame_mu)
    difference = abs(body.shear_stiffness - direct).max()
    assert difference <= 1e-12 * abs(direct).max()


def test_the_baseline_run_does_not_depend_on_the_memory():
    """The paper's baseline run twice, its shape in memory the second time, and once more
    after the memory is emptied: the same series to the last bit."""
    case = load_case(PAPER / "baseline.yaml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        body_module.forget_shapes()
        first = run_case(case)
        second = run_case(case)
        body_module.forget_shapes()
        third = run_case(case)
    series = [{k: [row[k] for row in timeseries_rows(r)] for k in SERIES}
              for r in (first, second, third)]
    assert series[0] == series[1] == series[2]
    per_record = max(float(np.linalg.norm(r.dofs_at(first.model.face_dofs), axis=1).max())
                     for r in first.run.records)
    assert max_face_displacement_m(first) == pytest.approx(per_record, rel=1e-12)


def _threads_after_limit(env: dict) -> list[int]:
    code = ("import numpy, scipy.sparse.linalg; from threadpoolctl import threadpool_info; "
            "from reduced_model.dynamics.coupling import limit_process_threads; "
            "limit_process_threads(); "
            "print([d['num_threads'] for d in threadpool_info() if d['user_api'] == 'blas'])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True).stdout
    return ast.literal_eval(out)


def test_a_sweep_worker_takes_one_blas_thread_unless_the_user_set_them():
    env = {k: v for k, v in os.environ.items()
           if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    assert set(_threads_after_limit(env)) == {1}
    assert set(_threads_after_limit({**env, "OPENBLAS_NUM_THREADS": "2"})) == {2}


def test_a_translates_edge_operators_are_its_shapes_with_the_points_moved():
    """A body's edge quadrature is made once per shape: a translate gets the same matrices,
    normals and weights, its points moved, and all of it equals the operators made on its own
    mesh (FacetBasis there) to round-off; the shared arrays are read-only."""
    from skfem import FacetBasis

    from reduced_model.fem.edge_load import EdgeLoad

    shift = np.array([0.0, 3.7e-3])
    edges = list(range(3, 12))
    body_module.forget_shapes()
    here = ElasticBody(OUTLINE, 1e4, 0.495, 1e-3).edge_load(edges)
    body = ElasticBody(OUTLINE + shift, 2e4, 0.45, 1e-3)
    there = body.edge_load(edges)
    assert there.interpolation_matrix is here.interpolation_matrix
    assert there.normals is here.normals and there.weights is here.weights
    # 1e-15 m: the round-off of coordinates of order 1e-2 m
    np.testing.assert_allclose(there.points, here.points + shift[:, None], rtol=0, atol=1e-15)
    own = EdgeLoad(FacetBasis(body.mesh, body_module.DISPLACEMENT_ELEMENT,
                              facets=body.edge_facets(edges), intorder=body.intorder),
                   body.n_dofs)
    np.testing.assert_allclose(there.points, own.points, rtol=0, atol=1e-15)
    # 1e-12: the Jacobians of triangles from coordinates translated or not (round-off)
    for name in ("normals", "weights", "tangents"):
        np.testing.assert_allclose(getattr(there, name), getattr(own, name), rtol=1e-12,
                                   atol=1e-12 * np.abs(getattr(own, name)).max(), err_msg=name)
    for name in ("interpolation_matrix", "tangential_derivative_matrix", "assembly_matrix"):
        want = getattr(own, name)
        assert abs(getattr(there, name) - want).max() <= 1e-12 * abs(want).max(), name
    with pytest.raises(ValueError):
        there.points[0, 0] = 0.0
    with pytest.raises(ValueError):
        there.normals[0, 0] = 0.0


def test_a_translates_edge_vertices_are_found_as_on_its_own_mesh():
    """edge_nodes from the shape's memory against the vertices found on the body's own mesh
    (sorted by their distance from each edge's start, the shared ones once): the same
    vertices in the same order, the same normals bit for bit."""
    shift = np.array([0.0, 3.7e-3])
    edges = list(range(3, 12))
    body_module.forget_shapes()
    ElasticBody(OUTLINE, 1e4, 0.495, 1e-3).edge_nodes(edges)
    body = ElasticBody(OUTLINE + shift, 1e4, 0.495, 1e-3)
    vertices, normals = body.edge_nodes(edges)
    order, want = [], []
    for k, e in enumerate(edges):
        facets = body.mesh.facets[:, body.mesh.boundaries[mesh_module.edge_boundary_name(e)]]
        verts = np.unique(facets)
        verts = verts[np.argsort(np.linalg.norm(body.mesh.p[:, verts].T - body.edge_starts[e],
                                                axis=1))]
        if k:
            verts = verts[1:]
            want[-1] = want[-1] + body.edge_normals[e]
        order.extend(verts.tolist())
        want.extend([body.edge_normals[e].copy() for _ in verts])
    want = np.array(want)
    np.testing.assert_array_equal(vertices, order)
    np.testing.assert_array_equal(normals, want / np.linalg.norm(want, axis=1, keepdims=True))


def test_the_unknowns_are_numbered_as_the_bases_number_them():
    """The body's numbering (scikit-fem's Dofs) is that of its bases, built when asked for."""
    body = ElasticBody(OUTLINE, 1e4, 0.495, 1e-3)
    assert "displacement_basis" not in body.__dict__
    ub, pb = body.displacement_basis, body.pressure_basis
    assert (body.n_u, body.n_p) == (ub.N, pb.N)
    np.testing.assert_array_equal(body.displacement_dofs.nodal_dofs, ub.nodal_dofs)
    np.testing.assert_array_equal(body.displacement_dofs.facet_dofs, ub.facet_dofs)
    np.testing.assert_array_equal(body.pressure_dofs.nodal_dofs, pb.nodal_dofs)


def test_a_clamped_site_is_what_a_zero_displacement_makes():
    """The clamp's shortcut (no least squares, no SVD) against the general path of a
    prescribed zero displacement at the same sites: the same space entry for entry."""
    from reduced_model.fem import Clamped
    from reduced_model.fem.boundary import Displacement, build_constraints

    site_dofs = np.arange(12).reshape(6, 2)
    site_points = np.column_stack([np.arange(6.0), np.zeros(6)])
    normal = np.array([0.0, -1.0])

    def space(condition):
        return build_constraints(site_dofs, site_points,
                                 {1: [(condition, normal)], 4: [(condition, normal)] * 2}, 12)

    clamped, zero = space(Clamped()), space(Displacement(0.0, 0.0))
    assert (clamped.T != zero.T).nnz == 0 and clamped.T.shape == (12, 8)
    np.testing.assert_array_equal(clamped.prescribed, zero.prescribed)
    np.testing.assert_array_equal(clamped.rows, zero.rows)
    np.testing.assert_array_equal(clamped.row_points, zero.row_points)


def test_a_checked_outline_is_checked_again_once_changed():
    """validate_outline keeps the outlines it passed, by their bytes: an outline changed
    after it passed, and one that failed, are checked (and fail) every time."""
    from reduced_model.errors import InputError
    from reduced_model.fem.geometry import validate_outline

    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert validate_outline(square) is square
    assert validate_outline(square) is square
    square[[1, 2]] = square[[2, 1]]  # now a bow tie
    for _ in range(2):
        with pytest.raises(InputError, match="self-intersecting"):
            validate_outline(square)
