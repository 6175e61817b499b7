"""Post-processing of a solved channel with pyvista: wall pressure and shear, separation and
reattachment points, flow rate, the channel's own pressure drop, wall forces, pictures.

Conventions: pressures in Pa (OpenFOAM's kinematic p times the density); the tangential wall
shear stress tau_t is positive where the near-wall flow runs from inlet to outlet, so a
separation point is a downstream + to - zero crossing of tau_t and a reattachment a - to +
one, interpolated linearly between face centres. Forces are those of the fluid on each wall
(pressure along the normal into the wall, plus shear), over the depth, on the channel's own
length (the added extensions excluded).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from channel_format import Channel
from pipeline.mesh import domain_walls
from pipeline.settings import MeshSettings

os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")


#: The time averages of a transient run (OpenFOAM's fieldAverage) that stand in for the fields
#: of a steady one.
MEAN_FIELDS = {"p": "pMean", "U": "UMean", "wallShearStress": "wallShearStressMean"}


def _use_means(dataset) -> None:
    for data in (dataset.cell_data, dataset.point_data):
        for name, mean in MEAN_FIELDS.items():
            if mean in data.keys():
                data[name] = np.asarray(data[mean])
        if "pPrime2Mean" in data.keys():
            data["p_rms"] = np.sqrt(np.clip(np.asarray(data["pPrime2Mean"]), 0, None))


def _reader(case: Path):
    import pyvista as pv

    reader = pv.POpenFOAMReader(str(case / "case.foam"))
    reader.enable_all_patch_arrays()
    reader.cell_to_point_creation = True
    return reader


def read_at(reader, time_value: float, averaged: bool = False):
    """(internal mesh, boundary blocks) at ``time_value``; with ``averaged``, the time averages
    under the names of the fields (p, U, wallShearStress) and p_rms, the RMS fluctuation."""
    reader.set_active_time_value(time_value)
    data = reader.read()
    internal, boundary = data["internalMesh"], data["boundary"]
    if averaged:
        for block in [internal, *[boundary[name] for name in boundary.keys()]]:
            _use_means(block)
    return internal, boundary


def _project(points: np.ndarray, polyline: np.ndarray):
    """Arc length, tangent and segment of the nearest polyline point to each point (M, 2)."""
    a, b = polyline[:-1], polyline[1:]
    seg = b - a
    length = np.linalg.norm(seg, axis=1)
    rel = points[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("mkj,kj->mk", rel, seg) / length**2, 0, 1)
    nearest = a[None] + t[..., None] * seg[None]
    dist = np.linalg.norm(points[:, None, :] - nearest, axis=2)
    k = np.argmin(dist, axis=1)
    s0 = np.concatenate([[0.0], np.cumsum(length)])
    rows = np.arange(len(points))
    return s0[k] + t[rows, k] * length[k], seg[k] / length[k, None], k


def face_data(patch, density: float) -> dict:
    """One wall patch's faces (OpenFOAM's, pyvista): centres (M, 3), areas, pressure (Pa), the
    fluid's shear on the wall (M, 3, Pa), y+ (NaN where not computed) and the pressure's RMS
    fluctuation (Pa, zero for a steady run)."""
    centres = np.asarray(patch.cell_centers().points)
    data = patch.cell_data
    return {
        "centres": centres,
        "area": np.asarray(patch.compute_cell_sizes(length=False, volume=False)["Area"]),
        "p": np.asarray(data["p"]) * density,
        # OpenFOAM's wallShearStress is the stress on the fluid: the wall is dragged by its
        # opposite.
        "shear": -np.asarray(data["wallShearStress"]) * density,
        "y_plus": (np.asarray(data["yPlus"]) if "yPlus" in data.keys()
                   else np.full(len(centres), np.nan)),
        "p_rms": (np.asarray(data["p_rms"]) * density if "p_rms" in data.keys()
                  else np.zeros(len(centres)))}


def faces_profile(faces: dict, polyline: np.ndarray, wall: str, pick=slice(None)) -> dict:
    """:func:`profile_of_faces` of the faces :func:`face_data` read (those ``pick`` selects),
    in the x-y plane."""
    return profile_of_faces(faces["centres"][pick, :2], faces["area"][pick], faces["p"][pick],
                            faces["shear"][pick, :2], polyline, wall, faces["y_plus"][pick],
                            faces["p_rms"][pick])


def wall_profile(patch, polyline: np.ndarray, wall: str, density: float) -> dict:
    """Face-centre data of one wall patch (OpenFOAM's), sorted along the wall."""
    return faces_profile(face_data(patch, density), polyline, wall)


def profile_of_faces(centres: np.ndarray, area: np.ndarray, p_pa: np.ndarray,
                     shear_on_wall_pa: np.ndarray, polyline: np.ndarray, wall: str,
                     y_plus: np.ndarray, p_rms_pa: np.ndarray) -> dict:
    """One wall's profile from its faces (centres (M, 2), areas, pressure, the fluid's shear
    on the wall (M, 2)), sorted along the wall: its arc length, the normal into the wall and
    the tangential shear tau_t (positive for flow from inlet to outlet)."""
    s, tangent, _ = _project(centres, polyline)
    order = np.argsort(s)
    into_wall = np.column_stack([tangent[:, 1], -tangent[:, 0]])
    if wall == "upperWall":
        into_wall = -into_wall
    tau_t = np.einsum("ij,ij->i", shear_on_wall_pa, tangent)
    return {k: v[order] for k, v in {
        "s_m": s, "x_m": centres[:, 0], "y_m": centres[:, 1], "p_pa": p_pa, "tau_t_pa": tau_t,
        "area_m2": area, "nx": into_wall[:, 0], "ny": into_wall[:, 1],
        "shear_x_pa": shear_on_wall_pa[:, 0], "shear_y_pa": shear_on_wall_pa[:, 1],
        "y_plus": y_plus, "p_rms_pa": p_rms_pa}.items()}


def pressure_roughness(profile: dict, x_range: tuple[float, float], dp_pa: float) -> float | None:
    """RMS of the second difference of the wall pressure from face to face along the wall
    inside ``x_range``, over ``dp_pa``: node-to-node noise (a smooth field resolved by the mesh
    gives well under 1 %, NOTES.md)."""
    inside = (profile["x_m"] >= x_range[0]) & (profile["x_m"] <= x_range[1])
    p = profile["p_pa"][inside]
    if len(p) < 3 or not dp_pa:
        return None
    return float(np.sqrt(np.mean(np.diff(p, 2) ** 2)) / abs(dp_pa))


def zero_crossings(x: np.ndarray, tau: np.ndarray) -> tuple[list[float], list[float]]:
    """(separations, reattachments): + to - and - to + crossings of tau along the wall."""
    sep, reat = [], []
    for i in range(len(tau) - 1):
        a, b = tau[i], tau[i + 1]
        if a > 0 >= b or a >= 0 > b:
            if a == b:
                continue
            sep.append(float(x[i] + (x[i + 1] - x[i]) * a / (a - b)))
        elif a < 0 <= b or a <= 0 < b:
            if a == b:
                continue
            reat.append(float(x[i] + (x[i + 1] - x[i]) * a / (a - b)))
    return sep, reat


def wall_force(profile: dict, x_range: tuple[float, float]) -> dict:
    """Pressure, shear and total force (N, over the depth) on the part of a wall in x_range."""
    inside = (profile["x_m"] >= x_range[0]) & (profile["x_m"] <= x_range[1])
    a = profile["area_m2"][inside]
    pressure = np.array([np.sum(profile["p_pa"][inside] * profile["nx"][inside] * a),
                         np.sum(profile["p_pa"][inside] * profile["ny"][inside] * a)])
    shear = np.array([np.sum(profile["shear_x_pa"][inside] * a),
                      np.sum(profile["shear_y_pa"][inside] * a)])
    return {"force_n": (pressure + shear).tolist(), "pressure_force_n": pressure.tolist(),
            "shear_force_n": shear.tolist()}


def section_pressure(internal, channel: Channel, x: float, density: float,
                     z_m: float | None = None) -> float:
    """Mean pressure (Pa) over the cross-section at x, sampled on 200 points across the gap
    at depth ``z_m`` (mid-depth when not given)."""
    lo = float(np.interp(x, channel.lower[:, 0], channel.lower[:, 1]))
    hi = float(np.interp(x, channel.upper[:, 0], channel.upper[:, 1]))
    eps = 1e-6 * (hi - lo)
    z = 0.5 * channel.depth_m if z_m is None else z_m
    line = internal.sample_over_line((x, lo + eps, z), (x, hi - eps, z), resolution=199)
    valid = np.asarray(line.point_data["vtkValidPointMask"]).astype(bool)
    return float(np.mean(np.asarray(line.point_data["p"])[valid]) * density)


def inlet_flow_rate(boundary) -> float:
    """Q (m^3/s over the depth) through the inlet patch, + into the channel."""
    inlet = boundary["inlet"]
    area = np.asarray(inlet.compute_cell_sizes(length=False, volume=False)["Area"])
    return float(np.sum(np.asarray(inlet.cell_data["U"])[:, 0] * area))


def first_separations(boundary, channel: Channel, polylines: dict) -> dict[str, float | None]:
    """The first separation point past the throat on each wall of one solution."""
    out = {}
    for wall in ("lowerWall", "upperWall"):
        prof = wall_profile(boundary[wall], polylines[wall], wall, channel.density_kg_m3)
        sep, _ = zero_crossings(prof["x_m"], prof["tau_t_pa"])
        after = [x for x in sep if x >= channel.x_throat_m]
        out[wall.replace("Wall", "")] = min(after) if after else None
    return out


def separation_fluctuation(reader, channel: Channel, polylines: dict, start_s: float) -> dict:
    """Per wall, the mean and amplitude ((max - min) / 2) of the first separation point past
    the throat over the instantaneous solutions written inside the averaging window (of the
    case ``reader`` reads), and the fraction of them that separate at all."""
    times = [t for t in reader.time_values if t >= start_s]
    points: dict[str, list] = {"lower": [], "upper": []}
    for t in times:
        _, boundary = read_at(reader, t)
        for wall, x in first_separations(boundary, channel, polylines).items():
            points[wall].append(x)
    out = {}
    for wall, xs in points.items():
        found = [x for x in xs if x is not None]
        out[wall] = {"snapshots": len(xs),
                     "separated_fraction": len(found) / len(xs) if xs else None,
                     "mean_m": float(np.mean(found)) if found else None,
                     "amplitude_m": float(0.5 * (max(found) - min(found))) if found else None}
    return out


def wall_summary(prof: dict, channel: Channel, dp_pa: float) -> dict:
    """What the summary says of one wall: its separation and reattachment points, the forces
    on its part inside the channel, the pressure's roughness there (over ``dp_pa``), y+."""
    sep, reat = zero_crossings(prof["x_m"], prof["tau_t_pa"])
    inside = (channel.x_inlet, channel.x_outlet)
    forces = wall_force(prof, inside)
    in_channel = (prof["x_m"] >= inside[0]) & (prof["x_m"] <= inside[1])
    y_plus = prof["y_plus"][in_channel]
    return {"separation_m": sep, "reattachment_m": reat, **forces,
            "force_per_depth_n_m": [f / channel.depth_m for f in forces["force_n"]],
            "pressure_roughness": pressure_roughness(prof, inside, dp_pa),
            "y_plus_max": float(np.max(y_plus)) if np.isfinite(y_plus).any() else None,
            "y_plus_mean": float(np.mean(y_plus)) if np.isfinite(y_plus).any() else None}


def postprocess(case: Path, channel: Channel, settings: MeshSettings,
                average_start_s: float | None = None) -> dict:
    """Everything the summary needs, from the latest time of ``case``: its solution, or with
    ``average_start_s`` (a transient run) its time averages, with the RMS fluctuation of the
    wall pressure and the fluctuation of the separation points."""
    averaged = average_start_s is not None
    reader = _reader(case)
    time_value = float(reader.time_values[-1])
    internal, boundary = read_at(reader, time_value, averaged)
    lower, upper = domain_walls(channel, settings)
    polylines = {"lowerWall": lower, "upperWall": upper}
    flow = inlet_flow_rate(boundary)
    p_in = section_pressure(internal, channel, channel.x_inlet, channel.density_kg_m3)
    p_out = section_pressure(internal, channel, channel.x_outlet, channel.density_kg_m3)
    walls, profiles = {}, {}
    fluctuation = (separation_fluctuation(reader, channel, polylines, average_start_s)
                   if averaged else {})
    for wall in ("lowerWall", "upperWall"):
        prof = wall_profile(boundary[wall], polylines[wall], wall, channel.density_kg_m3)
        prof["p_pa"] = prof["p_pa"] - p_out  # gauge: the channel's outlet section is zero
        profiles[wall] = prof
        name = wall.replace("Wall", "")
        walls[name] = wall_summary(prof, channel, p_in - p_out)
        if averaged:
            inside = (channel.x_inlet, channel.x_outlet)
            in_channel = (prof["x_m"] >= inside[0]) & (prof["x_m"] <= inside[1])
            walls[name]["pressure_rms_max_pa"] = float(np.max(prof["p_rms_pa"][in_channel]))
            walls[name]["first_separation_fluctuation"] = fluctuation[name]
    return {"time": time_value, "flow_rate_m3s": flow, "pressure_drop_pa": p_in - p_out,
            "p_inlet_section_pa": p_in - p_out,
            "reynolds": channel.reynolds_number(flow),
            "walls": walls, "profiles": profiles, "internal": internal}


def write_wall_csv(profiles: dict, path: Path) -> None:
    import csv

    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["wall", "s_m", "x_m", "y_m", "p_pa", "tau_t_pa", "y_plus", "p_rms_pa"])
        for wall, prof in profiles.items():
            for row in zip(prof["s_m"], prof["x_m"], prof["y_m"], prof["p_pa"], prof["tau_t_pa"],
                           prof["y_plus"], prof["p_rms_pa"]):
                writer.writerow([wall, *(f"{v:.9g}" for v in row)])


def read_wall_csv(path: Path) -> dict:
    """walls.csv back as profiles {wall: {x_m, p_pa, ...}} (empty for a run with no solution)."""
    import csv

    columns: dict[str, dict[str, list]] = {}
    with open(path) as handle:
        for row in csv.DictReader(handle):
            wall = columns.setdefault(row["wall"], {k: [] for k in row if k != "wall"})
            for key, values in wall.items():
                values.append(float(row[key]))
    return {w: {k: np.array(v) for k, v in d.items()} for w, d in columns.items()}
