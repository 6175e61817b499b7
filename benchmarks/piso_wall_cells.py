"""A prescribed-flow transient run on wall-resolved cells: PISO (1 outer corrector) against
SIMPLEC-consistent PIMPLE outer passes (transient.outer_correctors), and the steady solution.

    .venv/bin/python benchmarks/piso_wall_cells.py [CHANNEL] [FLOW_THROUGHS] [--json [PATH]]

CHANNEL: a cases/channels/ file with a prescribed flow rate (default cosine_bump_re100, Re 100,
whose steady laminar solution exists); FLOW_THROUGHS: simulated time in flow-through times
(default 2). Meshes it at level small, runs simpleFoam, then pimpleFoam with 1 and 3 outer
correctors from rest, and prints, over the last flow-through time, the inlet pressure's mean and
RMS fluctuation (time-weighted, pipeline.foam.judge.window_statistics) against the steady one,
the throat's wall-cell diffusion number nu dt / dy^2 and the run times; one core, one run
after the other.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from channel_format import load_channel  # noqa: E402
from pipeline import steps  # noqa: E402
from pipeline.channels import channel_path  # noqa: E402
from pipeline.foam.judge import monitored_series, window_statistics  # noqa: E402
from pipeline.foam.run import run_foam  # noqa: E402
from pipeline.settings import complete, load_config  # noqa: E402

sys.path.insert(0, str(ROOT / "benchmarks"))
from report import Report  # noqa: E402


def transient_run(channel_file: Path, work: Path, config: dict, outer: int,
                  flow_throughs: float) -> dict:
    config = complete({**config, "transient": {**config["transient"],
                                               "outer_correctors": outer}})
    case = work / f"outer{outer}"
    steps.case_step(channel_file, work / "mesh.msh", work / "mesh.json", case, 1, config,
                    "laminar_transient")
    period = json.loads((case / "setup.json").read_text())["flow_through_time_s"]
    control = case / "system" / "controlDict"
    control.write_text(re.sub(r"^endTime\s+[^;]+;", f"endTime         {flow_throughs * period};",
                              control.read_text(), flags=re.M))
    start = time.perf_counter()
    run_foam(["pimpleFoam"], case, "pimpleFoam", timeout_s=7200)
    elapsed = time.perf_counter() - start
    last = window_statistics(monitored_series(case)["inletPressure"],
                             (flow_throughs - 1) * period)
    dt = [float(m) for m in re.findall(r"^deltaT = (\S+)", (case / "log.pimpleFoam").read_text(),
                                        flags=re.M)]
    return {"mean": last["mean"], "rms": last["rms"], "dt": dt[-1] if dt else float("nan"),
            "run_s": elapsed}


def main(name: str = "cosine_bump_re100", flow_throughs: float = 2.0,
         json_path: str | None = None) -> None:
    report = Report("piso_wall_cells", "Transient CFD on wall-resolved cells: PISO against "
                    "PIMPLE outer passes")
    config = load_config()
    channel_file = channel_path(name, ROOT)
    channel = load_channel(channel_file)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        steps.mesh_step(channel_file, "small", work / "mesh.msh", work / "mesh.json", config)
        first_cell = json.loads((work / "mesh.json").read_text())["sizes_m"]["throat_first_cell"]
        steps.case_step(channel_file, work / "mesh.msh", work / "mesh.json", work / "steady", 1,
                        config)
        steps.solve_step(channel_file, work / "steady", 1, work / "steady.json", config)
        steady = monitored_series(work / "steady")["inletPressure"][-1, 1]
        print(f"{name}, level small: steady inlet pressure {steady:.5g} m2/s2 (simpleFoam)")
        for outer in (1, 3):
            r = transient_run(channel_file, work, config, outer, flow_throughs)
            diffusion = channel.kinematic_viscosity_m2_s * r["dt"] / first_cell**2
            print(f"  outer correctors {outer}: mean {r['mean']:.5g} ({r['mean'] / steady - 1:+.2%}"
                  f" from steady), RMS {r['rms']:.3g} ({r['rms'] / abs(r['mean']):.2%} of the "
                  f"mean) over flow-through {flow_throughs - 1:g}-{flow_throughs:g}; last dt "
                  f"{r['dt']:.3g} s, throat wall-cell diffusion number {diffusion:.3g}; "
                  f"{r['run_s']:.0f} s", flush=True)
            label = "PISO" if outer == 1 else f"{outer} outer passes"
            report.add(f"{label}: mean inlet pressure from steady ({name})",
                       100 * (r["mean"] / steady - 1), "%")
            report.add(f"{label}: inlet-pressure RMS over its mean",
                       100 * r["rms"] / abs(r["mean"]), "%")
            report.add(f"{label}: throat wall-cell diffusion number", diffusion, "")
            report.add(f"{label}: run time (one core)", r["run_s"], "s")
    report.write(json_path)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("channel", nargs="?", default="cosine_bump_re100")
    parser.add_argument("flow_throughs", nargs="?", type=float, default=2.0)
    parser.add_argument("--json", nargs="?", const="", default=None, metavar="PATH",
                        help="also write the figures as JSON for the Performance page")
    args = parser.parse_args()
    main(args.channel, args.flow_throughs, args.json)
