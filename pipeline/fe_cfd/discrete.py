"""The steady Navier–Stokes equations of :mod:`.forms` discretized by Taylor–Hood P2–P1
elements on a triangular mesh: the residual R(x, s) at a drive scale s, its exact Jacobian,
the boundary conditions, and the sparse linear solves (the solvers are in :mod:`.newton`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import splu
from skfem import Basis, ElementTriP1, ElementTriP2, ElementVector, FacetBasis, MeshTri

from pipeline.fe_cfd import forms

#: A velocity prescribed on a boundary: (boundary name, components (0 = x, 1 = y), the
#: values at points ``x`` of shape (2, N) as an array (2, N), for a drive scale of 1).
Prescribed = tuple[str, tuple[int, ...], Callable[[np.ndarray], np.ndarray]]


def sparse_solve(matrix: sparse.spmatrix, rhs: np.ndarray) -> np.ndarray:
    """A sparse direct solve: Intel MKL's PARDISO (pypardiso, in the lock) where installed,
    else SciPy's SuperLU (COLAMD ordering, the fastest of its orderings on these saddle-point
    systems); PARDISO took 0.28 s against SuperLU's 0.73 s on the 14,267 unknowns of the
    cosine bump at level small."""
    try:
        import pypardiso
    except ImportError:
        return splu(sparse.csc_matrix(matrix)).solve(rhs)
    return pypardiso.spsolve(sparse.csr_matrix(matrix), rhs)


class SteadyFlow:
    """Taylor–Hood P2–P1 discretization of :mod:`.forms` on ``mesh`` with viscosity ``nu``
    (1/Re), velocities ``prescribed`` on boundaries, a total pressure ``inlet_p0`` on the
    boundary named ``total_pressure_on`` (if any), and the pressure pinned at one node to
    ``pin_pressure`` (for a problem whose velocity is prescribed everywhere), and the
    directional do-nothing condition of :mod:`.forms` on the boundary named ``outflow_on``
    (if any; elsewhere a free boundary is do-nothing)."""

    def __init__(self, mesh: MeshTri, nu: float, prescribed: list[Prescribed],
                 total_pressure_on: str | None = None, inlet_p0: float = 0.0,
                 pin_pressure: tuple[np.ndarray, float] | None = None,
                 outflow_on: str | None = None):
        self.mesh, self.nu = mesh, float(nu)
        self.u_basis = Basis(mesh, ElementVector(ElementTriP2()), intorder=4)
        self.p_basis = Basis(mesh, ElementTriP1(), intorder=4)
        self.n_u, self.n_p = self.u_basis.N, self.p_basis.N
        viscous = forms.viscous.assemble(self.u_basis)
        div = forms.divergence.assemble(self.u_basis, self.p_basis)
        self.stokes = sparse.bmat([[self.nu * viscous, div.T], [div, None]], format="csr")
        self.convection = forms.Convection(self.u_basis)
        self.inlet_basis = None
        if total_pressure_on is not None:
            self.inlet_basis = FacetBasis(mesh, self.u_basis.elem,
                                          facets=mesh.boundaries[total_pressure_on],
                                          intorder=4)
        self.inlet_p0 = float(inlet_p0)
        self.outlet_basis = None
        if outflow_on is not None:
            self.outlet_basis = FacetBasis(mesh, self.u_basis.elem,
                                           facets=mesh.boundaries[outflow_on], intorder=4)
        self.fixed, self.fixed_values = self._fixed(prescribed, pin_pressure)
        self.free = np.setdiff1d(np.arange(self.n_u + self.n_p), self.fixed)
        keep = np.ones(self.n_u + self.n_p)
        keep[self.fixed] = 0.0
        self._keep, self._pin = sparse.diags(keep), sparse.diags(1.0 - keep)

    def _fixed(self, prescribed, pin_pressure):
        dofs, values = [], []
        for name, components, values_at in prescribed:
            view = self.u_basis.get_dofs(self.mesh.boundaries[name])
            for c in components:
                d = view.all([f"u^{c + 1}"])
                dofs.append(d)
                values.append(values_at(self.u_basis.doflocs[:, d])[c])
        if pin_pressure is not None:
            point, value = pin_pressure
            node = int(np.argmin(np.linalg.norm(self.mesh.p - np.asarray(point)[:, None],
                                                axis=0)))
            dofs.append(np.array([self.n_u + node]))
            values.append(np.array([value]))
        dofs, values = np.concatenate(dofs), np.concatenate(values)
        first = np.unique(dofs, return_index=True)[1]  # a corner shared by two boundaries
        return dofs[first], values[first]

    def velocity(self, x: np.ndarray) -> np.ndarray:
        return x[:self.n_u]

    def pressure(self, x: np.ndarray) -> np.ndarray:
        return x[self.n_u:]

    def residual(self, x: np.ndarray, s: float) -> np.ndarray:
        r = self.stokes @ x
        r[:self.n_u] += self.convection.residual(self.velocity(x))
        if self.inlet_basis is not None:
            w = self.inlet_basis.interpolate(self.velocity(x))
            r[:self.n_u] += forms.total_pressure_residual.assemble(
                self.inlet_basis, w=w, p0=s * self.inlet_p0)
        if self.outlet_basis is not None:
            w = self.outlet_basis.interpolate(self.velocity(x))
            r[:self.n_u] += forms.backflow_residual.assemble(self.outlet_basis, w=w)
        return r

    def jacobian(self, x: np.ndarray) -> sparse.csr_matrix:
        block = self.convection.jacobian(self.velocity(x))
        if self.inlet_basis is not None:
            w = self.inlet_basis.interpolate(self.velocity(x))
            block = block + forms.total_pressure_jacobian.assemble(self.inlet_basis, w=w)
        if self.outlet_basis is not None:
            w = self.outlet_basis.interpolate(self.velocity(x))
            block = block + forms.backflow_jacobian.assemble(self.outlet_basis, w=w)
        return (self.stokes + sparse.block_diag(
            (block, sparse.csr_matrix((self.n_p, self.n_p))), format="csr")).tocsr()

    def drive_derivative(self, x: np.ndarray) -> np.ndarray:
        """∂R/∂s at fixed x: the total pressure's ∫ p̂₀ v·n ds (the residual is linear in
        it); zero for a prescribed flow, whose drive enters through the fixed values."""
        out = np.zeros(self.n_u + self.n_p)
        if self.inlet_basis is not None:
            w = self.inlet_basis.interpolate(self.velocity(x))
            out[:self.n_u] = (
                forms.total_pressure_residual.assemble(self.inlet_basis, w=w, p0=self.inlet_p0)
                - forms.total_pressure_residual.assemble(self.inlet_basis, w=w, p0=0.0))
        return out

    def stokes_solution(self, s: float) -> np.ndarray:
        """The Stokes flow (no convective term) at drive s: the continuation's start."""
        x = self.with_prescribed(np.zeros(self.n_u + self.n_p), s)
        rhs = -(self.stokes @ x)
        if self.inlet_basis is not None:
            zero = self.inlet_basis.interpolate(np.zeros(self.n_u))
            rhs[:self.n_u] -= forms.total_pressure_residual.assemble(
                self.inlet_basis, w=zero, p0=s * self.inlet_p0)
        x[self.free] = self.solve_free(self.stokes, rhs)[self.free]
        return x

    def with_prescribed(self, x: np.ndarray, s: float) -> np.ndarray:
        """``x`` with its prescribed velocities at drive s (a prescribed flow scales with s;
        the tangential zero of a total-pressure inlet and the walls' zero do not change)."""
        x = x.copy()
        x[self.fixed] = s * self.fixed_values
        return x

    def solve_free(self, matrix: sparse.spmatrix, rhs: np.ndarray) -> np.ndarray:
        """The solution of ``matrix`` δ = ``rhs`` over the free unknowns, δ = 0 on the fixed
        ones (their rows replaced by the identity's)."""
        return sparse_solve(self.free_system(matrix), rhs * self._keep.diagonal())

    def free_system(self, matrix: sparse.spmatrix) -> sparse.csr_matrix:
        """``matrix`` with the fixed unknowns' rows replaced by the identity's."""
        return (self._keep @ matrix + self._pin).tocsr()

    def reference_norm(self, s: float) -> float:
        """The residual's norm (free unknowns) of the zero field at drive s."""
        r = self.residual(self.with_prescribed(np.zeros(self.n_u + self.n_p), s), s)
        return float(np.linalg.norm(r[self.free])) or 1.0
