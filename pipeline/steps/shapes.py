"""The reduced solver's shapes as channel files: the CFD's input (rules reduced_baseline,
reduced_ring)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from channel_format import ChannelError, load_channel, write_channel
from pipeline import response


def reduced_baseline_step(case_file: Path, duration_s: float, shape_interval_s: float,
                          shape_times_s: list[float], names: list[str], run_dir: Path,
                          channel_files: list[Path]) -> None:
    """Run the reduced solver on ``case_file`` (its production defaults, the duration and shape
    interval overridden) into ``run_dir``, and write its shape at each time as a channel file
    (the CFD's input only: walls, fluid, pressure drop; the reduced answer is recomputed by
    the comparison)."""
    from reduced_model import load_case, run_case, write_run

    overrides = [f"drive.duration_s={duration_s}", f"output.shape_interval_s={shape_interval_s}"]
    case = load_case(case_file, overrides=overrides)
    result = run_case(case)
    write_run(result, run_dir)
    records = {round(r.t_s, 9): r for r in result.run.records}
    missing = [t for t in shape_times_s if round(t, 9) not in records]
    if missing:
        raise ChannelError(f"{case_file}: the run has no state at t = {missing} s")
    response.write_states(run_dir / response.STATES_FILE, case_file, overrides, names,
                          shape_times_s, [records[round(t, 9)].dofs for t in shape_times_s])
    for time_s, name, out in zip(shape_times_s, names, channel_files):
        tag = f"_t{time_s:.4f}.yaml"
        matches = sorted((run_dir / "shapes").glob(f"shape_*{tag}"))
        if not matches:
            raise ChannelError(f"{run_dir / 'shapes'}: no shape at t = {time_s} s "
                               f"(files end in {tag})")
        write_channel(replace(load_channel(matches[0]), name=name, reduced={}), out)
