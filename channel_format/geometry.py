"""Plane segment geometry shared by the channel format and the velum's polygons."""

from __future__ import annotations

import numpy as np


def segments_cross(p0, p1, q0, q1, tol: float = 0.0) -> np.ndarray:
    """Whether segments p0-p1 and q0-q1 intersect or touch (broadcasting over leading axes).

    Orientation test of the segment-intersection problem (Cormen et al., Introduction to
    Algorithms, 33.1), with collinear overlaps counted as crossings.
    """
    def orient(a, b, c):
        return (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (
            b[..., 1] - a[..., 1]) * (c[..., 0] - a[..., 0])

    def on_segment(a, b, c):
        return ((np.minimum(a[..., 0], b[..., 0]) - tol <= c[..., 0])
                & (c[..., 0] <= np.maximum(a[..., 0], b[..., 0]) + tol)
                & (np.minimum(a[..., 1], b[..., 1]) - tol <= c[..., 1])
                & (c[..., 1] <= np.maximum(a[..., 1], b[..., 1]) + tol))

    d1, d2 = orient(q0, q1, p0), orient(q0, q1, p1)
    d3, d4 = orient(p0, p1, q0), orient(p0, p1, q1)
    proper = (((d1 > tol) & (d2 < -tol)) | ((d1 < -tol) & (d2 > tol))) & (
        ((d3 > tol) & (d4 < -tol)) | ((d3 < -tol) & (d4 > tol)))
    touching = ((np.abs(d1) <= tol) & on_segment(q0, q1, p0)) | (
        (np.abs(d2) <= tol) & on_segment(q0, q1, p1)) | (
        (np.abs(d3) <= tol) & on_segment(p0, p1, q0)) | (
        (np.abs(d4) <= tol) & on_segment(p0, p1, q1))
    return proper | touching
