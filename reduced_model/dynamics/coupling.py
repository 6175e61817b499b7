"""The coupled model: the FE velum loaded by the reduced flow of its own deformed airway.

Three parts meet here: the solid operator (:mod:`reduced_model.bodies.solid`), the fluid load
(:mod:`reduced_model.dynamics.fluid_load`) and the wall (:mod:`reduced_model.bodies.wall`). At
every fixed-point iterate of every time step (seed paper, sec. 5) the deformed airway face and
the rigid pharyngeal wall make a rigid channel whose reduced flow gives p(x) on the face; the
load on the face is p(x) - p_other, p_other being the pressure on the velum's other faces (which
then carry no load: a uniform pressure on a closed body only compresses it). The coupled
residual of a step is that load as a function of the face's displacement
(:meth:`CoupledModel.face_load`). The face's vertices cannot cross the wall (exact unilateral
contact, :mod:`reduced_model.dynamics.timeint`); at closure the channel carries no flow."""

from __future__ import annotations

import contextlib
import math
import os
import time
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from reduced_model import defaults
from reduced_model.errors import InputError
from reduced_model.processes import raise_lost_interrupt
from reduced_model.fem import Clamped
from reduced_model.fem.factorization import factor_quasi_definite
from reduced_model.flow import ChannelFlow, FlowSettings
from reduced_model.dynamics import compiled_step
from reduced_model.dynamics.fluid_load import CLOSED_GAP_M, FaceFlowLoad, SeparationCut
from reduced_model.dynamics.reduction import ReducedSystem
from reduced_model.dynamics.reduction_cache import cached_reduction, remembered
from reduced_model.bodies.solid import VelumOperator, follower_load
from reduced_model.fem.hyperelastic import InvertedElementError
from reduced_model.dynamics.timeint import (ContactPoints, GeneralizedAlpha, NewtonGeneralizedAlpha,
                                   VolumeConstraint)
from reduced_model.bodies.velum import VelumGeometry
from reduced_model.bodies.wall import Wall

__all__ = ["CLOSED_GAP_M", "CoupledModel", "Drive", "ModelParameters", "Record", "Run"]

#: The rest state of a body with side loads (a ring inflated by its cavity): Newton's method in
#: REST_LOAD_STEPS increments to REST_NEWTON_RTOL of the load (the static solve's tolerance,
#: reduced_model.fem.static.NEWTON_RTOL), at most REST_NEWTON_ITERATIONS per increment.
REST_LOAD_STEPS = 4
REST_NEWTON_RTOL = 1e-9
REST_NEWTON_ITERATIONS = 30

#: Environment variables by which a user sets the BLAS threads himself (then left alone).
BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def solver_threads():
    """One BLAS thread for a solve, unless one of BLAS_THREAD_VARIABLES is set: the solver's
    linear algebra is small dense products and sparse LU, which threads do not speed up, and
    runs go parallel as processes (``--jobs``, Snakemake's jobs), where each run's BLAS
    threads only contend with the others' (docs/theory/reduced-order.md: a sweep's runs
    3.4x slower with OpenBLAS's default threads on a 2-core machine). threadpoolctl sets it
    on the loaded library, whatever was imported first."""
    if any(v in os.environ for v in BLAS_THREAD_VARIABLES):
        return contextlib.nullcontext()
    from threadpoolctl import threadpool_limits

    return threadpool_limits(limits=1, user_api="blas")


#: The limit :func:`limit_process_threads` set (kept so that it stays in force).
_PROCESS_LIMIT = None


def limit_process_threads() -> None:
    """:func:`solver_threads` for the rest of this process: a sweep's worker, whose runs go
    parallel as processes, so that a run's work outside the solve (building the velum,
    reading its records) takes one BLAS thread too. Idle OpenBLAS threads spin before they
    sleep; two workers with two threads each on two cores made the shipped 1000-run study
    slower and its time erratic (benchmarks/study_1000.py)."""
    global _PROCESS_LIMIT
    _PROCESS_LIMIT = solver_threads()


@dataclass(frozen=True)
class Drive:
    """dp(t) = pmax sin(2 pi f t) (seed paper: pmax sin(4 pi t), f = 2 Hz)."""

    pmax_pa: float = defaults.PMAX_PA
    frequency_hz: float = defaults.FREQUENCY_HZ

    def dp_pa(self, t_s: float) -> float:
        return float(self.pmax_pa * np.sin(2 * np.pi * self.frequency_hz * t_s))


@dataclass(frozen=True)
class ModelParameters:
    """The body's parameters, the flow theory's settings (``flow``, handed to the flow model
    as they are) and the theory's name."""

    youngs_modulus_pa: float = defaults.YOUNGS_MODULUS_PA
    poisson_ratio: float = defaults.POISSON_RATIO
    density_kg_m3: float = defaults.TISSUE_DENSITY_KG_M3
    damping_ratio: float = defaults.DAMPING_RATIO
    mesh_size_m: float = defaults.MESH_SIZE_M
    other_faces_pressure: str | float = defaults.OTHER_FACES_PRESSURE
    load_past_separation: bool = defaults.LOAD_PAST_SEPARATION
    flow_model: str = defaults.FLOW_MODEL
    material: str = defaults.MATERIAL
    flow: FlowSettings = field(default_factory=FlowSettings)
    #: The pressure in the body's cavity (a ring's water), over the downstream reservoir's:
    #: held whatever the cavity's volume (``reservoir``), or its value at rest, the cavity's
    #: area then held (``enclosed``: incompressible water, its pressure an unknown).
    cavity_pressure_pa: float = 0.0
    cavity: str = "reservoir"


@dataclass
class Record:
    """One accepted time: the channel's state and the velum's displacement, ``dofs`` (all FE
    unknowns [u; p]), expanded from the solver's own coordinates ``state`` when first asked."""

    t_s: float
    dp_pa: float
    flow: ChannelFlow
    contact: bool
    rigid_flow_m3s: float
    state: np.ndarray = field(repr=False)
    expansion: "StateExpansion" = field(repr=False)
    #: the pressure in the body's cavity (a ring's water), if it has one (Pa)
    cavity_pressure_pa: float | None = None

    @cached_property
    def dofs(self) -> np.ndarray:
        return self.expansion.full(self.state)

    def dofs_at(self, index: np.ndarray) -> np.ndarray:
        """The FE unknowns ``index`` (any shape) only: cheap where ``dofs`` is not."""
        return self.expansion.rows(self.state, index)


class StateExpansion:
    """The map from the solver's coordinates to the FE unknowns [u; p], dense (a reduced
    basis) or sparse (the clamp's), with its rows for a few unknowns kept for reuse."""

    def __init__(self, matrix):
        self.matrix = matrix
        self._rows: dict[bytes, object] = {}

    def full(self, state: np.ndarray) -> np.ndarray:
        return self.matrix @ state

    def rows(self, state: np.ndarray, index: np.ndarray) -> np.ndarray:
        index = np.asarray(index)
        return (self.matrix_rows(index) @ state).reshape(index.shape)

    def matrix_rows(self, index: np.ndarray):
        """The map's rows for the FE unknowns ``index`` (flattened), kept for reuse."""
        index = np.asarray(index)
        key = index.tobytes() + bytes(str(index.shape), "ascii")
        rows = self._rows.get(key)
        if rows is None:
            rows = self._rows[key] = self.matrix[index.ravel()]
        return rows


@dataclass
class Run:
    records: list[Record] = field(default_factory=list)
    wall_time_s: float = 0.0
    build_time_s: float = 0.0
    stats: object = None
    reduced: ReducedSystem | None = None


class CoupledModel:
    """FE velum + reduced flow + contact, integrated in time."""

    def __init__(self, geometry: VelumGeometry, params: ModelParameters):
        self.geometry, self.params = geometry, params
        inputs = (geometry, params.youngs_modulus_pa, params.poisson_ratio, params.mesh_size_m,
                  params.material)
        self.solid = remembered(("velum", *inputs),
                                lambda: VelumOperator(*inputs[:4], material=inputs[4]))
        self._velum_inputs = inputs
        self.wall = Wall(geometry.wall)
        self.fluid = FaceFlowLoad(self.wall, params.flow, params.flow_model,
                                  params.other_faces_pressure, params.load_past_separation,
                                  params.cavity_pressure_pa)
        load = self.solid.face_load
        self.fluid.cut = SeparationCut(load.n_facets, load.facet_points, load.facet_weights)
        #: The state at rest before the drive starts ([u; p]): undeformed, or a ring inflated
        #: by its cavity's pressure, the wall then placed at the case's gap below it.
        self.initial_dofs = np.zeros(self.body.n_dofs)
        self._rest_z = None
        if self.solid.side_load is not None:
            self._rest_z = self._rest_state()
            self.initial_dofs = self.solid.T @ self._rest_z
            gap = float(self.face_gaps(self.initial_dofs)[0].min())
            wall = self.geometry.wall + np.array([0.0, gap - geometry.min_gap_m])
            self.geometry = replace(geometry, wall=wall)
            self.wall = self.fluid.wall = Wall(wall)

    @property
    def body(self):
        return self.solid.body

    @property
    def face_points(self) -> np.ndarray:
        """Reference positions of the airway face's vertices (K, 2), upstream to downstream."""
        return self.solid.face_points

    @property
    def face_dofs(self) -> np.ndarray:
        """Full-vector x and y unknowns of each face vertex (K, 2)."""
        return self.solid.face_dofs

    # -- the deformed state's channel, flow and load ----------------------------------------
    def face_position(self, dofs: np.ndarray) -> np.ndarray:
        return self.face_points + dofs[self.face_dofs]

    def channel(self, dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) walls of the rigid channel of the deformed state, inlet to outlet."""
        return self.fluid.channel(self.face_position(dofs))

    def flow(self, dofs: np.ndarray, dp_pa: float) -> ChannelFlow:
        """The reduced flow of the deformed state, wall pressures and forces included."""
        return self.fluid.flow(self.face_position(dofs), dp_pa)

    def station_flow(self, dofs: np.ndarray, dp_pa: float) -> ChannelFlow:
        """The reduced flow of the deformed state on the face's stations (cheap)."""
        return self.fluid.station_flow(self.face_position(dofs), dp_pa)

    def rigid_flow_m3s(self, dp_pa: float) -> float:
        """The flow of the channel at rest (``initial_dofs``) under the same flow model: the
        reference of the volume ratio."""
        return self.fluid.flow_of_stations(*self._rigid_stations, dp_pa).flow_m3s

    @cached_property
    def _rigid_stations(self) -> tuple[np.ndarray, np.ndarray]:
        return self.fluid.stations(self.face_position(self.initial_dofs))

    def _rest_state(self, load_steps: int = REST_LOAD_STEPS) -> np.ndarray:
        """The body's static equilibrium, on the solver's unknowns, under its side faces' loads
        at dp = 0 (a ring's cavity pressure): the linear solve, or Newton's method (the
        internal force's tangent less the follower load's stiffness) in ``load_steps``
        increments."""
        face = self.solid.face_operators()
        side, R = face.side, face.R
        pressures = self.fluid.side_pressures(0.0)

        def load(z, scale):
            f = np.zeros(len(z))
            f[R] = scale * side.follower_load(z[R], pressures[side.group])
            return f

        n = self.solid.n_reduced
        if self.body.linear:  # a dead load on the reference faces
            K = (self.solid.T.T @ self.body.stiffness_matrix @ self.solid.T).tocsc()
            return spla.spsolve(K, load(np.zeros(n), 1.0))
        stiffness = self.solid.side_stiffness(pressures)
        z = np.zeros(n)
        for step in range(1, load_steps + 1):
            scale = step / load_steps
            for _ in range(REST_NEWTON_ITERATIONS):
                f_ext = load(z, scale)
                residual = self.solid.internal_force(z) - f_ext
                if np.linalg.norm(residual) <= REST_NEWTON_RTOL * np.linalg.norm(f_ext):
                    break
                jacobian = (self.solid.tangent(z) - scale * stiffness).tocsc()
                z = z - spla.spsolve(jacobian, residual)
            else:
                raise InputError(
                    f"the body at rest does not settle under its cavity pressure "
                    f"({self.params.cavity_pressure_pa:g} Pa) in {REST_NEWTON_ITERATIONS} "
                    f"iterations of load step {step} of {load_steps}: lower the pressure")
        return z

    def face_quadrature_x(self, dofs: np.ndarray) -> np.ndarray:
        """Abscissae of the face's quadrature points in the state ``dofs``: where its load is
        read from the flow."""
        return self.solid.face_load.points[0] + self.solid.face_load.interpolate(dofs)[0]

    def face_load_vector(self, dofs: np.ndarray, flow: ChannelFlow) -> np.ndarray:
        """Full load vector of ``flow`` on the face of the state ``dofs`` (for static checks)."""
        return self.solid.face_load.assemble_pressure(
            self.fluid.face_pressure(flow, self.face_quadrature_x(dofs)))

    @property
    def tip_vertex(self) -> int:
        """The face vertex whose displacement the series and checks follow: the velum's tip
        (furthest downstream), a ring's lowest point (its side of the constriction)."""
        if self.geometry.kind == "ring":
            return int(np.argmin(self.face_points[:, 1]))
        return int(np.argmax(self.face_points[:, 0]))

    def static_response(self, load: np.ndarray) -> np.ndarray:
        """[u; p] of the velum, clamped at its attachment, under a dead load vector (n_dofs,);
        the linear velum's factorization is kept for the next load. A body with side loads
        (the ring): the increment from its rest state (inflated) under the load, linearized
        there (the tangent with its tension's and the follower pressures' stiffness), the
        enclosed water's area held."""
        if self._rest_z is not None:
            return self._rest_response(load)
        if not self.body.linear:
            return self.body.solve_static({tuple(self.geometry.attached_edges): Clamped()},
                                          load=load).dofs
        T, lu = self._static_factor
        return T @ lu.solve(T.T @ load)

    def _rest_response(self, load: np.ndarray) -> np.ndarray:
        T, lu, held = self._rest_factor
        du = lu.solve(T.T @ load)
        if held is not None:
            direction, response = held
            du = du - response * float(direction @ du) / float(direction @ response)
        return T @ du

    @cached_property
    def _rest_factor(self):
        face = self.solid.face_operators()
        side, z = face.side, self._rest_z
        K = self.solid.tangent(z) - self.solid.side_stiffness(self.fluid.side_pressures(0.0))
        lu = spla.splu(K.tocsc())
        held = None
        if self.params.cavity == "enclosed":
            direction = np.zeros(len(z))
            direction[face.R] = side.cavity_load_per_pressure(z[face.R])
            held = (direction, lu.solve(direction))
        return self.solid.T, lu, held

    @cached_property
    def _static_factor(self):
        T = self.solid.T
        return T, factor_quasi_definite(self.solid.restricted(self.body.stiffness_matrix))

    def face_gaps(self, dofs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gap and wall slope at each face vertex of the state ``dofs``."""
        return self.wall.gap_and_slope(self.face_position(dofs))

    # -- time integration ------------------------------------------------------------------
    def reduced_system(self, cutoff_hz: float = defaults.REDUCTION_CUTOFF_HZ) -> ReducedSystem:
        """The Craig-Bampton model of the velum on every unknown of its airway face (vertices
        and mid-edges: all the face load touches), reduced_model.dynamics.reduction. A boundary
        of the vertices alone is statically exact there too, but misses the mid-edges' dynamics:
        1.7 % of the peak flow off the full model on the baseline, against 0.4 %
        (docs/theory/reduced-order.md). Read from the store of reductions when it holds the
        very same computation, found by what the matrices are made from before they are
        (reduced_model.dynamics.reduction_cache.cached_reduction)."""
        density, damping = self.params.density_kg_m3, self.params.damping_ratio
        boundary = self.solid.face_operators().R

        def matrices():
            M, D, K, mask = self.solid.matrices(density, damping)
            return M, D, K, boundary, mask

        return cached_reduction(("velum", *self._velum_inputs, density, damping), matrices,
                                cutoff_hz, self.solid.n_reduced, boundary,
                                rayleigh=self.solid.damping_coefficients(damping))

    def run(self, drive: Drive, duration_s: float, rtol: float = defaults.RTOL,
            atol_m: float = defaults.ATOL_M, output_times=(), progress=None,
            rho_inf: float = defaults.RHO_INF, max_steps: int = defaults.MAX_STEPS,
            reduction: str = defaults.REDUCTION,
            cutoff_hz: float = defaults.REDUCTION_CUTOFF_HZ) -> Run:
        """Integrate from rest over [0, duration_s]; one Record per accepted step.

        ``reduction``: ``craig_bampton`` integrates the reduced-order velum (its fixed-interface
        modes up to ``cutoff_hz``), ``none`` the full FE model. A neo-Hookean velum is always
        the full model (a linear basis cannot follow its large rotations), integrated by
        Newton's method within each step, its face loaded on the deformed face (the pressure
        along cof(F) N). ``Run.build_time_s`` is the
        time spent making the solver's matrices (and the reduction), ``wall_time_s`` that of
        the whole solve, both included."""
        with solver_threads():
            return self._run(drive, duration_s, rtol, atol_m, output_times, progress, rho_inf,
                             max_steps, reduction, cutoff_hz)

    def _run(self, drive, duration_s, rtol, atol_m, output_times, progress, rho_inf, max_steps,
             reduction, cutoff_hz) -> Run:
        start = time.perf_counter()
        face = self.solid.face_operators()
        side = face.side
        finite_strain = self.params.material == "neo_hookean"
        if finite_strain or side is not None:
            reduction = "none"
        space = Discretization.of(self, reduction, cutoff_hz, face)
        built = time.perf_counter()
        settings = dict(error_mask=space.mask, load_dofs=space.load_dofs, rtol=rtol,
                        atol=atol_m, dt_max=self.largest_step(drive, output_times),
                        rho_inf=rho_inf, max_steps=max_steps)
        material = (FiniteStrainLoading if finite_strain else SmallStrainLoading)(self, face, space)
        last = {}
        integrator = material.integrator(settings, last)
        run = Run(reduced=space.system)
        free_rows = np.flatnonzero(face.free)
        free_points = self.face_points[free_rows]
        vertex_dofs = space.vertex_dofs
        rigid_flow_m3s = self.rigid_flow_m3s
        #: the rigid channel's flows at many drops in one call, filled in after the run (the
        #: compiled path's); None: each record's at its step
        rigid_flows_m3s = None

        def face_positions(sub):
            position = self.face_points.copy()
            position[free_rows] = free_points + sub[vertex_dofs]
            return position

        def face_load(t, sub):
            """The coupled residual's load: the flow of the face at ``sub`` (the load subset's
            unknowns), as a load on them."""
            dp = drive.dp_pa(t)
            flow = self.fluid.station_flow(face_positions(sub), dp)
            last.update(t=t, dp=dp, sub=sub, flow=flow)
            pressure = self.fluid.face_pressure(flow, face.points_x + space.x_map @ sub)
            load = material.pressure_load(sub, pressure)
            if side is not None:
                load = load + material.side_load(sub, self.fluid.side_pressures(dp)[side.group])
            return load

        def gaps(sub):
            return self.wall.gap_and_slope(free_points + sub[vertex_dofs])

        def on_step(t, state, active, _result):
            raise_lost_interrupt()
            # the compiled step's drop where it ended at this very t (a step landing on an
            # output time ends there, not at t + dt)
            dp = last["dp"] if last.get("t") == t else drive.dp_pa(t)
            if last.get("state") is state and last.get("dp") == dp:
                flow = last["flow"]  # the compiled step's, of this very state
            else:
                sub = state[space.load_dofs]
                if last.get("dp") == dp and np.array_equal(last["sub"], sub):
                    flow = last["flow"]
                else:
                    flow = self.fluid.station_flow(face_positions(sub), dp)
            run.records.append(Record(
                t_s=t, dp_pa=dp, flow=flow, contact=bool(np.count_nonzero(active)),
                rigid_flow_m3s=math.nan if rigid_flows_m3s is not None else rigid_flow_m3s(dp),
                state=state, expansion=space.expansion,
                cavity_pressure_pa=None if side is None else
                self.params.cavity_pressure_pa + integrator.volume_pressure))

        if compiled_step.eligible(self, space, finite_strain, side):
            compiled = compiled_step.CompiledStep(self, face, space, drive, last)
            integrator.step_kernel = compiled.step
            rigid_flows_m3s = compiled.rigid_flows_m3s
        start_state = np.zeros(space.M.shape[0]) if self._rest_z is None else self._rest_z
        if side is not None and self.params.cavity == "enclosed":
            integrator.volume = VolumeConstraint(
                area=side.cavity_area, load_per_pressure=side.cavity_load_per_pressure,
                target=side.cavity_area(start_state[space.load_dofs]))
        integrator.run(start_state, 0.0, duration_s, 1e-3 / drive.frequency_hz,
                       face_load, on_step, output_times=output_times,
                       contact=ContactPoints(dofs=vertex_dofs, gap_fn=gaps),
                       progress=progress)
        if rigid_flows_m3s is not None:
            flows = rigid_flows_m3s(np.array([r.dp_pa for r in run.records]))
            for record, q in zip(run.records, flows.tolist()):
                record.rigid_flow_m3s = q
        run.wall_time_s = time.perf_counter() - start
        run.build_time_s = built - start
        run.stats = integrator.stats
        return run

    @staticmethod
    def largest_step(drive: Drive, output_times=()) -> float:
        """1/80 of a breath, or the output interval over a power of two."""
        dt_max = 0.0125 / drive.frequency_hz
        spacing = np.diff(np.concatenate([[0.0], np.sort(np.asarray(output_times, float))]))
        spacing = spacing[spacing > 1e-12]
        if spacing.size:
            interval = float(spacing.min())
            dt_max = interval / 2 ** max(0, int(np.ceil(np.log2(interval / dt_max))))
        return dt_max


def _pressure_load_map(load: sp.spmatrix, normals: np.ndarray) -> sp.csr_matrix:
    """The load on R of a pressure p (n,) at a face's quadrature points: load (-p n)."""
    n_q = normals.shape[1]
    return (load[:, :n_q] @ sp.diags(-normals[0])
            + load[:, n_q:] @ sp.diags(-normals[1])).tocsr()


@dataclass
class Discretization:
    """The velum's unknowns in time: the matrices ``M``, ``D``, ``K``, the error ``mask``, the
    unknowns the flow loads (``load_dofs``) and among them the face's vertices
    (``vertex_dofs``), the face's x and pressure maps on them, and the expansion of a state to
    every FE unknown; ``system`` is the reduction (None: the full model)."""

    M: sp.spmatrix
    D: sp.spmatrix
    K: sp.spmatrix
    mask: np.ndarray
    load_dofs: np.ndarray
    vertex_dofs: np.ndarray
    x_map: sp.csr_matrix
    load_map: sp.csr_matrix
    expansion: StateExpansion
    system: ReducedSystem | None = None

    @classmethod
    def of(cls, model: "CoupledModel", reduction: str, cutoff_hz: float, face
           ) -> "Discretization":
        """The reduced-order velum (``craig_bampton``) or the full FE model (``none``)."""
        pressure_load = _pressure_load_map(face.load, face.normals)
        if reduction == "craig_bampton":
            system = model.reduced_system(cutoff_hz)
            # The face's unknowns are the first coordinates, z = [u_R; q]: the load, the flow
            # and the contact act on them as on the full model's.
            return cls(system.M, system.D, system.K, np.ones(system.size, dtype=bool),
                       np.arange(system.n_boundary), face.vertex_dofs, face.interp_x.tocsr(),
                       pressure_load, StateExpansion(model.solid.T @ system.basis), system)
        if reduction == "none":
            M, D, K, mask = model.solid.matrices(model.params.density_kg_m3,
                                                 model.params.damping_ratio)
            return cls(M, D, K, mask, face.R, face.vertex_dofs, face.interp_x.tocsr(),
                       pressure_load, StateExpansion(model.solid.T))
        raise ValueError(f"unknown reduction {reduction!r}; allowed: craig_bampton, none")


class SmallStrainLoading:
    """The linear velum: generalized-alpha on M, D, K, the face's (and the sides') pressures
    a load on the reference face."""

    def __init__(self, model: "CoupledModel", face, space: Discretization):
        self.model, self.face, self.space = model, face, space
        if face.side is not None:
            self.side_map = _pressure_load_map(face.side.load, face.side.normals)

    def integrator(self, settings: dict, last: dict):
        system = self.space.system
        return GeneralizedAlpha(self.space.M, self.space.D, self.space.K, **settings,
                                level_store=None if system is None else system.levels)

    def pressure_load(self, sub, pressure):
        return self.space.load_map @ pressure

    def side_load(self, sub, pressure):
        return self.side_map @ pressure


class FiniteStrainLoading:
    """The neo-Hookean velum: Newton's method within each step, the pressures following the
    deformed faces (along cof(F) N), the sides' follower pressures in the Jacobian."""

    def __init__(self, model: "CoupledModel", face, space: Discretization):
        self.model, self.face, self.space = model, face, space

    def integrator(self, settings: dict, last: dict):
        model, solid = self.model, self.model.solid
        tangent = solid.tangent
        if self.face.side is not None:
            # the side faces' follower pressures (a ring's water and reservoirs) in the
            # Jacobian, at the last pressures seen
            def tangent(z):
                pressures = model.fluid.side_pressures(last.get("dp", 0.0))
                pressures[-1] += integrator.volume_pressure
                return (solid.tangent(z) - solid.side_stiffness(pressures)).tocsr()
        integrator = NewtonGeneralizedAlpha(
            self.space.M, self.space.D, solid.internal_force, tangent,
            failure_types=(InvertedElementError,), **settings)
        return integrator

    def pressure_load(self, sub, pressure):
        face = self.face
        return follower_load(face.load, face.tangents, face.tangential, sub, pressure)

    def side_load(self, sub, pressure):
        return self.face.side.follower_load(sub, pressure)
