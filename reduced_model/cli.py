"""Command line: ``reduced-model run CASE.yaml --out DIR [--set key=value]...`` and
``reduced-model sweep SWEEP.yaml --out DIR [--jobs N] [--fresh] [--chunk K/N | --merge DIR...]``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from channel_format import FileFormatError
from reduced_model.errors import InputError


def _run(args) -> int:
    from tqdm import tqdm

    from reduced_model.case import load_case
    from reduced_model.output import output_lock, write_run
    from reduced_model.runner import run_case

    case = load_case(args.case, overrides=args.set)
    out = Path(args.out)
    duration = case.get("drive.duration_s")
    with output_lock(out):
        with tqdm(total=duration, desc=case.config["name"], unit="s sim", disable=args.quiet,
                  bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}]") as bar:
            result = run_case(case, progress=lambda t: bar.update(t - bar.n))
        write_run(result, out, figures=not args.no_figures)
    if result.run.stats.stopped:
        print(f"error: {result.run.stats.warnings[-1]}; wrote {out} with status 'stopped' "
              "(raise solver.max_steps to go on)", file=sys.stderr)
        return 1
    m = result.measures
    print(f"{case.config['name']}: {result.classification}; airflow left "
          f"{m['volume_ratio'] or 0:.2f} of the rigid airway's, peak flow "
          f"{m['peak_flow_m3s'] * 1e3:.3f} L/s (rigid {m['rigid_peak_flow_m3s'] * 1e3:.3f} L/s), "
          f"NED {m['negative_effort_dependence'] or 0:.2f}; {result.run.stats.accepted} steps in "
          f"{result.run.wall_time_s:.2f} s; wrote {args.out}")
    return 0


def _sweep(args) -> int:
    import shutil

    from reduced_model.output import output_lock
    from reduced_model.sweep import chunk_runs, load_sweep, merge, run_sweep

    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: allowed: an integer >= 1")
    plan = load_sweep(Path(args.sweep))
    out = Path(args.out)
    runs = None
    if args.chunk:
        try:
            k, n = (int(v) for v in args.chunk.split("/"))
        except ValueError:
            raise InputError(f"--chunk {args.chunk!r}: expected K/N, for example 0/8") from None
        runs = chunk_runs(len(plan.cases), k, n)
    with output_lock(out):
        if args.merge:
            merge(plan, [Path(d) for d in args.merge], out)
            print(f"merged {len(args.merge)} chunk(s) of {plan.name} into {out}")
            return 0
        if args.fresh and out.exists():
            shutil.rmtree(out)
        rows = run_sweep(plan, out, jobs=args.jobs, progress=not args.quiet, runs=runs)
    failed = [r for r in rows if r["status"] != "ok"]
    if len(rows) <= 50:
        for row in rows:
            values = ", ".join(f"{k}={row[k]}" for k in plan.keys)
            print(f"{values}: {row.get('classification') or row.get('error')}")
    print(f"wrote {args.out}/sweep.csv ({len(rows)} runs, {len(failed)} failed)")
    return 1 if failed else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="reduced-model", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run one case")
    run.add_argument("case", help="case file (YAML)")
    run.add_argument("--out", required=True, help="output folder (replaced as a whole)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a case key by its dotted name; repeatable")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_run)
    sweep = sub.add_parser("sweep", help="run a parameter sweep")
    sweep.add_argument("sweep", help="sweep file (YAML)")
    sweep.add_argument("--out", required=True)
    sweep.add_argument("--jobs", type=int, default=1)
    sweep.add_argument("--quiet", action="store_true")
    sweep.add_argument("--fresh", action="store_true",
                       help="start over: remove OUT's earlier runs instead of resuming them")
    sweep.add_argument("--chunk", metavar="K/N",
                       help="run only the K-th of N slices of the runs (0-based), no pictures")
    sweep.add_argument("--merge", nargs="+", metavar="CHUNK_DIR",
                       help="merge the chunks' results into OUT (tables, pictures)")
    sweep.set_defaults(func=_sweep)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (InputError, FileFormatError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: nothing was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
