"""Plane polygons and polylines: validation and the few measures the models need.

An outline is an (N, 2) array of vertices in counter-clockwise order; it closes itself, so
edge ``i`` runs from vertex ``i`` to vertex ``(i + 1) % N`` and no vertex is repeated.
"""

from __future__ import annotations

import numpy as np

from channel_format.geometry import segments_cross
from reduced_model.errors import InputError

__all__ = ["signed_area", "edge_lengths", "outward_normals", "segments_cross",
           "validate_outline", "validate_holes"]


def signed_area(outline: np.ndarray) -> float:
    """Shoelace formula: positive for a counter-clockwise polygon."""
    x, y = np.asarray(outline, dtype=float).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def edge_lengths(outline: np.ndarray) -> np.ndarray:
    """Length of each edge ``i`` (vertex ``i`` to ``i + 1``, closing back to 0)."""
    outline = np.asarray(outline, dtype=float)
    return np.linalg.norm(np.roll(outline, -1, axis=0) - outline, axis=1)


def outward_normals(outline: np.ndarray) -> np.ndarray:
    """Unit outward normal of each edge of a counter-clockwise outline, shape (N, 2)."""
    outline = np.asarray(outline, dtype=float)
    tangent = np.roll(outline, -1, axis=0) - outline
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    return normal / np.linalg.norm(normal, axis=1, keepdims=True)


def validate_outline(outline, name: str = "outline") -> np.ndarray:
    """Return ``outline`` as a float (N, 2) array, or raise InputError saying what is wrong.

    Checks: shape, finiteness, at least three distinct vertices, no repeated closing vertex,
    no zero-length edge, a non-zero enclosed area (an open or degenerate outline has none),
    counter-clockwise order and no self-intersection.
    """
    try:
        pts = np.asarray(outline, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected an (N, 2) array of numbers ({exc})") from None
    key = (pts.shape, pts.tobytes()) if pts.ndim == 2 else None
    if key in _VALID_OUTLINES:
        return pts
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InputError(f"{name}: expected shape (N, 2), got {pts.shape}")
    if len(pts) < 3:
        raise InputError(f"{name}: an outline needs at least 3 vertices, got {len(pts)}")
    if not np.all(np.isfinite(pts)):
        raise InputError(f"{name}: contains NaN or infinite coordinates")
    scale = float(np.ptp(pts, axis=0).max())
    lengths = edge_lengths(pts)
    if np.isclose(lengths[-1], 0.0, atol=1e-12 * scale):
        raise InputError(
            f"{name}: the last vertex repeats the first; give each vertex once "
            "(the outline closes itself from the last vertex back to the first)")
    short = np.flatnonzero(lengths <= 1e-12 * scale)
    if short.size:
        raise InputError(f"{name}: edge(s) {short.tolist()} have zero length (repeated vertices)")
    n = len(pts)
    a0, a1 = pts, np.roll(pts, -1, axis=0)
    i, j = np.triu_indices(n, k=2)
    not_adjacent = ~((i == 0) & (j == n - 1))
    i, j = i[not_adjacent], j[not_adjacent]
    hits = segments_cross(a0[i], a1[i], a0[j], a1[j], tol=1e-12 * scale**2)
    if np.any(hits):
        k = int(np.flatnonzero(hits)[0])
        raise InputError(
            f"{name}: self-intersecting: edge {int(i[k])} crosses edge {int(j[k])}")
    area = signed_area(pts)
    if abs(area) <= 1e-10 * scale**2:
        raise InputError(f"{name}: encloses no area (open or degenerate outline)")
    if area < 0:
        raise InputError(f"{name}: vertices are in clockwise order; give them counter-clockwise")
    if len(_VALID_OUTLINES) >= 64:
        _VALID_OUTLINES.clear()
    _VALID_OUTLINES[key] = True
    return pts


#: The outlines :func:`validate_outline` passed (their coordinates' bytes), up to 64: a run
#: checks its velum's outline where it is built, placed and meshed, and only once computes it.
_VALID_OUTLINES: dict = {}


def _crossing(a: np.ndarray, b: np.ndarray, scale: float) -> bool:
    """Whether an edge of closed polygon ``a`` crosses one of closed polygon ``b``."""
    a0, a1 = np.repeat(a, len(b), axis=0), np.repeat(np.roll(a, -1, axis=0), len(b), axis=0)
    b0, b1 = np.tile(b, (len(a), 1)), np.tile(np.roll(b, -1, axis=0), (len(a), 1))
    return bool(np.any(segments_cross(a0, a1, b0, b1, tol=1e-12 * scale**2)))


def validate_holes(outline: np.ndarray, holes, name: str = "outline") -> list[np.ndarray]:
    """The holes of a body on ``outline`` (validated), each a counter-clockwise polygon
    (validate_outline) lying strictly inside it, apart from each other; InputError if not."""
    from matplotlib.path import Path

    scale = float(np.ptp(outline, axis=0).max())
    out = []
    for k, hole in enumerate(holes):
        hole = validate_outline(hole, name=f"{name}: hole {k}")
        if not np.all(Path(outline).contains_points(hole)) or _crossing(hole, outline, scale):
            raise InputError(f"{name}: hole {k} does not lie inside the outline")
        for j, other in enumerate(out):
            if (_crossing(hole, other, scale) or Path(other).contains_points(hole[:1])[0]
                    or Path(hole).contains_points(other[:1])[0]):
                raise InputError(f"{name}: holes {j} and {k} overlap")
        out.append(hole)
    return out
