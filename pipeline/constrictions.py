"""The envelope's rigid constrictions: cosine bumps on the upper wall of a straight channel of
height H, gap(x) = h0 + (H - h0)(1 + cos(2 pi x / L)) / 2 over 0 <= x <= L, at a Reynolds number
Re = q / nu (q the flow rate per unit depth) with a parabolic inlet, named by (Re, h0/H, L/H).
The envelope's maps (pipeline/envelope.py) and the calibrated flow model's fit
(pipeline/calibrate.py) run on them; this module alone makes their channel files, so editing a
map or the fit remakes no channel and reruns no CFD.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from channel_format import Channel, write_channel
from reduced_model import defaults


def envelope_name(reynolds: float, gap_ratio: float, length_ratio: float) -> str:
    return f"env_re{reynolds:g}_g{gap_ratio:g}_l{length_ratio:g}"


def grid_names(grid: dict) -> list[str]:
    return [envelope_name(re, g, length) for re, g, length in itertools.product(
        grid["reynolds"], grid["gap_ratio"], grid["length_ratio"])]


def parse_name(name: str) -> tuple[float, float, float]:
    parts = name[len("env_"):].split("_")
    return float(parts[0][2:]), float(parts[1][1:]), float(parts[2][1:])


def constriction(name: str, height_m: float, points: int = 61) -> Channel:
    """The named constriction, in air, over the production model's default depth."""
    reynolds, gap_ratio, length_ratio = parse_name(name)
    length = length_ratio * height_m
    x = np.linspace(0.0, length, points)
    h0 = gap_ratio * height_m
    gap = h0 + (height_m - h0) * 0.5 * (1 + np.cos(2 * np.pi * x / length))
    nu, depth_m = defaults.AIR_KINEMATIC_VISCOSITY_M2_S, defaults.DEPTH_M
    return Channel(name=name, lower=np.column_stack([x, 0 * x])[[0, -1]],
                   upper=np.column_stack([x, gap]), depth_m=depth_m,
                   density_kg_m3=defaults.AIR_DENSITY_KG_M3, kinematic_viscosity_m2_s=nu,
                   inlet_profile="parabolic", flow_rate_m3s=float(reynolds * nu * depth_m),
                   model="auto")


def write_constriction(name: str, height_m: float, out: Path) -> None:
    write_channel(constriction(name, height_m), out)
