"""The ``calibrated`` flow model's fit: its jet-area ratio as a function of the Reynolds number
and the convergence slope, fitted to the CFD of cosine bumps (reduced_model/flow/calibrated.py).

At each converged CFD point the jet-area ratio s* with which the ``viscous`` model reproduces
the CFD's flow rate at the CFD's pressure drop is found (the viscous flow rate grows with s
until the jet leaves at the outlet; s* < 1 is a jet contracted below the throat's area); then
the form of reduced_model.flow.calibrated (lg Re, the convergence slope beta and their
product), Re = q / nu of the CFD, is fitted to those s* by linear least squares.
``snakemake calibration`` writes the fit, its data and its residual to results/calibration/;
``make calibration`` also installs the fit as reduced_model/flow/calibration.yaml, the file the
model reads.
"""

from __future__ import annotations

import csv
import json
import warnings
from datetime import date
from pathlib import Path

import numpy as np
import yaml
from scipy.optimize import brentq

from channel_format import Channel, load_channel
from pipeline.constrictions import parse_name
from reduced_model.flow import FlowSettings, channel_gap
from reduced_model.flow.calibrated import (FORM_TERMS, LOWEST_RATIO, convergence_slope,
                                           form, jet_at_ratio)
from reduced_model.flow.viscous import poiseuille_resistance

DATA_COLUMNS = ["channel", "reynolds", "gap_ratio", "length_ratio", "slope", "status",
                "converged", "model", "pressure_drop_pa", "flow_rate_cfd_m3s", "fitted_ratio",
                "note", "fit_ratio", "residual"]


def viscous_flow(channel: Channel, dp_pa: float):
    """ratio -> the ``viscous`` model's flow rate on ``channel`` at ``dp_pa`` with that jet-area
    ratio (the channel's stations and resistance computed once)."""
    x, gap = channel_gap(channel.lower, channel.upper)
    area = channel.depth_m * gap
    settings = FlowSettings(density_kg_m3=channel.density_kg_m3,
                            kinematic_viscosity_m2_s=channel.kinematic_viscosity_m2_s,
                            depth_m=channel.depth_m)
    resistance = poiseuille_resistance(x, area, settings)
    return lambda ratio: jet_at_ratio(x, area, dp_pa, settings, ratio, resistance).flow_m3s


def viscous_flow_at(channel: Channel, dp_pa: float, ratio: float) -> float:
    """The ``viscous`` model's flow rate on ``channel`` at jet-area ratio ``ratio``."""
    return viscous_flow(channel, dp_pa)(ratio)


def fitted_ratio(channel: Channel, dp_pa: float, flow_m3s: float) -> tuple[float | None, str]:
    """s* with viscous(s*) = the CFD's flow rate, and a note where there is none (the CFD's
    flow is below the answer at the lowest ratio searched, or above that of a jet leaving at
    the outlet). The lowest ratio is the calibrated model's floor, a jet of a fifth of the
    throat, far below the contraction coefficients of orifices (about 0.6, Batchelor 1967,
    sec. 6.13)."""
    _, gap = channel_gap(channel.lower, channel.upper)
    i_min = int(np.argmin(gap))
    top = float(gap[i_min:].max() / gap[i_min]) * (1 - 1e-9)
    flow_at = viscous_flow(channel, dp_pa)
    if flow_at(LOWEST_RATIO) > flow_m3s:
        return None, f"CFD flow below viscous at s = {LOWEST_RATIO}"
    if flow_at(top) < flow_m3s:
        return None, "CFD flow above viscous with the jet at the outlet"
    return brentq(lambda s: flow_at(s) - flow_m3s, LOWEST_RATIO, top, xtol=1e-10), ""


def data_rows(channel_files: list[Path], summary_files: list[Path]) -> list[dict]:
    rows = []
    for channel_file, summary_file in zip(channel_files, summary_files):
        channel = load_channel(channel_file)
        summary = json.loads(Path(summary_file).read_text())
        reynolds, gap_ratio, length_ratio = parse_name(channel.name)
        row = {"channel": channel.name, "reynolds": summary.get("reynolds") or reynolds,
               "gap_ratio": gap_ratio, "length_ratio": length_ratio,
               "slope": float(convergence_slope(*channel_gap(channel.lower, channel.upper))),
               "status": summary.get("status"), "converged": bool(summary.get("converged")),
               "model": summary.get("model"),
               "pressure_drop_pa": summary.get("pressure_drop_pa"),
               "flow_rate_cfd_m3s": summary.get("flow_rate_m3s")}
        if row["converged"] and row["pressure_drop_pa"] and row["flow_rate_cfd_m3s"]:
            row["fitted_ratio"], row["note"] = fitted_ratio(
                channel, row["pressure_drop_pa"], row["flow_rate_cfd_m3s"])
        else:
            row["fitted_ratio"], row["note"] = None, "CFD not converged: not used"
        rows.append(row)
    return rows


def design(reynolds, slope) -> np.ndarray:
    """The columns of reduced_model.flow.calibrated.form: 1, lg Re, beta, beta lg Re."""
    lg = np.log10(np.asarray(reynolds, float))
    slope = np.asarray(slope, float)
    return np.column_stack([np.ones_like(lg), lg, slope, slope * lg])


def leave_one_out(matrix: np.ndarray, values: np.ndarray) -> np.ndarray:
    """The residual of each point under the fit of all the others."""
    out = np.empty(len(values))
    for i in range(len(values)):
        keep = np.arange(len(values)) != i
        coefficients, *_ = np.linalg.lstsq(matrix[keep], values[keep], rcond=None)
        out[i] = values[i] - matrix[i] @ coefficients
    return out


def fit(rows: list[dict]) -> dict:
    """Least squares of s* to reduced_model.flow.calibrated.form over the rows with a fitted
    ratio, with the residuals and leave-one-out residuals; and the same for the Re-only fit
    (s0 + s_re lg Re), to show what the slope's terms buy."""
    used = [r for r in rows if r.get("fitted_ratio") is not None]
    if len(used) < 5:
        raise ValueError(f"calibration: {len(used)} usable CFD points; at least 5 are needed")
    re = np.array([r["reynolds"] for r in used], float)
    slope = np.array([r["slope"] for r in used], float)
    s = np.array([r["fitted_ratio"] for r in used], float)
    matrix = design(re, slope)
    coefficients, *_ = np.linalg.lstsq(matrix, s, rcond=None)
    loo = leave_one_out(matrix, s)
    re_only, *_ = np.linalg.lstsq(matrix[:, :2], s, rcond=None)
    for r in rows:
        r["fit_ratio"] = float(form(r["reynolds"], r["slope"], coefficients))
        if r.get("fitted_ratio") is not None:
            r["residual"] = r["fitted_ratio"] - r["fit_ratio"]
    residual = np.array([r["residual"] for r in used])

    def rms(v):
        return float(np.sqrt(np.mean(v**2)))

    return {**dict(zip(FORM_TERMS, map(float, coefficients))), "points": len(used),
            "residual_rms": rms(residual), "residual_max": float(np.max(np.abs(residual))),
            "leave_one_out_rms": rms(loo), "leave_one_out_max": float(np.max(np.abs(loo))),
            "reynolds_only_residual_rms": rms(s - matrix[:, :2] @ re_only),
            "reynolds_only_leave_one_out_rms": rms(leave_one_out(matrix[:, :2], s)),
            "reynolds_range": [float(re.min()), float(re.max())],
            "slope_range": [float(slope.min()), float(slope.max())]}


def write_calibration(rows: list[dict], result: dict, level: str, out_yaml: Path,
                      out_csv: Path, out_png: Path) -> None:
    out_yaml.parent.mkdir(parents=True, exist_ok=True)
    with open(out_csv, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=DATA_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        for r in rows:
            writer.writerow({k: "" if r.get(k) is None else r.get(k) for k in DATA_COLUMNS})
    document = {
        "model": "calibrated (reduced_model/flow/calibrated.py)",
        "form": "jet-area ratio = s0 + s_re lg Re + beta (s_slope + s_slope_re lg Re), "
                "Re = |Phi| / (w nu), beta the throat's convergence slope",
        "fit": {k: round(result[k], 6) for k in FORM_TERMS},
        "reynolds_range": result["reynolds_range"],
        "slope_range": [round(v, 6) for v in result["slope_range"]],
        "far_factor": 10.0,
        "residual": {"rms": round(result["residual_rms"], 5),
                     "max": round(result["residual_max"], 5), "points": result["points"],
                     "leave_one_out_rms": round(result["leave_one_out_rms"], 5),
                     "leave_one_out_max": round(result["leave_one_out_max"], 5),
                     "rms_without_the_slope_terms":
                         round(result["reynolds_only_residual_rms"], 5),
                     "leave_one_out_rms_without_the_slope_terms":
                         round(result["reynolds_only_leave_one_out_rms"], 5)},
        "source": {"command": "make calibration (snakemake calibration)",
                   "cfd_level": level, "written": date.today().isoformat(),
                   "channels": "envelope cosine bumps (pipeline/envelope.py), config key "
                               "'calibration'"},
        "data": [{k: (round(float(r[k]), 6) if isinstance(r.get(k), float) else r.get(k))
                  for k in ("channel", "reynolds", "slope", "status", "fitted_ratio",
                            "residual")} for r in rows],
    }
    out_yaml.write_text("# The calibrated flow model's fit; written by `make calibration`, do "
                        "not edit by hand.\n" + yaml.safe_dump(document, sort_keys=False))
    _plot(rows, result, out_png)


def _plot(rows, result, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4))
    for (gap, length), marker in zip(sorted({(r["gap_ratio"], r["length_ratio"]) for r in rows}),
                                     "osD^v<>"):
        pts = [r for r in rows if (r["gap_ratio"], r["length_ratio"]) == (gap, length)
               and r.get("fitted_ratio") is not None]
        ax.plot([r["reynolds"] for r in pts], [r["fitted_ratio"] for r in pts], marker,
                ls="none", label=f"h0/H {gap:g}, L/H {length:g}")
    re = np.geomspace(*result["reynolds_range"], 100)
    coefficients = [result[k] for k in FORM_TERMS]
    for slope in sorted({round(r["slope"], 3) for r in rows}):
        ax.plot(re, form(re, slope, coefficients), "k-", lw=0.8, alpha=0.4 + 0.6 * slope)
        ax.annotate(f"β {slope:g}", (re[-1], form(re[-1], slope, coefficients)), fontsize=6)
    ax.axhline(1.2, color="0.5", ls=":", label="paper: 1.2")
    ax.set_xscale("log")
    ax.set_xlabel("Re = q/ν (CFD)")
    ax.set_ylabel("separation ratio that matches the CFD flow")
    ax.set_title(f"calibrated: residual RMS {result['residual_rms']:.3f}, leave-one-out "
                 f"{result['leave_one_out_rms']:.3f} (lines: the fit at each β)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def calibration_step(channel_files: list[Path], summary_files: list[Path], level: str,
                     out_yaml: Path, out_csv: Path, out_png: Path) -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rows = data_rows(channel_files, summary_files)
    write_calibration(rows, fit(rows), level, out_yaml, out_csv, out_png)
