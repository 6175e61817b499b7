"""Pictures of a CFD run: the velocity field, the wall pressure against the reduced model's,
and a placeholder saying why there is no solution to show."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from channel_format import Channel

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


def velocity_picture(internal, channel: Channel, path: Path) -> None:
    """|U| on the mid-plane, the channel and a few heights downstream, as a PNG."""
    import pyvista as pv

    mid = internal.slice(normal="z", origin=(0, 0, 0.5 * channel.depth_m))
    # the channel and its jet: from one inlet height upstream to at most four channel
    # heights past the outlet (a long outlet extension would make the picture a thin strip)
    height = max(channel.inlet_height_m, channel.outlet_height_m,
                 float(np.ptp(np.concatenate([channel.lower[:, 1], channel.upper[:, 1]]))))
    x0 = channel.x_inlet - channel.inlet_height_m
    x1 = min(channel.x_outlet + 4 * height, x0 + 12 * height)
    ys = np.concatenate([channel.lower[:, 1], channel.upper[:, 1]])
    mid = mid.clip_box([x0, x1, float(ys.min()) - height, float(ys.max()) + height, -1.0,
                        1.0 + channel.depth_m], invert=False)
    speed = np.linalg.norm(np.asarray(mid.point_data["U"]), axis=1)
    mid.point_data["|U| (m/s)"] = speed
    plotter = pv.Plotter(off_screen=True, window_size=(1600, 500))
    plotter.add_mesh(mid, scalars="|U| (m/s)", cmap="viridis", show_edges=False,
                     scalar_bar_args={"vertical": True, "position_x": 0.9, "position_y": 0.1,
                                      "height": 0.8, "title_font_size": 14})
    plotter.view_xy()
    plotter.camera.tight(padding=0.02)
    plotter.screenshot(str(path))
    plotter.close()


def wall_pressure_plot(profiles: dict, reduced: dict, channel: Channel, path: Path,
                       production: str | None = None) -> None:
    """CFD wall pressure on both walls and each flow model's p(x) (``reduced``: name ->
    ChannelFlow), the production model in black with its separation point."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.4))
    for wall, style in (("lowerWall", "C0-"), ("upperWall", "C1-")):
        prof = profiles[wall]
        ax.plot(prof["x_m"] * 1e3, prof["p_pa"], style, lw=1, label=f"CFD {wall}")
    others = iter(["C2", "C3", "C4", "C5", "C6", "C8"])
    for name, answer in reduced.items():
        color = "k" if name == production else next(others)
        ax.plot(answer.x_m * 1e3, answer.pressure_at(answer.x_m), "--", color=color,
                lw=1.5 if name == production else 1,
                label=f"{name}{' (production)' if name == production else ''}")
        if name == production and answer.x_sep_m is not None:
            ax.axvline(answer.x_sep_m * 1e3, color="k", ls=":", lw=1,
                       label=f"{name} separation")
    ax.axvspan(channel.x_inlet * 1e3, channel.x_outlet * 1e3, color="0.9", zorder=0)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("wall pressure, outlet section = 0 (Pa)")
    ax.set_title(f"{channel.name}: wall pressure (grey: the channel itself)")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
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
