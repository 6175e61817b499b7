"""The reduced solver's command line.

    reduced-model run CASE.yaml --out DIR [--set KEY=VALUE]...
    reduced-model sweep SWEEP.yaml --out DIR [--jobs N] [--fresh] [--chunk K/N | --merge DIR...]
    reduced-model sensitivity STUDY.yaml --out DIR [same options as sweep]
    reduced-model keys [PREFIX]
    reduced-model outline CASE.yaml [--out PNG]

Exit status: 0 done, 1 a run stopped or a sweep had failed runs, 2 bad input (nothing written),
130 interrupted.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from channel_format import FileFormatError
from reduced_model import __version__
from reduced_model.errors import InputError

EPILOG = """examples:
  reduced-model run cases/paper/baseline.yaml --out results/baseline
  reduced-model run cases/paper/baseline.yaml --out results/stiff --set velum.youngs_modulus_pa=1e6
  reduced-model sweep cases/paper/stiffness_sweep.yaml --out results/stiffness --jobs 2
  reduced-model sensitivity cases/paper/sensitivity.yaml --out results/sensitivity --jobs 2
  reduced-model keys velum
  reduced-model outline cases/examples/custom_outline/case.yaml --out outline.png
"""


def print_warnings(warnings_list) -> None:
    """A run's warnings (its summary's), one line each on stderr."""
    for text in warnings_list:
        print(f"warning: {text}", file=sys.stderr)


def _run(args) -> int:
    from tqdm import tqdm

    from reduced_model.io.case import load_case
    from reduced_model.flow.base import FlowModelRangeWarning
    from reduced_model.io.output import output_lock, run_warnings, validity_reasons, write_run
    from reduced_model.runner import run_case

    from reduced_model.io.output import resolved_destination

    out = resolved_destination(args.out)
    case = load_case(args.case, overrides=args.set)
    duration = case.get("drive.duration_s")
    with output_lock(out):
        with tqdm(total=duration, desc=case.config["name"], unit="s sim", disable=args.quiet,
                  bar_format="{l_bar}{bar}| {n:.3f}/{total:.3f} s [{elapsed}]") as bar, \
                warnings.catch_warnings():
            # gathered into one line of the run's warnings, printed below
            warnings.simplefilter("ignore", FlowModelRangeWarning)
            result = run_case(case, progress=lambda t: bar.update(t - bar.n))
        write_run(result, out, figures=not args.no_figures)
    if result.run.stats.stopped:
        reason = result.run.stats.warnings[-1]
        print_warnings([w for w in run_warnings(result) if w != reason])
        print(f"error: {reason}; wrote {out} with status 'stopped' "
              "(raise solver.max_steps to go on)", file=sys.stderr)
        return 1
    m = result.measures
    breath = " (an expiration)" if m.get("breath") == "expiration" else ""
    print(f"{case.config['name']}{breath}: {result.classification}; airflow left "
          f"{m['volume_ratio'] or 0:.2f} of the rigid airway's, peak flow "
          f"{m['peak_flow_m3s'] * 1e3:.3f} L/s (rigid {m['rigid_peak_flow_m3s'] * 1e3:.3f} L/s), "
          f"NED {m['negative_effort_dependence'] or 0:.2f}; {result.run.stats.accepted} steps in "
          f"{result.run.wall_time_s:.2f} s; wrote {args.out}", flush=True)
    print_warnings(run_warnings(result))
    for reason in validity_reasons(result):
        print(f"outside validity: {reason}; summary.json's status is 'outside_validity': "
              "read no verdict from this run", file=sys.stderr)
    return 0


def _sweep(args) -> int:
    import shutil

    from reduced_model.io.output import output_lock
    from reduced_model.studies import sensitivity
    from reduced_model.studies.sweep import chunk_runs, load_sweep, merge, run_sweep

    if args.jobs < 1:
        raise InputError(f"--jobs {args.jobs}: allowed: an integer >= 1")
    from reduced_model.io.output import resolved_destination

    plan = load_sweep(Path(args.sweep))
    if args.command == "sensitivity" and not sensitivity.is_sensitivity(plan):
        raise InputError(f"{args.sweep}: key 'sample.method' must be saltelli for a "
                         "sensitivity study (got "
                         f"{plan.definition.get('sample', {}).get('method', 'a grid')!r})")
    out = resolved_destination(args.out)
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
    warned = [r for r in rows if r.get("warnings")]
    outside = [r for r in rows if r.get("validity", "within") not in ("within", "")]
    if outside:
        print(f"warning: {len(outside)} of {len(rows)} runs lie outside the models' validity "
              f"(column 'validity' of {args.out}/sweep.csv): read no verdict from them",
              file=sys.stderr)
    if len(rows) <= 50:
        for row in rows:
            values = ", ".join(f"{k}={row[k]}" for k in plan.keys)
            print(f"{values}: {row.get('classification') or row.get('error')}")
    if warned:
        print(f"warning: {len(warned)} of {len(rows)} runs have warnings (column 'warnings' "
              f"of {args.out}/sweep.csv)", file=sys.stderr)
    print(f"wrote {args.out}/sweep.csv ({len(rows)} runs, {len(failed)} failed)")
    if sensitivity.is_sensitivity(plan) and (out / "sensitivity.json").exists():
        print_sensitivity(out)
    return 1 if failed else 0


def print_sensitivity(out: Path) -> None:
    """The inputs that decide each output, by total index, from OUT/sensitivity.json."""
    import json

    summary = json.loads((out / "sensitivity.json").read_text())
    for name, entry in summary["outputs"].items():
        ranking = ", ".join(entry["ranking_by_ST"][:3]) or "none (no variance)"
        width = entry["widest_ST_half_width"]
        print(f"{name}: decided by {ranking} (total indices; widest 95 % half-width "
              f"{'n/a' if width is None else f'{width:.3f}'}, {entry['dropped_blocks']} "
              f"block(s) left out)")
    if not summary["within_half_width_bar"]:
        print(f"warning: a total index's interval is wider than "
              f"+-{summary['half_width_bar']}: raise sample.n (indices.csv)", file=sys.stderr)
    print(f"wrote {out}/indices.csv, sensitivity_indices.png, classification_share.png")


def _keys(args) -> int:
    from reduced_model.io.case import key_table

    rows = key_table(args.prefix or "")
    if not rows:
        sections = dict.fromkeys(r["key"].split(".")[0] for r in key_table())
        raise InputError(f"keys {args.prefix!r}: no case key starts with it; the sections are "
                         f"{', '.join(sections)}")
    width = max(len(r["key"]) for r in rows)
    for r in rows:
        print(f"{r['key']:<{width}}  default {r['default']!r}; {r['allowed']}")
        if r["meaning"]:
            print(f"{'':<{width}}  {r['meaning']}")
    return 0


def _outline(args) -> int:
    from reduced_model.io.case import load_case
    from reduced_model.io.outline_plot import draw_outline
    from reduced_model.runner import build_geometry

    case = load_case(args.case, overrides=args.set)
    geometry = build_geometry(case)
    out = Path(args.out) if args.out else Path(f"{Path(args.case).stem}_outline.png")
    draw_outline(geometry, out, title=f"{case.config['name']} ({args.case})")
    print(f"{len(geometry.outline)} edges; attached (clamped): "
          f"{_ranges(geometry.attached_edges)}; airway face: {_ranges(geometry.airway_edges)}; "
          f"wrote {out}")
    return 0


def _ranges(edges) -> str:
    """[0, 1, 2, 5] -> '0-2, 5'."""
    edges = sorted(int(e) for e in edges)
    if not edges:
        return "none"
    parts, start = [], edges[0]
    for a, b in zip(edges, edges[1:] + [None]):
        if b != a + 1:
            parts.append(f"{start}" if start == a else f"{start}-{a}")
            start = b
    return ", ".join(parts)


def _study_options(parser) -> None:
    """The options a sweep and a sensitivity study share."""
    parser.add_argument("--out", required=True,
                        help="study folder: sweep.csv, runs/, plan.json, pictures, summary.json")
    parser.add_argument("--jobs", type=int, default=1,
                        help="runs in parallel, one process and one BLAS thread each "
                        "(default 1)")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument("--fresh", action="store_true",
                        help="start over: remove OUT's earlier runs instead of resuming them")
    parser.add_argument("--chunk", metavar="K/N",
                        help="run only the K-th of N slices of the runs (0-based), no pictures")
    parser.add_argument("--merge", nargs="+", metavar="CHUNK_DIR",
                        help="merge the chunks' results into OUT (tables, pictures)")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="reduced-model", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="The reduced fluid-structure solver of velum collapse: a 2D FE velum "
                    "loaded by quasi-steady 1D flow through the airway, integrated over a "
                    "breath (Payan, Pelorson & Perrier).", epilog=EPILOG)
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    run = sub.add_parser("run", help="run one case", description="Run one case file: the "
                         "velum over the drive's breath; writes timeseries.csv, summary.json, "
                         "shapes/, the velum's VTU series and figures into OUT.")
    run.add_argument("case", help="case file (YAML); every key it leaves out has its default "
                     "(reduced-model keys)")
    run.add_argument("--out", required=True,
                     help="output folder; written aside and moved into place at the end (an "
                          "earlier result folder there is replaced as a whole)")
    run.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                     help="override a case key by its dotted name, e.g. "
                          "velum.youngs_modulus_pa=2e4; repeatable")
    run.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_run)
    sweep = sub.add_parser("sweep", help="run a parameter sweep or sampled study",
                           description="Run every case of a sweep file (a grid under 'vary' "
                           "or samples under 'sample'); rows are written as runs end, and the "
                           "same command again resumes, skipping the runs already done.")
    sweep.add_argument("sweep", help="sweep file (YAML): base, vary or sample, set")
    _study_options(sweep)
    sweep.set_defaults(func=_sweep)
    sens = sub.add_parser("sensitivity", help="run a global sensitivity study (Sobol' "
                          "indices)", description="Run a sweep file with sample.method "
                          "saltelli (Saltelli's design, SALib) like a sweep, resumable and "
                          "chunked; then Sobol' first-order and total indices with bootstrap "
                          "intervals of the volume ratio, the first closure time, NED and "
                          "the apnea verdict: OUT/indices.csv, sensitivity.json and the "
                          "pictures.")
    sens.add_argument("sweep", metavar="study", help="sweep file (YAML) with sample.method "
                      "saltelli")
    _study_options(sens)
    sens.set_defaults(func=_sweep)
    keys = sub.add_parser("keys", help="list the case keys with their defaults and ranges",
                          description="Every case key (or those under PREFIX): its default, "
                          "the allowed values and its meaning and source.")
    keys.add_argument("prefix", nargs="?", default="",
                      help="a section or dotted key, e.g. velum or drive.pmax_pa")
    keys.set_defaults(func=_keys)
    outline = sub.add_parser("outline", help="draw a case's outline with its numbered edges",
                             description="Draw the case's velum (or ring) and wall with every "
                             "edge numbered, the attached (clamped) edges and the airway face "
                             "marked: the picture to pick velum.attached_edges and "
                             "velum.airway_edges from.")
    outline.add_argument("case", help="case file (YAML)")
    outline.add_argument("--out", help="PNG to write (default: CASE_outline.png here)")
    outline.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                         help="override a case key by its dotted name; repeatable")
    outline.set_defaults(func=_outline)
    return parser


def main(argv=None) -> int:
    from reduced_model.processes import (Terminated, interruption, keep_lost_interrupts,
                                         terminate_as_interrupt)

    args = build_parser().parse_args(argv)
    if argv is None:  # the program itself, not a caller in Python: SIGTERM ends it as Ctrl-C
        terminate_as_interrupt()
        keep_lost_interrupts()
    try:
        return args.func(args)
    except (InputError, FileFormatError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BaseException as exc:
        stop = interruption(exc)
        if stop is None:
            raise
        if isinstance(stop, Terminated):
            print("terminated: nothing was written", file=sys.stderr)
            return 143
        print("interrupted: nothing was written", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
