"""Clinical-style measures of a simulated breath: flow ratio, flow limitation, classification.

Definitions (over the inspiratory part of the run, dp > 0):
- ``volume_ratio`` = inspired volume / inspired volume of the same channel kept rigid
  (undeformed) under the same dp(t): the airflow left. The seed paper's hypopnea is a decrease
  of airflow of 50 % or more without cessation; the AASM scoring manual (Berry et al. 2012,
  J. Clin. Sleep Med. 8:597) scores an apnea at a drop of 90 % or more.
- ``flow_ratio`` = peak flow / rigid peak flow (reported beside it).
- ``negative_effort_dependence`` (NED) = (peak flow - flow at peak effort) / peak flow: how far
  the flow falls while the pressure drop still rises, as in the sleep literature's
  flow-limitation indices (ATS workshop report, Pamidi et al., Ann. Am. Thorac. Soc. 2017);
  0 when flow follows dp.
- ``closure_fraction``: share of the time with dp > 10 % of pmax during which the channel is
  closed; ``first_closure_s``: the first time the channel is closed (None if never).

Classification, in this order: apnea if volume_ratio <= 0.1; hypopnea if volume_ratio <= 0.5;
flow-limited if NED >= FLOW_LIMITED_NED; normal otherwise. The volume, not the peak, is used
because a velum that bounces on the wall lets short puffs through a mostly closed airway.
"""

from __future__ import annotations

import numpy as np

APNEA_FLOW_RATIO = 0.1
HYPOPNEA_FLOW_RATIO = 0.5
#: NED from which a breath counts as flow-limited: 10 %, our choice (a rigid channel gives 0;
#: the flow limitation of the seed paper's Fig. 5 is a flow that falls by tens of per cent).
FLOW_LIMITED_NED = 0.10
CLASSES = ("normal", "flow-limited", "hypopnea", "apnea")


def verdict_counts(verdicts) -> dict[str, int]:
    """How many of ``verdicts`` (classifications) are each class, and ``stopped``."""
    verdicts = list(verdicts)
    return {c: verdicts.count(c) for c in (*CLASSES, "stopped")}


def first_closure_s(t_s: np.ndarray, closed: np.ndarray) -> float | None:
    """The first time at which the channel is closed, or None."""
    shut = np.flatnonzero(closed)
    return float(t_s[shut[0]]) if shut.size else None


def breath_measures(t_s, dp_pa, flow_m3s, rigid_flow_m3s, closed) -> dict:
    """Measures of the inspiratory (dp > 0) part of a run; see the module docstring."""
    t_s, dp_pa = np.asarray(t_s, float), np.asarray(dp_pa, float)
    flow, rigid = np.asarray(flow_m3s, float), np.asarray(rigid_flow_m3s, float)
    closed = np.asarray(closed, bool)
    inspiring = dp_pa > 0
    if not inspiring.any():
        return {"peak_flow_m3s": 0.0, "rigid_peak_flow_m3s": 0.0, "flow_ratio": None,
                "volume_ratio": None,
                "negative_effort_dependence": None, "closure_fraction": 0.0,
                "first_closure_s": first_closure_s(t_s, closed),
                "inspired_volume_m3": 0.0, "rigid_inspired_volume_m3": 0.0}
    q = np.where(inspiring, flow, 0.0)
    qr = np.where(inspiring, rigid, 0.0)
    peak = float(q.max())
    rigid_peak = float(qr.max())
    at_peak_effort = float(q[np.argmax(np.where(inspiring, dp_pa, -np.inf))])
    ned = (peak - at_peak_effort) / peak if peak > 0 else 1.0
    driven = dp_pa > 0.1 * dp_pa.max()
    closure = float(closed[driven].mean()) if driven.any() else 0.0
    volume, rigid_volume = float(np.trapezoid(q, t_s)), float(np.trapezoid(qr, t_s))
    return {"peak_flow_m3s": peak, "rigid_peak_flow_m3s": rigid_peak,
            "flow_ratio": peak / rigid_peak if rigid_peak > 0 else None,
            "volume_ratio": volume / rigid_volume if rigid_volume > 0 else None,
            "negative_effort_dependence": float(ned), "closure_fraction": closure,
            "first_closure_s": first_closure_s(t_s, closed),
            "inspired_volume_m3": volume, "rigid_inspired_volume_m3": rigid_volume}


def classify(measures: dict) -> str:
    """normal / flow-limited / hypopnea / apnea from :func:`breath_measures`."""
    ratio = measures["volume_ratio"]
    if ratio is None:
        return "normal"
    if ratio <= APNEA_FLOW_RATIO:
        return "apnea"
    if ratio <= HYPOPNEA_FLOW_RATIO:
        return "hypopnea"
    if measures["negative_effort_dependence"] >= FLOW_LIMITED_NED:
        return "flow-limited"
    return "normal"
