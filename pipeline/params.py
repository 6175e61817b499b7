"""The settings each workflow rule gets as its params where they differ from one channel or
reference to another. Snakemake reruns a job whose params changed, so what these return is
tracked and this file is no rule's input (as the schema is none)."""

from __future__ import annotations

from pipeline.channels import RING_SHAPE_PREFIX
from pipeline.settings import complete


def channel_mesh_config(config: dict, name: str) -> dict:
    """The mesh section a channel is meshed with: ``config["mesh"]``, and for the in-vitro
    ring's shapes (``ring_tT``) ``config["invitro"]["mesh"]`` over it."""
    filled = complete(config)
    mesh = dict(filled["mesh"])
    if name.startswith(RING_SHAPE_PREFIX):
        mesh.update(filled["invitro"]["mesh"])
    return mesh


def second_reference_transient(config: dict) -> dict:
    """The transient section the second reference (transient laminar, time-averaged) runs
    with: ``config["transient"]`` and ``config["model_form_transient"]`` over it."""
    filled = complete(config)
    transient = {**filled["transient"], **filled["model_form_transient"]}
    complete({"transient": transient})
    return transient
