"""Post-processing of a 3D channel run: the 2D run's outputs (:mod:`pipeline.post`) read at
mid-depth, the flow rate and the wall forces over the whole depth, and the separation line
across it.

Half the slot is meshed by default (a symmetry plane at mid-depth): the flow rate and the
forces of the meshed half are doubled. The wall pressure and shear of ``walls.csv`` are those
of the wall faces in the layer next to mid-depth, so that they compare with the 2D run's; the
pressure drop is the 2D run's definition (the section means across the gap at the channel's
inlet and outlet) on the line through the middle of that layer.
"""

from __future__ import annotations

import numpy as np

from channel_format import Channel
from pipeline.mesh import domain_walls
from pipeline.post import (_reader, face_data, faces_profile, inlet_flow_rate, read_at,
                           section_pressure, wall_force, wall_summary, zero_crossings)
from pipeline.settings import MeshSettings

WALLS = ("lowerWall", "upperWall")


def layer_centres_m(z_nodes_m) -> np.ndarray:
    z = np.asarray(z_nodes_m, float)
    return 0.5 * (z[1:] + z[:-1])


def mid_layer(z_nodes_m, depth_m: float) -> int:
    """The layer whose centre lies nearest mid-depth."""
    return int(np.argmin(np.abs(layer_centres_m(z_nodes_m) - 0.5 * depth_m)))


def layer_profile(faces: dict, layer_z_m: float, thickness_m: float, polyline: np.ndarray,
                  wall: str) -> dict:
    """The wall's profile along x in one layer of the depth (its faces within a quarter of
    the layer's thickness of ``layer_z_m``), as :func:`pipeline.post.profile_of_faces`; the
    areas are those of the layer's faces."""
    pick = np.abs(faces["centres"][:, 2] - layer_z_m) < 0.25 * thickness_m
    return faces_profile(faces, polyline, wall, pick)


def separation_line(faces: dict, z_nodes_m, polyline: np.ndarray, wall: str,
                    x_throat_m: float) -> list[dict]:
    """The first separation past the throat on one wall in every layer of the depth: its
    z and x (None where that layer's wall does not separate)."""
    z = np.asarray(z_nodes_m, float)
    out = []
    for k, z_c in enumerate(layer_centres_m(z)):
        prof = layer_profile(faces, z_c, z[k + 1] - z[k], polyline, wall)
        separations, _ = zero_crossings(prof["x_m"], prof["tau_t_pa"])
        after = [x for x in separations if x >= x_throat_m]
        out.append({"z_m": float(z_c), "x_m": min(after) if after else None})
    return out


def postprocess_3d(case, channel: Channel, settings: MeshSettings, z_nodes_m,
                   half_depth: bool, averaged: bool = False) -> dict:
    """Everything a 3D run's summary needs, from the latest time of ``case`` (module
    docstring), with ``averaged`` (a transient run) from its time averages: the 2D summary's
    keys, plus per wall the forces over the whole depth and the separation line across
    it."""
    share = 2.0 if half_depth else 1.0
    reader = _reader(case)
    time_value = float(reader.time_values[-1])
    internal, boundary = read_at(reader, time_value, averaged)
    lower, upper = domain_walls(channel, settings)
    polylines = {"lowerWall": lower, "upperWall": upper}
    z = np.asarray(z_nodes_m, float)
    k = mid_layer(z, channel.depth_m)
    z_mid, thickness = float(layer_centres_m(z)[k]), float(z[k + 1] - z[k])
    density = channel.density_kg_m3
    flow = share * inlet_flow_rate(boundary)
    p_in = section_pressure(internal, channel, channel.x_inlet, density, z_mid)
    p_out = section_pressure(internal, channel, channel.x_outlet, density, z_mid)
    inside = (channel.x_inlet, channel.x_outlet)
    walls, profiles = {}, {}
    for wall in WALLS:
        faces = face_data(boundary[wall], density)
        faces["p"] = faces["p"] - p_out
        prof = layer_profile(faces, z_mid, thickness, polylines[wall], wall)
        profiles[wall] = prof
        name = wall.replace("Wall", "")
        summary = wall_summary(prof, channel, p_in - p_out)
        # the mid-depth layer's forces per unit depth; the whole depth's from every face
        layer_force = wall_force(prof, inside)
        summary["force_per_depth_n_m"] = [f / thickness for f in layer_force["force_n"]]
        whole = faces_profile(faces, polylines[wall], wall)
        forces = wall_force(whole, inside)
        summary.update({key: [share * f for f in value] for key, value in forces.items()})
        in_channel = (whole["x_m"] >= inside[0]) & (whole["x_m"] <= inside[1])
        y_plus = whole["y_plus"][in_channel]
        if np.isfinite(y_plus).any():
            summary["y_plus_max"] = float(np.nanmax(y_plus))
        line = separation_line(faces, z, polylines[wall], wall, channel.x_throat_m)
        summary["separation_line"] = line
        summary["first_separation_mid_depth_m"] = line[k]["x_m"]
        summary["first_separation_side_wall_m"] = line[0]["x_m"]
        walls[name] = summary
    side = boundary["sideWall"] if "sideWall" in boundary.keys() else None
    side_y_plus = (float(np.nanmax(np.asarray(side.cell_data["yPlus"])))
                   if side is not None and "yPlus" in side.cell_data.keys() else None)
    return {"time": time_value, "flow_rate_m3s": flow, "pressure_drop_pa": p_in - p_out,
            "p_inlet_section_pa": p_in - p_out, "reynolds": channel.reynolds_number(flow),
            "mid_depth_z_m": z_mid, "side_wall_y_plus_max": side_y_plus,
            "walls": walls, "profiles": profiles, "internal": internal}

