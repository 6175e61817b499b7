"""gmsh meshes of a channel with straight inlet and outlet extensions, one cell thick.

Quad-dominant (Frontal-Delaunay for quads, recombined), graded to the walls and to the throat by
distance-threshold size fields, extruded one layer in z over the channel's depth (OpenFOAM's 2D),
written as ASCII MSH 2.2 for gmshToFoam. Every size scales by 1/2 from one level to the next, in
the whole domain, so grid convergence can be measured (Celik et al. 2008).
"""

from __future__ import annotations

import os
from pathlib import Path

import gmsh
import numpy as np

from channel_format import Channel
from pipeline.blocks import (NotBlockable, SmoothWall, block_channel, graded_sizes, refine,
                             vertical_pieces, wall_y)
from pipeline.settings import MeshSettings
from reduced_model.fem.mesh import gmsh_session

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


#: Memory of a 2D run per cell and its fixed part, the larger of gmsh's (in the mesh rule's
#: process) and OpenFOAM's (gmshToFoam, simpleFoam): measured on this project's meshes of
#: the cosine bump at levels medium and fine (24k and 98k cells), gmsh 0.8 kB a cell,
#: gmshToFoam 1.0 kB and laminar simpleFoam 1.2 kB over about 115 MB; 2 kB leaves room for
#: kOmegaSST's two fields and a decomposed run's halo.
MEMORY_PER_CELL_MB = 2.0e-3
MEMORY_BASE_MB = 150.0


class MeshTooLarge(ValueError):
    """A mesh whose run would not fit in the memory allowed."""


def estimated_cells(channel: Channel, level: str, settings: MeshSettings) -> tuple[int, str]:
    """The mesh's cell count before gmsh builds it, and how it was found: exact for the
    structured mesh (its columns × rows); for the unstructured fallback the integral of
    1/size² over the domain of the size fields (far size everywhere, the linear ramp from the
    wall size over the wall band, the throat's box), within about a factor 2 (recombination)."""
    if settings.structured:
        try:
            *_, columns = structured_blocks(channel, level, settings)
            return int(sum(c.cells * sum(r.cells for r in c.rows) for c in columns)), "exact"
        except NotBlockable:
            pass
    outline, patches = domain_outline(channel, settings)
    sizes = cell_sizes(channel, settings, level)
    area = _polygon_area(outline)
    edges = np.linalg.norm(np.diff(np.vstack([outline, outline[:1]]), axis=0), axis=1)
    wall_length = float(sum(e for e, p in zip(edges, patches) if p.endswith("Wall")))
    band = 0.5 * max(channel.inlet_height_m, channel.outlet_height_m)
    half = settings.throat_zone_gaps * channel.min_gap_m
    throat_area = 4 * half * channel.min_gap_m * 2
    cells = (area / sizes["far"] ** 2 + wall_length * band / (sizes["wall"] * sizes["far"])
             + throat_area / sizes["throat"] ** 2)
    return int(cells), "estimated"


def memory_limit_mb(settings: MeshSettings) -> tuple[float, str]:
    """The memory a channel's run may use: ``mesh.max_memory_mb`` when set, else this
    machine's physical memory."""
    if settings.max_memory_mb is not None:
        return float(settings.max_memory_mb), "mesh.max_memory_mb"
    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    return float(total), "this machine's memory"


def run_memory_mb(cells: int) -> float:
    """The memory a run of ``cells`` cells needs: :data:`MEMORY_BASE_MB` and
    :data:`MEMORY_PER_CELL_MB` a cell."""
    return MEMORY_BASE_MB + MEMORY_PER_CELL_MB * cells


def refuse_beyond_memory(cells: int, settings: MeshSettings, what: str, advice: str) -> dict:
    """Refuse (:class:`MeshTooLarge`: ``what`` with its figures, then ``advice``) a mesh of
    ``cells`` whose run would need more than :func:`memory_limit_mb`; else the estimate."""
    need_mb = run_memory_mb(cells)
    limit_mb, source = memory_limit_mb(settings)
    if need_mb > limit_mb:
        raise MeshTooLarge(
            f"{what} and its run need about {need_mb / 1024:.1f} GB, more than the "
            f"{limit_mb / 1024:.1f} GB of {source}; {advice}")
    return {"estimated_cells": cells, "estimated_memory_mb": round(need_mb, 1)}


def check_memory(channel: Channel, level: str, settings: MeshSettings) -> dict:
    """Refuse (:class:`MeshTooLarge`, naming the figures) a mesh whose run would need more
    memory than :func:`memory_limit_mb`; else the estimate, for the mesh's info."""
    cells, how = estimated_cells(channel, level, settings)
    return refuse_beyond_memory(
        cells, settings, f"channel {channel.name!r} at level {level}: the mesh would have "
        f"about {cells:,} cells ({how})", "coarsen the mesh (mesh.cells_across_throat, "
        "mesh.cells_along_gap, a coarser level) or check the channel's scales")


def mesh_channel(channel: Channel, level: str, out_msh: Path, settings: MeshSettings) -> dict:
    """Write the mesh of ``channel`` at ``level`` to ``out_msh``: structured where the walls
    can be blocked (:mod:`pipeline.blocks`), else (or with ``settings.structured`` off)
    unstructured, and the returned info says which and why."""
    if level not in LEVELS:
        raise ValueError(f"level must be one of {list(LEVELS)}, got {level!r}")
    estimate = check_memory(channel, level, settings)
    reason = "structured meshing switched off in the settings"
    if settings.structured:
        try:
            return {**structured_mesh(channel, level, out_msh, settings), **estimate}
        except NotBlockable as exc:
            reason = str(exc)
    info = unstructured_mesh(channel, level, out_msh, settings)
    return {**info, "mesh_kind": "unstructured", "fallback_reason": reason, **estimate}


def domain_walls(channel: Channel, settings: MeshSettings) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper walls with the straight inlet and outlet extensions, inlet to outlet."""
    outline, patches = domain_outline(channel, settings)
    n_lower = patches.count("lowerWall") + 1
    return outline[:n_lower], outline[n_lower:][::-1]


def gap_doubling_cuts(lower: np.ndarray, upper: np.ndarray, x_from: float, x_throat: float,
                      min_gap: float, cap_gaps: float | None) -> list[float]:
    """Cuts upstream of the throat at the wall vertices where the gap, walked back from the
    throat, first reaches 2, 4, 8, ... minimum gaps (below ``cap_gaps`` of them, none past
    ``x_from``): sized by their own gap, the columns between them follow the local gap within
    about a factor 2."""
    xs = np.unique(np.concatenate([lower[:, 0], upper[:, 0], [x_from, x_throat]]))
    xs = xs[(xs >= x_from) & (xs <= x_throat)][::-1]
    gaps = np.array([wall_y(upper, x, "left") - wall_y(lower, x, "left") for x in xs])
    cuts, target = [], 2.0 * min_gap
    for k in range(1, len(xs)):
        while gaps[k] >= target and (cap_gaps is None or target < cap_gaps * min_gap):
            if xs[k] > x_from:
                cuts.append(float(xs[k]))
            target *= 2.0
    return cuts


def structured_blocks(channel: Channel, level: str, settings: MeshSettings):
    """The structured mesh's walls, x-cuts, sizes at the cuts and columns at ``level``
    (:func:`pipeline.blocks.block_channel`, refined): everything but gmsh. Raises
    :class:`NotBlockable` where the walls cannot be blocked."""
    lower, upper = domain_walls(channel, settings)
    x_start, x_end = float(lower[0, 0]), float(lower[-1, 0])
    steps = [x for x, _, _ in vertical_pieces(lower) + vertical_pieces(upper)]
    x_separated = channel.x_throat_m + settings.separated_zone_gaps * channel.min_gap_m
    cuts = sorted({x_start, channel.x_inlet, channel.x_outlet, x_end, channel.x_throat_m, *steps,
                   *gap_doubling_cuts(lower, upper, channel.x_inlet, channel.x_throat_m,
                                      channel.min_gap_m, settings.upstream_cap_min_gaps)}
                  | ({x_separated} if x_separated < x_end else set()))
    keep = [cuts[0]]
    for x in cuts[1:]:
        if x - keep[-1] > 1e-6 * (x_end - x_start):
            keep.append(x)
    cuts = keep

    def gap(x, side):
        return wall_y(upper, x, side) - wall_y(lower, x, side)

    breaks = np.unique(np.concatenate([lower[:, 0], upper[:, 0]]))
    sizes = []
    for k, x in enumerate(cuts):
        local = min(gap(x, "left") if k > 0 else gap(x, "right"),
                    gap(x, "right") if k < len(cuts) - 1 else gap(x, "left"))
        if k == 0:
            sizes.append(settings.inlet_end_size_gaps * local)
        elif k == len(cuts) - 1 or x > x_separated + 1e-12:
            sizes.append(settings.outlet_end_size_gaps * local)
        else:  # from the throat on no coarser than twice the throat (the jet, the separated
            # region), upstream as the settings say, nor than a few times the wall's own
            # vertex spacing next to the cut
            spacing = breaks[np.abs(breaks - x) > 1e-12 * (x_end - x_start)]
            near = np.min(np.abs(spacing - x)) if spacing.size else np.inf
            cap_gaps = 2.0 if x >= channel.x_throat_m else settings.upstream_cap_min_gaps
            scale = local if cap_gaps is None else min(local, cap_gaps * channel.min_gap_m)
            sizes.append(min(scale / settings.cells_along_gap, 3.0 * near))
    sizes = graded_sizes(cuts, sizes, settings.max_growth_along)
    columns = refine(block_channel(lower, upper, cuts, sizes, settings.first_cell_fraction,
                                   settings.max_growth), LEVELS[level])
    return lower, upper, cuts, sizes, columns


def structured_mesh(channel: Channel, level: str, out_msh: Path, settings: MeshSettings,
                    z_nodes_m: np.ndarray | None = None,
                    depth_patches: tuple[str, str] = ("frontAndBack", "frontAndBack")) -> dict:
    """Mapped quadrilaterals: the columns and rows of :func:`structured_blocks`, one gmsh
    transfinite surface each, extruded one cell thick (OpenFOAM's 2D), or with ``z_nodes_m``
    (0 first, increasing) through those layers of hexahedra, the surfaces at its first and
    last node named ``depth_patches``. The walls between mesh nodes are the smooth walls
    through the channel file's vertices (:class:`SmoothWall`); every node of a finer level
    lies on them too, so the levels share one geometry."""
    lower, upper, cuts, sizes, columns = structured_blocks(channel, level, settings)
    x_start, x_end = float(lower[0, 0]), float(lower[-1, 0])
    with gmsh_session():
        gmsh.model.add(channel.name)
        surfaces, roles = column_surfaces(gmsh.model.geo, columns, SmoothWall(lower),
                                           SmoothWall(upper))
        z_nodes = (np.array([0.0, channel.depth_m]) if z_nodes_m is None
                   else np.asarray(z_nodes_m, float))
        _extrude_and_name(gmsh.model.geo, surfaces, roles, z_nodes, depth_patches)
        gmsh.option.setNumber("Mesh.MshFileVersion", 2.2)
        gmsh.option.setNumber("Mesh.Binary", 0)
        gmsh.model.mesh.generate(3)
        types, tags, _ = gmsh.model.mesh.getElements(3)
        cells = int(sum(len(t) for t in tags))
        inlet_y = _inlet_nodes_y(roles)
        out_msh.parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(out_msh))
    outline, _ = domain_outline(channel, settings)
    area = _polygon_area(outline)
    first = settings.first_cell_fraction / 2 ** LEVELS[level]
    return {"level": level, "cells": cells, "mesh_kind": "structured", "fallback_reason": "",
            "sizes_m": {"throat_first_cell": first * channel.min_gap_m,
                        "throat_along": min(sizes[1:-1]) / 2 ** LEVELS[level]},
            "blocks": sum(len(c.rows) for c in columns),
            "cells_x": int(sum(c.cells for c in columns)),
            "representative_size_m": float(np.sqrt(area / cells)),
            "domain_x_m": [x_start, x_end], "inlet_nodes_y_m": inlet_y.tolist()}


def column_surfaces(geo, columns, smooth_lower, smooth_upper
                     ) -> tuple[list[tuple[int, list[int]]], dict[int, str]]:
    """One transfinite, recombined surface per row of every column (its tag and its boundary
    curves), and the patch of each boundary curve (lowerWall, upperWall, inlet, outlet)."""
    point_tags: dict[tuple, int] = {}
    line_tags: dict[tuple, int] = {}

    def point(x, y):
        key = (round(float(x), 13), round(float(y), 13))
        if key not in point_tags:
            point_tags[key] = geo.addPoint(float(x), float(y), 0.0)
        return point_tags[key]

    def line(a, b):
        if (a, b) not in line_tags:
            line_tags[(a, b)] = geo.addLine(a, b)
        return line_tags[(a, b)]

    roles: dict[int, str] = {}
    surfaces = []
    for c_index, col in enumerate(columns):
        xs = np.concatenate([a + (b - a) * np.arange(col.x_split) / col.x_split
                             for a, b in zip(col.x_nodes[:-1], col.x_nodes[1:])]
                            + [col.x_nodes[-1:]])
        lo = np.array([smooth_lower(x, "right" if x == col.x0 else "left") for x in xs])
        hi = np.array([smooth_upper(x, "right" if x == col.x0 else "left") for x in xs])
        divisions = []
        for k, eta in enumerate(col.etas):
            ys = lo + eta * (hi - lo)
            tags = [point(x, y) for x, y in zip(xs, ys)]
            segments = [line(a, b) for a, b in zip(tags[:-1], tags[1:])]
            for segment in segments:
                geo.mesh.setTransfiniteCurve(segment, 2)
                if k == 0:
                    roles[segment] = "lowerWall"
                elif k == len(col.etas) - 1:
                    roles[segment] = "upperWall"
            divisions.append((tags, segments))
        for r, row in enumerate(col.rows):
            (b_tags, bottom), (t_tags, top) = divisions[r], divisions[r + 1]
            left = line(b_tags[0], t_tags[0])
            right = line(b_tags[-1], t_tags[-1])
            for side in (left, right):
                geo.mesh.setTransfiniteCurve(side, row.cells + 1, "Progression", row.ratio)
            if c_index == 0:
                roles[left] = "inlet"
            elif r in col.face_rows:
                roles[left] = "lowerWall" if r < len(col.rows) // 2 else "upperWall"
            if c_index == len(columns) - 1:
                roles[right] = "outlet"
            boundary = [*bottom, right, *[-t for t in reversed(top)], -left]
            loop = geo.addCurveLoop(boundary)
            surface = geo.addPlaneSurface([loop])
            geo.mesh.setTransfiniteSurface(surface, cornerTags=[
                b_tags[0], b_tags[-1], t_tags[-1], t_tags[0]])
            geo.mesh.setRecombine(2, surface)
            surfaces.append((surface, [abs(c) for c in boundary]))
    return surfaces, roles


def _extrude_and_name(geo, surfaces, roles: dict[int, str], z_nodes_m: np.ndarray,
                      depth_patches: tuple[str, str]) -> None:
    """The surfaces extruded over the layers between ``z_nodes_m`` (one cell: OpenFOAM's
    2D), the patches and the volume named: the walls, inlet and outlet from ``roles``, the
    surfaces at the first and last z node ``depth_patches``."""
    extruded_laterals: dict[int, int] = {}
    volumes, tops = [], []
    depth_m = float(z_nodes_m[-1] - z_nodes_m[0])
    layers = len(z_nodes_m) - 1
    heights = ((np.asarray(z_nodes_m[1:]) - z_nodes_m[0]) / depth_m).tolist()
    heights[-1] = 1.0
    out = geo.extrude([(2, surface) for surface, _ in surfaces], 0, 0, depth_m,
                      numElements=[1] * layers, heights=heights if layers > 1 else [],
                      recombine=True)
    start = 0
    for surface, curves in surfaces:
        # top, volume, then one lateral per boundary curve, in the loop's order
        chunk = out[start: start + 2 + len(curves)]
        start += 2 + len(curves)
        tops.append(chunk[0][1])
        volumes.append(chunk[1][1])
        for curve, lateral in zip(curves, chunk[2:]):
            extruded_laterals.setdefault(curve, lateral[1])
    geo.synchronize()
    by_patch: dict[str, list[int]] = {p: [] for p in PATCHES[:-1]}
    for curve, patch in roles.items():
        by_patch[patch].append(extruded_laterals[curve])
    front, back = depth_patches
    by_patch.setdefault(front, []).extend(s for s, _ in surfaces)
    by_patch.setdefault(back, []).extend(tops)
    for name, tags in by_patch.items():
        gmsh.model.addPhysicalGroup(2, sorted(set(tags)), name=name)
    gmsh.model.addPhysicalGroup(3, volumes, name="fluid")


def _inlet_nodes_y(roles: dict[int, str]) -> np.ndarray:
    """The y of the mesh's nodes on the inlet, bottom to top."""
    inlet_curves = [c for c, p in roles.items() if p == "inlet"]
    ys = []
    for curve in inlet_curves:
        _, coords, _ = gmsh.model.mesh.getNodes(1, curve, includeBoundary=True)
        ys.append(np.asarray(coords).reshape(-1, 3)[:, 1])
    return np.unique(np.round(np.concatenate(ys), 13))


def unstructured_mesh(channel: Channel, level: str, out_msh: Path,
                      settings: MeshSettings) -> dict:
    """Frontal-Delaunay quads refined to the walls and the throat (the fallback)."""
    outline, patches = domain_outline(channel, settings)
    sizes = cell_sizes(channel, settings, level)
    n = len(outline)
    with gmsh_session():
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
    area = _polygon_area(outline)
    return {"level": level, "cells": cells, "sizes_m": sizes,
            "representative_size_m": float(np.sqrt(area / cells)),
            "domain_x_m": [float(outline[:, 0].min()), float(outline[:, 0].max())],
            "inlet_nodes_y_m": inlet_y.tolist()}


def _polygon_area(points: np.ndarray) -> float:
    x, y = points.T
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))
