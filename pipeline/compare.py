"""Reduced model vs CFD on the same rigid channel.

Every flow model of reduced_model.flow (``paper``, the production default, and the others),
with the options every run starts from (reduced_model.production_flow_options) and only the
model's name changed, is evaluated on the channel with the CFD's own pressure drop (mean
pressure over the channel's first cross-section minus over its last), so every error is that
of the flow theory at equal Delta p; one row per model, ``flow_model`` naming it and
``production`` marking the model ``reduced-model run`` uses by default:
- ``flow_rate_error`` = (Phi_reduced - Phi_cfd) / Phi_cfd;
- ``separation_error_gaps`` = (x_sep_reduced - x_sep_cfd) / h0, the CFD's separation being its
  first one downstream of the throat on either wall; ``cfd_area_ratio`` = A(x_sep_cfd) / A0 is
  the CFD's own value of the model's separation ratio;
- ``pressure_rms_error``, ``pressure_max_error``: (p_reduced - p_cfd) / Delta p on both walls'
  face centres from the inlet section to the earlier of the two separation points, the outlet
  section being the zero of both;
- ``velum_force_error`` = (F_reduced - F_cfd) / (Delta p L w) for the y force on the upper wall
  (the velum in the reduced solver's shapes) over the channel's own length L and depth w: the
  net force is a difference of suction and overpressure that can nearly cancel, so it is
  measured against the force scale Delta p L w rather than against itself;
- on a shape from the reduced solver (its velum state given), ``velum_response_error`` and
  ``face_displacement_rms_error``: the FE velum's static response to the reduced load against
  its response to the CFD's wall load (pipeline.response).
"""

from __future__ import annotations

import numpy as np

import warnings

from channel_format import Channel
from pipeline.response import response_errors
from pipeline.tables import first_separation_after
from reduced_model import bernoulli_flow, production_flow_options
from reduced_model.errors import InputError
from reduced_model.flow import MODELS

#: Every flow model, in the order of the tables.
FLOW_MODELS = tuple(MODELS)


def reduced_answer(channel: Channel, dp_pa: float, **variant):
    """The reduced model on ``channel`` at the pressure drop ``dp_pa``, the outlet at 0 Pa.

    ``variant`` overrides options of the production model (:func:`production_flow_options`,
    read when called): ``model`` names another flow model; other keys make the gate's broken
    variants. Without it, this is what ``reduced-model run`` computes."""
    options = {**production_flow_options(), **variant}
    return bernoulli_flow(channel.lower, channel.upper, dp_pa=dp_pa, p_inlet_pa=dp_pa,
                          depth_m=channel.depth_m, density_kg_m3=channel.density_kg_m3,
                          kinematic_viscosity_m2_s=channel.kinematic_viscosity_m2_s,
                          **options)


def compare_models(channel: Channel, summary: dict, profiles: dict | None = None,
                   models=FLOW_MODELS, velum=None) -> list[dict]:
    """One row per flow model (:func:`compare`), the production model first."""
    production = production_flow_options()["model"]
    ordered = [production] + [m for m in models if m != production]
    return [compare(channel, summary, profiles, velum=velum, model=m) for m in ordered]


def compare(channel: Channel, summary: dict, profiles: dict | None = None, velum=None,
            **variant) -> dict:
    """One row of the error table (see the module docstring) of the production reduced model,
    or of the variant ``variant`` (options of :func:`reduced_answer`). A model that has no
    answer for the channel (InputError) leaves its errors empty and says why in
    ``flow_model_note``; one used outside its data says so there too. ``velum``: the
    reduced solver's velum state of this shape (pipeline.response.VelumState), for the
    one-way response check."""
    dp = summary.get("pressure_drop_pa")
    options = {**production_flow_options(), **variant}
    row = {"channel": channel.name, "flow_model": options["model"],
           "production": options == production_flow_options(),
           "level": summary.get("level"),
           "reference": summary.get("reference", "auto"),
           "status": summary.get("status"), "converged": summary.get("converged"),
           "model": summary.get("model"), "reynolds": summary.get("reynolds"),
           "cells": summary.get("cells"), "iterations": summary.get("iterations"),
           "wall_time_s": summary.get("wall_time_s"), "mesh_kind": summary.get("mesh_kind")}
    walls = summary.get("walls") or {}
    roughness = [w.get("pressure_roughness") for w in walls.values()]
    y_plus = [w.get("y_plus_max") for w in walls.values()]
    row["pressure_roughness"] = max((r for r in roughness if r is not None), default=None)
    row["y_plus_max"] = max((y for y in y_plus if y is not None), default=None)
    row["validity_warnings"] = "; ".join(summary.get("validity_warnings") or [])
    flow_stats = (summary.get("average") or {}).get("flow_rate_m3s")
    if flow_stats and flow_stats.get("mean"):
        row["flow_rate_fluctuation"] = flow_stats["rms"] / abs(flow_stats["mean"])
    if not dp or dp <= 0 or summary.get("flow_rate_m3s") is None:
        return row
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            reduced = reduced_answer(channel, dp, **variant)
    except InputError as exc:
        row["flow_model_note"] = f"no answer: {exc}"
        return row
    if caught:
        row["flow_model_note"] = "; ".join(sorted({str(w.message) for w in caught}))
    q_cfd = summary["flow_rate_m3s"]
    x_sep_cfd = first_separation_after(summary, channel.x_throat_m)
    h0 = channel.min_gap_m
    row.update({"flow_rate_cfd_m3s": q_cfd, "flow_rate_reduced_m3s": reduced.flow_m3s,
                "flow_rate_error": (reduced.flow_m3s - q_cfd) / q_cfd,
                "pressure_drop_cfd_pa": dp, "x_sep_cfd_m": x_sep_cfd,
                "x_sep_reduced_m": reduced.x_sep_m,
                "separation_ratio_reduced": reduced.separation_area_ratio})
    if x_sep_cfd is not None and reduced.x_sep_m is not None:
        row["separation_error_gaps"] = (reduced.x_sep_m - x_sep_cfd) / h0
    if x_sep_cfd is not None:
        row["cfd_area_ratio"] = float(channel.gap_at(x_sep_cfd) / h0)
    if profiles is not None:
        ends = [x for x in (x_sep_cfd, reduced.x_sep_m) if x is not None]
        x_end = min(ends) if ends else channel.x_outlet
        errors = []
        for prof in profiles.values():
            inside = (prof["x_m"] >= channel.x_inlet) & (prof["x_m"] <= x_end)
            errors.append((reduced.pressure_at(prof["x_m"][inside]) - prof["p_pa"][inside]) / dp)
        errors = np.concatenate(errors) if errors else np.zeros(0)
        if errors.size:
            row["pressure_rms_error"] = float(np.sqrt(np.mean(errors**2)))
            row["pressure_max_error"] = float(np.max(np.abs(errors)))
    f_cfd = summary["walls"]["upper"]["force_n"][1]
    f_red = float(reduced.upper_force_n[1])
    row.update({"velum_force_cfd_n": f_cfd, "velum_force_reduced_n": f_red,
                "velum_force_error": (f_red - f_cfd) / (dp * channel.length_m * channel.depth_m)})
    if velum is not None and profiles is not None:
        row.update(response_errors(velum, profiles, summary, reduced))
    return row
