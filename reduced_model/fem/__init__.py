"""The elastic velum: plane-strain linear elasticity on any polygonal outline.

    from reduced_model.fem import ElasticBody, Clamped, Roller, Traction, Pressure
    body = ElasticBody(outline, youngs_modulus=E, poisson_ratio=nu, mesh_size=h)
    solution = body.solve_static({0: Clamped(), 3: Traction(0.0, 1.0), 5: Pressure(2.0)})
    u = solution.displacement(points)

Meshing by gmsh, assembly by scikit-fem, Taylor-Hood P2-P1 displacement-pressure elements;
an outline's checks (:mod:`.geometry`) before it is meshed.

May import: :mod:`reduced_model.defaults` and :mod:`reduced_model.errors` only; the rest of the
package builds on it.
"""

from reduced_model.fem.body import ElasticBody, plane_strain_lame, rayleigh_coefficients
from reduced_model.fem.edge_load import EdgeLoad
from reduced_model.fem.solution import Solution
from reduced_model.fem.boundary import Clamped, Displacement, Pressure, Roller, Traction

__all__ = ["ElasticBody", "Solution", "EdgeLoad", "Clamped", "Roller", "Displacement",
           "Traction", "Pressure", "plane_strain_lame", "rayleigh_coefficients"]
