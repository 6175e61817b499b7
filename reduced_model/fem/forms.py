"""Weak forms of mixed displacement-pressure plane-strain elasticity, as plain functions.

With the pressure p = -lambda * div(u) as a second unknown, linear elasticity
sigma = 2 mu eps(u) + lambda tr(eps(u)) I reads sigma = 2 mu eps(u) - p I and

    a(u, v) - b(v, p) = l(v)          a(u, v) = int 2 mu eps(u):eps(v),  b(v, q) = int q div v
    -b(u, q) - c(p, q) / lambda = 0   c(p, q) = int p q

which stays well posed as nu -> 1/2 (lambda -> infinity) when (u, p) is inf-sup stable, here
Taylor-Hood P2-P1 (Brezzi & Fortin, Mixed and Hybrid Finite Element Methods, 1991, VI.6).
Parameters arrive through ``w`` (``asm(form, basis, mu=...)``).
"""

import numpy as np
from skfem.helpers import ddot, det, div, dot, grad, identity, inv, mul, sym_grad, transpose


def shear_stiffness(u, v, w):
    """a(u, v) = int 2 mu eps(u) : eps(v)."""
    return 2.0 * w["mu"] * ddot(sym_grad(u), sym_grad(v))


def divergence(u, q, w):
    """b(u, q) = int q div u; trial u (vector P2), test q (scalar P1)."""
    return q * div(u)


def pressure_mass(p, q, w):
    """c(p, q) = int p q."""
    return p * q


def mass(u, v, w):
    """m(u, v) = int rho u . v (consistent mass)."""
    return w["density"] * dot(u, v)


# -- neo-Hookean (reduced_model.fem.hyperelastic): the weak forms of its residual and tangent,
# the reference against which tests check the quadrature-point operators that assemble them.
# The current state arrives as w["u"] (the displacement) and w["p"] (the pressure).

def _deformation(w):
    F = identity(grad(w["u"])) + grad(w["u"])
    return F, transpose(inv(F))


def neo_hookean_residual_u(v, w):
    """int P : grad v, P = mu (F - F^-T) - p F^-T."""
    F, Finv_T = _deformation(w)
    return ddot(w["mu"] * (F - Finv_T) - w["p"] * Finv_T, grad(v))


def neo_hookean_residual_p(q, w):
    """int (-ln J - p / lambda) q."""
    F, _ = _deformation(w)
    return (-np.log(det(F)) - w["p"] / w["lam"]) * q


def neo_hookean_tangent_uu(du, v, w):
    """int [mu grad du + (mu + p) F^-T grad du^T F^-T] : grad v."""
    _, Finv_T = _deformation(w)
    return ddot(w["mu"] * grad(du) + (w["mu"] + w["p"])
                * mul(Finv_T, mul(transpose(grad(du)), Finv_T)), grad(v))


def neo_hookean_tangent_pu(du, q, w):
    """int -(F^-T : grad du) q; trial du (vector P2), test q (scalar P1)."""
    _, Finv_T = _deformation(w)
    return -ddot(Finv_T, grad(du)) * q


def _cofactor_normal(F, n):
    """cof(F) N = J F^-T N in 2D, cof(F) = [[F11, -F10], [-F01, F00]]."""
    return np.array([F[1, 1] * n[0] - F[1, 0] * n[1], -F[0, 1] * n[0] + F[0, 0] * n[1]])


def follower_pressure_load(v, w):
    """int -p cof(F) N . v dS: a pressure p on the deformed face (n da = cof(F) N dA,
    Nanson's formula), per unit reference length."""
    F = identity(grad(w["u"])) + grad(w["u"])
    return -w["pressure"] * dot(_cofactor_normal(F, w.n), v)


def follower_pressure_tangent(du, v, w):
    """d(follower_pressure_load)/du [du] = int -p cof(grad du) N . v dS (cof is linear in 2D)."""
    return -w["pressure"] * dot(_cofactor_normal(grad(du), w.n), v)
