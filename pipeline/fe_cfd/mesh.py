"""The finite-element mesh of a channel: the OpenFOAM reference's structured blocks
(:func:`pipeline.mesh.structured_blocks`: the same walls, extensions, grading toward both
walls and the throat, and levels of ratio 2) with half their cells in each direction, meshed
in two dimensions by gmsh, each quadrilateral cut into two triangles, the boundary named as
the OpenFOAM patches are. A quadratic element spans two of the reference's cells each way, so
the P2 velocity's nodes sit about where the reference's cell vertices do at the same level:
the two codes resolve the flow on about the same points.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import gmsh
import numpy as np
from skfem import MeshTri

from channel_format import Channel
from pipeline.blocks import Column, Row, SmoothWall
from pipeline.mesh import column_surfaces, structured_blocks
from pipeline.settings import MeshSettings
from reduced_model.fem.mesh import gmsh_session

BOUNDARIES = ("inlet", "outlet", "lowerWall", "upperWall")


@dataclass
class ChannelMesh:
    """A channel's triangles in metres, its boundaries named (facet indices)."""

    mesh: MeshTri
    level: str
    cells: int  # triangles
    lower: np.ndarray  # the walls with their extensions, inlet to outlet
    upper: np.ndarray


def coarsened(column: Column) -> Column:
    """A column with half its cells each way: along x every other cell edge (the last one
    kept), across each row half its cells (rounded up) graded by the square of its ratio."""
    if column.x_split >= 2:
        x_nodes, x_split = column.x_nodes, column.x_split // 2
    else:
        x_nodes, x_split = column.x_nodes[::2], 1
        if x_nodes[-1] != column.x_nodes[-1]:
            x_nodes = np.append(x_nodes, column.x_nodes[-1])
    rows = [Row(max(1, math.ceil(r.cells / 2)), r.ratio**2) for r in column.rows]
    return Column(column.x0, column.x1, x_nodes, list(column.etas), rows,
                  list(column.face_rows), x_split)


def channel_mesh(channel: Channel, level: str, settings: MeshSettings) -> ChannelMesh:
    """The triangles of ``channel`` at ``level`` (module docstring). Raises
    :class:`pipeline.blocks.NotBlockable` where the walls cannot be blocked."""
    lower, upper, _, _, columns = structured_blocks(channel, level, settings)
    columns = [coarsened(c) for c in columns]
    with gmsh_session():
        gmsh.model.add(channel.name)
        _, roles = column_surfaces(gmsh.model.geo, columns, SmoothWall(lower),
                                   SmoothWall(upper))
        gmsh.model.geo.synchronize()
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        index = {int(t): i for i, t in enumerate(tags)}
        points = np.asarray(coords).reshape(-1, 3)[:, :2].T
        quads = []
        for kind, _, nodes in zip(*gmsh.model.mesh.getElements(2)):
            if kind != 3:
                raise ValueError(f"{channel.name}: the blocks gave gmsh element type {kind}, "
                                 "not quadrilaterals")
            quads.append(np.asarray(nodes, dtype=np.int64).reshape(-1, 4))
        quads = np.vectorize(index.get)(np.concatenate(quads))
        edges = {name: [] for name in BOUNDARIES}
        for curve, role in roles.items():
            for kind, _, nodes in zip(*gmsh.model.mesh.getElements(1, curve)):
                edges[role].append(np.vectorize(index.get)(
                    np.asarray(nodes, dtype=np.int64).reshape(-1, 2)))
    used = np.unique(quads)
    renumber = -np.ones(points.shape[1], dtype=np.int64)
    renumber[used] = np.arange(len(used))
    quads = renumber[quads]
    triangles = np.vstack([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]).T
    mesh = MeshTri(points[:, used], triangles)
    facet_of = {tuple(sorted(pair)): k for k, pair in enumerate(mesh.facets.T)}
    boundaries = {name: np.array(sorted(facet_of[tuple(sorted(renumber[pair]))]
                                        for chunk in chunks for pair in chunk), dtype=np.int64)
                  for name, chunks in edges.items()}
    return ChannelMesh(mesh=mesh.with_boundaries(boundaries), level=level,
                       cells=int(triangles.shape[1]), lower=lower, upper=upper)
