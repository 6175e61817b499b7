"""OpenFOAM for the pipeline: the case as a template tree on disk (:mod:`.case`, ``templates/``),
running the utilities (:mod:`.run`), and judging a run from its log (:mod:`.judge`).

Debian's OpenFOAM v1912 (package ``openfoam``); :data:`.run.FOAM_ENV` holds the environment it
needs there.
"""

from pipeline.foam.case import (choose_model, import_mesh, map_fields, sizing_flow_rate,
                                time_dirs, write_case)
from pipeline.foam.judge import RunReport, judge_run, monitored_series, output_change, parse_log
from pipeline.foam.run import FoamError, run_foam, solve

__all__ = ["FoamError", "RunReport", "choose_model", "import_mesh", "judge_run", "map_fields",
           "monitored_series", "output_change", "parse_log", "run_foam", "sizing_flow_rate",
           "solve", "time_dirs", "write_case"]
