"""The reduced-order velum against the full FE one (its accuracy table).

For the baseline and every run of cases/paper/stiffness_sweep.yaml, prints the largest
difference of the flow and of the tip displacement between solver.reduction=craig_bampton and
none, over 1 ms samples both solvers step on, relative to the full model's peaks: at rtol 1e-4
(where the full model is within 0.3 % of its time-converged answer: the reduction's own error)
and at the production rtol 1e-3 (the reduction's plus both solvers' time errors), with each
model's verdict at the production settings.
Run: .venv/bin/python benchmarks/reduction_accuracy.py [--json [PATH]]
"""

import os

for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from reduced_model import defaults  # noqa: E402
from reduced_model.io.case import load_case  # noqa: E402
from reduced_model.dynamics.coupling import CoupledModel, Drive  # noqa: E402
from reduced_model.runner import build_geometry, build_parameters, run_case  # noqa: E402
from reduced_model.studies.sweep import load_sweep  # noqa: E402

from report import Report, arguments  # noqa: E402

CASES = Path(__file__).resolve().parents[1] / "cases" / "paper"
SAMPLES = np.round(np.arange(1, 250) * 1e-3, 12)


def sampled(run, model):
    tip = int(np.argmax(model.face_points[:, 0]))
    t = np.array([r.t_s for r in run.records])
    index = [int(np.argmin(np.abs(t - x))) for x in SAMPLES]
    flow = np.array([run.records[i].flow.flow_m3s for i in index])
    u_tip = np.array([run.records[i].dofs_at(model.face_dofs[tip]) for i in index])
    return flow, u_tip


def differences(model, drive, rtol):
    (q0, u0), (q1, u1) = (sampled(model.run(drive, 0.25, output_times=SAMPLES, reduction=name,
                                            rtol=rtol), model)
                          for name in ("none", "craig_bampton"))
    return (np.abs(q1 - q0).max() / np.abs(q0).max(),
            np.abs(u1 - u0).max() / np.linalg.norm(u0, axis=1).max())


def main():
    args = arguments(__doc__.splitlines()[0])
    report = Report("reduction_accuracy", "The reduced-order velum against the full FE model")
    plan = load_sweep(CASES / "stiffness_sweep.yaml")
    print(f"{'E_Pa':>9} {'flow_1e-4':>9} {'tip_1e-4':>9} {'flow_1e-3':>9} {'tip_1e-3':>9} "
          f"{'verdict_full':>13} {'verdict_reduced':>15}")
    for case in plan.cases:
        model = CoupledModel(build_geometry(case), build_parameters(case))
        drive = Drive(case.get("drive.pmax_pa"), case.get("drive.frequency_hz"))
        fine = differences(model, drive, 1e-4)
        production = differences(model, drive, defaults.RTOL)
        verdicts = [run_case(load_case(case.path, raw=_with(case, name))).classification
                    for name in ("none", "craig_bampton")]
        print(f"{case.get('velum.youngs_modulus_pa'):9.3g} {fine[0]:9.2%} {fine[1]:9.2%} "
              f"{production[0]:9.2%} {production[1]:9.2%} {verdicts[0]:>13} {verdicts[1]:>15}")
        e = f"E = {case.get('velum.youngs_modulus_pa'):g} Pa"
        report.add(f"{e}: flow difference, rtol 1e-4", 100 * fine[0], "%",
                   note="of the full model's peak, 1 ms samples both step on")
        report.add(f"{e}: tip difference, rtol 1e-4", 100 * fine[1], "%")
        report.add(f"{e}: flow difference, production rtol", 100 * production[0], "%",
                   note=f"verdicts: full {verdicts[0]}, reduced {verdicts[1]}")
    report.write(args.json)


def _with(case, reduction):
    raw = {k: v for k, v in case.config.items()}
    raw["solver"] = {**raw["solver"], "reduction": reduction}
    return raw


if __name__ == "__main__":
    main()
