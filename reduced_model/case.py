"""Case files (YAML) of the coupled model: schema, defaults, overrides, validation.

A case names the velum, the airway, the fluid, the flow model and its parameters, the drive and
the solver settings; every key has a default (``DEFAULTS``, whose values are those of
:mod:`reduced_model.defaults`), so a case file holds only what it changes. Bad input raises
:class:`CaseError` naming the file, the key and the allowed range.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

import jsonschema
import numpy as np
import yaml

from channel_format.yaml_io import first_non_finite, load_yaml
from channel_format.yaml_io import read_mapping_file as _read_mapping_file

from reduced_model import defaults as D
from reduced_model.errors import InputError
from reduced_model.fem.hyperelastic import MATERIALS
from reduced_model.flow import MODELS as FLOW_MODELS
from reduced_model.reduction import REDUCTIONS
from reduced_model.ring import DEFAULTS as RING_DEFAULTS
from reduced_model.ring import WATER_MODELS

DEFAULTS = {
    "name": "case",
    "velum": {
        "youngs_modulus_pa": D.YOUNGS_MODULUS_PA,
        "poisson_ratio": D.POISSON_RATIO,
        "material": D.MATERIAL,
        "density_kg_m3": D.TISSUE_DENSITY_KG_M3,
        "damping_ratio": D.DAMPING_RATIO,
        "mesh_size_m": D.MESH_SIZE_M,
        "other_faces_pressure": D.OTHER_FACES_PRESSURE,
        "load_past_separation": D.LOAD_PAST_SEPARATION,
        "outline": "default",
        "attached_edges": None,
        "airway_edges": None,
        "geometry": {},
    },
    "airway": {"min_gap_m": None, "depth_m": D.DEPTH_M, "wall": "flat"},
    "fluid": {"density_kg_m3": D.AIR_DENSITY_KG_M3,
              "kinematic_viscosity_m2_s": D.AIR_KINEMATIC_VISCOSITY_M2_S},
    "flow": {"model": D.FLOW_MODEL, "separation_ratio": D.SEPARATION_RATIO,
             "thwaites_separation": D.THWAITES_SEPARATION},
    "drive": {"pmax_pa": D.PMAX_PA, "frequency_hz": D.FREQUENCY_HZ, "duration_s": D.DURATION_S},
    "solver": {"rtol": D.RTOL, "atol_m": D.ATOL_M, "rho_inf": D.RHO_INF,
               "max_steps": D.MAX_STEPS, "reduction": D.REDUCTION,
               "reduction_cutoff_hz": D.REDUCTION_CUTOFF_HZ},
    "output": {"shape_interval_s": D.SHAPE_INTERVAL_S},
    "ring": None,
}

#: A case with a ``ring`` section is the in-vitro set-up (reduced_model.ring): its body's keys
#: are there (defaults RING_DEFAULTS), the ``velum`` section does not apply.


def _number(minimum=None, maximum=None, exclusive_min=None, exclusive_max=None,
            doc: str | None = None):
    schema = {"type": "number"}
    for key, value in (("minimum", minimum), ("maximum", maximum),
                       ("exclusiveMinimum", exclusive_min), ("exclusiveMaximum", exclusive_max)):
        if value is not None:
            schema[key] = value
    return _doc(doc, schema) if doc else schema


def _doc(text: str, schema: dict) -> dict:
    """``schema`` with its key's meaning and source as its ``description`` (the keys table of
    ``reduced-model keys`` and of the documentation is made from these)."""
    return {**schema, "description": text}


_POINTS = {"type": "array", "minItems": 2,
           "items": {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "number"}}}
_EDGES = {"type": ["array", "null"], "items": {"type": "integer", "minimum": 0}}

SCHEMA = {
    "type": "object", "additionalProperties": False,
    "properties": {
        "name": _doc("name of the run, used in messages and the progress bar",
                     {"type": "string"}),
        "velum": {"type": "object", "additionalProperties": False, "properties": {
            "youngs_modulus_pa": _number(minimum=100, maximum=1e9, doc=(
                "Young's modulus E of the velum (Pa); seed paper sec. 3: 10 kPa; soft tissues "
                "from about 100 Pa (brain) up")),
            "poisson_ratio": _number(minimum=0, exclusive_max=0.5, doc=(
                "Poisson's ratio; seed paper sec. 3: 'close to 0.5' (0 runs: the mixed "
                "form's lambda -> 0 limit)")),
            "material": _doc("small strain (linear, the seed paper's assumption) or finite "
                             "strain (neo_hookean; always the full FE model)",
                             {"enum": list(MATERIALS)}),
            "density_kg_m3": _number(minimum=100, maximum=1e4, doc=(
                "tissue density (kg/m3): soft tissue, mostly water (1000-1100)")),
            "damping_ratio": _number(minimum=0, maximum=2, doc=(
                "Rayleigh damping ratio at 2 and 40 Hz, spanning the velum's lowest modes; "
                "soft-tissue loss factors 0.1-0.3 (Fung, Biomechanics, 1993, ch. 7)")),
            "mesh_size_m": _number(minimum=1e-5, maximum=0.01, doc=(
                "FE element size (m); the baseline's outputs change < 0.1 % from 1.25 to "
                "0.6 mm")),
            "other_faces_pressure": _doc(
                "pressure on the velum's non-airway faces: upstream, downstream or a number "
                "(Pa, outlet = 0); the seed paper does not say (our assumption: upstream)",
                {"anyOf": [{"enum": ["upstream", "downstream"]},
                           _number(minimum=-1e5, maximum=1e5)]}),
            "load_past_separation": _doc(
                "whether the airway face carries the jet's pressure p2 past the separation "
                "point (true) or nothing there (false): the two readings of the seed's "
                "'integrating the pressure ... up to the flow separation point'",
                {"type": "boolean"}),
            "outline": _doc("the velum's outline: default, a CSV file of x,y (m, "
                            "counter-clockwise) or a list of [x, y] points",
                            {"anyOf": [{"type": "string"}, _POINTS]}),
            "attached_edges": _doc("with a custom outline: the edge indices clamped to the "
                                   "palate (edge i runs from point i to point i+1)", _EDGES),
            "airway_edges": _doc("with a custom outline: the edge indices facing the airway, "
                                 "consecutive, upstream to downstream", _EDGES),
            "geometry": {"type": "object", "additionalProperties": False,
                         "description": "the default outline's shape (our assumptions: the "
                                        "seed paper gives no coordinates)",
                         "properties": {
                "length_m": _number(minimum=5e-3, maximum=0.2, doc=(
                    "velum length (m); seed paper sec. 3: 'of order of 30 mm'")),
                "root_thickness_m": _number(minimum=2e-4, maximum=0.05, doc=(
                    "thickness at the palate (m); with the tip's, the seed's 5 mm mean")),
                "tip_thickness_m": _number(minimum=2e-4, maximum=0.05, doc=(
                    "thickness at the tip (m)")),
                "throat_fraction": _number(minimum=0.05, maximum=1, doc=(
                    "where the face's closest point to the wall lies, as a fraction of the "
                    "length from the root")),
                "root_extra_gap_m": _number(minimum=0, maximum=0.05, doc=(
                    "how much farther from the wall the face is at the root than at the "
                    "throat (m)")),
                "attached_top_fraction": _number(minimum=0, maximum=0.9, doc=(
                    "the top face clamped too over this fraction of the length from the "
                    "root"))}},
        }},
        "airway": {"type": "object", "additionalProperties": False, "properties": {
            "min_gap_m": _doc("initial minimum gap between velum and wall (m; null: the "
                              "outline's own, 5 mm for the default one); a custom outline is "
                              "shifted to reach it",
                              {"anyOf": [{"type": "null"},
                                         _number(minimum=1e-5, maximum=0.05)]}),
            "depth_m": _number(minimum=1e-3, maximum=0.2, doc=(
                "frontal width over which forces are integrated (m); seed paper sec. 3: "
                "30 mm")),
            "wall": _doc("the rigid pharyngeal wall: flat (y = 0) or a polyline of [x, y] "
                         "points", {"anyOf": [{"enum": ["flat"]}, _POINTS]})}},
        "fluid": {"type": "object", "additionalProperties": False, "properties": {
            "density_kg_m3": _number(minimum=0.05, maximum=20, doc=(
                "air density (kg/m3), room temperature: 1.2 (heliox 0.4)")),
            "kinematic_viscosity_m2_s": _number(minimum=1e-7, maximum=1e-3, doc=(
                "air kinematic viscosity (m2/s), room temperature: 1.5e-5 (heliox 1.2e-4)"))}},
        "flow": {"type": "object", "additionalProperties": False, "properties": {
            "model": _doc("the flow theory (reduced_model/flow/); paper: the seed's eqs. 3-4",
                          {"enum": list(FLOW_MODELS)}),
            "separation_ratio": _number(minimum=1, maximum=5, doc=(
                "A_sep / A0 of paper, consistent and viscous; seed paper sec. 4: 1.2")),
            "thwaites_separation": _number(exclusive_min=-1, exclusive_max=0, doc=(
                "Thwaites' lambda at which boundary_layer separates (Thwaites 1949; White, "
                "Viscous Fluid Flow, sec. 4-6.6)"))}},
        "drive": {"type": "object", "additionalProperties": False, "properties": {
            "pmax_pa": _doc(
                "peak of dp(t) = pmax sin(2 pi f t) (Pa), not 0; seed paper sec. 5: 800 Pa; "
                "negative: an expiration, measured on the expiratory flow",
                {**_number(minimum=-1e4, maximum=1e4), "not": {"const": 0}}),
            "frequency_hz": _number(minimum=0.05, maximum=100, doc=(
                "f of the drive (Hz); the seed's sin(4 pi t): 2 Hz; breaths last 1-20 s")),
            "duration_s": _number(minimum=1e-3, maximum=60, doc=(
                "simulated time (s); the seed's half period: 0.25 s"))}},
        "solver": {"type": "object", "additionalProperties": False, "properties": {
            "rtol": _number(minimum=1e-8, maximum=0.1, doc=(
                "local error tolerance of the adaptive time integration")),
            "atol_m": _number(minimum=1e-12, maximum=1e-3, doc=(
                "absolute displacement floor of the error estimate (m)")),
            "rho_inf": _number(minimum=0, maximum=1, doc=(
                "generalized-alpha spectral radius at infinity (Chung & Hulbert 1993)")),
            "max_steps": _doc("step budget (accepted and rejected); past it the run stops "
                              "with status stopped",
                              {"type": "integer", "minimum": 10, "maximum": 10_000_000}),
            "reduction": _doc("the velum in time: craig_bampton (reduced-order model) or none "
                              "(the full FE model)", {"enum": list(REDUCTIONS)}),
            "reduction_cutoff_hz": _number(minimum=1, maximum=1e6, doc=(
                "fixed-interface modes kept by the reduction (Hz); more than 200 modes is "
                "refused"))}},
        "output": {"type": "object", "additionalProperties": False, "properties": {
            "shape_interval_s": _number(minimum=1e-4, maximum=60, doc=(
                "interval of exported shapes, VTU files and snapshots (s)"))}},
        "ring": {"type": ["object", "null"], "additionalProperties": False,
                 "description": "the in-vitro set-up's latex ring instead of a velum "
                                "(docs: the in-vitro set-up, sources of each default)",
                 "properties": {
            "radius_m": _number(minimum=1e-3, maximum=0.2, doc=(
                "outer radius of the latex tube (m)")),
            "thickness_m": _number(minimum=1e-5, maximum=0.05, doc=(
                "latex wall thickness (m)")),
            "internal_pressure_pa": _number(minimum=-1e5, maximum=1e5, doc=(
                "water pressure at rest (Pa); not published")),
            "water": _doc("enclosed (sealed, incompressible) or reservoir (pressure held)",
                          {"enum": list(WATER_MODELS)}),
            "attached_half_angle_deg": _number(minimum=1, exclusive_max=90, doc=(
                "half-angle of the clamped arc on the ring's top (deg); our assumption")),
            "youngs_modulus_pa": _number(minimum=1e3, maximum=1e9, doc=(
                "latex Young's modulus (Pa)")),
            "poisson_ratio": _number(minimum=0, exclusive_max=0.5, doc=(
                "latex Poisson's ratio; rubber is nearly incompressible")),
            "material": _doc("the ring's material (finite strain only)",
                             {"enum": ["neo_hookean"]}),
            "density_kg_m3": _number(minimum=100, maximum=1e4, doc=(
                "latex density (kg/m3); not published")),
            "damping_ratio": _number(minimum=0, maximum=2, doc=(
                "Rayleigh damping ratio; the velum's, not published")),
            "mesh_size_m": _number(minimum=1e-5, maximum=0.01, doc=(
                "FE element size (m)"))}},
    },
}


def key_table(prefix: str = "") -> list[dict]:
    """Every case key under ``prefix`` (dotted; "" for all), depth first in the schema's
    order: ``key``, ``default``, ``allowed`` and ``meaning`` (the schema's description).
    ``reduced-model keys`` prints it and the documentation's keys table is made from it."""
    rows = []

    def walk(schema: dict, defaults, path: list[str]):
        key = ".".join(path)
        children = schema.get("properties")
        nested = children and key not in ("velum.geometry", "ring")
        if nested:
            for name, child in children.items():
                default = defaults.get(name) if isinstance(defaults, dict) else None
                walk(child, default, path + [name])
            return
        if children:  # a section whose keys are all optional: list them, defaults inside
            section_defaults = RING_DEFAULTS if key == "ring" else {}
            for name, child in children.items():
                rows.append({"key": f"{key}.{name}",
                             "default": section_defaults.get(name, _geometry_default(name)),
                             "allowed": _allowed(child),
                             "meaning": child.get("description", "")})
            return
        rows.append({"key": key, "default": defaults, "allowed": _allowed(schema),
                     "meaning": schema.get("description", "")})

    walk(SCHEMA, DEFAULTS, [])
    return [r for r in rows if r["key"] == prefix or r["key"].startswith(prefix.rstrip(".")
                                                                            + ".")
            or not prefix]


def _geometry_default(name: str):
    """The default outline's value of a ``velum.geometry`` key (reduced_model.velum)."""
    import inspect

    from reduced_model.velum import default_velum

    parameter = inspect.signature(default_velum).parameters.get(name)
    return None if parameter is None else parameter.default


class CaseError(InputError):
    """A case file or override that cannot be used."""


def _allowed(schema: dict) -> str:
    if "not" in schema and "const" in schema["not"]:
        rest = {k: v for k, v in schema.items() if k != "not"}
        return f"{_allowed(rest)} other than {schema['not']['const']!r}"
    if "anyOf" in schema:
        return " or ".join(_allowed(s) for s in schema["anyOf"])
    if "enum" in schema:
        return "one of " + ", ".join(repr(v) for v in schema["enum"])
    kind = schema.get("type")
    lo = schema.get("minimum", schema.get("exclusiveMinimum"))
    hi = schema.get("maximum", schema.get("exclusiveMaximum"))
    if kind in ("number", "integer") and (lo is not None or hi is not None):
        left = "[" if "minimum" in schema else "("
        right = "]" if "maximum" in schema else ")"
        what = "an integer" if kind == "integer" else "a number"
        return (f"{what} in {left}{'-inf' if lo is None else f'{lo:g}'}, "
                f"{'inf' if hi is None else f'{hi:g}'}{right}")
    if kind == "object":
        return "a mapping with keys " + ", ".join(schema.get("properties", {}))
    if kind == "array":
        return "a list of [x, y] points" if schema is _POINTS else "a list"
    if schema is _EDGES or kind == ["array", "null"]:
        return "null or a list of edge indices (integers >= 0)"
    if kind == "null":
        return "null"
    return "true or false" if kind == "boolean" else "a " + str(kind)


def _merge(base: dict, update: dict) -> dict:
    out = copy.deepcopy(base)
    for key, value in update.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict) and key != "geometry":
            out[key] = _merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def _schema_of(dotted: str) -> dict:
    node = SCHEMA
    for part in dotted.split("."):
        props = node.get("properties") if isinstance(node, dict) else None
        if not props or part not in props:
            return {}
        node = props[part]
    return node


def validate(raw: dict, source: str) -> None:
    """Raise CaseError for the first non-finite number or schema violation, naming file, key
    and allowed values."""
    bad = first_non_finite(raw)
    if bad:
        key, value = bad
        allowed = _allowed(_schema_of(key)) if _schema_of(key) else "a finite number"
        raise CaseError(f"{source}: key '{key}': {value!r} is not a finite number; "
                        f"allowed: {allowed}")
    validator = jsonschema.Draft202012Validator(SCHEMA)
    errors = sorted(validator.iter_errors(raw), key=lambda e: list(e.absolute_path))
    if not errors:
        return
    error = errors[0]
    key = ".".join(str(p) for p in error.absolute_path) or "(top level)"
    if error.validator == "additionalProperties":
        known = ", ".join(error.schema.get("properties", {}))
        raise CaseError(f"{source}: {error.message} under '{key}'; known keys: {known}")
    raise CaseError(f"{source}: key '{key}': {error.instance!r} is not allowed; "
                    f"allowed: {_allowed(error.schema)}")


def parse_override(text: str, source: str = "case") -> tuple[list[str], object]:
    """'a.b.c=value' -> (['a', 'b', 'c'], value parsed as YAML)."""
    if "=" not in text:
        raise CaseError(f"{source}: --set {text!r}: expected KEY=VALUE, "
                        "for example velum.youngs_modulus_pa=2e4")
    key, value = text.split("=", 1)
    try:
        parsed = load_yaml(value)
    except yaml.YAMLError as exc:
        raise CaseError(f"{source}: --set {key}: cannot read value {value!r}: {exc}") from None
    return key.strip().split("."), parsed


def apply_override(raw: dict, path: list[str], value, source: str = "--set") -> dict:
    out = copy.deepcopy(raw)
    node, schema = out, SCHEMA
    for i, part in enumerate(path):
        props = schema.get("properties", {})
        if part not in props:
            where = ".".join(path[:i]) or "(top level)"
            raise CaseError(f"{source}: unknown key '{'.'.join(path)}'; keys under {where}: "
                            f"{', '.join(props)}")
        schema = props[part]
        if i == len(path) - 1:
            node[part] = value
        else:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise CaseError(f"{source}: '{'.'.join(path[:i + 1])}' is not a mapping")
    return out


@dataclass
class Case:
    """A validated case: ``config`` has every key (defaults filled), ``path`` where it came from."""

    config: dict
    path: Path | None

    @property
    def source(self) -> str:
        return str(self.path) if self.path else "case"

    @property
    def body_section(self) -> str:
        """The section holding the soft body's keys: ``ring`` (the in-vitro set-up) or
        ``velum``."""
        return "velum" if self.config.get("ring") is None else "ring"

    @property
    def body(self) -> dict:
        return self.config[self.body_section]

    def get(self, dotted: str):
        node = self.config
        for part in dotted.split("."):
            node = node[part]
        return node


def read_mapping_file(path: Path, kind: str, shape: str) -> dict:
    """The YAML mapping in ``path``; CaseError if it is missing, unreadable or not a mapping."""
    return _read_mapping_file(path, kind, shape, error=CaseError)


def load_case(path: str | Path | None = None, overrides=(), raw: dict | None = None) -> Case:
    """Read a case file (or take ``raw``), apply ``--set`` overrides, validate, fill defaults."""
    source = str(path) if path else "case"
    if raw is None:
        path = Path(path)
        raw = read_mapping_file(path, "case file", "of sections (velum, airway, ...)")
    elif not isinstance(raw, dict):
        raise CaseError(f"{source}: a case is a mapping of sections (velum, airway, ...)")
    for text in overrides:
        keys, value = parse_override(text, source)
        raw = apply_override(raw, keys, value, source=f"{source} (--set {text})")
    validate(raw, source)
    config = _merge(DEFAULTS, raw)
    if config["ring"] is not None:
        if "velum" in raw and _merge(DEFAULTS["velum"], raw["velum"]) != DEFAULTS["velum"]:
            raise CaseError(f"{source}: a case with a 'ring' section (the in-vitro set-up) has "
                            "no 'velum' section: the ring's own keys are under 'ring'")
        config["ring"] = _merge(RING_DEFAULTS, config["ring"])
    return Case(config=config, path=Path(path) if path else None)


def read_points_csv(path: Path, source: str) -> np.ndarray:
    """Two columns x, y in metres, comma-separated, an optional header line."""
    if not path.is_file():
        raise CaseError(f"{source}: key 'velum.outline': no such file {path}")
    try:
        lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.strip()]
    except UnicodeDecodeError:
        raise CaseError(f"{source}: key 'velum.outline': {path} is not UTF-8 text (a CSV of "
                        "x, y in metres)") from None
    try:
        start = 0 if lines and _is_number(lines[0].split(",")[0]) else 1
        points = np.array([[float(v) for v in ln.split(",")[:2]] for ln in lines[start:]])
    except ValueError as exc:
        raise CaseError(f"{source}: key 'velum.outline': {path} is not two numeric columns "
                        f"x, y ({exc})") from None
    if len(points) < MIN_OUTLINE_POINTS or points.ndim != 2 or points.shape[1] != 2:
        raise CaseError(f"{source}: key 'velum.outline': {path} holds {len(points)} point(s) "
                        f"of x, y; an outline needs at least {MIN_OUTLINE_POINTS}")
    if not np.all(np.isfinite(points)):
        raise CaseError(f"{source}: key 'velum.outline': {path} holds a NaN or infinite "
                        "coordinate")
    return points


#: A polygon needs three vertices.
MIN_OUTLINE_POINTS = 3


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False
