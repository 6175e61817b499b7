"""The bad-input battery as a table: every case key x {NaN, +-inf, huge, tiny, empty, wrong
type} is refused with an InputError naming the key (the CLI's exit 2), never a traceback and
never a run; what a key legitimately accepts (a null gap, a name of any text, 0 where 0 is
allowed) is left out by the table itself, from the schema."""

import math
from pathlib import Path

import pytest

from reduced_model.io.case import SCHEMA, _schema_of, key_table, load_case
from reduced_model.errors import InputError
from reduced_model.runner import build_geometry

ROOT = Path(__file__).resolve().parents[1]
VELUM_CASE = ROOT / "cases" / "paper" / "baseline.yaml"
RING_CASE = ROOT / "cases" / "invitro" / "latex_cylinder.yaml"

BAD = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "huge": 1e300, "-huge": -1e300,
       "tiny": 1e-300, "empty": None, "text": "abc", "list": [1.5, 2.5], "mapping": {"a": 1}}


def _accepts(schema: dict, value) -> bool:
    """Whether the schema's own type lets the value through (then it is no bad input)."""
    if "anyOf" in schema:
        return any(_accepts(s, value) for s in schema["anyOf"])
    kinds = schema.get("type")
    kinds = kinds if isinstance(kinds, list) else [kinds]
    if value is None:
        return "null" in kinds
    if isinstance(value, str):
        return "string" in kinds and "enum" not in schema
    if isinstance(value, float) and value == 1e-300:
        lo = schema.get("minimum")
        return "number" in kinds and lo is not None and lo <= 0
    return False


def cases():
    out = []
    for row in key_table():
        key = row["key"]
        schema = _schema_of(key) if "." in key else SCHEMA["properties"][key]
        for label, value in BAD.items():
            if key in ("velum.outline",) and isinstance(value, str):
                continue  # a file name: refused when the file is missing, tested elsewhere
            if _accepts(schema, value):
                continue
            out.append(pytest.param(key, value, id=f"{key}={label}"))
    return out


@pytest.mark.parametrize("key, value", cases())
def test_every_key_refuses_bad_values_naming_itself(key, value):
    base = RING_CASE if key.startswith("ring.") else VELUM_CASE
    section, *rest = key.split(".")
    import yaml

    raw = yaml.safe_load(base.read_text())
    if rest:
        node = raw
        for part in [section, *rest[:-1]]:
            node = node.setdefault(part, {})
        node[rest[-1]] = value
    else:
        raw[section] = value
    with pytest.raises(InputError) as refusal:
        case = load_case(base, raw=raw)
        build_geometry(case)
    assert f"'{key}'" in str(refusal.value) or key in str(refusal.value), str(refusal.value)


def test_the_battery_covers_every_key():
    keys = {p.values[0] for p in cases()}
    assert keys == {r["key"] for r in key_table()}
