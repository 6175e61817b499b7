"""The static equilibrium of an elastic body: K [u; p] = f (small strain), or Newton's method
over load steps with the consistent tangent and follower pressures (neo-Hookean)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from skfem import BilinearForm, FacetBasis, LinearForm, asm

from reduced_model.errors import InputError
from reduced_model.fem import forms
from reduced_model.fem.boundary import Pressure, evaluate_field, normalize_conditions
from reduced_model.fem.hyperelastic import InvertedElementError, NewtonError
from reduced_model.fem.solution import Solution

if TYPE_CHECKING:
    from reduced_model.fem.body import ElasticBody

#: Newton's method of a neo-Hookean static solve: converged when the residual is below
#: NEWTON_RTOL times the larger of the load and the internal force (1e-9: a few digits above
#: round-off of the assembled forces), at most NEWTON_MAX_ITERATIONS per load step, and an
#: update that would invert an element is halved up to NEWTON_BACKTRACKS times.
NEWTON_RTOL = 1e-9
NEWTON_MAX_ITERATIONS = 30
NEWTON_BACKTRACKS = 12


def solve_static(body: ElasticBody, conditions: Mapping, load: np.ndarray | None = None,
                 load_steps: int = 1) -> Solution:
    """Static equilibrium under ``conditions`` {edge: condition} plus an optional extra
    dead load vector (n_dofs,). Raises InputError if the body is free to move rigidly.

    Linear: K [u; p] = f in one solve (``load_steps`` is checked and has nothing to do).
    Neo-Hookean: the load (and any prescribed displacement) is applied in ``load_steps``
    equal increments, each solved by Newton's method with the consistent tangent; a
    Traction is a dead load per unit reference length, a Pressure follows the deformed
    face (Nanson's formula; the pressure field is evaluated at the reference position).
    Raises NewtonError if a load step does not converge, InvertedElementError if the
    equilibrium found turns an element inside out."""
    if isinstance(load_steps, bool) or not isinstance(load_steps, (int, np.integer)) \
            or load_steps < 1:
        raise InputError(f"load_steps must be an integer >= 1, got {load_steps!r}")
    constraints = body.constraints(conditions)
    unheld = constraints.unheld_rigid_motions(float(np.ptp(body.outline, axis=0).max()))
    if unheld:
        raise InputError(
            "the body is not held: its boundary conditions leave "
            f"{', '.join(unheld)} free; clamp, roll or prescribe enough edges")
    T = sp.block_diag([constraints.T, sp.identity(body.n_p)]).tocsr()
    prescribed = np.concatenate([constraints.prescribed, np.zeros(body.n_p)])
    if body.linear:
        f = body.load_vector(conditions)
        if load is not None:
            f = f + load
        K = body.stiffness_matrix
        reduced = (T.T @ K @ T).tocsc()
        rhs = T.T @ (f - K @ prescribed)
        x = spla.spsolve(reduced, rhs)
        return Solution(body, T @ x + prescribed)
    per_edge = normalize_conditions(conditions, body.n_edges)
    followers = {e: c for e, c in per_edge.items() if isinstance(c, Pressure)}
    dead = body.load_vector({e: c for e, c in per_edge.items() if e not in followers})
    if load is not None:
        dead = dead + load
    follower = _follower_pressure(body, followers)
    z = np.zeros(T.shape[1])
    iterations = []
    for step in range(1, load_steps + 1):
        s = step / load_steps
        z, count = _newton(body, T, s * prescribed, (step - 1) / load_steps * prescribed, z,
                                s * dead, follower, s, step, load_steps)
        iterations.append(count)
    return Solution(body, T @ z + prescribed, newton_iterations=iterations)

def _follower_pressure(body: ElasticBody, followers: dict):
    """(load(u, scale), tangent(u, scale)) of Pressure conditions on the deformed face."""
    if not followers:
        return None
    parts = []
    for edge, condition in followers.items():
        fb = FacetBasis(body.mesh, body.displacement_basis.elem,
                        facets=body.edge_facets(edge), intorder=body.intorder)
        x, y = fb.global_coordinates()
        parts.append((fb, evaluate_field(condition.p, np.asarray(x), np.asarray(y))))

    def load(dofs, scale):
        f = np.zeros(body.n_dofs)
        for fb, pressure in parts:
            f[: body.n_u] += asm(LinearForm(forms.follower_pressure_load), fb,
                                 u=fb.interpolate(dofs[: body.n_u]), pressure=scale * pressure)
        return f

    def tangent(dofs, scale):
        K = sp.csr_matrix((body.n_dofs, body.n_dofs))
        for fb, pressure in parts:
            block = asm(BilinearForm(forms.follower_pressure_tangent), fb,
                        pressure=scale * pressure)
            K = K + sp.block_diag([block, sp.csr_matrix((body.n_p, body.n_p))])
        return K

    return load, tangent

def _newton(body: ElasticBody, T, prescribed, previous, z, dead, follower, scale, step,
            n_steps):
    """Newton's method for internal_force(T z + prescribed) = dead + follower load, from
    the equilibrium z of the previous load step at the prescribed displacement
    ``previous``: the first update carries the prescribed increment through the tangent
    (so that it spreads into the body instead of shearing the boundary's elements)."""
    ops = body.neo_hookean

    def residual(x):
        f_int = ops.internal_force(x)
        f_ext = dead + (follower[0](x, scale) if follower else 0.0)
        reference = max(np.linalg.norm(f_ext), np.linalg.norm(f_int), 1e-300)
        return T.T @ (f_int - f_ext), reference

    x = T @ z + previous
    r, reference = residual(x)
    increment = prescribed - previous
    for iteration in range(NEWTON_MAX_ITERATIONS + 1):
        if iteration and np.linalg.norm(r) <= NEWTON_RTOL * reference:
            return z, iteration
        K = ops.tangent(x)
        if follower:
            K = K - follower[1](x, scale)
        rhs = -r if iteration else -(r + T.T @ (K @ increment))
        dz = spla.spsolve((T.T @ K @ T).tocsc(), rhs)
        base = T @ z + prescribed
        for _ in range(NEWTON_BACKTRACKS):
            try:
                x_new = base + T @ dz
                r_new, reference = residual(x_new)
                break
            except InvertedElementError:
                dz = 0.5 * dz
        else:
            raise InvertedElementError(
                f"load step {step} of {n_steps}: every Newton update inverts an element "
                "(J <= 0): the load is too large for the body, or use more load_steps")
        z, x, r = z + dz, x_new, r_new
    raise NewtonError(
        f"Newton's method did not converge at load step {step} of {n_steps}: residual "
        f"{np.linalg.norm(r) / reference:.2g} of the load after {NEWTON_MAX_ITERATIONS} "
        f"iterations (tolerance {NEWTON_RTOL:g}); use more load_steps or a smaller load")
