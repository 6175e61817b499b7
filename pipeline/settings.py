"""The pipeline's settings: config/config.yaml completed with the defaults of its schema.

Every default lives in ``workflow/schemas/config.schema.yaml`` (``default:``), nowhere else;
:func:`complete` fills them in the same way as the workflow's ``validate(config, schema)``, and
the setting classes below have no defaults of their own.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

import jsonschema
import yaml

#: The workflow's files, in the project's folder: the working directory the workflow runs in
#: (the Snakefile refuses any other), as every path of a Snakemake workflow.
SCHEMA_PATH = Path("workflow") / "schemas" / "config.schema.yaml"
CONFIG_PATH = Path("config") / "config.yaml"


def project_file(path: Path) -> Path:
    """``path`` of the project's folder; a clear error if the working directory is not it."""
    if not Path(path).is_file():
        raise FileNotFoundError(f"{path}: no such file in the working directory {Path.cwd()}; "
                                "the pipeline runs in the project's folder (where its "
                                "Snakefile is)")
    return Path(path)


@lru_cache(maxsize=1)
def schema() -> dict:
    return yaml.safe_load(project_file(SCHEMA_PATH).read_text())


def _fill(node: dict, sub: dict) -> dict:
    for key, prop in sub.get("properties", {}).items():
        if key not in node and "default" in prop:
            node[key] = copy.deepcopy(prop["default"])
        if isinstance(node.get(key), dict) and prop.get("type") == "object":
            _fill(node[key], prop)
    return node


def complete(config: dict | None = None) -> dict:
    """``config`` validated against the schema, with every missing key at its default."""
    filled = _fill(copy.deepcopy(config or {}), schema())
    jsonschema.Draft202012Validator(schema()).validate(filled)
    return filled


def load_config(path: Path = CONFIG_PATH) -> dict:
    """The repository's configuration, completed."""
    return complete(yaml.safe_load(project_file(path).read_text()) or {})


def _section(cls, config: dict, key: str):
    values = complete(config)[key]
    return cls(**{f.name: values[f.name] for f in fields(cls)})


@dataclass(frozen=True)
class MeshSettings:
    """Sizes at level ``small`` (each finer level halves them all); see the schema's
    descriptions."""

    inlet_extension_heights: float
    outlet_extension_heights: float
    cells_across_throat: float
    cells_across_inlet: float
    wall_refinement: float
    throat_zone_gaps: float
    structured: bool
    first_cell_fraction: float
    max_growth: float
    max_growth_along: float
    cells_along_gap: float
    upstream_cap_min_gaps: float | None
    inlet_end_size_gaps: float
    outlet_end_size_gaps: float
    separated_zone_gaps: float
    max_memory_mb: float | None


@dataclass(frozen=True)
class ThreeDSettings:
    """The 3D meshes' layers over the depth (pipeline.three_d.mesh); see the schema."""

    half_depth: bool
    side_first_cell_fraction: float
    side_max_growth: float
    depth_cell_max_gaps: float
    initialise_from_2d: bool
    non_orthogonal_correctors: int
    max_iterations: int


@dataclass(frozen=True)
class SolverSettings:
    """simpleFoam settings and the bounds of the convergence verdict; see the schema."""

    laminar_max_reynolds: float
    max_iterations: int
    stop_tolerance: float
    stop_window: int
    initialise_from_coarser: bool
    residual_p: float
    residual_u: float
    residual_turbulence: float
    stability_tolerance: float
    stability_window: float
    turbulence_intensity: float
    continuity_tolerance: float


@dataclass(frozen=True)
class TransientSettings:
    """pimpleFoam runs and their time average; see the schema."""

    max_courant: float
    startup_flow_throughs: float
    average_flow_throughs: float
    max_average_flow_throughs: float
    settle_tolerance: float
    outer_correctors: int


@dataclass(frozen=True)
class GciSettings:
    """Safety factors of the grid uncertainty (Celik et al. 2008; Roache 1998)."""

    safety_factor: float
    fallback_safety_factor: float


def mesh_settings(config: dict | None = None) -> MeshSettings:
    return _section(MeshSettings, config or {}, "mesh")


def three_d_settings(config: dict | None = None) -> ThreeDSettings:
    return _section(ThreeDSettings, config or {}, "three_d")


def solver_settings(config: dict | None = None) -> SolverSettings:
    return _section(SolverSettings, config or {}, "solver")


def transient_settings(config: dict | None = None) -> TransientSettings:
    return _section(TransientSettings, config or {}, "transient")


def gci_settings(config: dict | None = None) -> GciSettings:
    return _section(GciSettings, config or {}, "gci")
