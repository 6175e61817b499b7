"""Bad input to ElasticBody is refused with a message naming the problem."""

import numpy as np
import pytest

from reduced_model.errors import InputError
from reduced_model.fem import Clamped, ElasticBody, Pressure, Roller, Traction
from reduced_model.fem.geometry import validate_outline

SQUARE = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]


@pytest.mark.parametrize("outline, message", [
    ([[0, 0], [1, 0]], "at least 3 vertices"),
    ([[0, 0], [1, 0], [2, 0]], "encloses no area"),
    (SQUARE + [[0.0, 0.0]], "last vertex repeats the first"),
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "zero length"),
    ([[0, 0], [1, 1], [1, 0], [0, 1]], "self-intersecting"),
    ([[0, 0], [2, 0], [2, 2], [1, -1], [0, 2]], "self-intersecting"),
    (SQUARE[::-1], "clockwise"),
    ([[0, 0], [1, np.nan], [0, 1]], "NaN"),
    (np.zeros((4, 3)), "shape"),
])
def test_bad_outline(outline, message):
    with pytest.raises(InputError, match=message):
        validate_outline(outline)
    with pytest.raises(InputError, match=message):
        ElasticBody(outline, youngs_modulus=1.0, poisson_ratio=0.3, mesh_size=0.2)


@pytest.mark.parametrize("kwargs, message", [
    ({"poisson_ratio": 0.5}, r"poisson_ratio must lie in \(-1, 0.5\)"),
    ({"poisson_ratio": 0.7}, "poisson_ratio"),
    ({"poisson_ratio": -1.0}, "poisson_ratio"),
    ({"youngs_modulus": 0.0}, "youngs_modulus must be > 0"),
    ({"youngs_modulus": -5.0}, "youngs_modulus must be > 0"),
    ({"mesh_size": 0.0}, "mesh_size must be > 0"),
    ({"mesh_size": 10.0}, "larger than the body"),
])
def test_bad_material_or_mesh(kwargs, message):
    args = {"youngs_modulus": 1.0, "poisson_ratio": 0.3, "mesh_size": 0.25} | kwargs
    with pytest.raises(InputError, match=message):
        ElasticBody(SQUARE, **args)


@pytest.fixture(scope="module")
def square_body():
    return ElasticBody(SQUARE, youngs_modulus=1.0, poisson_ratio=0.3, mesh_size=0.25)


@pytest.mark.parametrize("conditions, message", [
    ({4: Clamped()}, r"edge index 4 out of range: this outline has 4 edges, numbered 0 to 3"),
    ({-1: Clamped()}, "out of range"),
    ({0: Clamped(), (0, 1): Roller()}, "edge 0 is given more than one"),
    ({0: "clamped"}, "not a boundary condition"),
    ({1.5: Clamped()}, "not an integer"),
    ({1: Traction(0.0, 1.0)}, "not held"),
    ({}, "not held"),
    ({0: Roller(), 2: Roller()}, r"not held.*translation in x"),
    ({0: Roller(), 1: Pressure(1.0)}, "not held"),
])
def test_bad_conditions(square_body, conditions, message):
    with pytest.raises(InputError, match=message):
        square_body.solve_static(conditions)


def test_two_perpendicular_rollers_hold_the_body(square_body):
    solution = square_body.solve_static({0: Roller(), 3: Roller(), 1: Traction(1.0, 0.0)})
    assert np.all(np.isfinite(solution.dofs))


def test_bad_condition_values():
    with pytest.raises(InputError, match="Traction.ty must be a number"):
        Traction(0.0, "up")
    with pytest.raises(InputError, match="Pressure.p must be finite"):
        Pressure(np.inf)


def test_points_outside_the_body(square_body):
    solution = square_body.solve_static({0: Clamped()})
    with pytest.raises(InputError, match="outside the body"):
        solution.displacement([[0.5, 0.5], [2.0, 0.5]])
