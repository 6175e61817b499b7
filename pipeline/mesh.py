"""gmsh meshes of a channel with straight inlet and outlet extensions, one cell thick.

Quad-dominant (Frontal-Delaunay for quads, recombined), graded to the walls and to the throat by
distance-threshold size fields, extruded one layer in z over the channel's depth (OpenFOAM's 2D),
written as ASCII MSH 2.2 for gmshToFoam. Every size scales by 1/2 from one level to the next, in
the whole domain, so grid convergence can be measured (Celik et al. 2008).
"""

from __future__ import annotations

from pathlib import Path

import gmsh
import numpy as np

from channel_format import Channel
from pipeline.settings import MeshSettings

LEVELS = {"small": 0, "medium": 1, "fine": 2}
PATCHES = ("inlet", "outlet", "lowerWall", "upperWall", "frontAndBack")


def domain_outline(channel: Channel, settings: MeshSettings) -> tuple[np.ndarray, list[str]]:
    """Counter-clockwise polygon of the fluid (lower wall with extensions, outlet, upper wall
    back, inlet) and the patch of each of its edges."""
    l_in = settings.inlet_extension_heights * channel.inlet_height_m
    l_out = settings.outlet_extension_heights * channel.outlet_height_m
    lower = np.vstack([[channel.lower[0, 0] - l_in, channel.lower[0, 1]], channel.lower,
                       [channel.lower[-1, 0] + l_out, channel.lower[-1, 1]]])
    upper = np.vstack([[channel.upper[0, 0] - l_in, channel.upper[0, 1]], channel.upper,
                       [channel.upper[-1, 0] + l_out, channel.upper[-1, 1]]])
    outline = np.vstack([lower, upper[::-1]])
    patches = (["lowerWall"] * (len(lower) - 1) + ["outlet"] + ["upperWall"] * (len(upper) - 1)
               + ["inlet"])
    return outline, patches


def cell_sizes(channel: Channel, settings: MeshSettings, level: str) -> dict:
    """Target cell sizes (m) at the throat, at the walls and far from both."""
    factor = 0.5 ** LEVELS[level]
    throat = channel.min_gap_m / settings.cells_across_throat * factor
    height = max(channel.inlet_height_m, channel.outlet_height_m)
    far = max(height / settings.cells_across_inlet * factor, throat)
    return {"throat": throat, "far": far, "wall": max(throat, far / settings.wall_refinement)}


def mesh_channel(channel: Channel, level: str, out_msh: Path, settings: MeshSettings) -> dict:
    """Write the mesh of ``channel`` at ``level`` to ``out_msh``; returns sizes and counts."""
    if level not in LEVELS:
        raise ValueError(f"level must be one of {list(LEVELS)}, got {level!r}")
    outline, patches = domain_outline(channel, settings)
    sizes = cell_sizes(channel, settings, level)
    n = len(outline)
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add(channel.name)
        geo = gmsh.model.geo
        pts = [geo.addPoint(float(x), float(y), 0.0) for x, y in outline]
        lines = [geo.addLine(pts[i], pts[(i + 1) % n]) for i in range(n)]
        surface = geo.addPlaneSurface([geo.addCurveLoop(lines)])
        extruded = geo.extrude([(2, surface)], 0, 0, channel.depth_m, numElements=[1],
                               recombine=True)
        geo.synchronize()
        top, volume, laterals = extruded[0], extruded[1], extruded[2:]
        by_patch: dict[str, list[int]] = {p: [] for p in PATCHES}
        for patch, lateral in zip(patches, laterals):
            by_patch[patch].append(lateral[1])
        by_patch["frontAndBack"] = [surface, top[1]]
        for name, tags in by_patch.items():
            gmsh.model.addPhysicalGroup(2, tags, name=name)
        gmsh.model.addPhysicalGroup(3, [volume[1]], name="fluid")

        field = gmsh.model.mesh.field
        walls = [lines[i] for i, p in enumerate(patches) if p.endswith("Wall")]
        d_wall = field.add("Distance")
        field.setNumbers(d_wall, "CurvesList", walls)
        field.setNumber(d_wall, "Sampling", 200)
        t_wall = field.add("Threshold")
        field.setNumber(t_wall, "InField", d_wall)
        field.setNumber(t_wall, "SizeMin", sizes["wall"])
        field.setNumber(t_wall, "SizeMax", sizes["far"])
        field.setNumber(t_wall, "DistMin", 0.0)
        field.setNumber(t_wall, "DistMax", 0.5 * max(channel.inlet_height_m,
                                                    channel.outlet_height_m))
        x_t = channel.x_throat_m
        throat_box = field.add("Box")
        half = settings.throat_zone_gaps * channel.min_gap_m
        field.setNumber(throat_box, "VIn", sizes["throat"])
        field.setNumber(throat_box, "VOut", sizes["far"])
        field.setNumber(throat_box, "XMin", x_t - half)
        field.setNumber(throat_box, "XMax", x_t + 3 * half)
        ys = np.concatenate([channel.lower[:, 1], channel.upper[:, 1]])
        field.setNumber(throat_box, "YMin", float(ys.min()) - 1.0)
        field.setNumber(throat_box, "YMax", float(ys.max()) + 1.0)
        field.setNumber(throat_box, "ZMin", -1.0)
        field.setNumber(throat_box, "ZMax", 1.0 + channel.depth_m)
        field.setNumber(throat_box, "Thickness", 4 * half)
        both = field.add("Min")
        field.setNumbers(both, "FieldsList", [t_wall, throat_box])
        field.setAsBackgroundMesh(both)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.Algorithm", 8)
        gmsh.option.setNumber("Mesh.RecombineAll", 1)
        gmsh.option.setNumber("Mesh.RecombinationAlgorithm", 1)
        gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
        gmsh.option.setNumber("Mesh.Binary", 0)
        gmsh.model.mesh.generate(3)
        types, tags, _ = gmsh.model.mesh.getElements(3)
        cells = int(sum(len(t) for t in tags))
        _, inlet_coords, _ = gmsh.model.mesh.getNodes(1, lines[-1], includeBoundary=True)
        inlet_y = np.sort(np.asarray(inlet_coords).reshape(-1, 3)[:, 1])
        out_msh.parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(out_msh))
    finally:
        gmsh.finalize()
    area = _polygon_area(outline)
    return {"level": level, "cells": cells, "sizes_m": sizes,
            "representative_size_m": float(np.sqrt(area / cells)),
            "domain_x_m": [float(outline[:, 0].min()), float(outline[:, 0].max())],
            "inlet_nodes_y_m": inlet_y.tolist()}


def _polygon_area(points: np.ndarray) -> float:
    x, y = points.T
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))
