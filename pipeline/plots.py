"""Pictures of a CFD run: the velocity field, the wall pressure against the reduced model's,
and a placeholder saying why there is no solution to show."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from channel_format import Channel

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def velocity_picture(internal, channel: Channel, path: Path, title: str = "",
                     z_m: float | None = None) -> None:
    """|U| on the plane z = ``z_m`` (the mid-plane when not given) of an OpenFOAM solution
    (pyvista), as :func:`velocity_figure`."""
    z = 0.5 * channel.depth_m if z_m is None else z_m
    mid = internal.slice(normal="z", origin=(0, 0, z)).triangulate()
    points = np.asarray(mid.points)[:, :2]
    triangles = np.asarray(mid.faces).reshape(-1, 4)[:, 1:]
    speed = np.linalg.norm(np.asarray(mid.point_data["U"]), axis=1)
    velocity_figure(points, triangles, speed, channel, path, title)


def velocity_figure(points_m, triangles, speed_m_s, channel: Channel, path: Path,
                    title: str = "") -> None:
    """|U| on the channel's mid-plane (``points_m`` (N, 2) in metres, ``triangles`` (M, 3),
    ``speed_m_s`` at the points), from one inlet height upstream to at most four channel
    heights past the outlet (a long outlet extension would make the picture a thin strip),
    the walls drawn, axes in mm, a colour bar in m/s."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.tri import Triangulation

    height = max(channel.inlet_height_m, channel.outlet_height_m,
                 float(np.ptp(np.concatenate([channel.lower[:, 1], channel.upper[:, 1]]))))
    x0 = channel.x_inlet - channel.inlet_height_m
    x1 = min(channel.x_outlet + 4 * height, x0 + 12 * height)
    ys = np.concatenate([channel.lower[:, 1], channel.upper[:, 1]])
    y0, y1 = float(ys.min()), float(ys.max())
    aspect = (y1 - y0) / (x1 - x0)
    fig, ax = plt.subplots(figsize=(11, max(2.4, 9 * aspect + 1.3)), layout="constrained")
    mesh = Triangulation(points_m[:, 0] * 1e3, points_m[:, 1] * 1e3, triangles)
    image = ax.tripcolor(mesh, speed_m_s, shading="gouraud", cmap="viridis")
    for wall in (channel.lower, channel.upper):
        ax.plot(wall[:, 0] * 1e3, wall[:, 1] * 1e3, "w-", lw=1.0)
    ax.set_xlim(x0 * 1e3, x1 * 1e3)
    ax.set_ylim(y0 * 1e3, y1 * 1e3)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(f"{channel.name}: speed on the mid-plane{'; ' + title if title else ''}",
                 fontsize=10)
    bar = fig.colorbar(image, ax=ax, shrink=0.9, pad=0.01)
    bar.ax.set_ylabel("|U| (m/s)")
    fig.savefig(path, dpi=120)
    plt.close(fig)


#: Each reduced flow model's line in wall_pressure.png: colour and dash pattern, all distinct
#: (the production model is black, dashed and thicker).
MODEL_STYLES = (("tab:green", "-."), ("tab:purple", (0, (6, 2, 1, 2, 1, 2))),
                ("tab:brown", (0, (1, 1.5))), ("tab:cyan", (0, (8, 3))),
                ("tab:olive", (0, (3, 1, 1, 1))), ("tab:pink", (0, (2, 2))))


def wall_pressure_plot(profiles: dict, reduced: dict, channel: Channel, path: Path,
                       production: str | None = None) -> None:
    """CFD wall pressure on both walls and each flow model's p(x) (``reduced``: name ->
    ChannelFlow), each model with its own colour and dashes and its separation point marked
    (a vertical line of its style), the production model in black; legend outside."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 4.6), layout="constrained")
    for wall, colour in (("lowerWall", "tab:blue"), ("upperWall", "tab:orange")):
        prof = profiles[wall]
        ax.plot(prof["x_m"] * 1e3, prof["p_pa"], "-", color=colour, lw=1.2,
                label=f"CFD {wall}")
    styles = iter(MODEL_STYLES)
    for name, answer in reduced.items():
        colour, dashes = ("k", "--") if name == production else next(styles)
        width = 1.8 if name == production else 1.2
        ax.plot(answer.x_m * 1e3, answer.pressure_at(answer.x_m), color=colour,
                linestyle=dashes, lw=width,
                label=f"{name}{' (production)' if name == production else ''}")
        if answer.x_sep_m is not None:
            ax.axvline(answer.x_sep_m * 1e3, color=colour, linestyle=dashes, lw=0.8,
                       alpha=0.8, label=f"{name} separation")
    ax.axvspan(channel.x_inlet * 1e3, channel.x_outlet * 1e3, color="0.93", zorder=0)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("wall pressure, outlet section = 0 (Pa)")
    ax.set_title(f"{channel.name}: wall pressure (grey band: the channel)", fontsize=9)
    fig.legend(loc="outside right upper", fontsize=7, frameon=False)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def no_solution_picture(name: str, status: str, message: str, path: Path) -> None:
    """A PNG saying that there is no CFD solution to show, and why."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 2.5))
    ax.axis("off")
    ax.text(0.5, 0.6, f"{name}: no CFD solution ({status})", ha="center", fontsize=14)
    ax.text(0.5, 0.3, message[:120], ha="center", fontsize=8, wrap=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
