"""Triangulate a polygonal outline with gmsh and hand it to scikit-fem, edge tags kept."""

from __future__ import annotations

import resource
import signal
import threading
from collections import OrderedDict
from contextlib import contextmanager
from dataclasses import dataclass

import gmsh
import numpy as np
from skfem import MeshTri

_GMSH_LOCK = threading.Lock()


@contextmanager
def gmsh_session():
    """gmsh initialized (quiet, not catching Ctrl-C) for the block, finalized after it, and the
    process's stack limit put back: gmsh.initialize lifts it to unlimited, which every program
    started from this process then inherits, and there glibc gives new threads small stacks,
    on which OpenBLAS's threaded LAPACK (numpy.linalg.inv of the reduced velum) crashed in the
    Snakemake jobs a test started after meshing in-process; and the signal handlers put back,
    which gmsh resets."""
    stack_limit = resource.getrlimit(resource.RLIMIT_STACK)
    handlers = {s: signal.getsignal(s) for s in (signal.SIGTERM, signal.SIGINT)}
    gmsh.initialize(interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        yield
    finally:
        gmsh.finalize()
        resource.setrlimit(resource.RLIMIT_STACK, stack_limit)
        # gmsh sets the process's SIGTERM disposition back to the default in C, behind
        # Python's back (signal.getsignal still shows the handler): set them again
        if threading.current_thread() is threading.main_thread():
            for signum, handler in handlers.items():
                if handler is not None:
                    signal.signal(signum, handler)


def edge_boundary_name(edge: int) -> str:
    """Name under which the facets of outline edge ``edge`` are stored in ``mesh.boundaries``."""
    return f"edge{edge}"


#: The grid, as a fraction of a polygon's size, to which its vertices' coordinates relative
#: to its lower left corner are rounded before meshing (2^-40: 3e-14 m on the 31 mm velum). Two
#: outlines that differ by a translation (a sweep's gaps) then are one shape to the last bit,
#: meshed once; the mesh stands off the given vertices by at most half a grid step.
SHAPE_GRID = 2.0**-40
#: Shapes whose meshes a process keeps (:func:`shape_mesh`), least recently used dropped.
SHAPE_MEMORY = 8


@dataclass(frozen=True)
class PolygonShape:
    """A polygon with holes in its own frame (coordinates relative to ``origin``, on the grid
    of :data:`SHAPE_GRID`), the mesh size it is meshed at, and where it lies."""

    key: bytes
    outline: np.ndarray
    holes: tuple
    mesh_size: float
    origin: np.ndarray


def polygon_shape(outline: np.ndarray, mesh_size: float, holes=()) -> PolygonShape:
    """``outline`` and ``holes`` in the frame of the outline's lower left corner, rounded to
    the grid of :data:`SHAPE_GRID` of the outline's size."""
    outline = np.asarray(outline, dtype=float)
    origin = outline.min(axis=0)
    step = float(np.ptp(outline, axis=0).max()) * SHAPE_GRID

    def local(points):
        return np.round((np.asarray(points, dtype=float) - origin) / step) * step

    own, own_holes = local(outline), tuple(local(h) for h in holes)
    key = b"|".join([np.float64(mesh_size).tobytes(), own.tobytes(),
                     *(h.tobytes() for h in own_holes)]) + bytes(
        str([own.shape, *(h.shape for h in own_holes)]), "ascii")
    return PolygonShape(key=key, outline=own, holes=own_holes, mesh_size=float(mesh_size),
                        origin=origin)


class ShapeMemory:
    """What a process keeps per shape (:attr:`PolygonShape.key`), for its last ``size``
    items (:data:`SHAPE_MEMORY` shapes by default), the least recently used dropped first."""

    def __init__(self, size: int | None = None):
        self.size = size
        self._items: OrderedDict = OrderedDict()
        self._lock = threading.Lock()

    def get(self, shape: PolygonShape, make, part: bytes = b""):
        """The item kept for ``shape`` (and ``part`` of it: an edge set's, say), or
        ``make()``'s, kept from now on."""
        key = shape.key + b"#" + part if part else shape.key
        with self._lock:
            found = self._items.get(key)
            if found is not None:
                self._items.move_to_end(key)
                return found
        found = make()
        with self._lock:
            self._items[key] = found
            while len(self._items) > (SHAPE_MEMORY if self.size is None else self.size):
                self._items.popitem(last=False)
        return found

    def clear(self) -> None:
        with self._lock:
            self._items.clear()

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: bytes) -> bool:
        return key in self._items


_SHAPE_MESHES = ShapeMemory()


def shape_mesh(shape: PolygonShape) -> MeshTri:
    """:func:`mesh_polygon_here` of ``shape`` in its own frame, meshed once per process."""
    return _SHAPE_MESHES.get(shape, lambda: mesh_polygon_here(shape.outline, shape.mesh_size,
                                                              shape.holes))


def forget_shapes() -> None:
    """Empty the memory of :func:`shape_mesh` (a benchmark's new velum)."""
    _SHAPE_MESHES.clear()


def mesh_polygon(outline: np.ndarray, mesh_size: float, holes=()) -> MeshTri:
    """:func:`mesh_polygon_here` of the polygon's shape (:func:`polygon_shape`), translated to
    where the polygon lies: a polygon and its translate get the same triangles."""
    shape = polygon_shape(outline, mesh_size, holes)
    return shape_mesh(shape).translated(shape.origin)


def mesh_polygon_here(outline: np.ndarray, mesh_size: float, holes=()) -> MeshTri:
    """Linear triangles on the polygon ``outline`` (counter-clockwise, validated) less the
    polygons ``holes`` (each counter-clockwise, inside it), element size about ``mesh_size``,
    every vertex a mesh node, meshed where the polygon lies.

    Edges are numbered along the outline first (edge ``i`` from vertex ``i`` to ``i + 1``),
    then along each hole in turn; the facets on edge ``i`` are
    ``mesh.boundaries[edge_boundary_name(i)]``. Uses gmsh's Frontal-Delaunay algorithm
    followed by its default smoothing.
    """
    with _GMSH_LOCK, gmsh_session():
        gmsh.option.setNumber("Mesh.Algorithm", 6)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.MeshSizeMin", mesh_size)
        gmsh.option.setNumber("Mesh.MeshSizeMax", mesh_size)
        gmsh.model.add("outline")
        geo = gmsh.model.geo
        loops = []
        for polygon in (outline, *holes):
            n = len(polygon)
            points = [geo.addPoint(float(x), float(y), 0.0) for x, y in polygon]
            ring = [geo.addLine(points[i], points[(i + 1) % n]) for i in range(n)]
            loops.append(geo.addCurveLoop(ring))
        geo.addPlaneSurface(loops)
        geo.synchronize()
        gmsh.model.mesh.generate(2)

        tags, coords, _ = gmsh.model.mesh.getNodes()
        xy = coords.reshape(-1, 3)[:, :2]
        index_of_tag = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
        index_of_tag[tags.astype(np.int64)] = np.arange(len(tags))
        _, _, tri_nodes = gmsh.model.mesh.getElements(2)
        triangles = index_of_tag[np.concatenate(tri_nodes).astype(np.int64)].reshape(-1, 3)

    used = np.unique(triangles)
    renumber = np.full(len(xy), -1, dtype=np.int64)
    renumber[used] = np.arange(len(used))
    mesh = MeshTri(np.ascontiguousarray(xy[used].T), np.ascontiguousarray(renumber[triangles].T))
    mesh = mesh.oriented() if hasattr(mesh, "oriented") else mesh
    return mesh.with_boundaries(_edge_boundaries(mesh, (outline, *holes)))


def _edge_boundaries(mesh: MeshTri, polygons) -> dict[str, np.ndarray]:
    """The boundary facets of ``mesh`` on each edge of ``polygons`` (edges numbered polygon
    by polygon), each edge's in order from its first vertex to its second: a boundary facet
    lies on the edge nearest its midpoint (at zero distance: every polygon vertex is a mesh
    node, so the facets subdivide the edges), ordered by where its midpoint projects."""
    starts = np.concatenate([np.asarray(q, dtype=float) for q in polygons])
    ends = np.concatenate([np.roll(np.asarray(q, dtype=float), -1, axis=0) for q in polygons])
    facets = mesh.boundary_facets()
    middle = mesh.p[:, mesh.facets[:, facets]].mean(axis=1).T  # (n_facets, 2)
    along = ends - starts
    length2 = np.einsum("ij,ij->i", along, along)
    offset = middle[:, None, :] - starts[None, :, :]
    t = np.clip(np.einsum("fej,ej->fe", offset, along) / length2, 0.0, 1.0)
    distance2 = np.sum((offset - t[..., None] * along[None]) ** 2, axis=2)
    edge = np.argmin(distance2, axis=1)
    order = np.lexsort((t[np.arange(len(facets)), edge], edge))
    edge, facets = edge[order], facets[order]
    bounds = np.searchsorted(edge, np.arange(len(starts) + 1))
    return {edge_boundary_name(i): np.ascontiguousarray(facets[bounds[i]:bounds[i + 1]],
                                                        dtype=np.int64)
            for i in range(len(starts))}
