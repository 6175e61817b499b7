"""The in-vitro ring (cases/invitro/latex_cylinder.yaml): its convergence and speed.

Prints, one core:
- mesh convergence: the flow series at ring.mesh_size_m = 0.6, 0.3, 0.15 mm (the default) against
  0.075 mm (four elements through the wall), as a fraction of its peak, and the volume ratio;
- time-step convergence (h = 0.3 mm): the flow series at solver.rtol = 1e-2, 1e-3, 1e-4 against
  1e-5, as a fraction of its peak;
- the default case's solver time, steps and Newton iterations per step.
Run: .venv/bin/python benchmarks/invitro.py [--json [PATH]]   (several minutes)
"""

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from reduced_model.io.case import load_case  # noqa: E402
from reduced_model.runner import run_case  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from report import Report, arguments  # noqa: E402

CASE = Path(__file__).resolve().parents[1] / "cases" / "invitro" / "latex_cylinder.yaml"
TIMES = np.linspace(0, 0.25, 41)


def run(*overrides):
    result = run_case(load_case(CASE, overrides=list(overrides)))
    records = result.run.records
    t = np.array([r.t_s for r in records])
    flow = np.interp(TIMES, t, [r.flow.flow_m3s for r in records])
    return flow, result


def main():
    args = arguments(__doc__.splitlines()[0])
    report = Report("invitro", "The in-vitro ring: mesh and time-step convergence, speed")
    print("mesh convergence (flow series vs h = 0.075 mm, fraction of its peak)")
    meshes = {h: run(f"ring.mesh_size_m={h}") for h in (6e-4, 3e-4, 1.5e-4, 7.5e-5)}
    ref_flow, ref = meshes[7.5e-5]
    for h in (6e-4, 3e-4, 1.5e-4):
        flow, result = meshes[h]
        report.add(f"flow series at h = {h * 1e3:.3f} mm against 0.075 mm, of its peak",
                   100 * np.abs(flow - ref_flow).max() / ref_flow.max(), "%")
        report.add(f"volume ratio at h = {h * 1e3:.3f} mm minus the finest's",
                   result.measures["volume_ratio"] - ref.measures["volume_ratio"], "")
        print(f"  h = {h * 1e3:.3f} mm: {np.abs(flow - ref_flow).max() / ref_flow.max():.2%}, "
              f"volume ratio {result.measures['volume_ratio']:.5f} "
              f"(finest {ref.measures['volume_ratio']:.5f}), {result.model.body.n_dofs} "
              f"unknowns, solver {result.run.wall_time_s:.1f} s")
    print("time-step convergence (h = 0.3 mm; flow series vs rtol = 1e-5, fraction of peak)")
    steps = {r: run("ring.mesh_size_m=3e-4", f"solver.rtol={r}", "solver.atol_m=1e-9")
             for r in (1e-2, 1e-3, 1e-4, 1e-5)}
    ref_flow = steps[1e-5][0]
    for r in (1e-2, 1e-3, 1e-4):
        flow, result = steps[r]
        report.add(f"flow series at rtol {r:g} against 1e-5, of its peak",
                   100 * np.abs(flow - ref_flow).max() / ref_flow.max(), "%")
        print(f"  rtol {r:g}: {np.abs(flow - ref_flow).max() / ref_flow.max():.3%} "
              f"({result.run.stats.accepted} steps)")
    _, result = meshes[1.5e-4]
    stats = result.run.stats
    print(f"default case: solver {result.run.wall_time_s:.1f} s, {stats.accepted} steps "
          f"({stats.rejected} rejected), "
          f"{stats.newton_iterations / (stats.accepted + stats.rejected):.2f} Newton "
          f"iterations per step, {stats.jacobians} Jacobians, {result.classification}, "
          f"volume ratio {result.measures['volume_ratio']:.3f}")
    report.add("default case: solver time", result.run.wall_time_s, "s")
    report.add("default case: Newton iterations per step",
               stats.newton_iterations / (stats.accepted + stats.rejected), "")
    report.write(args.json)


if __name__ == "__main__":
    main()
