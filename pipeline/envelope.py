"""Where the reduced model holds: a grid of rigid constrictions and maps of its errors.

Each constriction is a cosine bump on the upper wall of a straight channel of height H:
gap(x) = h0 + (H - h0)(1 + cos(2 pi x / L)) / 2 over 0 <= x <= L (the shape of NOTES.md's
measurements), at a Reynolds number Re = q / nu (q the flow rate per unit depth) with a
parabolic inlet. The grid spans Re, h0 / H and L / H; `snakemake envelope` solves each at level
small and draws one map per error metric.
"""

from __future__ import annotations

import csv
import itertools
import json
from pathlib import Path

import numpy as np

from channel_format import Channel, write_channel
from reduced_model import defaults

METRICS = ("flow_rate_error", "separation_error_gaps", "pressure_rms_error", "velum_force_error")


def envelope_name(reynolds: float, gap_ratio: float, length_ratio: float) -> str:
    return f"env_re{reynolds:g}_g{gap_ratio:g}_l{length_ratio:g}"


def grid_names(grid: dict) -> list[str]:
    return [envelope_name(re, g, length) for re, g, length in itertools.product(
        grid["reynolds"], grid["gap_ratio"], grid["length_ratio"])]


def parse_name(name: str) -> tuple[float, float, float]:
    parts = name[len("env_"):].split("_")
    return float(parts[0][2:]), float(parts[1][1:]), float(parts[2][1:])


def constriction(name: str, height_m: float, points: int = 61) -> Channel:
    """The named constriction, in air, over the production model's default depth."""
    reynolds, gap_ratio, length_ratio = parse_name(name)
    length = length_ratio * height_m
    x = np.linspace(0.0, length, points)
    h0 = gap_ratio * height_m
    gap = h0 + (height_m - h0) * 0.5 * (1 + np.cos(2 * np.pi * x / length))
    nu, depth_m = defaults.AIR_KINEMATIC_VISCOSITY_M2_S, defaults.DEPTH_M
    return Channel(name=name, lower=np.column_stack([x, 0 * x])[[0, -1]],
                   upper=np.column_stack([x, gap]), depth_m=depth_m,
                   density_kg_m3=defaults.AIR_DENSITY_KG_M3, kinematic_viscosity_m2_s=nu,
                   inlet_profile="parabolic", flow_rate_m3s=float(reynolds * nu * depth_m),
                   model="auto")


def write_constriction(name: str, height_m: float, out: Path) -> None:
    write_channel(constriction(name, height_m), out)


def collect(comparison_files: list[Path]) -> list[dict]:
    rows = []
    for f in comparison_files:
        row = json.loads(Path(f).read_text())
        reynolds, gap_ratio, length_ratio = parse_name(row["channel"])
        rows.append({**row, "reynolds_cfd": row.get("reynolds"), "reynolds": reynolds,
                     "gap_ratio": gap_ratio, "length_ratio": length_ratio})
    return rows


def write_maps(rows: list[dict], out_csv: Path, folder: Path) -> None:
    """envelope.csv and one map per metric: |error| over (Re, h0/H), a panel per L/H; runs
    that did not converge are crossed out, never coloured."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder.mkdir(parents=True, exist_ok=True)
    keys = ["reynolds", "gap_ratio", "length_ratio", "status", "converged", "model",
            "reynolds_cfd",
            *METRICS, "cfd_area_ratio", "pressure_max_error"]
    with open(out_csv, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: "" if row.get(k) is None else row.get(k) for k in keys})
    lengths = sorted({r["length_ratio"] for r in rows})
    res = sorted({r["reynolds"] for r in rows})
    gaps = sorted({r["gap_ratio"] for r in rows})
    for metric in METRICS:
        fig, axes = plt.subplots(1, len(lengths), figsize=(4.6 * len(lengths), 3.8),
                                 squeeze=False, layout="constrained")
        values = [abs(r[metric]) for r in rows if r.get(metric) is not None and r["converged"]]
        vmax = max(values) if values else 1.0
        for ax, length in zip(axes[0], lengths):
            grid = np.full((len(gaps), len(res)), np.nan)
            for r in rows:
                if r["length_ratio"] != length:
                    continue
                i, j = gaps.index(r["gap_ratio"]), res.index(r["reynolds"])
                if r["converged"] and r.get(metric) is not None:
                    grid[i, j] = abs(r[metric])
                    ax.text(j, i, f"{r[metric]:+.2f}", ha="center", va="center", fontsize=8,
                            color="k" if abs(r[metric]) > 0.6 * vmax else "w")
                else:
                    ax.text(j, i, "×\nnot conv.", ha="center", va="center", fontsize=7)
            image = ax.imshow(grid, origin="lower", cmap="magma", vmin=0, vmax=vmax,
                              aspect="auto")
            ax.set_xticks(range(len(res)), [f"{v:g}" for v in res])
            ax.set_yticks(range(len(gaps)), [f"{v:g}" for v in gaps])
            ax.set_xlabel("Re = q/ν")
            ax.set_ylabel("h0 / H")
            ax.set_title(f"L / H = {length:g}")
        fig.colorbar(image, ax=axes[0].tolist(), label=f"|{metric}|")
        fig.suptitle(f"reduced model vs CFD: {metric}")
        fig.savefig(folder / f"{metric}.png", dpi=120)
        plt.close(fig)
