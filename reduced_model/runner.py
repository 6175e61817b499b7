"""From a case to a finished run: geometry, model parameters, integration, measures."""

from __future__ import annotations

import contextlib
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from reduced_model import defaults
from reduced_model.io.case import Case, CaseError, read_points_csv
from reduced_model.dynamics.coupling import CoupledModel, Drive, ModelParameters, Run
from reduced_model.processes import raise_lost_interrupt
from reduced_model.flow import FlowSettings
from reduced_model.errors import InputError
from reduced_model.flow.base import FlowModelRangeWarning
from reduced_model.flow.calibrated import CalibrationRangeWarning
from reduced_model.flow.interactive_boundary_layer import LubricationLimitWarning
from reduced_model.studies.metrics import breath_measures, classify
from reduced_model.dynamics.reduction import ReductionError
from reduced_model.dynamics.fluid_load import CLOSED_GAP_M
from reduced_model.bodies.ring import DEFAULT_GAP_M as DEFAULT_RING_GAP_M
from reduced_model.bodies.ring import buckling_pressure_pa, latex_ring
from reduced_model.bodies.velum import VelumGeometry, default_velum


def build_ring(case: Case) -> VelumGeometry:
    """The in-vitro set-up's ring of a case (reduced_model.bodies.ring) above the flat wall, checked
    against what can hold it open: a wall thinner than the radius, water under pressure (a
    slack ring has only its bending stiffness) and, the water a reservoir, a pressure above
    what the upstream faces carry at the peak of the drive less the ring's buckling pressure
    (beyond it they are pushed in)."""
    ring, airway, source = case.config["ring"], case.config["airway"], case.source
    if airway["wall"] != "flat":
        raise CaseError(f"{source}: key 'airway.wall': a ring case faces the flat wall "
                        "(allowed: 'flat')")
    radius, thickness = ring["radius_m"], ring["thickness_m"]
    if not thickness < radius:
        raise CaseError(f"{source}: key 'ring.thickness_m': {thickness} m is not below "
                        f"ring.radius_m ({radius} m); allowed: (0, {radius})")
    pressure, pmax = ring["internal_pressure_pa"], case.get("drive.pmax_pa")
    if not pressure > 0:
        raise CaseError(f"{source}: key 'ring.internal_pressure_pa': {pressure} Pa cannot hold "
                        "the ring open (a slack latex ring has only its bending stiffness); "
                        "allowed: > 0")
    buckling = buckling_pressure_pa(ring["youngs_modulus_pa"], ring["poisson_ratio"], thickness,
                                    radius)
    if ring["water"] == "reservoir" and pressure <= abs(pmax) - buckling:
        raise CaseError(
            f"{source}: key 'ring.internal_pressure_pa': {pressure} Pa cannot hold the ring "
            f"open with the water a reservoir: its upstream faces carry up to |drive.pmax_pa| "
            f"= {abs(pmax):g} Pa, above the ring's buckling pressure ({buckling:.3g} Pa); "
            f"allowed: > {abs(pmax) - buckling:.4g} Pa (or ring.water: enclosed)")
    min_gap = DEFAULT_RING_GAP_M if airway["min_gap_m"] is None else airway["min_gap_m"]
    if min_gap <= CLOSED_GAP_M:
        raise CaseError(f"{source}: key 'airway.min_gap_m': the ring touches the wall at t = 0 "
                        f"(gap {min_gap:g} m); allowed: > {CLOSED_GAP_M:g} m")
    try:
        return latex_ring(radius, thickness, min_gap, ring["attached_half_angle_deg"],
                          ring["mesh_size_m"]).check(source)
    except CaseError:
        raise
    except InputError as exc:
        raise CaseError(f"{source}: {exc}") from None


def build_geometry(case: Case) -> VelumGeometry:
    """The velum and wall of a case: the default outline, or the case's own (list or CSV)
    with its attached and airway edges; ``airway.min_gap_m`` sets the initial minimum gap
    (a custom outline is shifted across the airway to reach it). A case with a ``ring``
    section: :func:`build_ring`."""
    if case.body_section == "ring":
        return build_ring(case)
    velum, airway, source = case.config["velum"], case.config["airway"], case.source
    min_gap = airway["min_gap_m"]
    if velum["outline"] == "default":
        for key in ("attached_edges", "airway_edges"):
            if velum[key] is not None:
                raise CaseError(f"{source}: key 'velum.{key}' is only for a custom "
                                "velum.outline (the default outline names its own edges)")
        try:
            geometry = default_velum(defaults.MIN_GAP_M if min_gap is None else min_gap,
                                     **velum["geometry"])
        except InputError as exc:
            raise CaseError(f"{source}: velum.geometry: {exc}") from None
        if airway["wall"] != "flat":
            geometry = VelumGeometry(geometry.outline, geometry.attached_edges,
                                     geometry.airway_edges, np.asarray(airway["wall"], float))
    else:
        if velum["geometry"]:
            raise CaseError(f"{source}: key 'velum.geometry' is only for the default outline")
        outline = velum["outline"]
        if isinstance(outline, str):
            path = Path(outline)
            if not path.is_absolute() and case.path is not None:
                path = case.path.parent / path
            outline = read_points_csv(path, source)
        outline = np.asarray(outline, dtype=float)
        for key in ("attached_edges", "airway_edges"):
            if not velum[key]:
                raise CaseError(f"{source}: key 'velum.{key}' is required with a custom "
                                "velum.outline: list the edge indices (edge i joins vertex i "
                                "and i+1)")
        if airway["wall"] == "flat":
            x = outline[:, 0]
            span = float(np.ptp(x))
            wall = np.array([[x.min() - span, 0.0], [x.max() + span, 0.0]])
        else:
            wall = np.asarray(airway["wall"], dtype=float)
        geometry = VelumGeometry(outline, tuple(velum["attached_edges"]),
                                 tuple(velum["airway_edges"]), wall)
        if min_gap is not None:
            try:
                current = geometry.min_gap_m
            except InputError:
                current = None
            if current is not None:
                shifted = outline + np.array([0.0, min_gap - current])
                geometry = VelumGeometry(shifted, geometry.attached_edges,
                                         geometry.airway_edges, wall)
    try:
        return geometry.check(source)
    except CaseError:
        raise
    except InputError as exc:
        raise CaseError(str(exc)) from None


def build_parameters(case: Case) -> ModelParameters:
    """The model's parameters; a ring's pressures are over the downstream reservoir's (the
    set-up's atmosphere), its whole channel face loaded."""
    c, body = case.config, case.body
    ring = case.body_section == "ring"
    return ModelParameters(
        youngs_modulus_pa=body["youngs_modulus_pa"],
        poisson_ratio=body["poisson_ratio"], density_kg_m3=body["density_kg_m3"],
        damping_ratio=body["damping_ratio"], mesh_size_m=body["mesh_size_m"],
        other_faces_pressure="downstream" if ring else body["other_faces_pressure"],
        load_past_separation=True if ring else body["load_past_separation"],
        flow_model=c["flow"]["model"], material=body["material"],
        flow=flow_settings(case),
        cavity_pressure_pa=body["internal_pressure_pa"] if ring else 0.0,
        cavity=body["water"] if ring else "reservoir")


def flow_settings(case: Case) -> FlowSettings:
    """The flow theory's settings of a case: its air, its frontal width and its ``flow:``
    parameters."""
    c = case.config
    return FlowSettings(density_kg_m3=c["fluid"]["density_kg_m3"],
                        kinematic_viscosity_m2_s=c["fluid"]["kinematic_viscosity_m2_s"],
                        depth_m=c["airway"]["depth_m"],
                        separation_ratio=c["flow"]["separation_ratio"],
                        thwaites_separation=c["flow"]["thwaites_separation"],
                        pressure_recovery=c["flow"]["pressure_recovery"])


@dataclass
class CaseResult:
    case: Case
    model: CoupledModel
    drive: Drive
    run: Run
    output_times: np.ndarray
    measures: dict
    classification: str

    def column(self, name: str) -> np.ndarray:
        """The series of ``timeseries.csv``'s column ``name`` (one value per accepted step;
        NaN where the CSV has an empty cell: no separation point, no cavity)."""
        from reduced_model.io.output import TIMESERIES_COLUMNS, timeseries_rows

        if name not in TIMESERIES_COLUMNS:
            raise KeyError(f"no series {name!r}; the series are timeseries.csv's columns: "
                           f"{', '.join(TIMESERIES_COLUMNS)}")
        return np.array([np.nan if row[name] == "" else float(row[name])
                         for row in timeseries_rows(self)])

    @property
    def warnings(self) -> list[str]:
        """What a reader must know before trusting the run (summary.json's ``warnings``)."""
        from reduced_model.io.output import run_warnings

        return run_warnings(self)


def output_times(case: Case) -> np.ndarray:
    duration = case.get("drive.duration_s")
    interval = case.get("output.shape_interval_s")
    count = int(np.floor(duration / interval + 1e-9))
    return np.round(np.arange(count + 1) * interval, 12)


def estimate_resources(case: Case, geometry: VelumGeometry) -> dict:
    """Before any work: FE triangles from the outline's area and velum.mesh_size_m (an
    equilateral triangle of side h has area sqrt(3)/4 h^2), and the number of output times;
    CaseError above the documented limits (reduced_model.defaults)."""
    from reduced_model.fem.geometry import signed_area

    key = f"{case.body_section}.mesh_size_m"
    h = case.get(key)
    area = signed_area(geometry.outline) - sum(signed_area(hole) for hole in geometry.holes)
    triangles = area / (np.sqrt(3) / 4 * h**2)
    if triangles > defaults.MAX_ELEMENTS:
        smallest = np.sqrt(area / (np.sqrt(3) / 4 * defaults.MAX_ELEMENTS))
        raise CaseError(f"{case.source}: key '{key}': {h} m would make about "
                        f"{triangles:,.0f} triangles, more than {defaults.MAX_ELEMENTS:,}; "
                        f"allowed for this outline: at least {smallest:.3g} m")
    outputs = len(output_times(case))
    if outputs > defaults.MAX_OUTPUTS:
        raise CaseError(f"{case.source}: key 'output.shape_interval_s': "
                        f"{case.get('output.shape_interval_s')} s makes {outputs:,} output "
                        f"times, more than {defaults.MAX_OUTPUTS:,}; allowed: at least "
                        f"{case.get('drive.duration_s') / defaults.MAX_OUTPUTS:.3g} s")
    return {"triangles": int(triangles), "outputs": outputs}


def check_flow_model(case: Case, model: CoupledModel) -> None:
    """Before any step: the case's flow model must have an answer for the undeformed channel at
    +-pmax (a calibrated model far outside its data, an inviscid jet wider than its inlet are
    refused here, naming the key, rather than in the middle of a run)."""
    pmax = case.get("drive.pmax_pa")
    try:
        for dp in (pmax, -pmax):
            model.rigid_flow_m3s(dp)
    except InputError as exc:
        raise CaseError(f"{case.source}: key 'flow.model': {exc}") from None


@contextlib.contextmanager
def range_notes(notes: list[str]):
    """The flow models' warnings of answering outside their theory's range (one per flow
    evaluation: thousands in a run) gathered into one per kind, appended to ``notes`` and
    warned once; every other warning passes through."""
    caught = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            yield
    finally:
        _gather(caught, notes)


#: Flow evaluations below this Re are at a pressure drop within a few micropascals of zero (Re
#: grows as sqrt(dp): the baseline's 1.9e4 at 800 Pa is 1 at 2e-6 Pa), where the flow is zero
#: to print precision: being outside a model's range there is no news to a user.
NEGLIGIBLE_REYNOLDS = 1.0


def _gather(caught, notes: list[str]) -> None:
    held = [w.message for w in caught if isinstance(w.message, FlowModelRangeWarning)
            and not w.message.reynolds < NEGLIGIBLE_REYNOLDS]
    for w in caught:
        if not isinstance(w.message, FlowModelRangeWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    calibrated = [h for h in held if isinstance(h, CalibrationRangeWarning)]
    lubrication = [h for h in held if isinstance(h, LubricationLimitWarning)]
    if calibrated:
        reynolds = [h.reynolds for h in calibrated]
        slopes = [h.slope for h in calibrated]
        data_re, data_slope = calibrated[0].data_reynolds, calibrated[0].data_slope
        note = (f"flow model 'calibrated' used outside its data (Re {data_re[0]:g}-"
                f"{data_re[1]:g}, convergence slope {data_slope[0]:.3g}-{data_slope[1]:.3g}) in "
                f"{len(calibrated)} flow evaluations, at Re {min(reynolds):.4g}-"
                f"{max(reynolds):.4g} and slope {min(slopes):.3g}-{max(slopes):.3g}; held at "
                "the range's end there")
        notes.append(note)
        warnings.warn(CalibrationRangeWarning(note), stacklevel=4)
    if lubrication:
        reynolds = [h.reynolds for h in lubrication]
        note = (f"flow model 'interactive_boundary_layer': its boundary layers had no solution "
                f"in {len(lubrication)} flow evaluations, at Re {min(reynolds):.4g}-"
                f"{max(reynolds):.4g} (a nearly closed or suddenly narrowing channel); "
                "'viscous' (the lubrication limit) answered there")
        notes.append(note)
        warnings.warn(LubricationLimitWarning(note), stacklevel=4)


def run_case(case: Case, progress=None) -> CaseResult:
    """Build and integrate the coupled model of ``case``; the calibrated flow model's
    out-of-range warnings come as one (:func:`range_notes`) in the run's
    warnings."""
    notes: list[str] = []
    with range_notes(notes):
        result = _run_case(case, progress)
    raise_lost_interrupt()  # a Ctrl-C dropped while a kernel compiled after the last step
    result.run.stats.warnings[:0] = notes  # the last one stays the reason a run stopped
    return result


def _run_case(case: Case, progress=None) -> CaseResult:
    geometry = build_geometry(case)
    estimate_resources(case, geometry)
    try:
        model = CoupledModel(geometry, build_parameters(case))
    except InputError as exc:
        raise CaseError(f"{case.source}: {exc}") from None
    drive = Drive(pmax_pa=case.get("drive.pmax_pa"), frequency_hz=case.get("drive.frequency_hz"))
    check_flow_model(case, model)
    times = output_times(case)
    solver = case.config["solver"]
    try:
        run = model.run(drive, case.get("drive.duration_s"), rtol=solver["rtol"],
                        atol_m=solver["atol_m"], rho_inf=solver["rho_inf"],
                        output_times=times, progress=progress, max_steps=solver["max_steps"],
                        reduction=solver["reduction"],
                        cutoff_hz=solver["reduction_cutoff_hz"])
    except ReductionError as exc:
        raise CaseError(f"{case.source}: key 'solver.reduction_cutoff_hz': {exc}") from None
    records = run.records
    # A negative drive is an expiration: its breath is measured on the expiratory flow, the
    # signs of dp and of the flows turned, so that its measures mean what an inspiration's do.
    sign = 1.0 if case.get("drive.pmax_pa") > 0 else -1.0
    measures = breath_measures([r.t_s for r in records], [sign * r.dp_pa for r in records],
                               [sign * r.flow.flow_m3s for r in records],
                               [sign * r.rigid_flow_m3s for r in records],
                               [r.flow.closed for r in records])
    measures["breath"] = "inspiration" if sign > 0 else "expiration"
    # A run stopped by its step budget covers only part of the drive: no verdict on it.
    classification = "stopped" if run.stats.stopped else classify(measures)
    return CaseResult(case=case, model=model, drive=drive, run=run, output_times=times,
                      measures=measures, classification=classification)
