"""Stress test of the reduced solver: random valid parameter sets, each run to the end.

    python benchmarks/stress_reduced.py [N] [--jobs J] [--seed S]

Samples N cases uniformly (log-uniformly for E and the gap) over the documented ranges that
matter physically, runs each in a worker with a 60 s limit and prints the counts: finished,
refused (bad input: a CaseError), crashed (any other exception), NaN (a finished run with a
non-finite flow or displacement), over the limit, and the slowest runs. Aim:
N / 0 / 0 / 0, slowest <= 10 s.
"""

import argparse
import multiprocessing
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

RANGES = {  # key: (low, high, log)
    "velum.youngs_modulus_pa": (3e3, 1e7, True),
    "velum.poisson_ratio": (0.0, 0.4999, False),
    "velum.density_kg_m3": (800.0, 2000.0, False),
    "velum.damping_ratio": (0.0, 0.5, False),
    "airway.min_gap_m": (5e-4, 2e-2, True),
    "drive.pmax_pa": (20.0, 3000.0, True),
    "drive.frequency_hz": (0.5, 5.0, False),
    "drive.duration_s": (0.05, 0.5, False),
    "flow.separation_ratio": (1.0, 2.0, False),
}


def sample(rng):
    values = {}
    for key, (lo, hi, log) in RANGES.items():
        values[key] = float(np.exp(rng.uniform(np.log(lo), np.log(hi))) if log
                            else rng.uniform(lo, hi))
    return values


def run_one(values):
    from reduced_model.io.case import CaseError, load_case
    from reduced_model.runner import run_case

    start = time.perf_counter()
    try:
        case = load_case("cases/paper/baseline.yaml",
                         overrides=[f"{k}={v!r}" for k, v in values.items()])
        result = run_case(case)
    except CaseError as exc:
        return "refused", time.perf_counter() - start, str(exc)[:200], values
    except Exception as exc:  # counted, never hidden
        return "crashed", time.perf_counter() - start, f"{type(exc).__name__}: {exc}"[:200], values
    flows = np.array([r.flow.flow_m3s for r in result.run.records])
    dofs = np.array([r.dofs for r in result.run.records])
    finite = np.all(np.isfinite(flows)) and np.all(np.isfinite(dofs))
    status = "finished" if finite else "nan"
    if result.run.stats.stopped:
        status = "stopped"
    return status, time.perf_counter() - start, result.classification, values


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("n", nargs="?", type=int, default=1000)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    work = [sample(rng) for _ in range(args.n)]
    counts, times, notes = {}, [], []
    start = time.perf_counter()
    with multiprocessing.get_context("fork").Pool(args.jobs, maxtasksperchild=20) as pool:
        pending = [pool.apply_async(run_one, (w,)) for w in work]
        for w, job in zip(work, pending):
            try:
                status, seconds, note, values = job.get(timeout=60)
            except multiprocessing.TimeoutError:
                status, seconds, note, values = "over 60 s", 60.0, "", w
            counts[status] = counts.get(status, 0) + 1
            times.append((seconds, status, values))
            if status in ("crashed", "nan", "refused"):
                notes.append((status, note, values))
    wall = time.perf_counter() - start
    print(f"{args.n} random valid cases in {wall:.0f} s with {args.jobs} jobs (seed {args.seed})")
    for status in ("finished", "stopped", "refused", "crashed", "nan", "over 60 s"):
        print(f"  {status:10s} {counts.get(status, 0)}")
    times.sort(key=lambda item: -item[0])
    print(f"  median {np.median([t for t, _, _ in times]):.2f} s")
    for seconds, status, values in times[:5]:
        print(f"  slowest {seconds:6.1f} s {status}: " + ", ".join(
            f"{k.split('.')[-1]}={v:.3g}" for k, v in values.items()))
    for status, note, values in notes[:10]:
        print(f"  {status}: {note}")


if __name__ == "__main__":
    main()
