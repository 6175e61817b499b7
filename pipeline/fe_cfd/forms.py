"""The steady incompressible Navier–Stokes equations in weak form, as plain scikit-fem forms.

Nondimensional (lengths over L, velocities over U, kinematic pressure over U², viscosity
ν̂ = ν / (U L) = 1/Re): find u (Taylor–Hood P2) and p (P1) with

    ν̂ (∇u, ∇v) + ((u·∇)u, v) − (p, ∇·v) − (q, ∇·u) + ∫_Γp (p̂₀ − ½|u|²) v·n ds = 0

for every v vanishing where u is prescribed and every q. The boundary term is a total
pressure p̂₀ on an inlet Γp (OpenFOAM's ``totalPressure``: p = p₀ − ½|u|² on inflow), n the
outward normal; elsewhere the natural condition is do-nothing, ν̂ ∂u/∂n − p n = 0 (an outlet
at zero pressure where the flow leaves fully developed). Newton's method needs the residual
and its exact derivative in (u, p): the convective term's derivative is
((w·∇)δu + (δu·∇)w, v) at the current velocity w, the total pressure's −∫ (w·δu) v·n ds.
"""

from __future__ import annotations

from skfem import BilinearForm, LinearForm
from skfem.helpers import dot, grad


@BilinearForm
def viscous(u, v, _):
    """(∇u, ∇v): the Laplacian form (its natural condition is ∂u/∂n = p n, do-nothing)."""
    return sum(dot(grad(u)[i], grad(v)[i]) for i in range(2))


@BilinearForm
def divergence(u, q, _):
    """−(q, ∇·u): continuity, and (transposed) the pressure's −(p, ∇·v)."""
    return -q * (grad(u)[0][0] + grad(u)[1][1])


def _convect(a, grad_b):
    """(a·∇)b: component i is a_j ∂b_i/∂x_j."""
    return [a[0] * grad_b[i][0] + a[1] * grad_b[i][1] for i in range(2)]


@LinearForm
def convection_residual(v, w):
    """((w·∇)w, v) at the current velocity w."""
    c = _convect(w["w"], w["w"].grad)
    return c[0] * v[0] + c[1] * v[1]


@BilinearForm
def convection_jacobian(du, v, w):
    """((w·∇)δu + (δu·∇)w, v): the derivative of the convective term at w."""
    a = _convect(w["w"], grad(du))
    b = _convect(du, w["w"].grad)
    return (a[0] + b[0]) * v[0] + (a[1] + b[1]) * v[1]


@LinearForm
def total_pressure_residual(v, w):
    """∫ (p̂₀ − ½|w|²) v·n ds on the total-pressure inlet (w["p0"]: p̂₀)."""
    return (w["p0"] - 0.5 * dot(w["w"], w["w"])) * dot(v, w.n)


@BilinearForm
def total_pressure_jacobian(du, v, w):
    """−∫ (w·δu) v·n ds: the derivative of the total-pressure term at w."""
    return -dot(w["w"], du) * dot(v, w.n)
