"""Both CFD codes on the same laminar channels at one level: OpenFOAM (SIMPLE, mesh to summary)
against the finite-element Newton code (mesh to outputs), their wall times and the ratio, and
how far their answers are apart.

    .venv/bin/python benchmarks/fe_cfd.py [--level small] [--json [PATH]] [CHANNEL ...]
    .venv/bin/python benchmarks/fe_cfd.py --study [--json [PATH]] [CHANNEL ...]

CHANNEL: names of channel files; default the laminar ones (poiseuille, cosine_bump_re100,
cosine_bump_re300, bfs_re100, and the in-vitro ring's shapes where results/channels/ has
them). A channel only one code solves has no ratio: its bar is not met. One run at a time,
nothing else running. The bar: the finite-element code at least 5 times faster at level small
on the laminar channels.
With ``--study``: the finite-element code's three levels of each channel, the bar under a
minute a channel.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.cfd_steady_small import run as openfoam_run  # noqa: E402
from benchmarks.report import Report  # noqa: E402
from pipeline import steps  # noqa: E402
from pipeline.channels import channel_path  # noqa: E402
from pipeline.params import channel_mesh_config  # noqa: E402
from pipeline.settings import load_config  # noqa: E402

LAMINAR = ["poiseuille", "cosine_bump_re100", "cosine_bump_re300", "bfs_re100"]


def laminar_channels() -> list[str]:
    """:data:`LAMINAR` and the in-vitro ring's shapes where the pipeline has written them."""
    return LAMINAR + sorted(p.stem for p in (ROOT / "results" / "channels").glob("ring_t*.yaml"))


def fe_run(channel_file: Path, level: str, work: Path, config: dict,
           initial: Path | None = None) -> dict:
    start = time.perf_counter()
    steps.fe_solve_step(channel_file, level, work / "summary.json", work / "walls.csv",
                        work / "fields.vtu", config, state_npz=work / "state.npz",
                        initial_npz=initial)
    summary = json.loads((work / "summary.json").read_text())
    summary["total_s"] = time.perf_counter() - start
    return summary


def study(names: list[str], report: Report, base: dict) -> None:
    """The finite-element code's three-level study of each channel as the workflow runs it
    (small, then medium and fine from the coarser level's solution), mesh to outputs; the
    bar: under a minute a channel on 2 cores."""
    print(f"{'channel':22s} {'level':7s} {'status':14s} {'newton':>6s} {'total s':>8s}")
    for name in names:
        config = {**base, "mesh": channel_mesh_config(base, name)}
        total, initial, statuses = 0.0, None, []
        with tempfile.TemporaryDirectory() as work:
            for level in ("small", "medium", "fine"):
                folder = Path(work) / level
                folder.mkdir()
                s = fe_run(channel_path(name), level, folder, config, initial)
                initial, total = folder / "state.npz", total + s["total_s"]
                statuses.append(s["status"])
                print(f"{name:22s} {level:7s} {s['status']:14s} {s['newton_steps']:6d} "
                      f"{s['total_s']:8.2f}", flush=True)
        report.add(f"{name}: three levels by finite elements", total, "s", bar=60.0,
                   note=", ".join(statuses))
        print(f"{name:22s} three levels {total:.1f} s (bar: under 60 s)")


def relative(a: dict, b: dict, key: str) -> float | None:
    return a[key] / b[key] - 1 if a.get(key) is not None and b.get(key) else None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("channels", nargs="*", default=None)
    parser.add_argument("--level", default="small", choices=["small", "medium", "fine"])
    parser.add_argument("--json", nargs="?", const="", default=None, metavar="PATH")
    parser.add_argument("--study", action="store_true",
                        help="time the finite-element code's three-level study instead")
    args = parser.parse_args(argv)
    args.channels = args.channels or laminar_channels()
    if args.study:
        report = Report("fe_cfd_study", "The finite-element code's three-level study")
        study(args.channels, report, load_config())
        report.write(args.json)
        return 0
    report = Report("fe_cfd", f"The two CFD codes at level {args.level}: wall time")
    base = load_config()
    print(f"{'channel':22s} {'code':9s} {'status':14s} {'cells':>7s} {'iters':>6s} "
          f"{'total s':>8s} {'Q diff':>9s} {'dp diff':>9s}")
    ratios = []
    for name in args.channels:
        config = {**base, "mesh": channel_mesh_config(base, name)}
        channel_file = channel_path(name)
        with tempfile.TemporaryDirectory() as foam_dir, tempfile.TemporaryDirectory() as fe_dir:
            if args.level != "small":
                raise SystemExit("the OpenFOAM side of this benchmark runs level small")
            foam = openfoam_run(channel_file, 2, Path(foam_dir), config)
            fe = fe_run(channel_file, args.level, Path(fe_dir), config)
        for code, s in (("openfoam", foam), ("fe_newton", fe)):
            dq, dp = relative(fe, foam, "flow_rate_m3s"), relative(fe, foam, "pressure_drop_pa")
            print(f"{name:22s} {code:9s} {s['status']:14s} {s.get('cells', 0):7d} "
                  f"{s.get('iterations', 0):6d} {s['total_s']:8.2f} "
                  + (f"{dq:+9.2e} {dp:+9.2e}" if code == "fe_newton" and dq is not None
                     and dp is not None else f"{'':9s} {'':9s}"), flush=True)
        statuses = f"OpenFOAM {foam['status']}, finite elements {fe['status']}"
        report.add(f"{name}: OpenFOAM, mesh to summary", foam["total_s"], "s",
                   note=foam["status"])
        report.add(f"{name}: finite elements, mesh to summary", fe["total_s"], "s",
                   note=fe["status"])
        if foam["status"] == fe["status"] == "steady":
            ratio = foam["total_s"] / fe["total_s"]
            ratios.append(f"{name} {ratio:.1f}")
            report.add(f"{name}: OpenFOAM's time over the finite elements'", ratio, "x",
                       bar=5.0, bar_kind="min")
        else:  # a time to an answer only one code gives is no speed-up: the bar is not met
            ratios.append(f"{name} none ({statuses})")
            report.figures.append({"name": f"{name}: OpenFOAM's time over the finite "
                                   "elements'", "value": None, "unit": "x", "bar": 5.0,
                                   "bar_kind": "min", "met": False, "note": statuses})
    print(f"ratio OpenFOAM / finite elements: {'; '.join(ratios)} (bar: at least 5)")
    report.write(args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
