"""Wall time of one steady CFD run at level small (mesh, case, solve, post), on 1 and 2 ranks.

    .venv/bin/python benchmarks/cfd_steady_small.py [CHANNEL ...]

CHANNEL: names of cases/channels/ files or of results/channels/ (the baseline's and the in-vitro
ring's shapes, after `snakemake verify`); default: cosine_bump_re2000 and, when present, the
baseline's shapes. One run at a time, nothing else running: the bar is a steady run
at level small within 15 s on 2 cores.
Prints, per channel and rank count: status, model, cells, iterations, solver time, total time.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from pipeline import steps  # noqa: E402
from pipeline.channels import channel_path  # noqa: E402
from pipeline.params import channel_mesh_config  # noqa: E402
from pipeline.settings import load_config  # noqa: E402


def run(channel_file: Path, ranks: int, work: Path, config: dict, prepare=None) -> dict:
    """Mesh, case, solve and post at level small in ``work``; ``prepare(case)``, if given,
    edits the case before the solve."""
    start = time.perf_counter()
    steps.mesh_step(channel_file, "small", work / "mesh.msh", work / "mesh.json", config)
    steps.case_step(channel_file, work / "mesh.msh", work / "mesh.json", work / "case", ranks,
                    config)
    if prepare is not None:
        prepare(work / "case")
    steps.solve_step(channel_file, work / "case", ranks, work / "solve.json", config)
    steps.post_step(channel_file, work / "case", work / "solve.json", work / "mesh.json",
                    "small", work / "summary.json", work / "walls.csv", work / "velocity.png",
                    config)
    summary = json.loads((work / "summary.json").read_text())
    summary["total_s"] = time.perf_counter() - start
    return summary


def default_channels() -> list[str]:
    """The 15 s bar's channels: cosine_bump_re2000 and, when present, the baseline's shapes."""
    return ["cosine_bump_re2000"] + sorted(
        p.stem for p in (ROOT / "results" / "channels").glob("baseline_t*.yaml"))


def relative_changes(summary: dict, base: dict) -> str:
    """A run's flow rate and pressure drop against ``base``'s (relative), "-" where either run
    has none (diverged, failed)."""
    return " ".join(
        f"{summary[k] / base[k] - 1:+9.1e}" if summary.get(k) is not None and base.get(k)
        else f"{'-':>9s}" for k in ("flow_rate_m3s", "pressure_drop_pa"))


def main(names: list[str]) -> None:
    config = load_config()
    names = names or default_channels()
    print(f"{'channel':22s} ranks status        model      cells  iterations  solve_s  total_s")
    for name in names:
        channel_file = channel_path(name, ROOT)
        settings = {**config, "mesh": channel_mesh_config(config, name)}  # as the mesh rule
        for ranks in (1, 2):
            with tempfile.TemporaryDirectory() as tmp:
                s = run(channel_file, ranks, Path(tmp), settings)
            print(f"{name:22s} {ranks:5d} {s['status']:13s} {s['model']:9s} {s['cells']:6d} "
                  f"{s['iterations']:11d} {s['wall_time_s']:8.1f} {s['total_s']:8.1f}",
                  flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
