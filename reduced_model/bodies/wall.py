"""The rigid pharyngeal wall: a polyline from inlet to outlet (x non-decreasing), the airway
above it. Its height under the velum makes the channel; its gap to the velum's face vertices
and its slope there make the contact constraint."""

from __future__ import annotations

import numpy as np


class Wall:
    def __init__(self, points):
        self.points = np.asarray(points, dtype=float)
        seg = np.diff(self.points, axis=0)
        self.slopes = seg[:, 1] / np.where(seg[:, 0] == 0, np.inf, seg[:, 0])
        #: A single horizontal segment (the default wall): height and slope are constants.
        self.flat_height = float(self.points[0, 1]) if (
            len(self.points) == 2 and self.points[0, 1] == self.points[1, 1]) else None

    def height(self, x):
        """y of the wall at abscissae x."""
        if self.flat_height is not None:
            return np.full(np.shape(x), self.flat_height)
        return np.interp(x, self.points[:, 0], self.points[:, 1])

    def gap_and_slope(self, position: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gap y - w(x) of points (K, 2) above the wall, and the wall slope dw/dx there."""
        if self.flat_height is not None:
            return position[:, 1] - self.flat_height, np.zeros(len(position))
        segment = np.clip(np.searchsorted(self.points[:, 0], position[:, 0], side="right") - 1,
                          0, len(self.slopes) - 1)
        return position[:, 1] - self.height(position[:, 0]), self.slopes[segment]
