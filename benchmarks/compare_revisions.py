"""The reduced solver's speed at a git revision against the working tree, interleaved.

    .venv/bin/python benchmarks/compare_revisions.py REV [--pairs 10] [--case CASE_FILE]

A shared machine's speed drifts by tens of per cent within minutes, so "before" and "after"
measured minutes apart can differ more than the change does. This runs the two codes in
alternation, ``--pairs`` times: REV from ``git archive`` on ``PYTHONPATH`` (byte-compiled like
the working tree, so neither pays for compiling its sources), each pair as (1) one process
running the case five times in process and reporting the best solver ``wall_time_s`` and its
``build_time_s``, (2) the whole ``reduced-model run CASE --quiet`` process, every output
written; CASE_FILE defaults to cases/paper/baseline.yaml. One core (OMP/BLAS threads 1).
Prints each pair and then, per code, the mean and the best, and the mean ratio new / old.
"""

from __future__ import annotations

import argparse
import compileall
import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOLVER_PROBE = """
import json, sys
from reduced_model.io.case import load_case
from reduced_model.runner import run_case
case = load_case(sys.argv[1])
best = min((run_case(case) for _ in range(5)), key=lambda r: r.run.wall_time_s)
print(json.dumps([best.run.wall_time_s, best.run.build_time_s]))
"""


def export(rev: str, into: Path) -> Path:
    """The tree of ``rev`` in ``into`` (git archive), byte-compiled."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", "--format=tar", rev],
                             check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, filter="data")
    compileall.compile_dir(str(into), quiet=1)
    return into


def measure(code_root: Path, case: Path, work: Path, env: dict) -> tuple[float, float, float]:
    """(best solver wall_time_s, its build_time_s, the whole run process's wall time)."""
    env = {**env, "PYTHONPATH": str(code_root)}
    out = subprocess.run([sys.executable, "-c", SOLVER_PROBE, str(case)], check=True,
                         capture_output=True, text=True, env=env, cwd=code_root)
    solver_s, build_s = json.loads(out.stdout.strip().splitlines()[-1])
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "reduced_model", "run", str(case), "--out",
                    str(work / "run"), "--quiet"], check=True, capture_output=True, env=env,
                   cwd=code_root)
    return solver_s, build_s, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="a git revision (the code before)")
    parser.add_argument("--pairs", type=int, default=10)
    parser.add_argument("--case", type=Path, default=ROOT / "cases" / "paper" / "baseline.yaml")
    args = parser.parse_args()
    if args.pairs < 1:
        parser.error(f"--pairs must be >= 1, got {args.pairs}")
    case = args.case.resolve()
    if not case.is_file():
        parser.error(f"--case {args.case}: no such file")
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
           "MKL_NUM_THREADS": "1"}
    compileall.compile_dir(str(ROOT / "reduced_model"), quiet=1)
    compileall.compile_dir(str(ROOT / "channel_format"), quiet=1)
    with tempfile.TemporaryDirectory() as tmp:
        old_root = export(args.rev, Path(tmp) / "old")
        codes = {args.rev: old_root, "working tree": ROOT}
        figures: dict[str, list[tuple[float, float, float]]] = {name: [] for name in codes}
        print(f"{'pair':>4} {'code':14s} {'solver_s':>8} {'build_s':>7} {'process_s':>9}")
        for k in range(args.pairs):
            for name, root in codes.items():
                with tempfile.TemporaryDirectory(dir=tmp) as work:
                    row = measure(root, case, Path(work), env)
                figures[name].append(row)
                print(f"{k + 1:4d} {name[:14]:14s} {row[0]:8.3f} {row[1]:7.3f} {row[2]:9.3f}",
                      flush=True)
        print(f"{'':4s} {'code':14s} {'solver mean / best':>20s} {'process mean / best':>21s}")
        for name, rows in figures.items():
            solver, process = [r[0] for r in rows], [r[2] for r in rows]
            print(f"{'':4s} {name[:14]:14s} {statistics.mean(solver):9.3f} / {min(solver):.3f}"
                  f" {statistics.mean(process):10.3f} / {min(process):.3f}")
        old, new = figures[args.rev], figures["working tree"]
        ratio = [b[2] / a[2] for a, b in zip(old, new)]
        solver_ratio = [b[0] / a[0] for a, b in zip(old, new)]
        print(f"new / old, mean over pairs: solver {statistics.mean(solver_ratio):.3f}, "
              f"process {statistics.mean(ratio):.3f}")


if __name__ == "__main__":
    main()
