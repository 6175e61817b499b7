"""The settings each workflow rule gets as its params where they differ from one channel or
reference to another. Snakemake reruns a job whose params changed, so what these return is
tracked and this file is no rule's input (as the schema is none)."""

from __future__ import annotations

import jsonschema

from pipeline.channels import RING_SHAPE_PREFIX
from pipeline.settings import complete


def channel_mesh_config(config: dict, name: str) -> dict:
    """The mesh section a channel is meshed with: ``config["mesh"]``, for the in-vitro
    ring's shapes (``ring_tT``) ``config["invitro"]["mesh"]`` over it, and the channel's own
    entry of ``config["mesh_by_channel"]`` over both (validated against the mesh section's
    keys and ranges)."""
    filled = complete(config)
    mesh = dict(filled["mesh"])
    if name.startswith(RING_SHAPE_PREFIX):
        mesh.update(filled["invitro"]["mesh"])
    own = filled["mesh_by_channel"].get(name, {})
    mesh.update(own)
    try:
        return complete({"mesh": mesh})["mesh"]
    except jsonschema.ValidationError as exc:
        raise ValueError(f"config/config.yaml: mesh_by_channel.{name} ({own}): {exc.message} "
                         "(the mesh section's keys and ranges, "
                         "workflow/schemas/config.schema.yaml)") from None


def changed_from_defaults(section: str, values: dict) -> dict:
    """The entries of ``values`` (a completed config section) that differ from the schema's
    defaults: what a job's command line needs to carry, the rest being filled in again."""
    defaults = complete({})[section]
    return {k: v for k, v in values.items() if k not in defaults or defaults[k] != v}


def second_reference_transient(config: dict) -> dict:
    """The transient section the second reference (transient laminar, time-averaged) runs
    with: ``config["transient"]`` and ``config["model_form_transient"]`` over it."""
    filled = complete(config)
    transient = {**filled["transient"], **filled["model_form_transient"]}
    complete({"transient": transient})
    return transient
