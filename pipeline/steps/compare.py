"""Every flow model against one CFD result (rules compare, compare_laminar)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

from channel_format import ChannelError, load_channel
from pipeline import plots, response, tables
from pipeline.compare import compare_models, reduced_answer
from pipeline.post import read_wall_csv


def compare_step(channel_file: Path, summary_json: Path, walls_csv: Path, comparison_json: Path,
                 errors_csv: Path, pressure_png: Path, states_npz: Path | None = None) -> None:
    """Every flow model against one CFD result: comparison.json (a list of rows, the
    production model first), errors.csv (the same rows as a table) and wall_pressure.png.
    ``states_npz``: the reduced run's velum states, for a channel made by it (the one-way
    response check, pipeline.response)."""
    channel = load_channel(channel_file)
    summary = json.loads(summary_json.read_text())
    profiles = read_wall_csv(walls_csv)
    velum = response.read_state(states_npz, channel.name) if states_npz else None
    if states_npz and velum is None:
        raise ChannelError(f"{states_npz}: no velum state for channel {channel.name}")
    rows = compare_models(channel, summary, profiles or None, velum=velum)
    dp = summary.get("pressure_drop_pa")
    if profiles and dp:
        answers = {}
        for row in rows:
            if dp > 0 and row.get("flow_rate_reduced_m3s") is not None:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    answers[row["flow_model"]] = reduced_answer(channel, dp,
                                                                model=row["flow_model"])
        plots.wall_pressure_plot(profiles, answers, channel, pressure_png,
                                 production=rows[0]["flow_model"])
    else:
        plots.no_solution_picture(channel.name, summary["status"],
                                  summary.get("status_message", ""), pressure_png)
    tables.write_csv(rows, tables.ERROR_COLUMNS, errors_csv)
    comparison_json.write_text(json.dumps(rows, indent=2, default=float))
