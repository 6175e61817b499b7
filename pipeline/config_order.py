"""The settings in one order whatever order a config file lists them in.

Snakemake compares a job's params as written, so the same settings in another order would rerun
it. The workflow puts its config in the schema's order before any rule sees it. This module is
no rule's code input: it changes no value (a bug that did would change the params, which
Snakemake compares), so editing it reruns nothing.
"""

from __future__ import annotations

from pipeline.settings import schema


def schema_ordered(value, sub: dict | None = None):
    """``value`` with every mapping's keys in its schema's order (``properties``; keys the
    schema does not name after them, sorted; a mapping with no schema of its own, sorted);
    list items in place."""
    sub = schema() if sub is None else sub
    if isinstance(value, list):
        return [schema_ordered(v, sub.get("items", {})) for v in value]
    if not isinstance(value, dict):
        return value
    properties = sub.get("properties", {})
    named = [k for k in properties if k in value]
    keys = named + sorted((k for k in value if k not in properties), key=str)
    return {k: schema_ordered(value[k], properties.get(k, {})) for k in keys}
