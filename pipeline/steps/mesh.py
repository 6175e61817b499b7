"""A channel's gmsh mesh (rule mesh), also a command of its own so that a refused channel
prints one line, not a traceback::

    python -m pipeline.steps mesh CHANNEL LEVEL MSH INFO --settings JSON --log LOG
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from channel_format import ChannelError, load_channel
from pipeline.mesh import MeshTooLarge, mesh_channel
from pipeline.settings import mesh_settings
from pipeline.steps.log import logged


def mesh_step(channel_file: Path, level: str, msh: Path, info_json: Path, config: dict) -> None:
    """The channel's mesh; a valid channel that gmsh cannot mesh gets an empty mesh file and
    ``mesh_kind: failed`` with the reason, which the run and every table report (status
    failed), never a crash of the workflow. An invalid channel file, or a mesh whose run
    would not fit in memory (:func:`pipeline.mesh.check_memory`), stops with its error."""
    channel = load_channel(channel_file)
    try:
        info = mesh_channel(channel, level, msh, mesh_settings(config))
    except MeshTooLarge:
        raise
    except Exception as exc:  # gmsh's own errors are plain Exceptions
        msh.write_text("")
        info = {"level": level, "cells": 0, "mesh_kind": "failed",
                "fallback_reason": f"the mesh failed: {type(exc).__name__}: {exc}",
                "representative_size_m": None, "sizes_m": {}}
    info_json.write_text(json.dumps(info, indent=2))


#: What a step refuses (bad input, a mesh too large): one line on the terminal, the traceback
#: in the step's log (:func:`main`).
REFUSALS = (ChannelError, MeshTooLarge)


def main(argv=None) -> int:
    """The steps that refuse bad input as commands of their own, so that a refusal reaches
    the terminal as one line (the traceback stays in the log) and exit status 2::

        python -m pipeline.steps mesh CHANNEL LEVEL MSH INFO --settings JSON --log LOG
    """
    import argparse

    from reduced_model.processes import die_with_ancestor

    parser = argparse.ArgumentParser(prog="python -m pipeline.steps",
                                     description=main.__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    mesh = commands.add_parser("mesh", help=mesh_step.__doc__.splitlines()[0])
    for name in ("channel", "level", "msh", "info"):
        mesh.add_argument(name)
    mesh.add_argument("--settings", default="{}", help="the pipeline's settings, as JSON")
    mesh.add_argument("--log", required=True)
    args = parser.parse_args(argv)
    die_with_ancestor()
    try:
        with logged(args.log):
            mesh_step(Path(args.channel), args.level, Path(args.msh), Path(args.info),
                      json.loads(args.settings))
    except REFUSALS as exc:
        print(f"refused: {exc} (log: {args.log})", file=sys.stderr, flush=True)
        return 2
    return 0
