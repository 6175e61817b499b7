"""The finite-element mesh of a channel: the OpenFOAM reference's structured blocks
(:func:`pipeline.mesh.structured_blocks`: the same walls, extensions, grading toward both
walls and the throat, and levels of ratio 2), meshed in two dimensions by gmsh, each of its
quadrilaterals cut into two triangles, the boundary named as the OpenFOAM patches are. The
P2 velocity then has a node at every vertex of the reference's cells and between them.
"""

from __future__ import annotations

from dataclasses import dataclass

import gmsh
import numpy as np
from skfem import MeshTri

from channel_format import Channel
from pipeline.blocks import SmoothWall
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


def channel_mesh(channel: Channel, level: str, settings: MeshSettings) -> ChannelMesh:
    """The triangles of ``channel`` at ``level`` (module docstring). Raises
    :class:`pipeline.blocks.NotBlockable` where the walls cannot be blocked."""
    lower, upper, _, _, columns = structured_blocks(channel, level, settings)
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
