"""An OpenFOAM case of a channel, filled from the template tree ``templates/`` (0/, constant/,
system/: real OpenFOAM files with Jinja2 placeholders) and the pipeline's settings."""

from __future__ import annotations

import math
import re
import shutil
from pathlib import Path

import jinja2
import numpy as np

from channel_format import Channel
from pipeline.foam.run import run_foam
from pipeline.settings import SolverSettings

TEMPLATES = Path(__file__).parent / "templates"
_ENV = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)),
                          keep_trailing_newline=True, undefined=jinja2.StrictUndefined,
                          autoescape=False)
#: The files of every case; the turbulence fields only with a RAS model, the decomposition only
#: on more than one rank.
BASE_FILES = ("system/controlDict", "system/fvSchemes", "system/fvSolution",
              "constant/transportProperties", "constant/turbulenceProperties", "0/U", "0/p")
RAS_FILES = ("0/k", "0/omega", "0/nut")

#: A vena contracta of 1.2 times the throat area: only to size the initial velocity field and to
#: choose the model (laminar or RAS) of a channel given by its pressure drop, before any
#: solution exists. The converged solution does not depend on it.
SIZING_CONTRACTION = 1.2


def render(case: Path, relative: str, **context) -> None:
    path = case / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(_ENV.get_template(relative).render(**context))


def _g(value: float, digits: int) -> str:
    return f"{value:.{digits}g}"


def import_mesh(msh: Path, case: Path) -> dict:
    """gmshToFoam, wall/empty patch types (PyFoam), checkMesh; returns the mesh check."""
    from PyFoam.RunDictionary.ParsedParameterFile import ParsedParameterFile

    case.mkdir(parents=True, exist_ok=True)
    render(case, "system/controlDict", end=1, monitors=False)
    render(case, "system/fvSchemes")
    render(case, "system/fvSolution", residual_p=1e-4, residual_u=1e-5,
           residual_turbulence=1e-5)
    run_foam(["gmshToFoam", str(msh.resolve())], case, "gmshToFoam")
    boundary = ParsedParameterFile(str(case / "constant" / "polyMesh" / "boundary"),
                                   boundaryDict=True)
    content = boundary.content
    for i in range(0, len(content), 2):
        name, entry = content[i], content[i + 1]
        kind = "empty" if name == "frontAndBack" else "wall" if name.endswith("Wall") else "patch"
        entry["type"] = kind
        entry["physicalType"] = kind
        entry.pop("inGroups", None)
    boundary.writeFile()
    log = run_foam(["checkMesh", "-constant"], case, "checkMesh")
    text = log.read_text(errors="replace")
    cells = re.search(r"cells:\s+(\d+)", text)
    return {"mesh_ok": "Mesh OK." in text, "cells": int(cells.group(1)) if cells else None,
            "failed_checks": re.findall(r"\*\*\*(.*)", text)}


def choose_model(channel: Channel, reynolds: float, settings: SolverSettings) -> str:
    if channel.model != "auto":
        return channel.model
    return "laminar" if reynolds <= settings.laminar_max_reynolds else "kOmegaSST"


def sizing_flow_rate(channel: Channel) -> float:
    """The flow rate to size the run by: the given one, or SIZING_CONTRACTION A0
    sqrt(2 dp / rho) for a given pressure drop."""
    if channel.flow_rate_m3s is not None:
        return float(channel.flow_rate_m3s)
    area = channel.depth_m * channel.min_gap_m
    return SIZING_CONTRACTION * area * math.sqrt(2 * abs(channel.pressure_drop_pa)
                                                 / channel.density_kg_m3)


def _inlet_velocity(channel: Channel, flow_rate: float, inlet_nodes_y=None) -> str:
    """Uniform, or parabolic u = 6 U s/h (1 - s/h) as a fixedProfile table, scaled so that
    the inlet faces (between ``inlet_nodes_y``) carry exactly the flow rate."""
    mean = flow_rate / (channel.depth_m * channel.inlet_height_m)
    if channel.inlet_profile == "uniform":
        return f"type fixedValue; value uniform ({mean:.10g} 0 0);"
    h = channel.inlet_height_m
    s = np.linspace(0.0, h, 81)
    u = 6 * mean * (s / h) * (1 - s / h)
    if inlet_nodes_y is not None and len(inlet_nodes_y) > 1:
        y = np.sort(np.asarray(inlet_nodes_y)) - channel.lower[0, 1]
        centres, widths = 0.5 * (y[1:] + y[:-1]), np.diff(y)
        u *= mean * h / np.sum(np.interp(centres, s, u) * widths)
    rows = " ".join(f"({si:.10g} ({ui:.10g} 0 0))" for si, ui in zip(s, u))
    return (f"type fixedProfile; profile table ({rows}); direction (0 1 0); "
            f"origin {channel.lower[0, 1]:.10g}; value uniform ({mean:.10g} 0 0);")


def write_case(channel: Channel, case: Path, settings: SolverSettings,
               threads: int = 1, inlet_nodes_y=None) -> dict:
    """Dictionaries and initial fields of the steady run of ``channel`` in ``case``."""
    q = sizing_flow_rate(channel)
    re_number = channel.reynolds_number(q)
    model = choose_model(channel, re_number, settings)
    mean_u = q / (channel.depth_m * channel.inlet_height_m)
    if channel.flow_rate_m3s is not None:
        u_inlet, p_inlet = _inlet_velocity(channel, q, inlet_nodes_y), "type zeroGradient;"
    else:
        p0 = _g(channel.pressure_drop_pa / channel.density_kg_m3, 10)
        u_inlet = "type pressureInletOutletVelocity; value uniform (0 0 0);"
        p_inlet = f"type totalPressure; p0 uniform {p0}; value uniform {p0};"
    context = {
        "end": settings.max_iterations, "monitors": True, "model": model,
        "nu": _g(channel.kinematic_viscosity_m2_s, 10), "mean_u": _g(mean_u, 10),
        "u_inlet": u_inlet, "p_inlet": p_inlet, "ranks": threads,
        # SIMPLE stops by itself 100x below the judgement bounds (or at max_iterations).
        "residual_p": settings.residual_p / 100, "residual_u": settings.residual_u / 100,
        "residual_turbulence": settings.residual_turbulence / 100,
    }
    files = list(BASE_FILES)
    if model != "laminar":
        k = 1.5 * (settings.turbulence_intensity * mean_u) ** 2
        length = 0.07 * channel.inlet_height_m  # mixing length of a duct, 0.07 D_h
        context.update(k=_g(k, 8), omega=_g(math.sqrt(k) / (0.09**0.25 * length), 8))
        files += RAS_FILES
    if threads > 1:
        files.append("system/decomposeParDict")
    if (case / "0").exists():
        shutil.rmtree(case / "0")
    for relative in files:
        render(case, relative, **context)
    (case / "case.foam").touch()
    return {"model": model, "reynolds_expected": re_number, "expected_flow_rate_m3s": q}
