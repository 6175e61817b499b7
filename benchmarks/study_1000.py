"""Wall time of the shipped 1000-run study (the bar: <= 90 s with --jobs 2), run as users
run it, into a temporary folder; prints the time and the verdict counts.
Run: .venv/bin/python benchmarks/study_1000.py [--json [PATH]]
"""

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from report import Report, arguments

STUDY = Path(__file__).resolve().parents[1] / "cases" / "paper" / "study_1000.yaml"


def main():
    args = arguments(__doc__.splitlines()[0])
    report = Report("study_1000", "The 1000-run sampled study (cases/paper/study_1000.yaml)")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "study"
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "reduced_model", "sweep", str(STUDY), "--out",
                        str(out), "--jobs", "2", "--quiet"], check=True,
                       env={"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                            "PATH": "/usr/bin:/bin"})
        seconds = time.perf_counter() - start
        summary = json.loads((out / "summary.json").read_text())
        print(f"study_1000, --jobs 2: {seconds:.0f} s ({seconds / 60:.1f} min), "
              f"{summary['completed']} runs, {summary['failed']} failed, "
              f"verdicts {summary['classification']}")
        report.add("1000-run study, --jobs 2", seconds, "s", bar=90.0,
                   note=f"{summary['completed']} runs, {summary['failed']} failed")
        report.add("runs per core-second", summary["completed"] / (2 * seconds), "1/s")
    report.write(args.json)


if __name__ == "__main__":
    main()
