"""What can be checked of a figure without looking at it: every plotting axes has its labels,
no legend covers the data, no two tick labels overlap, no title runs into an axes.

``capture_figures`` records every matplotlib figure saved while it is active, so a test can
render a small run's outputs and then judge each figure as it was written.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np


@contextlib.contextmanager
def capture_figures():
    """Yield a dict {file name: Figure} filled with every figure saved inside the block."""
    from matplotlib.figure import Figure

    saved: dict[str, Figure] = {}
    original = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        result = original(self, fname, *args, **kwargs)
        saved[Path(str(fname)).name] = self
        return result

    Figure.savefig = savefig
    try:
        yield saved
    finally:
        Figure.savefig = original


def _plotting_axes(fig):
    """Axes that show data (lines, collections, images or patches), visible; a colour bar
    counts (its scale needs a label)."""
    out = []
    for ax in fig.axes:
        if not ax.get_visible() or not ax.axison:
            continue
        if ax.lines or ax.collections or ax.images or ax.patches \
                or ax.get_label() == "<colorbar>":
            out.append(ax)
    return out


def _data_points_display(ax) -> np.ndarray:
    """The display coordinates of every plotted point of ``ax`` (lines and scatter
    collections; patches by their corners)."""
    points = []
    for line in ax.lines:
        xy = np.column_stack(line.get_data()).astype(float)
        if len(xy):
            points.append(line.get_transform().transform(xy))
    for collection in ax.collections:
        offsets = np.asarray(collection.get_offsets(), float)
        if offsets.size:
            points.append(collection.get_offset_transform().transform(offsets))
    for patch in ax.patches:
        path = patch.get_path().transformed(patch.get_transform())
        if len(path.vertices):
            points.append(path.vertices)
    if not points:
        return np.zeros((0, 2))
    xy = np.vstack(points)
    return xy[np.isfinite(xy).all(axis=1)]


def problems(fig) -> list[str]:
    """Everything wrong with ``fig`` that a test can find (empty when none)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)  # a closed figure keeps no canvas of its own
    canvas.draw()
    renderer = canvas.get_renderer()
    found = []
    axes = _plotting_axes(fig)
    for k, ax in enumerate(axes):
        name = ax.get_title() or f"axes {k}"
        colorbar = ax.get_label() == "<colorbar>"
        if not ax.get_xlabel() and not colorbar:
            shared = ax.get_shared_x_axes().get_siblings(ax)
            if not any(a.get_xlabel() for a in shared if a is not ax):
                found.append(f"{name}: no x label")
        if not ax.get_ylabel():
            shared = ax.get_shared_y_axes().get_siblings(ax)
            twins = [a for a in fig.axes if a is not ax and a.bbox.bounds == ax.bbox.bounds]
            if not any(a.get_ylabel() for a in list(shared) + twins if a is not ax):
                found.append(f"{name}: no y label")
        for axis_name, labels in (("x", ax.get_xticklabels()), ("y", ax.get_yticklabels())):
            boxes = [t.get_window_extent(renderer) for t in labels
                     if t.get_visible() and t.get_text()]
            for i in range(len(boxes)):
                for j in range(i + 1, len(boxes)):
                    if boxes[i].overlaps(boxes[j]):
                        found.append(f"{name}: {axis_name} tick labels "
                                     f"{labels[i].get_text()!r} and {labels[j].get_text()!r} "
                                     "overlap")
    page = fig.bbox
    texts = [fig._suptitle] if fig._suptitle is not None else []
    for ax in axes:
        texts += [ax.title, ax.xaxis.label, ax.yaxis.label]
    texts += [legend for legend in fig.legends]
    texts += [ax.get_legend() for ax in fig.axes if ax.get_legend()]
    for text in texts:
        if text is None or not text.get_visible() or (hasattr(text, "get_text")
                                                       and not text.get_text()):
            continue
        box = text.get_window_extent(renderer)
        if box.x0 < page.x0 - 2 or box.x1 > page.x1 + 2 or box.y0 < page.y0 - 2 or \
                box.y1 > page.y1 + 2:
            what = text.get_text() if hasattr(text, "get_text") else "a legend"
            found.append(f"{what[:40]!r} runs off the figure")
    legends = [(ax, ax.get_legend()) for ax in fig.axes if ax.get_legend()]
    legends += [(None, legend) for legend in fig.legends]
    for owner, legend in legends:
        box = legend.get_window_extent(renderer)
        for ax in axes:
            if owner is not None and ax is not owner and ax.bbox.bounds != owner.bbox.bounds:
                continue
            xy = _data_points_display(ax)
            inside_axes = ax.bbox.contains
            xy = np.array([p for p in xy if inside_axes(*p)]) if len(xy) else xy
            if len(xy):
                data = (xy[:, 0].min(), xy[:, 1].min(), xy[:, 0].max(), xy[:, 1].max())
                if box.x0 < data[2] and box.x1 > data[0] and box.y0 < data[3] and \
                        box.y1 > data[1]:
                    found.append(f"{ax.get_title() or 'axes'}: a legend lies over the data")
    for text in [fig._suptitle] if fig._suptitle is not None else []:
        box = text.get_window_extent(renderer)
        for ax in fig.axes:
            if ax.get_visible() and ax.axison:
                title_box = ax.title.get_window_extent(renderer) if ax.get_title() else None
                if box.overlaps(ax.bbox) or (title_box is not None and box.overlaps(title_box)):
                    found.append(f"the figure's title overlaps {ax.get_title() or 'an axes'}")
    for legend in fig.legends:
        box = legend.get_window_extent(renderer)
        for ax in axes:
            for text in (ax.title, ax.xaxis.label):
                if text.get_text() and box.overlaps(text.get_window_extent(renderer)):
                    found.append(f"a legend covers {text.get_text()[:40]!r}")
    return found
