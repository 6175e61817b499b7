"""Judging a run. Steady: initial residuals, SIMPLE's own message and floating-point blow-ups in
the log, mass conservation and the stability of the monitored outputs over the last
iterations. Transient: blow-ups, the end time reached, and an average that has settled (the
means of the averaging window's two halves agree).

Statuses: ``steady`` and ``time_averaged`` (results to use), ``not_converged`` (results
reported, never used as a reference), ``diverged`` and ``failed`` (no results)."""

from __future__ import annotations

import io
import json
import re
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from PyFoam.LogAnalysis.FoamLogAnalyzer import FoamLogAnalyzer
from PyFoam.LogAnalysis.LinearSolverLineAnalyzer import GeneralLinearSolverLineAnalyzer
from PyFoam.LogAnalysis.LogLineAnalyzer import LogLineAnalyzer
from PyFoam.LogAnalysis.SimpleLineAnalyzer import GeneralSimpleLineAnalyzer

from channel_format import Channel
from pipeline.settings import SolverSettings, TransientSettings


@dataclass
class RunReport:
    status: str        # steady | time_averaged | not_converged | diverged | failed
    converged: bool
    iterations: int
    wall_time_s: float
    final_residuals: dict = field(default_factory=dict)
    simple_converged: bool = False
    output_change: float | None = None
    continuity_error: float | None = None
    message: str = ""
    average: dict = field(default_factory=dict)
    #: a transient run that reached its end time but whose average has not settled
    unsettled: bool = False

    def to_json(self) -> str:
        return json.dumps(asdict(self), indent=2)


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        return float("nan")


class _LastInitialResiduals(GeneralLinearSolverLineAnalyzer):
    """PyFoam's linear-solver analyser keeping, per field and time step, the initial residual
    of the step's last solve (a field solved more than once a step: p with non-orthogonal or
    PISO correctors; PyFoam keeps the first), and reading any solver's line (PyFoam's pattern
    wants ``No Iterations``); an unreadable value is NaN, a blow-up."""

    def __init__(self):
        super().__init__(doTimelines=True, doFiles=False)
        self.exp = re.compile(r"^.*Solving for (\w+), Initial residual = ([^,]+), Final residual")
        self.registerRegexp(self.exp)

    def addToTimelines(self, match):
        name = self.fName(match.group(1))
        self.lines.setAccumulator(name, "last")
        self.lines.setValue(name, _number(match.group(2)))


class _RunFlags(LogLineAnalyzer):
    """The time steps (PyFoam's time changes), SIMPLE's own message and signs of a blow-up."""

    BLOWN_UP = re.compile(r"^#\d+ .*sigFpe|Floating point exception \(core|\bnan\b|FOAM FATAL")

    def __init__(self):
        super().__init__()
        self.steps = 0
        self.simple_converged = False
        self.blown_up = False

    def doAnalysis(self, line):
        self.blown_up = self.blown_up or bool(self.BLOWN_UP.search(line))
        self.simple_converged = self.simple_converged or "SIMPLE solution converged" in line

    def timeChanged(self):
        self.steps += 1


def parse_log(text: str) -> dict:
    """Iteration (time step) count, last time, last initial residual per field, SIMPLE's
    message, signs of blow-up, the last "sum local" continuity error: read by PyFoam's log
    analyser (its time steps, its linear-solver and simple-line analysers)."""
    analyzer = FoamLogAnalyzer()
    residuals, flags = _LastInitialResiduals(), _RunFlags()
    continuity = GeneralSimpleLineAnalyzer(
        "continuity", r"^time step continuity errors : sum local = ([^,\s]+)",
        titles=["sum_local"], doTimelines=True, doFiles=False)
    continuity.lines.setAccumulator("sum_local", "last")
    for name, line_analyzer in (("Linear", residuals), ("Continuity", continuity),
                                ("Flags", flags)):
        analyzer.addAnalyzer(name, line_analyzer)
    analyzer.analyze(io.StringIO(text))
    sum_local = continuity.getCurrentData().get("sum_local")
    last_time = analyzer.time
    return {"iterations": flags.steps,
            "last_time": float(last_time) if last_time != "" else 0.0,
            "residuals": {k: float(v) for k, v in residuals.getCurrentData().items()},
            "simple_converged": flags.simple_converged, "blown_up": flags.blown_up,
            "continuity_sum_local": float(sum_local) if sum_local is not None else None}


def relative_continuity_error(sum_local: float | None, flow_rate_m3s: float | None,
                              channel: Channel) -> float | None:
    """simpleFoam's "sum local" continuity error (the volume average of |div U|, 1/s, at
    deltaT = 1) over the throat's rate U0 / h0, U0 = Q / (depth h0): the mean mass imbalance
    of a cell as a fraction of the throat flux through it."""
    if sum_local is None or not flow_rate_m3s:
        return None
    h0 = channel.min_gap_m
    return float(sum_local) * h0 / (abs(flow_rate_m3s) / (channel.depth_m * h0))


def monitored_series(case: Path) -> dict[str, np.ndarray]:
    """Per-iteration outputs of the surfaceFieldValue function objects (last column)."""
    series = {}
    for name in ("inletFlow", "inletPressure"):
        files = sorted((case / "postProcessing" / name).glob("*/surfaceFieldValue*.dat"))
        rows = []
        for f in files:
            for line in f.read_text().splitlines():
                if line.strip() and not line.startswith("#"):
                    parts = line.split()
                    try:
                        rows.append((float(parts[0]), float(parts[-1])))
                    except ValueError:
                        continue
        if rows:
            series[name] = np.array(sorted(dict(rows).items()))
    return series


def output_change(series: np.ndarray, window: float, at_least: int = 5) -> float | None:
    """max |y - y_last| / |y_last| over the last ``window`` fraction of the iterations, and
    over at least ``at_least`` of them."""
    if series is None or len(series) < 10:
        return None
    n = min(len(series), max(at_least, int(len(series) * window)))
    tail = series[-n:, 1]
    last = tail[-1]
    if last == 0 or not np.all(np.isfinite(tail)):
        return float("inf")
    return float(np.max(np.abs(tail - last)) / abs(last))


def judge_run(case: Path, channel: Channel, settings: SolverSettings, failed: str,
              wall_time_s: float) -> RunReport:
    """The verdict of a finished (or failed, ``failed`` = its error) run in ``case``."""
    log_file = case / "log.simpleFoam"
    info = parse_log(log_file.read_text(errors="replace") if log_file.exists() else "")
    series = monitored_series(case)
    watched = series.get("inletPressure" if channel.flow_rate_m3s is not None else "inletFlow")
    change = output_change(watched, settings.stability_window, settings.stop_window)
    residuals = info["residuals"]
    flow = series.get("inletFlow")
    q = float(flow[-1, 1]) if flow is not None and len(flow) else channel.flow_rate_m3s
    continuity = relative_continuity_error(info["continuity_sum_local"], q, channel)
    limits = {"p": settings.residual_p, "Ux": settings.residual_u, "Uy": settings.residual_u,
              "k": settings.residual_turbulence, "omega": settings.residual_turbulence}
    # The pressure equation's normalised residual stalls, or creeps up, at a state whose
    # outputs no longer move on meshes with curved walls (its normalisation shrinks with the
    # source it normalises): mass conservation itself then decides for p.
    mass_conserved = continuity is not None and continuity <= settings.continuity_tolerance
    below = all(residuals.get(k, 0.0) <= v or (k == "p" and mass_conserved)
                for k, v in limits.items() if k in residuals)
    stable = change is not None and change <= settings.stability_tolerance
    if failed or info["blown_up"] or any(not np.isfinite(v) for v in residuals.values()):
        status = "diverged" if (info["blown_up"] or not failed) else "failed"
        message = failed.splitlines()[0] if failed else "floating-point blow-up in the log"
    elif (info["simple_converged"] or below) and stable:
        status, message = "steady", ""
    else:
        status = "not_converged"
        message = (f"after {info['iterations']} iterations: residuals {residuals}, continuity "
                   f"error {continuity}, output change {change} over the last "
                   f"{settings.stability_window:.0%}")
    return RunReport(status=status, converged=status == "steady",
                     iterations=info["iterations"], wall_time_s=wall_time_s,
                     final_residuals=residuals, simple_converged=info["simple_converged"],
                     output_change=change, continuity_error=continuity, message=message)


def window_statistics(series: np.ndarray, start: float) -> dict | None:
    """Mean, RMS fluctuation, amplitude ((max - min) / 2) of a time series (t, y) from
    ``start`` on, and the difference of the means of the window's two halves over the mean."""
    if series is None:
        return None
    window = series[series[:, 0] >= start]
    if len(window) < 20:
        return None
    t, y = window[:, 0], window[:, 1]
    if not np.all(np.isfinite(y)):
        return {"mean": float("nan"), "rms": float("nan"), "amplitude": float("nan"),
                "halves_difference": float("inf"), "samples": int(len(y))}
    dt = np.gradient(t)
    mean = float(np.sum(y * dt) / np.sum(dt))
    middle = 0.5 * (t[0] + t[-1])
    first, second = t < middle, t >= middle
    halves = [float(np.sum(y[m] * dt[m]) / np.sum(dt[m])) for m in (first, second)]
    return {"mean": mean, "rms": float(np.sqrt(np.sum((y - mean) ** 2 * dt) / np.sum(dt))),
            "amplitude": float(0.5 * (np.max(y) - np.min(y))),
            "halves_difference": abs(halves[1] - halves[0]) / abs(mean) if mean else
            float("inf"), "samples": int(len(y))}


def judge_transient(case: Path, channel: Channel, settings: TransientSettings, failed: str,
                    wall_time_s: float) -> RunReport:
    """The verdict of a transient run: ``time_averaged`` when it reached its end time without
    blowing up and the average of its free output (the flow rate at a given pressure drop,
    the inlet pressure at a given flow rate) settled to ``settle_tolerance``."""
    setup = json.loads((case / "setup.json").read_text())
    log_file = case / "log.pimpleFoam"
    info = parse_log(log_file.read_text(errors="replace") if log_file.exists() else "")
    series = monitored_series(case)
    start, end = setup["average_start_s"], setup["end_time_s"]
    stats = {name: window_statistics(series.get(name), start)
             for name in ("inletFlow", "inletPressure")}
    if stats["inletPressure"] is not None:
        stats["inletPressure"] = {k: v * channel.density_kg_m3 if k in ("mean", "rms",
                                                                        "amplitude") else v
                                  for k, v in stats["inletPressure"].items()}
    free = stats["inletPressure" if channel.flow_rate_m3s is not None else "inletFlow"]
    average = {"start_s": start, "end_s": end, "flow_through_time_s":
               setup["flow_through_time_s"], "flow_rate_m3s": stats["inletFlow"],
               "inlet_pressure_pa": stats["inletPressure"]}
    reached = info["last_time"] >= end * (1 - 1e-4)
    residuals = info["residuals"]
    unsettled = False
    if failed or info["blown_up"] or any(not np.isfinite(v) for v in residuals.values()):
        status = "diverged" if (info["blown_up"] or not failed) else "failed"
        message = failed.splitlines()[0] if failed else "floating-point blow-up in the log"
    elif not reached or free is None:
        status = "not_converged"
        message = f"stopped at t = {info['last_time']:.4g} s before the end {end:.4g} s"
    elif free["halves_difference"] > settings.settle_tolerance:
        status, unsettled = "not_converged", True
        message = (f"the average did not settle: the means of the two halves of "
                   f"[{start:.4g}, {end:.4g}] s differ by {free['halves_difference']:.2%} "
                   f"(> {settings.settle_tolerance:.2%})")
    else:
        status, message = "time_averaged", ""
    average["flow_throughs"] = (end - start) / setup["flow_through_time_s"]
    return RunReport(status=status, converged=status == "time_averaged",
                     iterations=info["iterations"], wall_time_s=wall_time_s,
                     final_residuals=residuals, output_change=free["halves_difference"]
                     if free else None, message=message, average=average,
                     unsettled=unsettled)
