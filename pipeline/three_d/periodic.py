"""The fully developed laminar duct of a slot by OpenFOAM: a short length of the 3D mesh's
cross-section (the 2D mesh's rows across the gap, :mod:`.mesh`'s layers across the depth) with
cyclic ends, driven by a uniform pressure gradient, its flow rate and its velocity at
mid-depth against the exact series (:mod:`.duct`).

The cross-section is the one every 3D channel mesh of that gap has at a straight piece: the
rows of :func:`pipeline.blocks.block_channel` (half the gap graded from each wall, first cell
``mesh.first_cell_fraction`` of the gap, ratio at most ``mesh.max_growth``) and the layers of
:func:`pipeline.three_d.mesh.depth_nodes_m`, refined by the same levels. Developed flow does
not vary along the duct, so it is a few cells long.
"""

from __future__ import annotations

import json
import re
import shutil
import time
from pathlib import Path

import numpy as np

from channel_format import channel_from_dict
from pipeline.blocks import geometric_cells
from pipeline.foam.case import patch_type, type_patches
from pipeline.foam.run import run_foam
from pipeline.mesh import LEVELS
from pipeline.settings import MeshSettings, ThreeDSettings
from pipeline.three_d import duct
from pipeline.three_d.mesh import Layers, depth_nodes_m
from reduced_model.fem.mesh import gmsh_session

TEMPLATE = Path(__file__).parent / "templates" / "duct_case.txt"
#: Cells along the duct (the flow does not vary along it) and its length in gaps.
CELLS_ALONG = 2
LENGTH_GAPS = 1.0


def gap_nodes_m(gap_m: float, level: str, mesh: MeshSettings) -> np.ndarray:
    """y of the rows' nodes across the gap: half the gap from each wall, geometric from
    ``first_cell_fraction`` of the gap, as :func:`pipeline.blocks.block_channel` rows them,
    refined to ``level`` (:class:`pipeline.three_d.mesh.Layers`)."""
    n, q = geometric_cells(0.5, mesh.first_cell_fraction, mesh.max_growth)
    half = Layers(((0.5 * gap_m, n, q),)).refined(LEVELS[level]).nodes_m()
    half[-1] = 0.5 * gap_m
    return np.concatenate([half, gap_m - half[::-1][1:]])


def duct_channel(gap_m: float, depth_m: float, nu_m2_s: float, density_kg_m3: float):
    """A straight channel of the duct's gap and depth (the channel format's object, for the
    depth layers of :func:`pipeline.three_d.mesh.depth_nodes_m`)."""
    length = LENGTH_GAPS * gap_m
    return channel_from_dict({
        "name": "duct", "lower": [[0.0, 0.0], [length, 0.0]],
        "upper": [[0.0, gap_m], [length, gap_m]], "depth_m": depth_m,
        "fluid": {"density_kg_m3": density_kg_m3, "kinematic_viscosity_m2_s": nu_m2_s},
        "flow_rate_m3s": 1e-6, "model": "laminar"}, "the developed duct")


def mesh_duct(channel, level: str, out_msh: Path, mesh: MeshSettings,
              three_d: ThreeDSettings, plane: bool = False) -> dict:
    """The duct's hexahedra: a line across the gap through :func:`gap_nodes_m`, extruded
    along the duct in :data:`CELLS_ALONG` cells, then across the depth through the layers;
    with ``plane``, one layer between ``frontAndBack`` patches (OpenFOAM's 2D: the plane
    channel on the same rows)."""
    import gmsh

    length, gap = float(channel.lower[-1, 0]), channel.min_gap_m
    y_nodes = gap_nodes_m(gap, level, mesh)
    z_nodes = (np.array([0.0, channel.depth_m]) if plane
               else depth_nodes_m(channel, level, three_d))
    with gmsh_session():
        gmsh.model.add("duct")
        geo = gmsh.model.geo
        start = geo.addPoint(0.0, 0.0, 0.0)
        across = geo.extrude([(0, start)], 0, gap, 0, numElements=[1] * (len(y_nodes) - 1),
                             heights=(y_nodes[1:] / gap).tolist())
        line = [e for e in across if e[0] == 1][0]
        along = geo.extrude([line], length, 0, 0, numElements=[CELLS_ALONG], recombine=True)
        surface = [e for e in along if e[0] == 2][0]
        depth = float(z_nodes[-1])
        heights = (z_nodes[1:] / depth).tolist()
        heights[-1] = 1.0
        volume = geo.extrude([surface], 0, 0, depth, numElements=[1] * (len(z_nodes) - 1),
                             heights=heights, recombine=True)
        geo.synchronize()
        top = volume[0][1]
        patches: dict[str, list[int]] = {"inlet": [], "outlet": [], "lowerWall": [],
                                          "upperWall": []}
        for dim, tag in volume[2:]:
            x0, y0, _, x1, y1, _ = gmsh.model.getBoundingBox(dim, tag)
            if abs(x1 - x0) < 1e-12 * length:
                patches["inlet" if x0 < 0.5 * length else "outlet"].append(tag)
            elif abs(y1 - y0) < 1e-12 * gap:
                patches["lowerWall" if y0 < 0.5 * gap else "upperWall"].append(tag)
        front, back = (("frontAndBack", "frontAndBack") if plane else
                       ("sideWall", "midPlane" if three_d.half_depth else "sideWall"))
        patches[front] = [surface[1]]
        patches.setdefault(back, []).append(top)
        for name, tags in patches.items():
            gmsh.model.addPhysicalGroup(2, tags, name=name)
        gmsh.model.addPhysicalGroup(3, [volume[1][1]], name="fluid")
        gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
        gmsh.option.setNumber("Mesh.Binary", 0)
        gmsh.model.mesh.generate(3)
        out_msh.parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(out_msh))
    return {"cells": CELLS_ALONG * (len(y_nodes) - 1) * (len(z_nodes) - 1),
            "cells_across_gap": len(y_nodes) - 1, "layers": len(z_nodes) - 1,
            "length_m": length, "y_nodes_m": y_nodes.tolist(), "z_nodes_m": z_nodes.tolist()}


def _write_case(case: Path, context: dict) -> None:
    import jinja2

    env = jinja2.Environment(undefined=jinja2.StrictUndefined, keep_trailing_newline=True)
    chunks = re.split(r"^== (\S+)\n", TEMPLATE.read_text(), flags=re.M)[1:]
    for relative, text in zip(chunks[::2], chunks[1::2]):
        path = case / relative
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(env.from_string(text).render(**context))


def _make_cyclic(case: Path, length_m: float) -> None:
    """gmshToFoam's patches typed: the ends a cyclic pair (translation by the length), the
    rest as every mesh's (:func:`pipeline.foam.case.patch_type`)."""
    def entry(name: str) -> dict:
        if name not in ("inlet", "outlet"):
            return {"type": patch_type(name)}
        sign = 1 if name == "inlet" else -1
        return {"type": "cyclic", "neighbourPatch": "outlet" if name == "inlet" else "inlet",
                "transform": "translational",
                "separationVector": f"({sign * length_m:.15g} 0 0)"}

    type_patches(case, entry)


def run_duct(case: Path, gap_m: float, depth_m: float, level: str, mesh: MeshSettings,
             three_d: ThreeDSettings, gradient_pa_m: float = 1.0, nu_m2_s: float = 1.5e-5,
             density_kg_m3: float = 1.2, max_iterations: int = 2000,
             plane: bool = False) -> dict:
    """Mesh, solve and judge the developed duct of ``gap_m`` x ``depth_m`` at ``level``:
    the flow rate over the whole depth and the velocity at mid-depth against
    :mod:`.duct`'s series; with ``plane``, the 2D run of the same rows (no side walls),
    against the plane channel's flow rate. ``status`` is ``steady`` only if the run settled
    (:func:`settled`) within ``max_iterations``."""
    start = time.perf_counter()
    if case.exists():
        shutil.rmtree(case)
    case.mkdir(parents=True)
    channel = duct_channel(gap_m, depth_m, nu_m2_s, density_kg_m3)
    info = mesh_duct(channel, level, case / "duct.msh", mesh, three_d, plane)
    mu = nu_m2_s * density_kg_m3
    plane_flow = gradient_pa_m * gap_m**3 * depth_m / (12 * mu)
    _write_case(case, {"max_iterations": max_iterations, "window": SETTLED_WINDOW,
                       "stop_tolerance": f"{0.5 * FLOW_SETTLED * plane_flow:.6g}",
                       "nu": f"{nu_m2_s:.10g}", "force": f"{gradient_pa_m / density_kg_m3:.12g}"})
    (case / "case.foam").touch()
    run_foam(["gmshToFoam", "duct.msh"], case, "gmshToFoam")
    _make_cyclic(case, info["length_m"])
    check = run_foam(["checkMesh", "-constant"], case, "checkMesh").read_text(errors="replace")
    log = run_foam(["simpleFoam"], case, "simpleFoam").read_text(errors="replace")
    flow_file = next((case / "postProcessing" / "outletFlow").glob("*/surfaceFieldValue.dat"))
    rows = np.loadtxt(flow_file, comments="#", ndmin=2)
    residual_ux = [float(r) for r in
                   re.findall(r"Solving for Ux, Initial residual = ([^,]+)", log)]
    converged, iterations = settled(rows[:, 1], residual_ux)
    share = 2.0 if three_d.half_depth and not plane else 1.0
    flow = share * float(rows[-1, 1])
    exact = (plane_flow if plane else duct.flow_rate_m3s(gap_m, depth_m, gradient_pa_m, mu))
    profile = ({} if plane else
               mid_depth_profile(case, info, gap_m, depth_m, gradient_pa_m, mu))
    summary = {
        "status": "steady" if converged else "not_converged", "level": level,
        "dimensions": 2 if plane else 3,
        "gap_m": gap_m, "depth_m": depth_m, "aspect_ratio": depth_m / gap_m,
        "gradient_pa_m": gradient_pa_m, "flow_rate_m3s": flow, "exact_flow_rate_m3s": exact,
        "flow_rate_rel_error": flow / exact - 1.0,
        "plane_flow_rate_m3s": plane_flow,
        "iterations": iterations, "ux_residual": residual_ux[-1] if residual_ux else None,
        "mesh_ok": "Mesh OK." in check,
        "failed_checks": re.findall(r"\*\*\*(.*)", check),
        **{k: info[k] for k in ("cells", "cells_across_gap", "layers")}, **profile,
        "wall_time_s": time.perf_counter() - start}
    (case / "summary.json").write_text(json.dumps(summary, indent=2))
    return summary


#: The developed duct has settled when the streamwise momentum's initial residual is below
#: RESIDUAL_UX and the flow rate moved by less than FLOW_SETTLED (relative) over the last
#: SETTLED_WINDOW iterations. Its cross-stream velocities are round-off, so their normalised
#: residuals (and the pressure's) stay near 1e-3 and are not judged.
RESIDUAL_UX = 1e-10
FLOW_SETTLED = 1e-10
SETTLED_WINDOW = 10


def settled(flow_rates: np.ndarray, residual_ux: list[float]) -> tuple[bool, int]:
    """Whether the run has settled (above), and the first iteration from which it has."""
    flows = np.asarray(flow_rates, float)
    for k in range(SETTLED_WINDOW, len(flows) + 1):
        window = flows[k - SETTLED_WINDOW:k]
        if (k - 1 < len(residual_ux) and residual_ux[k - 1] < RESIDUAL_UX
                and np.ptp(window) <= FLOW_SETTLED * abs(window[-1])):
            return True, k
    return False, len(flows)


def mid_depth_profile(case: Path, info: dict, gap_m: float, depth_m: float,
                      gradient_pa_m: float, mu_pa_s: float) -> dict:
    """The velocity of the cells of the layer at mid-depth (the last of the half depth, or
    the middle one of the full depth) against the series at their centres: the largest
    difference over the series' peak."""
    import pyvista as pv

    reader = pv.POpenFOAMReader(str(case / "case.foam"))
    reader.set_active_time_value(reader.time_values[-1])
    internal = reader.read()["internalMesh"]
    centres = np.asarray(internal.cell_centers().points)
    u = np.asarray(internal.cell_data["U"])[:, 0]
    z_nodes = np.asarray(info["z_nodes_m"])
    layer = np.argmin(np.abs(z_nodes[:-1] + 0.5 * np.diff(z_nodes) - 0.5 * depth_m))
    z_mid = z_nodes[layer] + 0.5 * (z_nodes[layer + 1] - z_nodes[layer])
    thickness = z_nodes[layer + 1] - z_nodes[layer]
    pick = ((np.abs(centres[:, 2] - z_mid) < 0.25 * thickness)
            & (centres[:, 0] < info["length_m"] / CELLS_ALONG))
    exact = duct.velocity(centres[pick, 1], centres[pick, 2], gap_m, depth_m, gradient_pa_m,
                          mu_pa_s)
    peak = float(duct.velocity(0.5 * gap_m, 0.5 * depth_m, gap_m, depth_m, gradient_pa_m,
                               mu_pa_s))
    return {"mid_depth_cells": int(pick.sum()), "mid_depth_z_m": float(z_mid),
            "mid_depth_max_rel_error": float(np.max(np.abs(u[pick] - exact)) / peak)}
