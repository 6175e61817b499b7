"""A displacement-pressure field [u; p] on an elastic body, its values at points and its mesh
for ParaView."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from reduced_model.fem.body import ElasticBody


@dataclass
class Solution:
    """A displacement-pressure field [u; p] on an ElasticBody; ``newton_iterations`` per load
    step of a neo-Hookean solve."""

    body: ElasticBody
    dofs: np.ndarray
    newton_iterations: list[int] = field(default_factory=list)

    @property
    def u(self) -> np.ndarray:
        return self.dofs[: self.body.n_u]

    @property
    def p(self) -> np.ndarray:
        return self.dofs[self.body.n_u:]

    def displacement(self, points) -> np.ndarray:
        """Displacement (M, 2) at points (M, 2) inside or on the body."""
        P = self.body.probe_matrix(self.body.displacement_basis, points)
        return (P @ self.u).reshape(2, -1).T

    def pressure(self, points) -> np.ndarray:
        """Pressure p (M,) at points (M, 2): -lambda div u, or -lambda ln J (neo-Hookean)."""
        return self.body.probe_matrix(self.body.pressure_basis, points) @ self.p

    def nodal_displacement(self) -> np.ndarray:
        """Displacement (n_vertices, 2) at the mesh vertices."""
        return self.u[self.body.displacement_basis.nodal_dofs].T

    def to_meshio(self):
        """The mesh with point data ``displacement`` (3 components, for ParaView) and
        ``pressure``."""
        import meshio

        disp = np.column_stack([self.nodal_displacement(), np.zeros(self.body.mesh.p.shape[1])])
        points = np.column_stack([self.body.mesh.p.T, np.zeros(self.body.mesh.p.shape[1])])
        return meshio.Mesh(points, [("triangle", self.body.mesh.t.T)],
                           point_data={"displacement": disp,
                                       "pressure": self.p[self.body.pressure_basis.nodal_dofs[0]]})
