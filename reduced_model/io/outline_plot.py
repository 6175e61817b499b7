"""A picture of a case's body and wall with every edge numbered: how a user finds the indices
of ``velum.attached_edges`` and ``velum.airway_edges`` for an outline of their own.

Edge ``i`` runs from outline point ``i`` to point ``i + 1`` (the last one back to point 0),
the numbering :class:`reduced_model.bodies.velum.VelumGeometry` and the case keys use.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: Up to this many edges every edge is numbered; beyond it every ``LABEL_STRIDE``-th one and
#: the first and last of each marked group, so that the numbers stay legible.
LABEL_ALL_UP_TO = 60
LABEL_STRIDE = 5


def labelled_edges(n_edges: int, groups) -> list[int]:
    """The edges whose number is drawn: all of them for a short outline, else every
    LABEL_STRIDE-th one and the ends of each group (attached, airway)."""
    if n_edges <= LABEL_ALL_UP_TO:
        return list(range(n_edges))
    chosen = set(range(0, n_edges, LABEL_STRIDE))
    for group in groups:
        group = sorted(group)
        if group:
            chosen.update((group[0], group[-1]))
    return sorted(chosen)


def draw_outline(geometry, out: Path, title: str = "") -> Path:
    """Write a PNG of ``geometry`` (a VelumGeometry): the outline in grey, the attached edges
    as a thick black line with hatching marks, the airway face in blue, the wall in brown,
    edge numbers outside the body; axes in mm, equal scale."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outline = np.asarray(geometry.outline, float) * 1e3
    wall = np.asarray(geometry.wall, float) * 1e3
    n = len(outline)
    ends = np.roll(outline, -1, axis=0)
    mids = 0.5 * (outline + ends)
    tangent = ends - outline
    normal = np.column_stack([tangent[:, 1], -tangent[:, 0]])  # outward for counter-clockwise
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-30)
    size = float(np.ptp(outline, axis=0).max())
    margin = 0.15 * size
    x_lim = (outline[:, 0].min() - margin, outline[:, 0].max() + margin)
    y_lim = (min(outline[:, 1].min(), wall[:, 1].min()) - margin,
             outline[:, 1].max() + margin)
    aspect = (y_lim[1] - y_lim[0]) / (x_lim[1] - x_lim[0])
    fig, ax = plt.subplots(figsize=(10, max(3.0, 7.5 * aspect + 1.2)), layout="constrained")
    closed = np.vstack([outline, outline[:1]])
    ax.plot(closed[:, 0], closed[:, 1], color="0.6", lw=1, label="outline")
    for edges, style, label in ((geometry.attached_edges, dict(color="k", lw=4),
                                 "attached (clamped)"),
                                (geometry.airway_edges, dict(color="tab:blue", lw=3),
                                 "airway face")):
        for k, e in enumerate(sorted(edges)):
            if e < n:
                ax.plot([outline[e, 0], ends[e, 0]], [outline[e, 1], ends[e, 1]], **style,
                        label=label if k == 0 else None)
    ax.plot(wall[:, 0], wall[:, 1], color="saddlebrown", lw=2, label="rigid wall")
    for e in labelled_edges(n, (geometry.attached_edges, geometry.airway_edges)):
        x, y = mids[e] + normal[e] * 0.035 * size
        ax.annotate(str(e), (mids[e, 0], mids[e, 1]), (x, y), fontsize=6, ha="center",
                    va="center", color="0.2",
                    arrowprops=dict(arrowstyle="-", color="0.7", lw=0.5))
    ax.set_aspect("equal")
    ax.set_xlim(*x_lim)
    ax.set_ylim(*y_lim)
    ax.set_xlabel("x along the airway (mm)")
    ax.set_ylabel("y across the airway (mm)")
    ax.set_title(title or "outline", fontsize=10)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130, bbox_inches="tight")
    plt.close(fig)
    return out
