"""The production path of the reduced-order velum in compiled code
(:mod:`reduced_model.dynamics.step_kernel`): the whole step, its load fixed point, contact and
face load, one call per step.

It runs where the kernel has the equations: the small-strain velum reduced by Craig–Bampton,
no side faces, the ``paper`` flow model without pressure recovery (the defaults: what sweeps
and sensitivity studies run). Everything else, and every run with the environment variable
``REDUCED_MODEL_KERNEL=python``, takes the interpreted path, the reference the kernel is
tested against (tests/test_compiled_step.py).
"""

from __future__ import annotations

import math
import os

import numpy as np

from reduced_model.dynamics.fluid_load import CLOSED_GAP_M
from reduced_model.errors import InputError
from reduced_model.flow import ChannelFlow

#: Environment variable choosing the path: ``compiled`` (default) or ``python``.
KERNEL_ENVIRONMENT = "REDUCED_MODEL_KERNEL"
KERNELS = ("compiled", "python")

#: The wall pressures and forces a station flow leaves empty, shared by every record's flow
#: (read-only).
_EMPTY = np.empty(0)
_NO_FORCE = np.zeros(2)
_EMPTY.flags.writeable = _NO_FORCE.flags.writeable = False


def kernel_choice() -> str:
    """The path the environment asks for; InputError naming the variable if it is unknown."""
    choice = os.environ.get(KERNEL_ENVIRONMENT, "compiled")
    if choice not in KERNELS:
        raise InputError(f"environment variable {KERNEL_ENVIRONMENT}={choice!r}; allowed: "
                         f"{', '.join(KERNELS)}")
    return choice


def eligible(model, space, finite_strain: bool, side) -> bool:
    """Whether the kernel holds this run's equations (and its M, D, K are exactly
    symmetric, as the Craig–Bampton reduction makes them: the kernel reads their lower
    triangles)."""
    settings = model.params.flow
    R = np.asarray(space.load_dofs)
    if not (space.system is not None and not finite_strain and side is None
            and model.params.flow_model == "paper" and settings.pressure_recovery == "none"
            and model.fluid.cut is not None
            and np.array_equal(R, np.arange(len(R))) and kernel_choice() == "compiled"):
        return False
    from reduced_model.dynamics.step_kernel import is_symmetric

    return all(is_symmetric(np.ascontiguousarray(X)) for X in (space.M, space.D, space.K))


def _csr(matrix):
    matrix = matrix.tocsr(copy=True)
    matrix.sort_indices()
    return (np.ascontiguousarray(matrix.indptr, dtype=np.int64),
            np.ascontiguousarray(matrix.indices, dtype=np.int64),
            np.ascontiguousarray(matrix.data, dtype=float))


class CompiledStep:
    """The kernel's constant inputs for one run, and the step as the integrator calls it
    (``GeneralizedAlpha.step_kernel``). ``last`` is the coupled run's record of the last
    face load (dp, load subset state, ChannelFlow), updated after every step."""

    def __init__(self, model, face, space, drive, last: dict):
        from reduced_model.dynamics import step_kernel, timeint

        self.kernel = step_kernel
        self._timeint = timeint
        self.model, self.drive, self.last = model, drive, last
        fluid, wall, cut = model.fluid, model.wall, model.fluid.cut
        free_rows = np.flatnonzero(face.free)
        flat = np.nan if wall.flat_height is None else wall.flat_height
        self.face = (
            np.ascontiguousarray(model.face_points, dtype=float),
            np.ascontiguousarray(free_rows, dtype=np.int64),
            np.ascontiguousarray(model.face_points[free_rows], dtype=float),
            np.ascontiguousarray(space.vertex_dofs, dtype=np.int64),
            np.ascontiguousarray(wall.points[:, 0]), np.ascontiguousarray(wall.points[:, 1]),
            np.ascontiguousarray(wall.slopes), float(flat),
            np.ascontiguousarray(face.points_x, dtype=float), *_csr(space.x_map),
            *_csr(space.load_map), int(cut.n_facets), np.ascontiguousarray(cut._ends),
            np.ascontiguousarray(cut._moments_to_weights), np.ascontiguousarray(cut.weights),
            bool(fluid.load_past_separation))
        settings = model.params.flow
        self.flow_settings = (float(settings.depth_m), float(settings.density_kg_m3),
                              float(settings.separation_ratio),
                              bool(settings.upstream_area_term), float(CLOSED_GAP_M))
        self.rigid_stations = tuple(np.ascontiguousarray(s) for s in model._rigid_stations)

    def rigid_flow_m3s(self, dp_pa: float) -> float:
        return float(self.kernel.stations_flow(*self.rigid_stations, float(dp_pa),
                                               self.flow_settings))

    def rigid_flows_m3s(self, dp_pa: np.ndarray) -> np.ndarray:
        """:meth:`rigid_flow_m3s` at each drop of ``dp_pa``, in one call."""
        return self.kernel.stations_flows(*self.rigid_stations,
                                          np.ascontiguousarray(dp_pa, dtype=float),
                                          self.flow_settings)

    def step(self, integrator, level, t, dt, u, v, a, f_n, active, force):
        """GeneralizedAlpha.step on the dense ``level``: a StepResult, or None when the load
        iteration does not converge (and ``force`` is False)."""
        timeint = self._timeint
        stats = integrator.stats
        level.steps += 1
        stats.solves += 1
        dp = self.drive.dp_pa(t + dt)
        previous = integrator._previous_load
        if not integrator.load_predictor:
            predictor, f_previous, ratio = self.kernel.NEWMARK, f_n, 0.0
        elif previous is None:
            predictor, f_previous, ratio = self.kernel.LAST_LOAD, f_n, 0.0
        else:
            predictor, f_previous, ratio = (self.kernel.EXTRAPOLATED, previous[1],
                                            dt / (t - previous[0]))
        (status, u_new, v_new, a_new, load, active, lam, error, iterations, unsettled, change,
         x, gap, flow) = self.kernel.step(
            integrator.M, integrator.D, integrator.K, level.inverse,
            integrator.mask, u, v, a, f_n, predictor, f_previous, ratio, dt,
            self._alpha(integrator),
            integrator.rtol, integrator.atol, integrator.max_fixed_point,
            integrator.fixed_point_tol, bool(force), active, dp,
            self.model.fluid.other_faces_pressure(dp), self.face, self.flow_settings)
        stats.fixed_point_iterations += iterations
        if unsettled:
            stats.warnings.extend([timeint.CONTACT_UNSETTLED] * unsettled)
        if status == self.kernel.UNCONVERGED:
            return None
        if status == self.kernel.FORCED:
            stats.warnings.append(timeint.unconverged_load_warning(t + dt, dt, change))
        self.last.update(t=t + dt, dp=dp, sub=u_new[: len(f_n)], state=u_new,
                         flow=self.channel_flow(x, gap, dp, flow))
        return timeint.StepResult(u=u_new, v=v_new, a=a_new, load=load, active=active,
                                  contact_multipliers=lam, error=float(error))

    @staticmethod
    def _alpha(integrator) -> tuple:
        return (integrator.alpha_m, integrator.alpha_f, integrator.beta, integrator.gamma)

    def channel_flow(self, x, gap, dp_pa, flow) -> ChannelFlow:
        """The ChannelFlow flow_on_stations answers for the same stations."""
        q, x_sep, closed, a_min, x_min, ratio, pressure, attached = flow
        settings = self.model.params.flow
        return ChannelFlow(
            flow_m3s=q, dp_pa=dp_pa, p_inlet_pa=max(dp_pa, 0.0), area_min_m2=a_min,
            x_min_m=x_min, x_sep_m=None if math.isnan(x_sep) else x_sep, closed=closed, x_m=x,
            gap_m=gap, pressure_pa=pressure, lower_pressure_pa=_EMPTY,
            upper_pressure_pa=_EMPTY, lower_force_n=_NO_FORCE, upper_force_n=_NO_FORCE,
            model="paper", separation_area_ratio=None if math.isnan(ratio) else ratio,
            attached_pressure_pa=attached, separated_pressure_pa=None,
            reynolds=abs(q) / (settings.depth_m * settings.kinematic_viscosity_m2_s))
