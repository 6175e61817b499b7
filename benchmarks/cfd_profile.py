"""Where a steady run's time goes, by OpenFOAM's own profiling, and what another pressure
solver changes: each channel run at level small to the pipeline's own verdict
(runTimeControl's stop, the judge's continuation) with `profiling` on in controlDict.

    .venv/bin/python benchmarks/cfd_profile.py [--ranks 1]
        [--p-solver "solver PCG; preconditioner DIC; tolerance 1e-08; relTol 0.05;"]
        [CHANNEL ...]

Prints, per channel and p solver (the production one of system/fvSolution, GAMG, and the
given one): status, iterations, solver time, milliseconds an iteration, and the shares of the
run in OpenFOAM's profiling: the pressure solves (two a SIMPLE iteration: one non-orthogonal
corrector), the momentum solve, the k and omega solves, the function objects, and the rest
(the equations' assembly, gradients, fluxes and the turbulence model's own work, which
v1912's profiling does not split); for the changed solver, its flow rate and pressure drop
against the production run (relative). The 15 s bar is a run at level small on 2
cores. Default channels: cosine_bump_re2000 and, when present, the baseline's shapes.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from cfd_steady_small import ROOT, default_channels, relative_changes, run  # noqa: E402

from pipeline.channels import channel_path  # noqa: E402
from pipeline.foam.case import time_dirs  # noqa: E402
from pipeline.params import channel_mesh_config  # noqa: E402
from pipeline.settings import load_config  # noqa: E402

PROFILING = """
profiling
{
    active      true;
    cpuInfo     false;
    memInfo     false;
    sysInfo     false;
}
"""

#: The shares printed: a name and the profiling entries (descriptions) it sums.
SHARES = {"p": ("fvMatrix::solve.p",), "U": ("fvMatrix::solve.U",),
          "k,omega": ("fvMatrix::solve.k", "fvMatrix::solve.omega"),
          "function objects": ("functionObjects.execute()",)}


def set_p_solver(fv_solution: Path, body: str) -> None:
    """Replace the body of the steady p solver's block of system/fvSolution."""
    text = fv_solution.read_text()
    match = re.search(r"(\n    p\n    \{)[^}]*(\})", text)
    if match is None:
        raise SystemExit(f"{fv_solution}: no p block (the fvSolution template changed)")
    lines = "".join(f"        {item.strip()};\n" for item in body.split(";") if item.strip())
    fv_solution.write_text(text[:match.end(1)] + "\n" + lines + "    " + text[match.start(2):])


def read_profiling(case: Path) -> dict[str, float]:
    """Total time (s) of every entry of the last time directory's uniform/profiling, by
    description; the run's own as ``"run"``."""
    text = (time_dirs(case)[-1] / "uniform" / "profiling").read_text()
    entries = {m.group(1): float(m.group(2)) for m in re.finditer(
        r'description\s+"([^"]*)";\s*calls\s+\d+;\s*totalTime\s+([0-9.eE+-]+);', text)}
    entries["run"] = next(v for k, v in entries.items() if k.startswith("time.run()"))
    return entries


def profiled_run(channel_file: Path, ranks: int, config: dict, p_solver: str | None) -> dict:
    def prepare(case: Path) -> None:
        control = case / "system" / "controlDict"
        control.write_text(control.read_text() + PROFILING)
        if p_solver:
            set_p_solver(case / "system" / "fvSolution", p_solver)

    with tempfile.TemporaryDirectory() as tmp:
        summary = run(channel_file, ranks, Path(tmp), config, prepare=prepare)
        summary["profiling"] = read_profiling(Path(tmp) / "case") if summary[
            "iterations"] else None
    return summary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ranks", type=int, default=1)
    parser.add_argument("--p-solver", default=None,
                        help="the body of p's solver block, entries separated by ';'")
    parser.add_argument("channels", nargs="*")
    args = parser.parse_args()
    if args.ranks < 1:
        parser.error(f"--ranks must be at least 1, got {args.ranks}")
    config = load_config()
    names = args.channels or default_channels()
    shares = "".join(f" {name:>8.8s}" for name in [*SHARES, "rest"])
    print(f"{'channel':20s} {'p solver':8s} status        iterations  solve_s  ms/it{shares}"
          f" {'d_flow':>9s} {'d_dp':>9s}")
    for name in names:
        channel_file = channel_path(name, ROOT)
        settings = {**config, "mesh": channel_mesh_config(config, name)}  # as the mesh rule
        base = None
        for p_solver in [None] + ([args.p_solver] if args.p_solver else []):
            s = profiled_run(channel_file, args.ranks, settings, p_solver)
            base = s if base is None else base
            line = (f"{name:20s} {'given' if p_solver else 'GAMG':8s} {s['status']:13s} "
                    f"{s['iterations']:10d} {s['wall_time_s']:8.1f} "
                    f"{1e3 * s['wall_time_s'] / max(s['iterations'], 1):6.1f}")
            prof = s["profiling"]
            if prof:
                parts = {key: sum(prof.get(d, 0.0) for d in ds) for key, ds in SHARES.items()}
                parts["rest"] = prof["run"] - sum(parts.values())
                line += "".join(f" {100 * v / prof['run']:7.0f}%" for v in parts.values())
            if s is not base:
                line += " " + relative_changes(s, base)
            print(line, flush=True)


if __name__ == "__main__":
    main()
