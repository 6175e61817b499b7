"""Structured meshes (pipeline/blocks.py, pipeline/mesh.py): progressions, exact refinement by
2 in both directions, steps, the fallback, and the wall-pressure roughness measure."""

import math
from pathlib import Path

import numpy as np
import pytest

from channel_format import channel_from_dict, load_channel
from pipeline.blocks import (NotBlockable, SmoothWall, block_channel, end_sizes_cells,
                             geometric_cells, graded_sizes, refine, x_nodes)
from pipeline.mesh import mesh_channel
from pipeline.post import pressure_roughness
from pipeline.settings import complete, mesh_settings

ROOT = Path(__file__).resolve().parents[1]
AIR = {"density_kg_m3": 1.2, "kinematic_viscosity_m2_s": 1.5e-5}


def test_geometric_progression_fills_the_length():
    """n cells from `first` with ratio q fill L = first (q^n - 1) / (q - 1) exactly."""
    n, q = geometric_cells(0.5, 0.02, 1.15)
    assert q <= 1.15 and 0.02 * (q**n - 1) / (q - 1) == pytest.approx(0.5, rel=1e-9)
    assert 0.02 * ((1.15 ** (n - 1)) - 1) / 0.15 < 0.5  # n is the fewest such cells


def test_end_sizes_progression_keeps_the_first_size():
    for s0, s1 in ((1.0, 4.0), (4.0, 1.0), (2.0, 2.0)):
        n, q = end_sizes_cells(40.0, s0, s1)
        sizes = s0 * q ** np.arange(n)
        assert sizes.sum() == pytest.approx(40.0, rel=1e-9)
        assert sizes[-1] == pytest.approx(s1, rel=0.35)


def test_graded_sizes_keep_neighbouring_cells_along_x_within_the_ratio():
    """Sizes wanted at cuts a hundredfold apart on short columns (the in-vitro ring's
    separated zone, 0.04 mm, then the gap's 10 mm within 9 mm): the graded sizes are the
    largest that cells growing by r reach, (s + (r − 1) L) / r, each column's progression
    between them then grows by at most about r (within the rounding of its cell count, and
    never the 2.4 the raw sizes give); sizes already within reach are left as they were."""
    cuts, wanted, r = [0.0, 4.86, 13.58, 118.0], [0.03, 0.043, 10.0, 10.0], 1.35
    sizes = graded_sizes(cuts, wanted, r)
    assert sizes[:2] == wanted[:2]
    assert sizes[2] == pytest.approx((0.043 + (r - 1) * 8.72) / r, rel=1e-12)
    assert sizes[3] == 10.0  # within reach of the cut before it over 104 mm

    def largest_ratio(s):
        nodes = np.unique(np.concatenate([x_nodes(a, b, s0, s1) for a, b, s0, s1
                                          in zip(cuts[:-1], cuts[1:], s[:-1], s[1:])]))
        d = np.diff(nodes)
        return np.max(np.maximum(d[1:] / d[:-1], d[:-1] / d[1:]))
    assert largest_ratio(wanted) > 2.0
    assert largest_ratio(sizes) < 1.1 * r
    feasible = [1.0, 1.2, 1.44, 1.2]
    assert graded_sizes([0.0, 10.0, 20.0, 30.0], feasible, r) == feasible


def test_refinement_splits_every_cell_in_two_in_both_directions(tmp_path):
    """Each level doubles every count (and takes the square root of every ratio), so the
    cell count grows by exactly 4 and sqrt(A/N) halves exactly (Celik et al. 2008: r = 2)."""
    channel = load_channel(ROOT / "cases" / "channels" / "cosine_bump_re100.yaml")
    cells = [mesh_channel(channel, level, tmp_path / f"{level}.msh", mesh_settings())
             for level in ("small", "medium")]
    assert all(info["mesh_kind"] == "structured" for info in cells)
    assert cells[1]["cells"] == 4 * cells[0]["cells"]
    assert cells[0]["representative_size_m"] / cells[1]["representative_size_m"] == \
        pytest.approx(2.0, rel=1e-12)
    lower, upper = channel.lower, channel.upper
    columns = block_channel(lower, upper, [0.0, 0.015, 0.03], [1e-3, 2e-4, 1e-3], 0.02, 1.15)
    fine = refine(columns, 1)
    for c, f in zip(columns, fine):
        assert f.cells == 2 * c.cells
        for r, rf in zip(c.rows, f.rows):
            assert rf.cells == 2 * r.cells and rf.ratio**2 == pytest.approx(r.ratio)


def test_a_backward_facing_step_gets_rows_on_its_face(tmp_path):
    step = load_channel(ROOT / "cases" / "channels" / "bfs_re100.yaml")
    info = mesh_channel(step, "small", tmp_path / "bfs.msh", mesh_settings())
    # two rows before the step, four (two more on its face) in every column after it
    assert info["mesh_kind"] == "structured" and (info["blocks"] - 2) % 4 == 0
    assert step.min_gap_m == pytest.approx(0.005)  # the inlet, before the step


def test_a_forward_facing_step_falls_back_to_an_unstructured_mesh(tmp_path):
    """A channel that narrows at a vertical piece cannot be blocked; it is meshed
    unstructured and the mesh info says why."""
    channel = channel_from_dict({
        "lower": [[0, 0], [0.02, 0], [0.02, 0.003], [0.05, 0.003]],
        "upper": [[0, 0.006], [0.05, 0.006]], "depth_m": 0.03, "fluid": AIR,
        "flow_rate_m3s": 1e-5}, "forward_step")
    with pytest.raises(NotBlockable, match="narrows"):
        block_channel(channel.lower, channel.upper, [0.0, 0.02, 0.05], [1e-3] * 3, 0.02, 1.15)
    info = mesh_channel(channel, "small", tmp_path / "ffs.msh", mesh_settings())
    assert info["mesh_kind"] == "unstructured" and "narrows" in info["fallback_reason"]
    off = mesh_channel(channel, "small", tmp_path / "off.msh",
                       mesh_settings(complete({"mesh": {"structured": False}})))
    assert off["mesh_kind"] == "unstructured"


def test_smooth_wall_passes_through_every_vertex_and_keeps_straight_pieces_straight():
    x = np.linspace(0, 1, 11)
    wall = np.column_stack([x, np.cos(np.pi * x)])
    smooth = SmoothWall(wall)
    assert all(smooth(a) == pytest.approx(b, abs=1e-15) for a, b in wall)
    # between vertices it is closer to the sampled curve than the polyline's chord
    mid = 0.05
    assert abs(smooth(mid) - math.cos(np.pi * mid)) < abs(
        np.interp(mid, x, wall[:, 1]) - math.cos(np.pi * mid))
    step = SmoothWall(np.array([[0, 1.0], [1, 1.0], [1, 0.0], [3, 0.0]]))
    assert step(0.5) == 1.0 and step(2.0) == 0.0 and step(1.0, "right") == 0.0


def test_roughness_of_a_smooth_field_is_its_second_difference():
    """p = a x^2 on a uniform grid has the constant second difference 2 a dx^2: the measure
    is 2 a dx^2 / dp for a smooth field (under 1 % once the grid resolves it), and noise of
    amplitude e on top adds about sqrt(6) e (the second difference of white noise)."""
    x = np.linspace(0, 1, 101)
    dx, a, dp = x[1] - x[0], 3.0, 1.0
    smooth = {"x_m": x, "p_pa": a * x**2}
    assert pressure_roughness(smooth, (0, 1), dp) == pytest.approx(2 * a * dx**2 / dp)
    noisy = {"x_m": x, "p_pa": a * x**2 + 0.01 * np.random.default_rng(1).standard_normal(101)}
    assert pressure_roughness(noisy, (0, 1), dp) == pytest.approx(math.sqrt(6) * 0.01, rel=0.2)


def _nearly_closed_channel():
    """A ring-like constriction: the gap falls from 10 mm to 0.1 mm (a hundredth, as on the
    in-vitro ring's shapes, 12.9 mm to 0.114 mm) and opens again."""
    x = np.linspace(0.0, 0.04, 81)
    upper = 0.0101 - 0.01 * np.exp(-(((x - 0.02) / 0.006) ** 2))
    return channel_from_dict({
        "lower": [[0.0, 0.0], [0.04, 0.0]], "upper": np.column_stack([x, upper]).tolist(),
        "depth_m": 0.03, "fluid": AIR, "flow_rate_m3s": 1e-6}, "nearly_closed")


def _column_widths(msh: Path, channel) -> tuple[np.ndarray, np.ndarray]:
    """Widths of the cells along the lower wall between the channel's inlet and its throat,
    and from the throat to its outlet."""
    import meshio

    mesh = meshio.read(msh)
    x = np.unique(np.round(mesh.points[np.abs(mesh.points[:, 1]) < 1e-12, 0], 12))
    widths, left = np.diff(x), x[:-1]
    inside = (left >= channel.x_inlet) & (x[1:] <= channel.x_outlet)
    upstream = left < channel.x_throat_m
    return widths[inside & upstream], widths[inside & ~upstream]


@pytest.mark.slow  # a long solve: make test runs it, make check does not
def test_upstream_cells_follow_the_local_gap_only_when_asked(tmp_path):
    """By default the cut at the channel's inlet is sized as the throat's (at most 2 minimum
    gaps over cells_along_gap); with upstream_cap_min_gaps null the cells upstream of the
    throat follow the local gap (cuts where it doubles, each sized by its own gap over
    cells_along_gap: within a factor 2 of gap / cells_along_gap everywhere); from the throat
    on the two meshes are the same."""
    channel = _nearly_closed_channel()
    held = mesh_channel(channel, "small", tmp_path / "held.msh", mesh_settings())
    local = mesh_channel(channel, "small", tmp_path / "local.msh",
                         mesh_settings(complete({"mesh": {"upstream_cap_min_gaps": None}})))
    up_held, down_held = _column_widths(tmp_path / "held.msh", channel)
    up_local, down_local = _column_widths(tmp_path / "local.msh", channel)
    settings = mesh_settings()
    cap = 2 * channel.min_gap_m / settings.cells_along_gap
    assert up_held.max() == pytest.approx(cap, rel=0.05)
    assert up_local.max() > 10 * cap  # the inlet's own gap, 50 times the throat's cap
    np.testing.assert_allclose(down_local, down_held, rtol=1e-9)
    import meshio

    x = np.unique(np.round(meshio.read(tmp_path / "local.msh").points[:, 0], 12))
    x = x[(x >= channel.x_inlet) & (x <= channel.x_throat_m)]
    centre = 0.5 * (x[1:] + x[:-1])
    local_gap = np.interp(centre, channel.upper[:, 0], channel.upper[:, 1])
    ratio = np.diff(x) / (local_gap / settings.cells_along_gap)
    assert 0.5 <= ratio.min() and ratio.max() <= 2.0
    assert local["cells"] < 0.5 * held["cells"]
    assert local["sizes_m"] == held["sizes_m"]


def test_the_ring_shapes_are_meshed_with_their_own_mesh_settings():
    from pipeline.params import channel_mesh_config

    config = complete({"mesh": {"max_growth": 1.1}})
    ring, velum = (channel_mesh_config(config, n) for n in ("ring_t0.0625", "baseline_t0.0200"))
    assert ring["upstream_cap_min_gaps"] is None and velum["upstream_cap_min_gaps"] == 2.0
    assert ring["max_growth"] == velum["max_growth"] == 1.1  # the rest of the section holds
    with pytest.raises(Exception, match="upstream_cap_min_gaps"):
        mesh_settings(complete({"mesh": {"upstream_cap_min_gaps": -1.0}}))


def test_a_channel_s_own_mesh_settings_apply_to_it_alone_and_are_checked():
    from pipeline.params import channel_mesh_config
    from pipeline.settings import load_config

    config = load_config()  # the production config: the Re 300 bump's longer outlet
    own, other = (channel_mesh_config(config, n) for n in ("cosine_bump_re300",
                                                            "cosine_bump_re100"))
    assert own["outlet_extension_heights"] == config["mesh_by_channel"]["cosine_bump_re300"][
        "outlet_extension_heights"] != other["outlet_extension_heights"]
    assert own["cells_across_throat"] == other["cells_across_throat"]
    bad = {**config, "mesh_by_channel": {"cosine_bump_re300": {"outlet_extension_heights": -1}}}
    with pytest.raises(ValueError, match=r"mesh_by_channel\.cosine_bump_re300.*minimum"):
        channel_mesh_config(bad, "cosine_bump_re300")
    with pytest.raises(ValueError, match="cosine_bump_re300"):
        channel_mesh_config({**config, "mesh_by_channel": {"cosine_bump_re300": {"cels": 1}}},
                            "cosine_bump_re300")
