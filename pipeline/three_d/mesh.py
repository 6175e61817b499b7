"""3D meshes of a channel: the structured 2D mesh (:func:`pipeline.mesh.structured_mesh`)
extruded over the depth in layers graded toward the side wall.

The layers follow the 2D mesh's wall rule across the depth: the first cell at the side wall
``side_first_cell_fraction`` of the channel's minimum gap at level small (the extrusion is the
same at every x, and the throat has the largest wall shear), the cells growing by at most
``side_max_growth`` up to ``depth_cell_max_gaps`` minimum gaps, then uniform to mid-depth. With
``half_depth`` the mesh ends there on a symmetry plane (patch ``midPlane``); else it is
mirrored over the full depth, a side wall (``sideWall``) at both ends. Every finer level splits
each layer in two (counts doubled, ratios square-rooted, as :func:`pipeline.blocks.refine` does
in x and y), so the refinement ratio is 2 in all three directions and the levels are nested.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from channel_format import Channel
from pipeline.blocks import NotBlockable, geometric_cells
from pipeline.mesh import LEVELS, refuse_beyond_memory, structured_blocks, structured_mesh
from pipeline.settings import MeshSettings, ThreeDSettings

#: The patches of a 3D mesh: the 2D mesh's walls, inlet and outlet, the side wall at z = 0
#: (and at z = depth for the full depth), the symmetry plane at mid-depth for the half.
PATCHES_3D = ("inlet", "outlet", "lowerWall", "upperWall", "sideWall", "midPlane")


class NotExtrudable(ValueError):
    """A channel the 3D mesh cannot be made of (its walls cannot be blocked)."""


@dataclass(frozen=True)
class Layers:
    """Graded pieces of the depth from the side wall: (length m, cells, ratio) each."""

    pieces: tuple[tuple[float, int, float], ...]

    def refined(self, level: int) -> "Layers":
        f = 2**level
        return Layers(tuple((length, n * f, q ** (1 / f)) for length, n, q in self.pieces))

    def nodes_m(self) -> np.ndarray:
        """z of the layers' nodes from the side wall (0) on."""
        nodes = [0.0]
        for length, n, q in self.pieces:
            sizes = np.ones(n) if q == 1.0 else q ** np.arange(n)
            nodes.extend(nodes[-1] + length * np.cumsum(sizes) / np.sum(sizes))
        return np.array(nodes)


def side_layers(min_gap_m: float, half_depth_m: float, settings: ThreeDSettings) -> Layers:
    """The layers of level small from the side wall to mid-depth (module docstring)."""
    first = settings.side_first_cell_fraction * min_gap_m
    cap = settings.depth_cell_max_gaps * min_gap_m
    growth = settings.side_max_growth
    n_graded = max(0, math.ceil(math.log(cap / first) / math.log(growth))) if cap > first else 0
    graded = first * (growth**n_graded - 1) / (growth - 1) if n_graded else 0.0
    if graded >= half_depth_m or n_graded == 0:
        n, q = geometric_cells(half_depth_m, first, growth)
        return Layers(((half_depth_m, n, q),))
    n_uniform = math.ceil((half_depth_m - graded) / cap - 1e-9)
    return Layers(((graded, n_graded, growth), (half_depth_m - graded, n_uniform, 1.0)))


def depth_nodes_m(channel: Channel, level: str, settings: ThreeDSettings) -> np.ndarray:
    """z of the mesh's layer nodes at ``level``: from the side wall (z = 0) to mid-depth, or
    over the full depth (mirrored) without ``half_depth``."""
    half = 0.5 * channel.depth_m
    nodes = side_layers(channel.min_gap_m, half, settings).refined(LEVELS[level]).nodes_m()
    nodes[-1] = half
    if settings.half_depth:
        return nodes
    return np.concatenate([nodes, channel.depth_m - nodes[::-1][1:]])


def estimated_cells(channel: Channel, level: str, mesh: MeshSettings,
                    settings: ThreeDSettings) -> int:
    """The 3D mesh's cell count, exact: the 2D structured mesh's columns × rows × layers."""
    try:
        *_, columns = structured_blocks(channel, level, mesh)
    except NotBlockable as exc:
        raise NotExtrudable(f"channel {channel.name!r}: no structured 2D mesh to extrude "
                            f"({exc})") from None
    layers = len(depth_nodes_m(channel, level, settings)) - 1
    return int(sum(c.cells * sum(r.cells for r in c.rows) for c in columns)) * layers


def check_memory(channel: Channel, level: str, mesh: MeshSettings,
                 settings: ThreeDSettings) -> dict:
    """Refuse (:class:`pipeline.mesh.MeshTooLarge`, with the figures) a 3D mesh whose run
    would need more memory than the machine (or ``mesh.max_memory_mb``) has, before any of it
    is built; the same memory per cell as in 2D (the 2D runs are one layer of the same
    hexahedra)."""
    cells = estimated_cells(channel, level, mesh, settings)
    return refuse_beyond_memory(
        cells, mesh, f"channel {channel.name!r} at level {level} in 3D: {cells:,} cells",
        "run it on a cluster (--profile profiles/slurm) or at a coarser level")


def mesh_channel_3d(channel: Channel, level: str, out_msh: Path, mesh: MeshSettings,
                    settings: ThreeDSettings) -> dict:
    """Write the 3D mesh of ``channel`` at ``level`` to ``out_msh`` (MSH 2.2, for
    gmshToFoam); the info of the 2D mesh's plus the layers'. Raises :class:`NotExtrudable`
    where the walls cannot be blocked and :class:`pipeline.mesh.MeshTooLarge` where the run
    would not fit."""
    if level not in LEVELS:
        raise ValueError(f"level must be one of {list(LEVELS)}, got {level!r}")
    estimate = check_memory(channel, level, mesh, settings)
    z_nodes = depth_nodes_m(channel, level, settings)
    back = "midPlane" if settings.half_depth else "sideWall"
    info = structured_mesh(channel, level, out_msh, mesh, z_nodes_m=z_nodes,
                           depth_patches=("sideWall", back))
    meshed_depth = float(z_nodes[-1])
    volume = info["representative_size_m"] ** 2 * info["cells"] * meshed_depth
    return {**info, **estimate, "dimensions": 3, "half_depth": settings.half_depth,
            "meshed_depth_m": meshed_depth, "layers": len(z_nodes) - 1,
            "z_nodes_m": z_nodes.tolist(),
            "side_first_cell_m": float(z_nodes[1] - z_nodes[0]),
            "depth_cell_max_m": float(np.max(np.diff(z_nodes))),
            "representative_size_m": float((volume / info["cells"]) ** (1 / 3))}
