"""Channel files: the rigid 2D channels the reduced solver exports and the CFD pipeline solves.

A channel file (YAML) holds ``lower`` and ``upper`` (the walls as [x, y] polylines in metres from
inlet to outlet; x must not decrease, vertical segments such as a step are allowed), ``depth_m``,
``fluid: {density_kg_m3, kinematic_viscosity_m2_s}``, ``inlet_profile`` (``uniform`` or
``parabolic``, default uniform), exactly one of ``flow_rate_m3s`` and ``pressure_drop_pa``, and
``model`` (``laminar``, ``kOmegaSST`` or ``auto``, default auto). ``reduced`` (the reduced
model's own answer, written by ``reduced-model run``) and ``name``/``description`` are
informative. The format states no physical default: a file says its own depth and fluid.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import jsonschema
import numpy as np
import yaml

from channel_format.geometry import segments_cross
from channel_format.yaml_io import FileFormatError, first_non_finite, read_mapping_file

_POINTS = {"type": "array", "minItems": 2,
           "items": {"type": "array", "minItems": 2, "maxItems": 2, "items": {"type": "number"}}}

SCHEMA = {
    "type": "object", "additionalProperties": False,
    "required": ["lower", "upper", "depth_m", "fluid"],
    "properties": {
        "name": {"type": "string"},
        "description": {"type": "string"},
        "lower": _POINTS, "upper": _POINTS,
        "depth_m": {"type": "number", "exclusiveMinimum": 0, "maximum": 10},
        "fluid": {"type": "object", "additionalProperties": False,
                  "required": ["density_kg_m3", "kinematic_viscosity_m2_s"], "properties": {
            "density_kg_m3": {"type": "number", "minimum": 0.05, "maximum": 20},
            "kinematic_viscosity_m2_s": {"type": "number", "minimum": 1e-7, "maximum": 1e-3}}},
        "inlet_profile": {"enum": ["uniform", "parabolic"]},
        "flow_rate_m3s": {"type": "number", "exclusiveMinimum": 0},
        "pressure_drop_pa": {"type": "number", "exclusiveMinimum": 0, "maximum": 1e5},
        "model": {"enum": ["laminar", "kOmegaSST", "auto"]},
        "reduced": {"type": "object"},
    },
}


class ChannelError(FileFormatError):
    """A channel file that cannot be meshed or solved."""


@dataclass
class Channel:
    """A validated channel; ``lower``/``upper`` (N, 2) arrays, SI units."""

    name: str
    lower: np.ndarray
    upper: np.ndarray
    depth_m: float
    density_kg_m3: float
    kinematic_viscosity_m2_s: float
    inlet_profile: str = "uniform"
    flow_rate_m3s: float | None = None
    pressure_drop_pa: float | None = None
    model: str = "auto"
    reduced: dict = field(default_factory=dict)

    @property
    def x_inlet(self) -> float:
        return float(self.lower[0, 0])

    @property
    def x_outlet(self) -> float:
        return float(self.lower[-1, 0])

    @property
    def length_m(self) -> float:
        """The channel's own length, inlet to outlet (extensions excluded)."""
        return self.x_outlet - self.x_inlet

    @property
    def inlet_height_m(self) -> float:
        return float(self.upper[0, 1] - self.lower[0, 1])

    @property
    def outlet_height_m(self) -> float:
        return float(self.upper[-1, 1] - self.lower[-1, 1])

    def gap_at(self, x) -> np.ndarray:
        """Vertical gap upper(x) - lower(x) (at a step, the value after it)."""
        return np.interp(x, self.upper[:, 0], self.upper[:, 1]) - np.interp(
            x, self.lower[:, 0], self.lower[:, 1])

    @property
    def stations(self) -> np.ndarray:
        return np.unique(np.concatenate([self.lower[:, 0], self.upper[:, 0]]))

    @property
    def min_gap_m(self) -> float:
        """The smallest gap, either side of a vertical piece included (a step's inlet)."""
        x = self.stations
        eps = 1e-9 * self.length_m
        probes = np.clip(np.concatenate([x, x - eps, x + eps]), self.x_inlet, self.x_outlet)
        return float(min(self.gap_at(probes).min(), self.inlet_height_m,
                         self.outlet_height_m))

    def reynolds_number(self, flow_rate_m3s: float) -> float:
        """Re = q / nu with q = Q / depth the flow per unit depth (the pipeline's definition)."""
        return float(flow_rate_m3s) / self.depth_m / self.kinematic_viscosity_m2_s

    @property
    def x_throat_m(self) -> float:
        x = self.stations
        return float(x[np.argmin(self.gap_at(x))])

    def to_dict(self) -> dict:
        doc = {"name": self.name, "lower": self.lower.tolist(), "upper": self.upper.tolist(),
               "depth_m": self.depth_m,
               "fluid": {"density_kg_m3": self.density_kg_m3,
                         "kinematic_viscosity_m2_s": self.kinematic_viscosity_m2_s},
               "inlet_profile": self.inlet_profile, "model": self.model}
        if self.flow_rate_m3s is not None:
            doc["flow_rate_m3s"] = self.flow_rate_m3s
        else:
            doc["pressure_drop_pa"] = self.pressure_drop_pa
        if self.reduced:
            doc["reduced"] = self.reduced
        return doc


def _check_walls(lower: np.ndarray, upper: np.ndarray, source: str) -> None:
    for name, wall in (("lower", lower), ("upper", upper)):
        if not np.all(np.isfinite(wall)):
            raise ChannelError(f"{source}: key '{name}': NaN or infinite coordinates")
        back = np.flatnonzero(np.diff(wall[:, 0]) < 0)
        if back.size:
            raise ChannelError(
                f"{source}: key '{name}': x decreases after point {int(back[0])}; walls run "
                "from inlet to outlet with x non-decreasing (vertical segments are allowed)")
        if np.any(np.all(np.diff(wall, axis=0) == 0, axis=1)):
            raise ChannelError(f"{source}: key '{name}': repeated consecutive points")
    for end, k in (("first", 0), ("last", -1)):
        if not np.isclose(lower[k, 0], upper[k, 0], rtol=0, atol=1e-9):
            raise ChannelError(
                f"{source}: the {end} points of 'lower' and 'upper' must share x (the inlet and "
                f"outlet are vertical cross-sections): {lower[k, 0]} vs {upper[k, 0]}")
        if not upper[k, 1] > lower[k, 1]:
            where = "inlet" if k == 0 else "outlet"
            raise ChannelError(f"{source}: zero or negative gap at the {where} "
                               f"(upper y {upper[k, 1]} <= lower y {lower[k, 1]})")
    i, j = np.meshgrid(np.arange(len(lower) - 1), np.arange(len(upper) - 1), indexing="ij")
    i, j = i.ravel(), j.ravel()
    hits = segments_cross(lower[i], lower[i + 1], upper[j], upper[j + 1], tol=0.0)
    if np.any(hits):
        k = int(np.flatnonzero(hits)[0])
        raise ChannelError(f"{source}: the walls cross or touch (lower segment {int(i[k])}, "
                           f"upper segment {int(j[k])}); the gap must stay > 0")
    x = np.unique(np.concatenate([lower[:, 0], upper[:, 0]]))
    gap = np.interp(x, upper[:, 0], upper[:, 1]) - np.interp(x, lower[:, 0], lower[:, 1])
    if np.any(gap <= 0):
        raise ChannelError(f"{source}: zero or negative gap {gap.min():.3g} m at x = "
                           f"{x[np.argmin(gap)]:.4g} m")


#: Plausible scales of an airway channel, in metres: longer than MAX_LENGTH_M suggests a file
#: written in millimetres; a gap below MIN_GAP_M (ten closure gaps of the reduced model) would
#: need a mesh of cells far below a micron.
MAX_LENGTH_M = 1.0
MIN_GAP_M = 1e-5
#: Re = q/nu beyond which a prescribed flow is no airway's (a few hundred to a few thousand).
MAX_REYNOLDS = 1e6


def _check_scales(lower: np.ndarray, upper: np.ndarray, raw: dict, source: str) -> None:
    """Refuse a channel of implausible units: metres expected everywhere."""
    length = float(max(lower[-1, 0], upper[-1, 0]) - min(lower[0, 0], upper[0, 0]))
    if length > MAX_LENGTH_M:
        raise ChannelError(f"{source}: key 'lower'/'upper': the channel is {length:.4g} m long "
                           f"(more than {MAX_LENGTH_M:g} m): channel files are in metres; "
                           "millimetres?")
    x = np.union1d(lower[:, 0], upper[:, 0])
    gap = np.interp(x, upper[:, 0], upper[:, 1]) - np.interp(x, lower[:, 0], lower[:, 1])
    if gap.min() < MIN_GAP_M:
        raise ChannelError(f"{source}: key 'lower'/'upper': a gap of {gap.min():.3g} m at x = "
                           f"{x[np.argmin(gap)]:.4g} m, below the {MIN_GAP_M:g} m a mesh "
                           "resolves; allowed: gaps of at least that")
    flow = raw.get("flow_rate_m3s")
    if flow is not None:
        reynolds = flow / raw["depth_m"] / raw["fluid"]["kinematic_viscosity_m2_s"]
        if reynolds > MAX_REYNOLDS:
            raise ChannelError(f"{source}: key 'flow_rate_m3s': Re = q/nu = {reynolds:.3g} "
                               f"(more than {MAX_REYNOLDS:g}): no airway's flow; check the "
                               "units (m3/s over the whole depth)")


def channel_from_dict(raw: dict, source: str, name: str | None = None) -> Channel:
    """Validate a channel mapping: finite numbers, schema, exactly one of flow rate and
    pressure drop, walls."""
    bad = first_non_finite(raw)
    if bad:
        raise ChannelError(f"{source}: key '{bad[0]}': {bad[1]!r} is not a finite number")
    errors = sorted(jsonschema.Draft202012Validator(SCHEMA).iter_errors(raw),
                    key=lambda e: list(e.absolute_path))
    if errors:
        error = errors[0]
        key = ".".join(str(p) for p in error.absolute_path) or "(top level)"
        if error.validator == "additionalProperties":
            raise ChannelError(f"{source}: {error.message}; known keys: "
                               f"{', '.join(SCHEMA['properties'])}")
        raise ChannelError(f"{source}: key '{key}': {error.message}")
    given = [k for k in ("flow_rate_m3s", "pressure_drop_pa") if k in raw]
    if len(given) != 1:
        raise ChannelError(f"{source}: give exactly one of 'flow_rate_m3s' and "
                           f"'pressure_drop_pa' (got {given or 'neither'})")
    lower = np.asarray(raw["lower"], dtype=float)
    upper = np.asarray(raw["upper"], dtype=float)
    _check_walls(lower, upper, source)
    _check_scales(lower, upper, raw, source)
    fluid = raw["fluid"]
    return Channel(name=raw.get("name", name or Path(source).stem), lower=lower, upper=upper,
                   depth_m=float(raw["depth_m"]),
                   density_kg_m3=float(fluid["density_kg_m3"]),
                   kinematic_viscosity_m2_s=float(fluid["kinematic_viscosity_m2_s"]),
                   inlet_profile=raw.get("inlet_profile", "uniform"),
                   flow_rate_m3s=raw.get("flow_rate_m3s"),
                   pressure_drop_pa=raw.get("pressure_drop_pa"),
                   model=raw.get("model", "auto"), reduced=raw.get("reduced", {}))


def load_channel(path: str | Path, name: str | None = None) -> Channel:
    path = Path(path)
    raw = read_mapping_file(path, "channel file", "with keys lower, upper, ...",
                            error=ChannelError)
    return channel_from_dict(raw, str(path), name=name or path.stem)


#: libyaml's emitter where PyYAML has it (the same text as yaml.safe_dump, 4x faster: the
#: velum's shapes take 8 ms each in Python's), Python's otherwise.
SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def write_channel(channel: Channel, path: str | Path) -> Path:
    """Write ``channel`` as a channel file (coordinates to the nanometre)."""
    doc = channel.to_dict()
    doc["lower"] = np.round(channel.lower, 9).tolist()
    doc["upper"] = np.round(channel.upper, 9).tolist()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.dump(doc, Dumper=SAFE_DUMPER, sort_keys=False, default_flow_style=None))
    return path
