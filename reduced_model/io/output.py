"""Writing a run: time series, summary, rigid channel shapes, the velum for ParaView, figures.

Everything is written into a temporary folder beside the destination and moved into place at
the end, so an interrupted or failed run never leaves a folder that looks complete.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import tempfile
import warnings as warnings_module
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from channel_format import Channel, write_channel
from reduced_model import __version__
from reduced_model.errors import InputError
from reduced_model.flow.base import FlowModelRangeWarning
from reduced_model.processes import process_start

TIMESERIES_COLUMNS = ["t_s", "dp_pa", "flow_m3s", "rigid_flow_m3s", "a_min_m2", "min_gap_m",
                      "x_min_m", "x_sep_m", "contact", "closed", "tip_ux_m", "tip_uy_m",
                      "cavity_pressure_pa"]


#: The file that marks a folder as this program's result (a run's or a sweep's): only such a
#: folder (or an empty one) is ever replaced or written into.
RESULT_MARKER = ".reduced-model-result"
#: What a result folder made before the marker existed holds (kept replaceable).
LEGACY_RESULT_FILES = (("summary.json", "timeseries.csv"), ("plan.json", "sweep.csv"))
#: Longest folder name most file systems take (bytes).
MAX_NAME_BYTES = 255


def mark_result_folder(folder: Path) -> None:
    """Write the marker that makes ``folder`` replaceable by a later result."""
    (Path(folder) / RESULT_MARKER).write_text(
        "a result folder of reduced-model: a new result may replace it as a whole\n")


def is_result_folder(folder: Path) -> bool:
    """Whether ``folder`` is a result folder of this program (its marker, or the files of an
    older one), which a new result may replace."""
    folder = Path(folder)
    if (folder / RESULT_MARKER).is_file():
        return True
    return any(all((folder / f).is_file() for f in files) for files in LEGACY_RESULT_FILES)


def resolved_destination(out) -> Path:
    """The output folder ``out`` names: a symbolic link is followed (its target is written,
    the link kept); '', '.', '..' and names the file system refuses are refused."""
    text = str(out)
    path = Path(text)
    if not text.strip() or path.name in ("", ".", "..") or text.rstrip("/") in (".", ".."):
        raise InputError(f"--out {text!r}: name a folder of its own (not '', '.' or '..'): the "
                         "results replace that folder as a whole")
    if "\x00" in text:
        raise InputError("--out: a name with a NUL character")
    if len(path.name.encode()) > MAX_NAME_BYTES:
        raise InputError(f"--out {text[:40]}...: a name of {len(path.name.encode())} bytes; "
                         f"the file system allows {MAX_NAME_BYTES}")
    if path.is_symlink():
        path = path.resolve()
    return path


def check_destination(out: Path) -> None:
    """Refuse, before any work, an output folder that cannot be one: an existing file, a folder
    that holds anything but an earlier result of this program (it is never replaced), or a
    place where no folder can be made or written."""
    out = resolved_destination(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out}: an existing file, not a folder; give a folder (an "
                         "existing result folder is replaced as a whole, a file never)")
    if out.is_dir() and any(out.iterdir()) and not is_result_folder(out):
        raise InputError(f"--out {out}: a folder that is not a result of reduced-model (no "
                         f"{RESULT_MARKER}) and is not empty; its files are never replaced: "
                         "give a new or an empty folder")
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{out.name}.probe-", dir=out.parent)
        os.rmdir(probe)
    except OSError as exc:
        raise InputError(f"--out {out}: cannot write there ({exc.strerror or exc})") from None


def lock_holder_alive(text: str) -> int | None:
    """The PID of a lock's holder if that very process still runs (the same PID and start
    time), else None."""
    parts = text.split()
    try:
        pid = int(parts[0]) if parts else 0
    except ValueError:
        return None
    if not pid or not _alive(pid):
        return None
    started = parts[1] if len(parts) > 1 else None
    now = process_start(pid)
    if started is not None and now is not None and started != now:
        return None  # the PID now belongs to another process
    return pid


def remove_leftovers(out: Path) -> list[Path]:
    """The partial, old and probe folders a killed run of ``out`` left beside it (only called
    while this run holds the lock: no other run writes them)."""
    gone = []
    for pattern in (f".{out.name}.partial-*", f".{out.name}.old-*", f".{out.name}.probe-*"):
        for leftover in out.parent.glob(pattern):
            if leftover.is_symlink() or leftover.is_file():
                leftover.unlink(missing_ok=True)
            else:
                shutil.rmtree(leftover, ignore_errors=True)
            gone.append(leftover)
    return gone


@contextmanager
def output_lock(out: Path):
    """Check the output place (:func:`check_destination`), then hold ``.NAME.lock`` beside it
    for the whole run: a second run writing the same folder is refused, unless the first one's
    process is gone (a stale lock: its PID dead, or reused by another process, told by its start
    time); what a killed run left (a partial folder) is removed."""
    out = resolved_destination(out)
    check_destination(out)
    lock = out.parent / f".{out.name}.lock"
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            break
        except FileExistsError:
            try:
                holder = lock_holder_alive(lock.read_text())
            except OSError:
                holder = None
            if holder:
                raise InputError(f"--out {out}: another run (process {holder}) is writing this "
                                 f"folder; wait for it or choose another (lock {lock})") from None
            lock.unlink(missing_ok=True)
    else:
        raise InputError(f"--out {out}: cannot take the lock {lock}")
    with os.fdopen(fd, "w") as handle:
        handle.write(f"{os.getpid()} {process_start(os.getpid()) or ''}".strip())
    try:
        remove_leftovers(out)
        yield
    finally:
        lock.unlink(missing_ok=True)


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def staged_directory(out: Path):
    """Yield a temporary folder that replaces ``out`` only if the block succeeds; it gets the
    user's usual permissions (0777 less the umask), not mkdtemp's 0700."""
    out = resolved_destination(out)
    check_destination(out)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.partial-", dir=out.parent))
    os.chmod(stage, 0o777 & ~_umask())
    mark_result_folder(stage)
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    if out.exists():
        old = out.parent / f".{out.name}.old-{stage.name.rsplit('-', 1)[-1]}"
        out.rename(old)
        stage.rename(out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        stage.rename(out)


#: The timeseries columns that read the velum's state (the tip's displacement).
TIP_COLUMNS = ("tip_ux_m", "tip_uy_m")


def timeseries_rows(result, columns=None) -> list[dict]:
    """One row a record (timeseries.csv's columns); ``columns``: those only (a study keeps a
    few; the tip's displacement is then read only where asked for)."""
    model = result.model
    tip = model.face_dofs[model.tip_vertex]
    depth_m = model.params.flow.depth_m
    with_tip = columns is None or any(c in TIP_COLUMNS for c in columns)
    rows = []
    for r in result.run.records:
        row = {"t_s": r.t_s, "dp_pa": r.dp_pa, "flow_m3s": r.flow.flow_m3s,
               "rigid_flow_m3s": r.rigid_flow_m3s, "a_min_m2": r.flow.area_min_m2,
               "min_gap_m": r.flow.area_min_m2 / depth_m, "x_min_m": r.flow.x_min_m,
               "x_sep_m": "" if r.flow.x_sep_m is None else r.flow.x_sep_m,
               "contact": int(r.contact), "closed": int(r.flow.closed)}
        if with_tip:
            u_tip = r.dofs_at(tip)
            row["tip_ux_m"], row["tip_uy_m"] = float(u_tip[0]), float(u_tip[1])
        row["cavity_pressure_pa"] = "" if r.cavity_pressure_pa is None \
            else r.cavity_pressure_pa
        rows.append(row if columns is None else {k: row[k] for k in columns})
    return rows


def channel_of_state(model, config: dict, dofs: np.ndarray, dp_pa: float, name: str,
                     reduced: dict | None = None) -> Channel:
    """The rigid channel of the state ``dofs`` at the pressure drop ``dp_pa``, as a channel
    file's content (the CFD pipeline's input), the case's fluid (``config``) in it."""
    lower, upper = model.channel(dofs)
    return Channel(
        name=name, lower=lower, upper=upper, depth_m=float(model.params.flow.depth_m),
        density_kg_m3=float(config["fluid"]["density_kg_m3"]),
        kinematic_viscosity_m2_s=float(config["fluid"]["kinematic_viscosity_m2_s"]),
        inlet_profile="uniform", pressure_drop_pa=float(dp_pa), model="auto",
        reduced=reduced or {})


def channel_of_record(result, record) -> Channel:
    """The rigid channel at one record, with the reduced model's own answer for it under
    ``reduced``."""
    model, config = result.model, result.case.config
    flow = model.flow(record.dofs, record.dp_pa)
    return channel_of_state(
        model, config, record.dofs, record.dp_pa, f"{config['name']}_t{record.t_s:.4f}",
        reduced={"t_s": float(record.t_s), "separation_ratio": model.params.flow.separation_ratio,
                 "contact": bool(record.contact), **flow.summary()})


def max_volume_change(result) -> float:
    """The largest |A/A0 - 1| of the velum's area over a run."""
    body = result.model.body
    reference = body.volume()
    return float(max(abs(body.volume(r.dofs) / reference - 1) for r in result.run.records))


#: Face displacement, relative to the velum's length, beyond which the small-strain theory of
#: the FE body (seed paper, sec. 3) is flagged as stretched: 10 %, where rotations of order
#: 0.1 rad make the neglected quadratic strain terms about 5 % of the linear ones.
SMALL_STRAIN_LIMIT = 0.10


def run_warnings(result, travel_m: float | None = None) -> list[str]:
    """What a run's reader must know before trusting it: the solver's own warnings (a flow
    model outside its data, a stop) and the validity checks of the outputs (a gap below the
    element size; a face that moved beyond small strain's 10 % of the length). ``travel_m``:
    :func:`max_face_displacement_m` of the run where the caller has it."""
    model = result.model
    records = result.run.records
    gaps = np.array([r.flow.area_min_m2 for r in records]) / model.params.flow.depth_m
    length = float(np.ptp(model.geometry.outline[:, 0]))
    warnings = list(result.run.stats.warnings)
    mesh_size = float(result.case.body["mesh_size_m"])
    if gaps[0] < mesh_size:
        warnings.append(f"the initial minimum gap ({gaps[0] * 1e3:.3g} mm) is below the "
                        f"{model.geometry.kind}'s "
                        f"element size ({mesh_size * 1e3:.3g} mm): the face between its "
                        "vertices, and so the contact, is resolved more coarsely than the gap")
    max_disp = max_face_displacement_m(result) if travel_m is None else travel_m
    if max_disp > SMALL_STRAIN_LIMIT * length and model.params.material != "neo_hookean":
        warnings.append(f"the velum moves {max_disp * 1e3:.1f} mm, {max_disp / length:.0%} of its "
                        "length: beyond the small-strain model's validity (10 %); read the "
                        "deformation as qualitative (velum.material: neo_hookean is the "
                        "finite-strain model)")
    return warnings


#: The regime every flow model and the body claim, beyond which a run is no result: the flow
#: incompressible (Mach at the narrowest section <= 0.3, the usual bound of incompressible
#: flow; air's speed of sound at room temperature), the airway face moving less than the
#: body's own length (past it the outline and its wall are a cartoon, whatever the material).
MAX_MACH = 0.3
SPEED_OF_SOUND_M_S = 343.0
MAX_TRAVEL_FRACTION = 1.0


def validity_reasons(result, travel_m: float | None = None) -> list[str]:
    """Why a run lies outside the regime its models claim (empty when it does not);
    ``travel_m`` as for :func:`run_warnings`."""
    model, records = result.model, result.run.records
    reasons = []
    speeds = [abs(r.flow.flow_m3s) / r.flow.area_min_m2 for r in records
              if not r.flow.closed and r.flow.area_min_m2 > 0]
    if speeds and max(speeds) / SPEED_OF_SOUND_M_S > MAX_MACH:
        reasons.append(f"Mach {max(speeds) / SPEED_OF_SOUND_M_S:.2f} at the narrowest section "
                       f"(the flow models are incompressible: Mach <= {MAX_MACH})")
    length = float(np.ptp(model.geometry.outline[:, 0]))
    travel = max_face_displacement_m(result) if travel_m is None else travel_m
    if travel > MAX_TRAVEL_FRACTION * length:
        reasons.append(f"the face travels {travel * 1e3:.0f} mm, {travel / length:.0%} of the "
                       f"body's length (more than {MAX_TRAVEL_FRACTION:.0%}: no model of this "
                       "body holds there)")
    return reasons


def max_face_displacement_m(result) -> float:
    """The largest displacement of an airway-face unknown over the run (m)."""
    face = np.asarray(result.model.face_dofs)
    records = result.run.records
    largest = 0.0
    for expansion in {id(r.expansion): r.expansion for r in records}.values():
        states = np.column_stack([r.state for r in records if r.expansion is expansion])
        moved = np.asarray(expansion.matrix_rows(face) @ states).reshape(*face.shape, -1)
        largest = max(largest, float(np.linalg.norm(moved, axis=1).max()))
    return largest


def summary_document(result) -> dict:
    model = result.model
    records = result.run.records
    gaps = np.array([r.flow.area_min_m2 for r in records]) / model.params.flow.depth_m
    stats = result.run.stats
    max_disp = max_face_displacement_m(result)
    warnings = run_warnings(result, max_disp)
    outside = validity_reasons(result, max_disp)
    finite_strain = model.params.material == "neo_hookean"
    newton = {}
    if finite_strain:
        steps = max(1, stats.accepted + stats.rejected)
        newton = {"newton_iterations": int(stats.newton_iterations),
                  "newton_iterations_per_step": round(stats.newton_iterations / steps, 3),
                  "jacobian_factorizations": int(stats.jacobians),
                  "max_volume_change": max_volume_change(result)}
    ring = {}
    if model.geometry.kind == "ring":
        cavity = np.array([r.cavity_pressure_pa for r in records])
        ring = {"body": "ring", "water": model.params.cavity,
                "cavity_pressure_at_rest_pa": float(cavity[0]),
                "cavity_pressure_max_pa": float(cavity.max()),
                "cavity_pressure_min_pa": float(cavity.min()),
                "rest_lowest_point_drop_m": float(-model.initial_dofs[
                    model.face_dofs[model.tip_vertex, 1]]),
                "wall_height_m": float(model.wall.points[0, 1])}
    return {
        "case": result.case.config["name"], "version": __version__, **ring,
        "status": "stopped" if stats.stopped else "outside_validity" if outside else "completed",
        "validity": "outside" if outside else "within", "validity_reasons": outside,
        "classification": result.classification,
        **result.measures,
        "initial_min_gap_m": float(gaps[0]), "min_gap_m": float(gaps.min()),
        "t_min_gap_s": float(records[int(np.argmin(gaps))].t_s),
        "contact_ever": bool(any(r.contact for r in records)),
        "wall_time_s": float(result.run.wall_time_s),
        "build_time_s": float(result.run.build_time_s),
        "fe_unknowns": int(model.body.n_dofs),
        "material": model.params.material,
        **_reduction_summary(result.run.reduced),
        **newton,
        "steps_accepted": stats.accepted, "steps_rejected": stats.rejected,
        "smallest_step_s": float(stats.smallest_step_s),
        "max_face_displacement_m": max_disp,
        "warnings": warnings,
        "parameters": result.case.config,
    }


def _reduction_summary(system) -> dict:
    if system is None:
        return {"reduction": "none", "solver_unknowns": None}
    return {"reduction": "craig_bampton", "solver_unknowns": int(system.size),
            "reduction_boundary_unknowns": int(system.n_boundary),
            "reduction_modes_hz": [round(float(f), 3) for f in system.mode_frequencies_hz],
            "reduction_cutoff_hz": system.cutoff_hz,
            "reduction_first_dropped_hz": system.first_dropped_hz,
            "reduction_from_cache": bool(system.from_cache)}


#: The body's point data in a run's VTU: the solid's displacement and the tissue's own
#: (mixed-form) pressure p = -lambda div u, which is not the airway's.
TISSUE_PRESSURE_FIELD = "tissue_pressure_pa"
#: Point data of the airway face's VTU: the flow's pressure p(x) on the face (p2 past
#: separation) and the net load the face carries (p(x) - p_other, what the coupling applies).
AIRWAY_PRESSURE_FIELD = "airway_pressure_pa"
NET_LOAD_FIELD = "face_net_load_pa"


def face_mesh(result, record):
    """The deformed airway face of ``record`` as a polyline (meshio): the flow's pressure and
    the net load at each face vertex."""
    import meshio

    model, flow = result.model, record.flow
    face = model.face_position(record.dofs)
    points = np.column_stack([face, np.zeros(len(face))])
    lines = np.column_stack([np.arange(len(face) - 1), np.arange(1, len(face))])
    p_air = np.asarray(flow.pressure_at(face[:, 0]), float)
    net = p_air - model.fluid.other_faces_pressure(flow.dp_pa)
    if flow.x_sep_m is not None and not model.fluid.load_past_separation:
        net = np.where(flow.past_separation(face[:, 0]), 0.0, net)
    return meshio.Mesh(points, [("line", lines)],
                       point_data={AIRWAY_PRESSURE_FIELD: p_air, NET_LOAD_FIELD: net})


def write_velum_series(result, folder: Path) -> None:
    """One VTU per output time of the body (displacement, the tissue's pressure) and one of
    its airway face (the airway's pressure, the net load), and a PVD collection of both parts
    for ParaView, named after the body (``velum``, ``ring``)."""
    from reduced_model.fem import Solution

    folder.mkdir()
    entries = []
    kind = result.model.geometry.kind
    times = set(np.round(result.output_times, 12))
    for k, r in enumerate(rec for rec in result.run.records if round(rec.t_s, 12) in times):
        name, face_name = f"{kind}_{k:04d}.vtu", f"airway_face_{k:04d}.vtu"
        mesh = Solution(result.model.body, r.dofs).to_meshio()
        mesh.point_data[TISSUE_PRESSURE_FIELD] = mesh.point_data.pop("pressure")
        mesh.write(folder / name)
        face_mesh(result, r).write(folder / face_name)
        entries.append(f'    <DataSet timestep="{r.t_s:.9g}" part="0" file="{name}"/>')
        entries.append(f'    <DataSet timestep="{r.t_s:.9g}" part="1" file="{face_name}"/>')
    (folder / f"{kind}.pvd").write_text(
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
        + "\n".join(entries) + "\n  </Collection>\n</VTKFile>\n")


#: Fixed margins of flow.png (figure fractions; constrained layout would draw it twice): room
#: for the twin axis's label between the panels and for the legend below them.
FLOW_MARGINS = dict(left=0.075, right=0.985, bottom=0.24, top=0.87, wspace=0.38)
#: At most this many snapshot panels (the paper's Figure 4 shows six); more output times are
#: thinned evenly, the first and the last kept.
MAX_SNAPSHOTS = 12
#: A face vertex closer to the wall than this is drawn as in contact (the exact contact holds
#: active points at zero gap; the closure gap of the flow is 1 um).
CONTACT_DRAW_GAP_M = 2e-6


def snapshot_records(result) -> list:
    """The records of the output times, thinned to MAX_SNAPSHOTS."""
    times = set(np.round(result.output_times, 12))
    shown = [r for r in result.run.records if round(r.t_s, 12) in times]
    if len(shown) <= MAX_SNAPSHOTS:
        return shown
    pick = np.unique(np.round(np.linspace(0, len(shown) - 1, MAX_SNAPSHOTS)).astype(int))
    return [shown[i] for i in pick]


def loop_arrows(ax, x, y, count: int = 4, color="b") -> None:
    """Arrows along a curve in the direction of its points (a loop's sense of travel)."""
    n = len(x)
    if n < 3:
        return
    for fraction in np.linspace(0.15, 0.85, count):
        i = int(fraction * (n - 2))
        j = min(i + max(1, n // 50), n - 1)
        if (x[j], y[j]) != (x[i], y[i]):
            ax.annotate("", xy=(x[j], y[j]), xytext=(x[i], y[i]),
                        arrowprops=dict(arrowstyle="-|>", color=color, lw=1.2,
                                        mutation_scale=12))


def write_figures(result, folder: Path) -> None:
    """snapshots.png (the body at the output times, one panel each: its rest outline, the wall,
    the face's contact with it and the separation point) and flow.png (flow and dp against
    time; flow against dp, arrows giving the breath's sense)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir()
    _draw_snapshots(result, folder / "snapshots.png", plt)
    _draw_flow(result, folder / "flow.png", plt)


def _draw_snapshots(result, path: Path, plt) -> None:
    """The body at the output times, one panel each (see :func:`write_figures`)."""
    from matplotlib.lines import Line2D

    model = result.model
    body = model.body
    kind = model.geometry.kind
    loops = [body.outline, *body.holes]
    probes = [body.probe_matrix(body.displacement_basis, loop) for loop in loops]
    shown = snapshot_records(result)
    cols = min(4, len(shown))
    rows = int(np.ceil(len(shown) / cols))
    wall = model.wall.points * 1e3
    outline_mm = body.outline * 1e3
    if kind == "ring":
        x_lim = (wall[0, 0] / 2, wall[1, 0] / 2.5)
    else:
        span = np.ptp(outline_mm[:, 0])
        x_lim = (outline_mm[:, 0].min() - 0.05 * span, outline_mm[:, 0].max() + 0.25 * span)
    y_lim = (min(wall[:, 1].min(), outline_mm[:, 1].min()) - 1.0,
             outline_mm[:, 1].max() + 1.0)
    aspect = (y_lim[1] - y_lim[0]) / (x_lim[1] - x_lim[0])
    height = 3.2 * aspect * rows + 0.9 + 0.35 * rows
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, height), squeeze=False,
                             sharex=True, sharey=True)
    # fixed margins (in inches, as fractions of this figure): constrained layout would draw
    # the eleven panels' text once more to find about the same
    fig.subplots_adjust(left=0.6 / (3.2 * cols), right=1 - 0.1 / (3.2 * cols),
                        bottom=0.75 / height, top=1 - 0.5 / height, wspace=0.12,
                        hspace=0.5 / max(1.0, 3.2 * aspect))
    attached = outline_mm[list(model.geometry.attached_edges)]
    for ax, r in zip(axes.ravel(), shown):
        _snapshot_panel(ax, model, r, loops, probes, wall, attached, x_lim, y_lim)
    for ax in axes.ravel()[len(shown):]:
        ax.set_visible(False)
    from matplotlib.ticker import MaxNLocator

    axes[0, 0].xaxis.set_major_locator(MaxNLocator(4))  # shared by every panel; fewer tick
    axes[0, 0].yaxis.set_major_locator(MaxNLocator(3))  # objects are most of the drawing time
    for c in range(cols):  # the lowest panel shown in each column carries the x axis
        lowest = axes[(len(shown) - 1 - c) // cols, c]
        lowest.xaxis.set_tick_params(labelbottom=True)
        lowest.set_xlabel("x along the airway (mm)", fontsize=8)
    for ax in axes[:, 0]:
        ax.set_ylabel("y (mm)", fontsize=8)
    handles = [Line2D([], [], color="0.75", lw=0.8, label="at rest"),
               Line2D([], [], color="tab:blue", lw=1.3, label=kind),
               Line2D([], [], color="k", lw=2.0,
                      label="pharyngeal wall" if kind == "velum" else "rigid wall"),
               Line2D([], [], ls="", marker="s", color="tab:red", ms=3, label="attachment"),
               Line2D([], [], ls="", marker="o", color="tab:orange", ms=3, label="contact"),
               Line2D([], [], ls="", marker="v", color="tab:green", ms=6,
                      label="separation point")]
    fig.legend(handles=handles, loc="lower center", ncol=6, fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"{result.case.config['name']}: {kind} at the output times "
                 f"({result.classification})", fontsize=10, y=1 - 0.12 / height)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _snapshot_panel(ax, model, r, loops, probes, wall, attached, x_lim, y_lim) -> None:
    """One output time ``r``: the rest and deformed outlines, the wall, the attachment, the
    face's contact and the separation point."""
    body = model.body
    for k, (loop, probe) in enumerate(zip(loops, probes)):
        rest = np.vstack([loop, loop[:1]]) * 1e3
        ax.plot(rest[:, 0], rest[:, 1], color="0.75", lw=0.8)
        u = (probe @ r.dofs[: body.n_u]).reshape(2, -1).T
        closed = np.vstack([loop + u, loop[:1] + u[:1]]) * 1e3
        ax.plot(closed[:, 0], closed[:, 1], color="tab:blue", lw=1.3 if k == 0 else 0.7)
    ax.plot(wall[:, 0], wall[:, 1], "k-", lw=2.0)
    ax.plot(attached[:, 0], attached[:, 1], "s", color="tab:red", ms=3)
    face = model.face_position(r.dofs)
    gap, _ = model.wall.gap_and_slope(face)
    touching = face[gap <= CONTACT_DRAW_GAP_M] * 1e3
    if len(touching):
        ax.plot(touching[:, 0], touching[:, 1], "o", color="tab:orange", ms=3)
    if r.flow.x_sep_m is not None and not r.flow.closed:
        x_sep = r.flow.x_sep_m
        y_sep = float(np.interp(x_sep, *face[np.argsort(face[:, 0])].T))
        ax.plot([x_sep * 1e3], [y_sep * 1e3], "v", color="tab:green", ms=6)
    ax.set_title(f"t = {r.t_s * 1e3:.0f} ms, Δp = {r.dp_pa:.0f} Pa"
                 + (", closed" if r.flow.closed else ""), fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(*x_lim)
    ax.set_ylim(*y_lim)
    ax.tick_params(labelsize=7)


def _draw_flow(result, path: Path, plt) -> None:
    """Flow and dp against time; flow against dp (see :func:`write_figures`)."""
    records = result.run.records
    kind = result.model.geometry.kind
    t = np.array([r.t_s for r in records])
    dp = np.array([r.dp_pa for r in records])
    q = np.array([r.flow.flow_m3s for r in records]) * 1e3
    qr = np.array([r.rigid_flow_m3s for r in records]) * 1e3
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4.2))
    fig.subplots_adjust(**FLOW_MARGINS)
    a1.plot(t, q, "b-", label=f"Φ, deforming {kind}")
    a1.plot(t, qr, "b:", label="Φ, rigid (undeformed) airway")
    a1.set_xlabel("t (s)")
    a1.set_ylabel("flow Φ (L/s)", color="b")
    a1b = a1.twinx()
    a1b.plot(t, dp, "r-", lw=0.8, label="Δp (right axis)")
    a1b.set_ylabel("Δp (Pa)", color="r")
    a2.plot(dp, q, "b-")
    a2.plot(dp, qr, "b:")
    loop_arrows(a2, dp, q)
    a2.set_xlabel("Δp (Pa)")
    a2.set_ylabel("flow Φ (L/s)")
    a2.set_title("flow against effort (arrows: time)", fontsize=9)
    handles = a1.get_lines() + a1b.get_lines()
    fig.legend(handles=handles, labels=[h.get_label() for h in handles],
               loc="lower center", ncol=3, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"{result.case.config['name']}: {result.classification}, "
                 f"NED {result.measures['negative_effort_dependence'] or 0:.2f}, "
                 f"airflow left {result.measures['volume_ratio'] or 0:.2f}", fontsize=10)
    fig.savefig(path, dpi=130)
    plt.close(fig)


def write_run(result, out: Path, figures: bool = True) -> Path:
    """Write every output of a run into ``out`` (replaced as a whole). The calibrated flow
    model's range warnings of the outputs' re-evaluations are the run's, already in its
    summary's warnings, and are not repeated."""
    with staged_directory(out) as stage, warnings_module.catch_warnings():
        warnings_module.simplefilter("ignore", FlowModelRangeWarning)
        rows = timeseries_rows(result)
        with open(stage / "timeseries.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=TIMESERIES_COLUMNS)
            writer.writeheader()
            writer.writerows(rows)
        shapes = stage / "shapes"
        shapes.mkdir()
        times = set(np.round(result.output_times, 12))
        k = 0
        for r in result.run.records:
            if round(r.t_s, 12) in times:
                write_channel(channel_of_record(result, r),
                              shapes / f"shape_{k:04d}_t{r.t_s:.4f}.yaml")
                k += 1
        write_velum_series(result, stage / result.model.geometry.kind)
        if figures:
            write_figures(result, stage / "figures")
        (stage / "summary.json").write_text(json.dumps(summary_document(result), indent=2))
    return resolved_destination(out)
