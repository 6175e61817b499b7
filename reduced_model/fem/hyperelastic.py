"""Finite-strain, nearly incompressible neo-Hookean elasticity in plane strain, mixed u-p.

Total-Lagrangian, on the Taylor-Hood P2-P1 unknowns [u; p] of :class:`ElasticBody`. The stored
energy is the compressible neo-Hookean one (Ciarlet, Mathematical Elasticity I, 1988, 4.10;
Bonet & Wood, Nonlinear Continuum Mechanics for Finite Element Analysis, 2008, eq. 6.28)

    W(F) = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2,   I1 = tr(F^T F) + 1 (F_33 = 1),

written with the pressure p = -lambda ln J as a second unknown so that it stays locking-free as
nu -> 1/2 (the perturbed Lagrangian: Pi(u, p) = int mu/2 (I1 - 3) - mu ln J - p ln J
- p^2 / (2 lambda)). Its equations, for all test functions (v, q),

    int P : grad v = l(v),   P = mu (F - F^-T) - p F^-T        (first Piola-Kirchhoff stress)
    int (-ln J - p / lambda) q = 0,

linearize at F = I, p = 0 to the mixed linear elasticity of :mod:`reduced_model.fem.forms`
(sigma = 2 mu eps - p I, p = -lambda div u) with the same Lame constants, so small loads give
the linear answer. The consistent tangent is

    dP = mu dF + (mu + p) F^-T dF^T F^-T - dp F^-T,
    d(-ln J - p / lambda) = -F^-T : dF - dp / lambda.

The weak forms are assembled through quadrature-point operators built once from scikit-fem's
bases (the gradient of u and the value of p at every quadrature point as sparse matrices), so
that a residual costs a few sparse products; :mod:`reduced_model.fem.forms` holds the same forms
as scikit-fem forms, against which tests check these operators.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from skfem import Basis

from reduced_model.errors import InputError

#: Materials an ElasticBody (and a case's ``velum.material``) may have.
MATERIALS = ("linear", "neo_hookean")


class InvertedElementError(InputError):
    """A deformation with J = det F <= 0 somewhere: an element turned inside out."""


class NewtonError(InputError):
    """Newton's method did not converge (load stepping of a static solve)."""


class NeoHookeanOperators:
    """Residual, tangent and volume of the neo-Hookean body on the P2 displacement basis
    ``ub`` and the P1 pressure basis ``pb`` (the dofs [u; p])."""

    def __init__(self, ub: Basis, pb: Basis, mu: float, lam: float):
        self.mu, self.lam = float(mu), float(lam)
        self.n_u, self.n_p = ub.N, pb.N
        weights = np.asarray(ub.dx, dtype=float)
        n_elem, n_qp = weights.shape
        self.n_q = n_elem * n_qp
        self.weights = weights.reshape(-1)
        q_index = np.arange(self.n_q).reshape(n_elem, n_qp)
        rows, cols, vals = [], [], []
        for i in range(ub.Nbfun):
            grad = np.asarray(ub.basis[i][0].grad)  # (component, direction, elem, qp)
            dofs = np.broadcast_to(ub.element_dofs[i][:, None], (n_elem, n_qp))
            for c in range(2):
                for d in range(2):
                    g = grad[c, d]
                    keep = g != 0.0
                    rows.append((4 * q_index + 2 * c + d)[keep])
                    cols.append(dofs[keep])
                    vals.append(g[keep])
        #: (4 n_q, n_u): rows 4q + 2c + d hold d u_c / d X_d at quadrature point q.
        self.gradient = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(4 * self.n_q, self.n_u))
        self.gradient.sum_duplicates()
        self.gradient_T = self.gradient.T.tocsr()
        rows, cols, vals = [], [], []
        for i in range(pb.Nbfun):
            value = np.asarray(pb.basis[i][0])
            rows.append(q_index.ravel())
            cols.append(np.broadcast_to(pb.element_dofs[i][:, None], (n_elem, n_qp)).ravel())
            vals.append(value.ravel())
        #: (n_q, n_p): the pressure at the quadrature points.
        self.pressure = sp.csr_matrix(
            (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
            shape=(self.n_q, self.n_p))
        self.pressure.sum_duplicates()
        self.pressure_T = self.pressure.T.tocsr()
        self.element_of_point = np.repeat(np.arange(n_elem), n_qp)
        # Element-local arrays for the tangent: B[e, q, 2c + d, i] = d phi_i,c / d X_d and
        # N[e, q, k] = psi_k of the element's 12 displacement and 3 pressure functions.
        self._B = np.zeros((n_elem, n_qp, 4, ub.Nbfun))
        for i in range(ub.Nbfun):
            grad = np.asarray(ub.basis[i][0].grad)
            self._B[:, :, :, i] = grad.reshape(4, n_elem, n_qp).transpose(1, 2, 0)
        self._N = np.stack([np.asarray(pb.basis[k][0]) for k in range(pb.Nbfun)],
                           axis=-1)
        self._w = weights
        self._element_dofs = np.vstack([ub.element_dofs, self.n_u + pb.element_dofs]).T
        self._patterns: dict = {}

    def _pattern(self, kept: np.ndarray | None):
        """Sparsity pattern of the tangent on the dofs ``kept`` (all if None), numbered in
        their order, and the map from element-matrix entries to its data (-1: dropped)."""
        key = None if kept is None else kept.tobytes()
        if key in self._patterns:
            return self._patterns[key]
        n_dofs = self.n_u + self.n_p
        number = np.arange(n_dofs) if kept is None else np.full(n_dofs, -1)
        if kept is not None:
            number[kept] = np.arange(len(kept))
        n = n_dofs if kept is None else len(kept)
        local = number[self._element_dofs]  # (e, 15)
        n_local = local.shape[1]
        rows = np.repeat(local, n_local, axis=1).ravel().astype(np.int64)
        cols = np.tile(local, (1, n_local)).ravel().astype(np.int64)
        inside = (rows >= 0) & (cols >= 0)
        keys, scatter = np.unique(rows[inside] * n + cols[inside], return_inverse=True)
        pattern = dict(n=n, inside=inside, scatter=scatter, nnz=len(keys),
                       indices=(keys % n).astype(np.int32),
                       indptr=np.searchsorted(keys // n, np.arange(n + 1)).astype(np.int32))
        self._patterns[key] = pattern
        return pattern

    # -- kinematics -----------------------------------------------------------------------
    def deformation_gradient(self, dofs: np.ndarray) -> np.ndarray:
        """F (n_q, 2, 2) at the quadrature points."""
        grad_u = (self.gradient @ dofs[: self.n_u]).reshape(-1, 2, 2)
        grad_u[:, 0, 0] += 1.0
        grad_u[:, 1, 1] += 1.0
        return grad_u

    def jacobian(self, dofs: np.ndarray) -> np.ndarray:
        """J = det F (n_q,) at the quadrature points."""
        F = self.deformation_gradient(dofs)
        return F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]

    def volume(self, dofs: np.ndarray) -> float:
        """Deformed area int J dX (per unit depth)."""
        return float(self.weights @ self.jacobian(dofs))

    def _state(self, dofs):
        F = self.deformation_gradient(dofs)
        J = F[:, 0, 0] * F[:, 1, 1] - F[:, 0, 1] * F[:, 1, 0]
        if not np.all(J > 0):
            bad = int(np.argmin(J))
            raise InvertedElementError(
                f"the deformation inverts element {int(self.element_of_point[bad])} "
                f"(J = det F = {J[bad]:.3g} <= 0): the load is too large for the body")
        # F^-T = cof(F) / J, cof(F) = [[F11, -F10], [-F01, F00]] in 2D
        Finv_T = np.empty_like(F)
        Finv_T[:, 0, 0], Finv_T[:, 1, 1] = F[:, 1, 1] / J, F[:, 0, 0] / J
        Finv_T[:, 0, 1], Finv_T[:, 1, 0] = -F[:, 1, 0] / J, -F[:, 0, 1] / J
        p = self.pressure @ dofs[self.n_u:]
        return F, J, Finv_T, p

    # -- residual and tangent --------------------------------------------------------------
    def internal_force(self, dofs: np.ndarray) -> np.ndarray:
        """[int P : grad v; int (-ln J - p / lambda) q] (n_u + n_p,); InvertedElementError if
        J <= 0 at a quadrature point."""
        F, J, Finv_T, p = self._state(dofs)
        P = self.mu * (F - Finv_T) - p[:, None, None] * Finv_T
        r_u = self.gradient_T @ (P.reshape(-1, 4) * self.weights[:, None]).ravel()
        r_p = self.pressure_T @ (self.weights * (-np.log(J) - p / self.lam))
        return np.concatenate([r_u, r_p])

    def tangent(self, dofs: np.ndarray, kept: np.ndarray | None = None) -> sp.csr_matrix:
        """The consistent tangent d(internal_force)/d[u; p], symmetric, on the dofs ``kept``
        (rows and columns, in that order; all if None): element matrices
        sum_q w B^T A B (u-u), -sum_q w B^T F^-T N (u-p), -sum_q w N N^T / lambda (p-p),
        summed into the global pattern."""
        F, J, Finv_T, p = self._state(dofs)
        n_elem, n_qp = self._w.shape
        # A[q, 2i+j, 2l+k] = mu d_il d_jk + (mu + p) Finv_T[i, k] Finv_T[l, j]: dP_ij per dF_lk
        A = np.einsum("qik,qlj->qijlk", Finv_T, Finv_T).reshape(-1, 4, 4) \
            * (self.mu + p)[:, None, None]
        A[:, [0, 1, 2, 3], [0, 1, 2, 3]] += self.mu
        A = A.reshape(n_elem, n_qp, 4, 4) * self._w[:, :, None, None]
        B, N = self._B, self._N
        K_uu = np.einsum("eqai,eqab,eqbj->eij", B, A, B, optimize=True)
        coupling = -Finv_T.reshape(n_elem, n_qp, 4) * self._w[:, :, None]
        K_up = np.einsum("eqai,eqa,eqk->eik", B, coupling, N, optimize=True)
        K_pp = np.einsum("eqk,eq,eql->ekl", N, -self._w / self.lam, N, optimize=True)
        local = np.block([[K_uu, K_up], [K_up.transpose(0, 2, 1), K_pp]])
        pattern = self._pattern(kept)
        data = np.bincount(pattern["scatter"], weights=local.ravel()[pattern["inside"]],
                           minlength=pattern["nnz"])
        n = pattern["n"]
        return sp.csr_matrix((data, pattern["indices"], pattern["indptr"]), shape=(n, n))
