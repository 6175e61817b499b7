"""Where the reduced model holds: maps of every flow model's errors over a grid of rigid
constrictions (pipeline/constrictions.py: cosine bumps over Re, h0 / H and L / H), which
`snakemake envelope` solves at level small.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from pipeline.constrictions import parse_name
from pipeline.tables import read_rows

METRICS = ("flow_rate_error", "separation_error_gaps", "pressure_rms_error", "velum_force_error")


def collect(comparison_files: list[Path]) -> list[dict]:
    """The rows of the envelope's comparisons (one per channel and flow model) with the
    grid's coordinates."""
    rows = []
    for row in read_rows(comparison_files):
        reynolds, gap_ratio, length_ratio = parse_name(row["channel"])
        rows.append({**row, "reynolds_cfd": row.get("reynolds"), "reynolds": reynolds,
                     "gap_ratio": gap_ratio, "length_ratio": length_ratio})
    return rows


def best_model_score(row: dict) -> float | None:
    """The larger of |flow_rate_error| and |pressure_rms_error| (None where either is
    missing or the CFD did not converge): what the "which model where" map minimises."""
    values = [row.get("flow_rate_error"), row.get("pressure_rms_error")]
    if not row.get("converged") or any(v is None for v in values):
        return None
    return max(abs(v) for v in values)


def best_models(rows: list[dict]) -> dict[tuple, tuple[str, float]]:
    """(Re, h0/H, L/H) -> (flow model, score) of smallest :func:`best_model_score`."""
    best = {}
    for row in rows:
        score = best_model_score(row)
        key = (row["reynolds"], row["gap_ratio"], row["length_ratio"])
        if score is not None and (key not in best or score < best[key][1]):
            best[key] = (row["flow_model"], score)
    return best


def _grid_figure(rows, title, cell, colour_label, cmap="magma", vmax=1.0, categories=None):
    """A panel per L/H of cells over (Re, h0/H); ``cell(row_list) -> (value, text)``."""
    import matplotlib.pyplot as plt

    lengths = sorted({r["length_ratio"] for r in rows})
    res = sorted({r["reynolds"] for r in rows})
    gaps = sorted({r["gap_ratio"] for r in rows})
    fig, axes = plt.subplots(1, len(lengths), figsize=(1.2 * len(res) * len(lengths) + 2, 3.8),
                             squeeze=False, layout="constrained")
    for ax, length in zip(axes[0], lengths):
        grid = np.full((len(gaps), len(res)), np.nan)
        for i, gap in enumerate(gaps):
            for j, re in enumerate(res):
                here = [r for r in rows if (r["reynolds"], r["gap_ratio"], r["length_ratio"])
                        == (re, gap, length)]
                if not here:
                    continue
                value, text = cell(here)
                if value is not None:
                    grid[i, j] = value
                ax.text(j, i, text, ha="center", va="center", fontsize=7,
                        color="w" if categories is None else "k")
        image = ax.imshow(grid, origin="lower", cmap=cmap, vmin=0, vmax=vmax, aspect="auto")
        ax.set_xticks(range(len(res)), [f"{v:g}" for v in res])
        ax.set_yticks(range(len(gaps)), [f"{v:g}" for v in gaps])
        ax.set_xlabel("Re = q/ν")
        ax.set_ylabel("h0 / H")
        ax.set_title(f"L / H = {length:g}")
    if categories is None:
        fig.colorbar(image, ax=axes[0].tolist(), label=colour_label)
    fig.suptitle(title, fontsize=9)
    return fig


def _hatch_beyond(fig, rows, best, aim: float) -> None:
    """Hatch the cells of best_model.png whose best model is beyond the aim."""
    from matplotlib.patches import Rectangle

    lengths = sorted({r["length_ratio"] for r in rows})
    res = sorted({r["reynolds"] for r in rows})
    gaps = sorted({r["gap_ratio"] for r in rows})
    for ax, length in zip(fig.axes, lengths):
        for i, gap in enumerate(gaps):
            for j, re in enumerate(res):
                found = best.get((re, gap, length))
                if found and found[1] > aim:
                    ax.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, hatch="///",
                                           edgecolor="0.3", lw=0))


def write_maps(rows: list[dict], out_csv: Path, folder: Path,
               aim: float | None = None) -> None:
    """envelope.csv (a row per constriction and flow model, with the cell's best model), one
    map per flow model and metric (|error| over (Re, h0/H), a panel per L/H; runs that did not
    converge are crossed out, never coloured) and best_model.png, the "which model where"
    map; with ``aim`` (a fraction: the verdict's flow-rate and wall-pressure aims, the larger)
    each cell says whether its best model meets it (✓) or not (✗, hatched)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    folder.mkdir(parents=True, exist_ok=True)
    best = best_models(rows)
    for row in rows:
        key = (row["reynolds"], row["gap_ratio"], row["length_ratio"])
        row["best_model"], row["best_model_score"] = best.get(key, (None, None))
        row["score"] = best_model_score(row)
    keys = ["reynolds", "gap_ratio", "length_ratio", "flow_model", "status", "converged",
            "model", "reynolds_cfd", *METRICS, "cfd_area_ratio", "separation_ratio_reduced",
            "pressure_max_error", "score", "best_model", "best_model_score", "flow_model_note"]
    with open(out_csv, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in keys})
    models = list(dict.fromkeys(r["flow_model"] for r in rows))
    for metric in METRICS:
        values = [abs(r[metric]) for r in rows if r.get(metric) is not None and r["converged"]]
        vmax = max(values) if values else 1.0
        for model in models:
            def cell(here, metric=metric):
                r = here[0]
                if not r["converged"]:
                    return None, "×\nnot conv."
                if r.get(metric) is None:
                    return None, "–"
                return abs(r[metric]), f"{r[metric]:+.2f}"
            fig = _grid_figure([r for r in rows if r["flow_model"] == model],
                               f"{model} vs CFD: {metric}", cell, f"|{metric}|", vmax=vmax)
            fig.savefig(folder / f"{model}_{metric}.png", dpi=120)
            plt.close(fig)
    colours = {m: k for k, m in enumerate(models)}

    def best_cell(here):
        key = (here[0]["reynolds"], here[0]["gap_ratio"], here[0]["length_ratio"])
        if key not in best:
            return None, "×\nnot conv."
        model, score = best[key]
        mark = "" if aim is None else (" ✓" if score <= aim else " ✗")
        return colours[model] + 0.5, f"{model}\n{100 * score:.1f} %{mark}"

    title = "which model where:\nsmallest max(|flow rate error|, |wall pressure error|)"
    if aim is not None:
        title += f"\n✓ within the aim of {100 * aim:g} %, ✗ (hatched) beyond it"
    fig = _grid_figure(rows, title, best_cell, "", cmap="Set2", vmax=8, categories=models)
    if aim is not None:
        _hatch_beyond(fig, rows, best, aim)
    palette = plt.get_cmap("Set2")
    fig.legend(handles=[Patch(color=palette((colours[m] + 0.5) / 8), label=m) for m in models],
               loc="outside lower center", ncol=len(models), fontsize=8)
    fig.savefig(folder / "best_model.png", dpi=120)
    plt.close(fig)
