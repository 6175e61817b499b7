"""The verdict of the verification: each reduced flow model's errors against declared aims, with
the CFD reference's own uncertainty beside every error, and a "which model where" summary
computed from the tables.

A cell's verdict, for an error e (flow rate and wall pressure as fractions, the separation
point in minimum gaps, the velum's response as a fraction), its aim a and the reference's
uncertainty u at that channel:

- ``no reference``: the CFD run did not converge (``converged`` false): never read as
  agreement or disagreement;
- ``no answer``: the model has none for that channel (``flow_model_note`` says why);
- ``not resolved``: |e| <= u: the reference cannot tell the error from zero, nor the model
  from one that is exact; not counted as a pass;
- ``pass``: |e| <= a (and |e| > u);
- ``fail``: |e| > a and |e| > u.

The reference's uncertainty u combines, in quadrature, its grid uncertainty (the three-grid
study's at the row's level where it ran, else the two-grid estimate below), the spread of
its two models (2D kOmegaSST against 2D laminar time-averaged) where that was measured, and
its code uncertainty on the laminar channels where ``snakemake crosscode`` ran: the
difference between OpenFOAM and the finite-element Newton code at the row's level (flow
rate, or the pressure drop where the flow is prescribed, as for the grid uncertainty; the
separation point in gaps; the wall pressure's RMS over dp), and its dimensional uncertainty
where ``snakemake three_d`` ran: the 3D run's difference from the 2D one (the same
quantities, the separation at mid-depth), at the row's level or the 3D study's finest.

Two-grid estimate (Roache 1998, the GCI on two grids): u = Fs |phi_level - phi_coarser| /
(r^p - 1), with r = 2 (every cell halves from one level to the next), p = 2 (the formal order
of the CFD's schemes) and Fs = 3 (the two-grid safety factor, the config's
``gci.fallback_safety_factor``): relative to |phi_level| for the flow rate and the pressure
drop (the wall-pressure errors are fractions of dp), in minimum gaps for the separation point.
"""

from __future__ import annotations

import csv
import fnmatch
import json
import math
from dataclasses import dataclass
from pathlib import Path

from pipeline.tables import first_separation_after, read_csv

#: Refinement ratio between levels, and the formal order assumed by the two-grid estimate.
REFINEMENT_RATIO = 2.0
FORMAL_ORDER = 2.0


@dataclass(frozen=True)
class Aim:
    """One use of the reduced model and the error it may have there."""

    name: str             # flow_rate, wall_pressure, separation, velum_response
    column: str           # its error column in errors.csv
    limit: float          # fraction (or minimum gaps)
    meaning: str
    in_gaps: bool = False

    def show(self, value: float | None, signed: bool = True) -> str:
        if value is None:
            return "–"
        if self.in_gaps:
            digits = 3 if abs(value) < 0.01 else 2
            text = f"{value:+.{digits}f} gaps" if signed else f"{value:.{digits}f} gaps"
        else:
            digits = 2 if abs(value) < 0.001 else 1
            text = (f"{100 * value:+.{digits}f} %" if signed
                    else f"{100 * value:.{digits}f} %")
        return text.replace("-", "−")

    @property
    def bar(self) -> str:
        return self.show(self.limit, signed=False)


#: The error column of each aim's key in config/config.yaml ``aims``.
AIM_COLUMNS = {"flow_rate": "flow_rate_error", "wall_pressure": "pressure_rms_error",
               "separation": "separation_error_gaps", "velum_response": "velum_response_error"}
#: Which reference uncertainty goes with which aim.
UNCERTAINTY_OF = {"flow_rate": "flow_rate", "wall_pressure": "wall_pressure",
                  "separation": "separation", "velum_response": None}


def aims_from_config(config: dict) -> list[Aim]:
    """``aims`` of the config: {name: {limit, meaning}}; percentages for all but the
    separation (minimum gaps)."""
    out = []
    for name, entry in config["aims"].items():
        in_gaps = name == "separation"
        limit = float(entry["limit"]) if in_gaps else float(entry["limit"]) / 100.0
        out.append(Aim(name, AIM_COLUMNS[name], limit, entry["meaning"], in_gaps))
    return out


def _number(value) -> float | None:
    if value is None or value == "":
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def _true(value) -> bool:
    return value is True or str(value) == "True"


def two_grid_uncertainty(fine: float | None, coarse: float | None, scale: float | None = None,
                         safety_factor: float = 3.0) -> float | None:
    """Fs |fine - coarse| / (r^p - 1), over |fine| (or over ``scale`` when given)."""
    if fine is None or coarse is None:
        return None
    error = safety_factor * abs(fine - coarse) / (REFINEMENT_RATIO ** FORMAL_ORDER - 1.0)
    if scale:
        return error / scale
    return error / abs(fine) if fine else None


def wall_pressure_difference(channel, level_walls: dict, coarser_walls: dict, dp_pa: float,
                             x_end: float | None) -> float | None:
    """RMS over both walls, from the channel's inlet to ``x_end`` (the CFD's separation point,
    else the outlet), of the level's wall pressure minus the coarser level's (interpolated to
    the level's face centres), over dp: the grid's own share of a wall-pressure error."""
    import numpy as np

    end = channel.x_outlet if x_end is None else x_end
    differences = []
    for wall, fine in level_walls.items():
        coarse = coarser_walls.get(wall)
        if coarse is None or not len(fine.get("x_m", [])):
            continue
        inside = (fine["x_m"] >= channel.x_inlet) & (fine["x_m"] <= end)
        order = np.argsort(coarse["x_m"])
        p_coarse = np.interp(fine["x_m"][inside], coarse["x_m"][order], coarse["p_pa"][order])
        differences.append(fine["p_pa"][inside] - p_coarse)
    if not differences or not dp_pa:
        return None
    d = np.concatenate(differences)
    return float(np.sqrt(np.mean(d ** 2))) / abs(dp_pa) if d.size else None


def grid_uncertainties(channel, level_summary: dict, coarser_summary: dict,
                       safety_factor: float, level_walls: dict | None = None,
                       coarser_walls: dict | None = None) -> dict:
    """The two-grid uncertainty of a channel's flow rate, wall pressure (over dp) and first
    separation point past the throat at its level, from the level's and the next coarser
    level's summary.json (and walls.csv); None where either run did not converge.

    Where the channel prescribes the flow rate, the CFD's flow is exact and the reduced
    model's is evaluated at the CFD's pressure drop: its reference uncertainty is that of the
    pressure drop times d ln Q / d ln dp, at most 1 (Poiseuille; 1/2 for Bernoulli), so the
    pressure drop's is taken."""
    if not (level_summary.get("converged") and coarser_summary.get("converged")):
        return {"flow_rate": None, "wall_pressure": None, "separation": None,
                "source": "coarser level not converged"}
    out = {}
    flow = two_grid_uncertainty(_number(level_summary.get("flow_rate_m3s")),
                                _number(coarser_summary.get("flow_rate_m3s")),
                                safety_factor=safety_factor)
    drop = two_grid_uncertainty(_number(level_summary.get("pressure_drop_pa")),
                                _number(coarser_summary.get("pressure_drop_pa")),
                                safety_factor=safety_factor)
    out["flow_rate"] = drop if channel.flow_rate_m3s is not None else flow
    x_fine = first_separation_after(level_summary, channel.x_throat_m) \
        if level_summary.get("walls") else None
    x_coarse = first_separation_after(coarser_summary, channel.x_throat_m) \
        if coarser_summary.get("walls") else None
    out["separation"] = two_grid_uncertainty(x_fine, x_coarse, scale=channel.min_gap_m,
                                             safety_factor=safety_factor)
    wall = None
    if level_walls and coarser_walls:
        difference = wall_pressure_difference(channel, level_walls, coarser_walls,
                                              _number(level_summary.get("pressure_drop_pa")),
                                              x_fine)
        if difference is not None:
            wall = safety_factor * difference / (REFINEMENT_RATIO ** FORMAL_ORDER - 1.0)
    out["wall_pressure"] = wall
    out["source"] = "two-grid"
    return out


def three_grid_uncertainties(gci_rows: list[dict], level: str) -> dict[str, dict]:
    """Per channel, the three-grid study's uncertainty at ``level`` (results/convergence/
    gci.csv) where every level converged."""
    names = {"flow_rate_m3s": "flow_rate", "pressure_drop_pa": "wall_pressure",
             "x_sep_m": "separation"}
    out: dict[str, dict] = {}
    for row in gci_rows:
        value = _number(row.get(f"uncertainty_{level}"))
        if row.get("metric") not in names or value is None or not _true(row.get("converged_all")):
            continue
        out.setdefault(row["channel"], {"source": "three-grid"})[names[row["metric"]]] = value
    return out


def model_form_spreads(rows: list[dict]) -> dict[str, dict]:
    """Per channel, the spread of the two CFD references (results/model_form/errors.csv)."""
    out = {}
    for row in rows:
        flow = _number(row.get("model_form_flow_uncertainty"))
        sep = _number(row.get("model_form_separation_gaps"))
        if flow is not None or sep is not None:
            out[row["channel"]] = {"flow_rate": flow, "separation": sep}
    return out


def code_differences(rows: list[dict], level: str, prescribed_flow: dict[str, bool]
                     ) -> dict[str, dict]:
    """Per channel, the two CFD codes' difference at ``level`` (results/crosscode/
    errors.csv) as an uncertainty of the reference: |Δp difference| where the channel
    prescribes its flow (``prescribed_flow``), else |flow-rate difference|."""
    out = {}
    for row in rows:
        if row.get("level") != level:
            continue
        flow = _number(row.get("pressure_drop_diff" if prescribed_flow.get(row["channel"])
                               else "flow_rate_diff"))
        sep, wall = _number(row.get("separation_diff")), _number(
            row.get("wall_pressure_rms_diff"))
        out[row["channel"]] = {"flow_rate": abs(flow) if flow is not None else None,
                               "separation": abs(sep) if sep is not None else None,
                               "wall_pressure": wall}
    return out


def dimension_differences(rows: list[dict], level: str, prescribed_flow: dict[str, bool]
                          ) -> dict[str, dict]:
    """Per channel, the 3D run's difference from the 2D one (results/three_d/errors.csv) as
    an uncertainty of the 2D reference, as :func:`code_differences` takes the codes': at
    ``level`` where the 3D study ran there, else at its finest level (``level`` in the
    entry says which). A 3D run without an answer gives nothing."""
    order = {"small": 0, "medium": 1, "fine": 2}
    chosen: dict[str, dict] = {}
    for row in rows:
        have = chosen.get(row["channel"])
        rank = 3 if row.get("level") == level else order.get(row.get("level"), -1)
        if have is None or rank > have["rank"]:
            chosen[row["channel"]] = {"rank": rank, "row": row}
    out = {}
    for channel, pick in chosen.items():
        row = pick["row"]
        flow = _number(row.get("pressure_drop_diff" if prescribed_flow.get(channel)
                               else "flow_rate_diff"))
        if flow is None:
            continue
        sep = _number(row.get("separation_mid_depth_diff_gaps"))
        out[channel] = {"flow_rate": abs(flow), "separation": abs(sep) if sep is not None
                        else None, "wall_pressure": _number(row.get("wall_pressure_rms_diff")),
                        "level": row.get("level")}
    return out


def combined(*parts: float | None) -> float | None:
    """Root sum of squares of the known parts; None if none is known."""
    known = [p for p in parts if p is not None]
    return math.sqrt(sum(p * p for p in known)) if known else None


def cell_verdict(error: float | None, limit: float, uncertainty: float | None,
                 converged: bool) -> str:
    if not converged:
        return "no reference"
    if error is None:
        return "no answer"
    if uncertainty is not None and abs(error) <= uncertainty:
        return "not resolved"
    return "pass" if abs(error) <= limit else "fail"


MARKS = {"pass": "✓", "fail": "✗", "not resolved": "≈", "no answer": "–",
         "no reference": "CFD not converged"}


@dataclass
class Judged:
    channel: str
    model: str
    aim: Aim
    error: float | None
    uncertainty: float | None
    verdict: str


def judge(rows: list[dict], aims: list[Aim], uncertainty: dict[str, dict],
          spread: dict[str, dict], code: dict[str, dict] | None = None,
          three_d: dict[str, dict] | None = None) -> list[Judged]:
    """Every (channel, flow model, aim) of the error rows, judged."""
    code, three_d = code or {}, three_d or {}
    out = []
    for row in rows:
        channel = row["channel"]
        for aim in aims:
            kind = UNCERTAINTY_OF[aim.name]
            u = None
            if kind:
                u = combined(uncertainty.get(channel, {}).get(kind),
                             spread.get(channel, {}).get(kind),
                             code.get(channel, {}).get(kind),
                             three_d.get(channel, {}).get(kind))
            error = _number(row.get(aim.column))
            out.append(Judged(channel, row["flow_model"], aim, error, u,
                              cell_verdict(error, aim.limit, u, _true(row.get("converged")))))
    return out


def groups_of(channels: list[str], groups: list[dict]) -> list[tuple[str, list[str]]]:
    """The config's groups (name, channel patterns) with the channels each holds, in order;
    channels no group names form a group of their own."""
    out, taken = [], set()
    for group in groups:
        members = [c for c in channels if any(fnmatch.fnmatch(c, p) for p in group["channels"])
                   and c not in taken]
        taken.update(members)
        if members:
            out.append((group["name"], members))
    rest = [c for c in channels if c not in taken]
    if rest:
        out.append(("other channels", rest))
    return out


def summary_sentences(judged: list[Judged], aims: list[Aim], groups) -> list[str]:
    """"Which model where": per group of channels and per use, the models that meet the aim on
    every channel with a reference, the best one by its worst error, and what is unresolved.
    Every sentence is made from ``judged``."""
    lines = []
    models = list(dict.fromkeys(j.model for j in judged))
    for name, members in groups:
        lines.append(f"**{name}** ({len(members)} channel{'s' if len(members) > 1 else ''}: "
                     f"{', '.join(members)}):")
        for aim in aims:
            cells = [j for j in judged if j.aim == aim and j.channel in members]
            referenced = sorted({j.channel for j in cells if j.verdict != "no reference"})
            if not referenced:
                lines.append(f"- {aim.meaning}: no converged reference; nothing can be said.")
                continue
            if all(j.error is None for j in cells if j.channel in referenced):
                lines.append(f"- {aim.meaning}: not measured on these channels.")
                continue
            meeting, worst = [], {}
            for model in models:
                mine = [j for j in cells if j.model == model and j.channel in referenced]
                errors = [abs(j.error) for j in mine if j.error is not None]
                if len(errors) == len(referenced):
                    worst[model] = max(errors)
                    if all(j.verdict in ("pass", "not resolved") for j in mine):
                        meeting.append(model)
            unresolved = sorted({j.channel for j in cells if j.verdict == "not resolved"})
            parts = [f"- {aim.meaning} (aim {aim.bar}, {len(referenced)} channel"
                     f"{'s' if len(referenced) > 1 else ''} with a converged reference): "]
            if meeting:
                parts.append("within the aim everywhere: " + ", ".join(
                    f"`{m}` (worst {aim.show(worst[m], signed=False)})" for m in meeting) + ". ")
            else:
                parts.append("no model is within the aim on every channel. ")
            if worst:
                best = min(worst, key=worst.get)
                parts.append(f"Best: `{best}`, worst error {aim.show(worst[best], False)}.")
            if unresolved:
                parts.append(f" The reference cannot resolve some errors on "
                             f"{', '.join(unresolved)} (marked ≈).")
            lines.append("".join(parts))
        lines.append("")
    return lines


def metric_table(judged: list[Judged], aim: Aim, rows_meta: dict[str, dict],
                 uncertainty_source: dict[str, str]) -> list[str]:
    """A table of one use: a line per channel, a column per model; the best model of the line
    (smallest |error| among those with an answer) in bold."""
    cells = [j for j in judged if j.aim == aim]
    models = list(dict.fromkeys(j.model for j in cells))
    channels = list(dict.fromkeys(j.channel for j in cells))
    if all(j.error is None for j in cells):
        return []
    lines = [f"### {aim.meaning} (aim {aim.bar})", "",
             "| channel | CFD | reference uncertainty | " + " | ".join(f"`{m}`" for m in models)
             + " |", "|---|---|---|" + "---|" * len(models)]
    for channel in channels:
        mine = {j.model: j for j in cells if j.channel == channel}
        if all(j.error is None for j in mine.values()):
            continue  # no model answers this use here (a velum response without a velum)
        meta = rows_meta[channel]
        known = {m: abs(j.error) for m, j in mine.items()
                 if j.error is not None and j.verdict != "no reference"}
        best = min(known, key=known.get) if known else None
        out = []
        for model in models:
            j = mine.get(model)
            if j is None:
                out.append("")
                continue
            if j.verdict in ("no reference", "no answer"):
                out.append(MARKS[j.verdict])
                continue
            text = f"{aim.show(j.error)} {MARKS[j.verdict]}"
            out.append(f"**{text}**" if model == best else text)
        any_j = next(iter(mine.values()))
        u_text = ("–" if any_j.uncertainty is None else
                  f"±{aim.show(any_j.uncertainty, signed=False)} "
                  f"({uncertainty_source.get(channel, 'two-grid')})")
        cfd = f"{meta.get('model', '')}, Re {float(meta['reynolds']):.0f}" \
            if _number(meta.get("reynolds")) is not None else str(meta.get("model", ""))
        if not _true(meta.get("converged")):
            cfd += f", **{meta.get('status')}**"
        lines.append(f"| {channel} | {cfd} | {u_text} | " + " | ".join(out) + " |")
    return lines + [""]


def collapse_lines(collapse_rows: list[dict], initial_gap_m: float, aim: Aim) -> list[str]:
    """The static collapse (snakemake coupled): each model's effort to close the gap to half
    its initial value against the CFD-coupled velum's, at the imposed effort."""
    from pipeline.coupled import effort_at_gap

    mine = [r for r in collapse_rows if r.get("dp_reference") == "imposed"]
    cfd = effort_at_gap([r for r in mine if r["flow_model"] == "cfd"], 0.5 * initial_gap_m)
    if cfd is None:
        return ["The CFD-coupled velum does not reach half its gap in the points run: no "
                "effort to compare.", ""]
    lines = ["### The collapse effort (snakemake coupled)", "",
             f"Effort (imposed pressure drop) at which the velum's equilibrium gap falls to half "
             f"its initial {initial_gap_m * 1e3:g} mm: CFD-coupled {cfd:.0f} Pa. Aim: "
             f"{aim.meaning.lower()} within {aim.bar}.", "",
             "| flow model | effort (Pa) | error | verdict |", "|---|---|---|---|"]
    results = {}
    for model in dict.fromkeys(r["flow_model"] for r in mine if r["flow_model"] != "cfd"):
        effort = effort_at_gap([r for r in mine if r["flow_model"] == model],
                               0.5 * initial_gap_m)
        error = None if effort is None else (effort - cfd) / cfd
        results[model] = error
        verdict = cell_verdict(error, aim.limit, None, True)
        lines.append(f"| `{model}` | {'not reached' if effort is None else f'{effort:.0f}'} | "
                     f"{aim.show(error)} | {MARKS[verdict]} |")
    good = [m for m, e in results.items() if e is not None and abs(e) <= aim.limit]
    best = min((m for m, e in results.items() if e is not None),
               key=lambda m: abs(results[m]), default=None)
    lines += ["", f"Within the aim: {', '.join(f'`{m}`' for m in good) or 'no model'}; "
              f"closest: `{best}` ({aim.show(results[best])})." if best else "", ""]
    return lines


def envelope_lines(envelope_rows: list[dict], aims: list[Aim]) -> list[str]:
    """Over the envelope's constrictions (snakemake envelope): per model, on how many of the
    converged ones it meets the flow-rate and the wall-pressure aims."""
    by_aim = [a for a in aims if a.name in ("flow_rate", "wall_pressure")]
    converged = [r for r in envelope_rows if _true(r.get("converged"))]
    points = sorted({r["channel"] for r in converged})
    if not points:
        return []
    lines = ["### The envelope (snakemake envelope)", "",
             f"{len(points)} converged cosine-bump constrictions (of "
             f"{len({r['channel'] for r in envelope_rows})}); per model, the constrictions on "
             "which it meets each aim. The map: results/envelope/maps/best_model.png.", "",
             "| flow model | " + " | ".join(f"{a.meaning} within {a.bar}" for a in by_aim)
             + " |", "|---|" + "---|" * len(by_aim)]
    for model in dict.fromkeys(r["flow_model"] for r in converged):
        mine = [r for r in converged if r["flow_model"] == model]
        cells = []
        for a in by_aim:
            values = [_number(r.get(a.column)) for r in mine]
            ok = sum(v is not None and abs(v) <= a.limit for v in values)
            cells.append(f"{ok} of {len(points)}")
        lines.append(f"| `{model}` | " + " | ".join(cells) + " |")
    return lines + [""]


def verdict_markdown(rows: list[dict], aims: list[Aim], groups: list[dict],
                     uncertainty: dict[str, dict], spread: dict[str, dict],
                     collapse: tuple[list[dict], float] | None = None,
                     envelope_rows: list[dict] | None = None, level: str = "",
                     code: dict[str, dict] | None = None,
                     three_d: dict[str, dict] | None = None) -> str:
    code, three_d = code or {}, three_d or {}
    judged = judge(rows, aims, uncertainty, spread, code, three_d)
    channels = list(dict.fromkeys(r["channel"] for r in rows))
    meta = {r["channel"]: r for r in rows}
    sources = {c: uncertainty.get(c, {}).get("source", "none") for c in channels}
    if spread:
        sources = {c: s + (" + model form" if c in spread else "") for c, s in sources.items()}
    if code:
        sources = {c: s + (" + code" if c in code else "") for c, s in sources.items()}
    if three_d:
        sources = {c: s + (f" + 3D ({three_d[c]['level']})" if c in three_d else "")
                   for c, s in sources.items()}
    lines = ["# Verdict: which reduced flow model to trust where", "",
             f"Every reduced flow model against the CFD reference at level {level or '?'} "
             "(`results/verify/errors.csv`), each error judged against its aim "
             "(`config/config.yaml`, key `aims`). ✓ within the aim; ✗ beyond it; ≈ within the "
             "reference's own uncertainty (not resolved: neither a pass nor a fail); – no "
             "answer from that model; **bold**: the line's smallest error. The reference "
             "uncertainty is its grid uncertainty (two-grid: this level against the next "
             "coarser, Fs = 3, p = 2; three-grid where `snakemake convergence` ran) combined "
             "with the spread of its two models where `snakemake model_form` ran and the "
             "difference of its two codes (OpenFOAM, finite elements) where `snakemake "
             "crosscode` ran, and the difference of its 3D run from its 2D one (the side "
             "walls; at the level named) where `snakemake three_d` ran.", "",
             "## Aims", "", "| use | aim | meaning |", "|---|---|---|"]
    lines += [f"| {a.name} | {a.bar} | {a.meaning} |" for a in aims]
    lines += ["", "## Which model where", ""]
    lines += summary_sentences(judged, aims, groups_of(channels, groups))
    if collapse:
        aim = next((a for a in aims if a.name == "velum_response"), None)
        if aim:
            lines += collapse_lines(collapse[0], collapse[1], aim)
    if envelope_rows:
        lines += envelope_lines(envelope_rows, aims)
    lines += ["## Per use and channel", ""]
    for aim in aims:
        lines += metric_table(judged, aim, meta, sources)
    unconverged = [c for c in channels if not _true(meta[c].get("converged"))]
    if unconverged:
        lines += ["CFD runs that did not converge (no verdict is drawn from them): "
                  + ", ".join(f"{c} ({meta[c].get('status')})" for c in unconverged), ""]
    return "\n".join(lines) + "\n"


def verdict_rows(judged: list[Judged]) -> list[dict]:
    return [{"channel": j.channel, "flow_model": j.model, "use": j.aim.name,
             "error": j.error, "aim": j.aim.limit, "reference_uncertainty": j.uncertainty,
             "verdict": j.verdict} for j in judged]


VERDICT_COLUMNS = ["channel", "flow_model", "use", "error", "aim", "reference_uncertainty",
                   "verdict"]


def verdict_step(errors_csv: Path, channel_files: dict[str, Path],
                 level_summaries: dict[str, Path], coarser_summaries: dict[str, Path],
                 config: dict, out_md: Path, out_csv: Path,
                 level_walls: dict[str, Path] | None = None,
                 coarser_walls: dict[str, Path] | None = None, gci_csv: Path | None = None,
                 model_form_csv: Path | None = None, collapse_csv: Path | None = None,
                 envelope_csv: Path | None = None, crosscode_csv: Path | None = None,
                 three_d_csv: Path | None = None) -> None:
    """results/verify/verdict.md and verdict.csv from the verification table and what the
    config's ``verdict_with`` adds (grid study, model-form spread, code difference, collapse,
    envelope)."""
    from channel_format import load_channel
    from pipeline.post import read_wall_csv

    level_walls, coarser_walls = level_walls or {}, coarser_walls or {}
    rows = read_csv(errors_csv)
    aims = aims_from_config(config)
    safety = float(config["gci"]["fallback_safety_factor"])
    uncertainty = {}
    for name, channel_file in channel_files.items():
        if name in level_summaries and name in coarser_summaries:
            walls = [read_wall_csv(Path(w[name])) if name in w else None
                     for w in (level_walls, coarser_walls)]
            uncertainty[name] = grid_uncertainties(
                load_channel(channel_file), json.loads(Path(level_summaries[name]).read_text()),
                json.loads(Path(coarser_summaries[name]).read_text()), safety, *walls)
    if gci_csv:
        uncertainty.update(three_grid_uncertainties(read_csv(gci_csv), config["verify_level"]))
    spread = model_form_spreads(read_csv(model_form_csv)) if model_form_csv else {}
    collapse = None
    if collapse_csv:
        from pipeline.coupled import initial_gap

        coupled = config["coupled"]
        collapse = (read_csv(collapse_csv),
                    initial_gap(Path(coupled["case"]), coupled.get("overrides", ())))
    envelope_rows = read_csv(envelope_csv) if envelope_csv else None
    code = {}
    if crosscode_csv:
        prescribed = {name: load_channel(f).flow_rate_m3s is not None
                      for name, f in channel_files.items()}
        code = code_differences(read_csv(crosscode_csv), config["verify_level"], prescribed)
    three_d = {}
    if three_d_csv:
        prescribed = {name: load_channel(f).flow_rate_m3s is not None
                      for name, f in channel_files.items()}
        three_d = dimension_differences(read_csv(three_d_csv), config["verify_level"],
                                        prescribed)
    text = verdict_markdown(rows, aims, config["verdict_groups"], uncertainty, spread,
                            collapse, envelope_rows, level=config["verify_level"], code=code,
                            three_d=three_d)
    judged = judge(rows, aims, uncertainty, spread, code, three_d)
    out_csv.parent.mkdir(parents=True, exist_ok=True)
    with open(out_csv, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=VERDICT_COLUMNS)
        writer.writeheader()
        writer.writerows({k: ("" if v is None else v) for k, v in r.items()}
                         for r in verdict_rows(judged))
    out_md.write_text(text)
