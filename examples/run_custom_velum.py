"""Run one's own velum through the Python API and read its series.

    .venv/bin/python examples/run_custom_velum.py [OUT]

The same as ``reduced-model run cases/examples/custom_outline/case.yaml --out OUT``, with the
drive shortened to its first 50 ms and the stiffness raised, to show the API's pieces:
load_case (a case file, with --set-style overrides), run_case (the coupled run), write_run
(every output) and the run's records, whose names are timeseries.csv's columns.
"""

import sys
from pathlib import Path

from reduced_model import load_case, run_case, write_run

CASE = Path(__file__).resolve().parents[1] / "cases" / "examples" / "custom_outline" / "case.yaml"


def main(out: Path) -> dict:
    case = load_case(CASE, overrides=["drive.duration_s=0.05", "velum.youngs_modulus_pa=3e4"])
    result = run_case(case)
    write_run(result, out)
    flow = result.column("flow_m3s")        # the column of timeseries.csv of that name
    gap = result.column("min_gap_m")
    print(f"{case.config['name']}: {result.classification}; {len(flow)} steps, peak flow "
          f"{max(flow) * 1e3:.2f} L/s, narrowest gap {min(gap) * 1e3:.2f} mm; wrote {out}")
    for warning in result.warnings:
        print(f"warning: {warning}")
    return result.measures


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("results/custom_velum"))
