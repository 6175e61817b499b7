"""The in-vitro set-up (cases/invitro/latex_cylinder.yaml, reduced_model.bodies.ring): the ring's
body (a hole in the FE outline), the inflated thin ring against its closed forms, the enclosed
water, the coupled run's mesh and time-step convergence, and bad input."""

import json

import numpy as np
import pytest

from reduced_model.io.case import load_case
from reduced_model.cli import main
from reduced_model.dynamics.coupling import CoupledModel
from reduced_model.errors import InputError
from reduced_model.fem import ElasticBody
from reduced_model.fem.geometry import signed_area
from reduced_model.bodies.ring import DEFAULTS, buckling_pressure_pa, latex_ring, thin_ring_stretch
from reduced_model.runner import build_geometry, build_parameters, run_case
from verification.invitro import inflated_ring_check

CASE = "cases/invitro/latex_cylinder.yaml"
#: The published latex ring (docs/invitro.md): outer radius, wall, modulus.
R, T, E, NU = DEFAULTS["radius_m"], DEFAULTS["thickness_m"], DEFAULTS["youngs_modulus_pa"], \
    DEFAULTS["poisson_ratio"]


def test_a_hole_is_cut_out_of_the_mesh_its_edges_numbered_after_the_outline():
    angles = np.linspace(0, 2 * np.pi, 49)[:-1]
    circle = np.column_stack([np.cos(angles), np.sin(angles)])
    body = ElasticBody(circle, 1.0, 0.3, 0.1, holes=[0.7 * circle])
    assert body.n_edges == 96
    assert body.volume() == pytest.approx(signed_area(circle) - signed_area(0.7 * circle),
                                          rel=1e-12)
    # the body's outward normal on the hole points into the hole (towards the centre)
    mid = body.mesh.p[:, body.mesh.facets[:, body.edge_facets(60)]].mean(axis=1)[:, 0]
    assert float(body.edge_load(60).normals[:, 0] @ mid) < 0
    assert float(body.edge_normals[60] @ mid) < 0
    assert body.next_edge[95] == 48 and body.next_edge[47] == 0


@pytest.mark.parametrize("hole, message", [
    (lambda c: 1.2 * c, "does not lie inside"),
    (lambda c: 0.5 * c + [0.6, 0.0], "does not lie inside"),
    (lambda c: 0.7 * c[::-1], "clockwise"),
])
def test_a_hole_that_is_not_one_is_refused(hole, message):
    angles = np.linspace(0, 2 * np.pi, 33)[:-1]
    circle = np.column_stack([np.cos(angles), np.sin(angles)])
    with pytest.raises(InputError, match=message):
        ElasticBody(circle, 1.0, 0.3, 0.1, holes=[hole(circle)])


@pytest.mark.parametrize("material, pressure_pa", [
    ("linear", 1500.0),
    # the finite-strain rings are long solves: make test runs them, make check does not
    pytest.param("neo_hookean", 1500.0, marks=pytest.mark.slow),
    pytest.param("neo_hookean", 8000.0, marks=pytest.mark.slow)])
def test_the_inflated_thin_ring_against_its_closed_forms(material, pressure_pa):
    """The published ring (R 12.5 mm, t 0.3 mm, E 1.68 MPa, nu 0.499) inflated, free (a
    quarter held by symmetry), one element through its wall: the mid-surface's hoop stretch
    against the thin ring's membrane law (ring.thin_ring_stretch; measured 0.056 % off at
    1500 and 8000 Pa, 2.9 % and 25 % stretch, 0.037 % on the default mesh h = t/2) and the
    hoop force through the wall, the reaction on the symmetry cut, against T = p r with r the
    radius the pressure acts on (the inner one, deformed for the follower pressure; exact
    statics for any wall: measured 3e-5), both within the issue's 1 %. T = p r_mid, the
    thin-walled formula's other reading, is t / 2r = 1.2 % away."""
    row = inflated_ring_check(material, pressure_pa, mesh_size_m=T)
    assert row["stretch_error"] < 0.01
    assert abs(row["hoop_error"]) < 0.01


def test_the_thin_ring_laws_agree_in_their_common_limit():
    """The neo-Hookean membrane law linearizes to the linear one: p r (1 - nu^2) / (E t)."""
    small = 1.0
    linear = thin_ring_stretch(small, E, NU, T, R, "linear") - 1
    assert thin_ring_stretch(small, E, NU, T, R, "neo_hookean") - 1 == pytest.approx(
        linear, rel=1e-4)
    assert buckling_pressure_pa(E, NU, T, R) == pytest.approx(
        3 * E * T**3 / (12 * (1 - NU**2)) / (R - T / 2) ** 3)


@pytest.fixture(scope="module")
def coarse_model():
    """The case's ring, one element through the wall (the test's speed)."""
    case = load_case(CASE, overrides=["ring.mesh_size_m=0.0003"])
    return CoupledModel(build_geometry(case), build_parameters(case))


def test_the_cavity_area_and_its_pressure_load_are_one_derivative(coarse_model):
    """Virtual work: the load of a unit follower pressure in the cavity is d(area)/d(state),
    checked by central differences of the deformed cavity's area."""
    face = coarse_model.solid.face_operators()
    rng = np.random.default_rng(3)
    state = 1e-5 * rng.standard_normal(len(face.R))
    step = 1e-9 * rng.standard_normal(len(face.R))
    change = (face.side.cavity_area(state + step) - face.side.cavity_area(state - step)) / 2
    assert change == pytest.approx(face.side.cavity_load_per_pressure(state) @ step, rel=1e-6)


def test_the_ring_at_rest_is_inflated_and_placed_at_the_case_gap(coarse_model):
    """Before the drive: the ring inflated by its 500 Pa (its lowest point drops 0.18 mm: the
    top is held) and the wall placed so that the inflated gap is airway.min_gap_m."""
    model = coarse_model
    gap, _ = model.face_gaps(model.initial_dofs)
    assert gap.min() == pytest.approx(0.25e-3, rel=1e-9)
    drop = -model.initial_dofs[model.face_dofs[np.argmin(model.face_points[:, 1]), 1]]
    assert 0.1e-3 < drop < 0.3e-3
    # at rest the residual of the static equilibrium vanishes
    face = model.solid.face_operators()
    z = model._rest_z
    residual = model.solid.internal_force(z)
    residual[face.R] -= DEFAULTS["internal_pressure_pa"] * face.side.cavity_load_per_pressure(
        z[face.R])
    assert np.linalg.norm(residual) < 1e-8 * np.linalg.norm(
        DEFAULTS["internal_pressure_pa"] * face.side.cavity_load_per_pressure(z[face.R]))


def run(*overrides):
    return run_case(load_case(CASE, overrides=["ring.mesh_size_m=0.0003", *overrides]))


def series(result, times):
    t = np.array([r.t_s for r in result.run.records])
    q = np.array([r.flow.flow_m3s for r in result.run.records])
    return np.interp(times, t, q)


def test_the_enclosed_water_keeps_its_volume_and_a_reservoir_its_pressure():
    enclosed = run("drive.duration_s=0.125")
    face = enclosed.model.solid.face_operators()
    areas = [face.side.cavity_area(r.state[face.R]) for r in enclosed.run.records]
    # held to what the Newton iteration leaves of its last linearized correction: measured
    # 9e-7 of the area, what water's own compressibility gives under the run's 1.5 kPa rise
    # (1.5e3 / 2.2e9 Pa = 7e-7)
    assert np.ptp(areas) < 1e-5 * areas[0]
    pressures = [r.cavity_pressure_pa for r in enclosed.run.records]
    assert pressures[0] == 500.0 and max(pressures) > 1000.0  # squeezed by the drive
    reservoir = run("drive.duration_s=0.125", "ring.water=reservoir",
                    "ring.internal_pressure_pa=1500", "drive.pmax_pa=500")
    assert {r.cavity_pressure_pa for r in reservoir.run.records} == {1500.0}
    areas = [face.side.cavity_area(r.state[face.R]) for r in reservoir.run.records]
    assert np.ptp(areas) > 1e-4 * areas[0]


@pytest.mark.slow  # a long solve: make test runs it, make check does not
def test_time_step_convergence_of_the_ring_run():
    """The flow series against rtol = 1e-5's: measured 0.97, 0.30, 0.060 % of its peak at
    rtol 1e-2, 1e-3, 1e-4 (a decade buys 3.2x and 5.1x)."""
    times = np.linspace(0, 0.25, 41)
    flows = {rtol: series(run(f"solver.rtol={rtol}", "solver.atol_m=1e-9"), times)
             for rtol in (1e-2, 1e-3, 1e-4, 1e-5)}
    errors = [np.abs(flows[r] - flows[1e-5]).max() / flows[1e-5].max()
              for r in (1e-2, 1e-3, 1e-4)]
    assert errors[0] > 2 * errors[1] > 4 * errors[2], errors
    assert errors[1] < 0.01


@pytest.mark.slow  # a long solve: make test runs it, make check does not
def test_mesh_convergence_of_the_ring_run():
    """The flow series on meshes of h = 0.6, 0.3, 0.15 mm: their differences shrink 4x per
    halving (measured: 3.3 % then 0.8 % of the peak; the default h = 0.15 mm is 0.53 % from
    h = 0.075 mm, and its volume ratio 1e-4 from it: benchmarks/invitro.py)."""
    times = np.linspace(0, 0.25, 41)
    flows = {h: series(run_case(load_case(CASE, overrides=[f"ring.mesh_size_m={h}"])), times)
             for h in (6e-4, 3e-4, 1.5e-4)}
    peak = flows[1.5e-4].max()
    coarse = np.abs(flows[6e-4] - flows[3e-4]).max() / peak
    fine = np.abs(flows[3e-4] - flows[1.5e-4]).max() / peak
    assert fine < 0.5 * coarse, (coarse, fine)
    assert fine < 0.02


def test_the_case_runs_through_the_command_line_with_every_output(tmp_path, capsys):
    out = tmp_path / "ring"
    assert main(["run", CASE, "--out", str(out), "--quiet", "--set",
                 "ring.mesh_size_m=0.0003", "--set", "drive.duration_s=0.05", "--set",
                 "output.shape_interval_s=0.025"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["body"] == "ring" and summary["water"] == "enclosed"
    assert summary["initial_min_gap_m"] == pytest.approx(0.25e-3)
    assert summary["cavity_pressure_at_rest_pa"] == 500.0
    for name in ("timeseries.csv", "ring/ring.pvd", "ring/ring_0002.vtu",
                 "shapes/shape_0002_t0.0500.yaml", "figures/flow.png",
                 "figures/snapshots.png"):
        assert (out / name).is_file(), name
    header = (out / "timeseries.csv").read_text().splitlines()[0]
    assert header.endswith("cavity_pressure_pa")


@pytest.mark.parametrize("override, key", [
    ("airway.min_gap_m=1e-7", "airway.min_gap_m"),  # touches the wall at t = 0
    ("airway.min_gap_m=0", "airway.min_gap_m"),
    ("ring.thickness_m=0.0125", "ring.thickness_m"),  # thickness >= radius
    ("ring.thickness_m=0.02", "ring.thickness_m"),
    ("ring.internal_pressure_pa=0", "ring.internal_pressure_pa"),  # slack
    ("ring.internal_pressure_pa=-100", "ring.internal_pressure_pa"),
    ("ring.material=linear", "ring.material"),
    ("ring.attached_half_angle_deg=90", "ring.attached_half_angle_deg"),
    ("airway.wall=[[0, 0], [1, 0.001]]", "airway.wall"),
])
def test_bad_ring_input_exits_2_naming_the_key_and_writes_nothing(tmp_path, capsys, override,
                                                                  key):
    out = tmp_path / "out"
    assert main(["run", CASE, "--out", str(out), "--quiet", "--set", override]) == 2
    assert key in capsys.readouterr().err
    assert not out.exists()


def test_a_reservoir_below_the_drive_cannot_hold_the_ring_open(tmp_path, capsys):
    """With the water a reservoir, the upstream faces carry up to pmax: a pressure below
    pmax less the ring's buckling pressure (3 D / r^3, 0.26 Pa here) pushes them in."""
    out = tmp_path / "out"
    assert main(["run", CASE, "--out", str(out), "--quiet", "--set", "ring.water=reservoir",
                 "--set", "ring.internal_pressure_pa=900"]) == 2
    err = capsys.readouterr().err
    assert "ring.internal_pressure_pa" in err and "buckling" in err
    assert not out.exists()


def test_a_ring_case_has_no_velum_section(tmp_path, capsys):
    case = tmp_path / "case.yaml"
    case.write_text("ring: {}\nvelum: {youngs_modulus_pa: 2.0e4}\n")
    assert main(["run", str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 2
    assert "velum" in capsys.readouterr().err


def test_the_default_ring_geometry_names_its_faces():
    ring = latex_ring()
    n = len(ring.outline)
    assert set(ring.inlet_edges) | set(ring.airway_edges) | set(ring.outlet_edges) | \
        set(ring.attached_edges) == set(range(n))
    face = ring.airway_points()
    assert face[0, 0] == pytest.approx(-R) and face[-1, 0] == pytest.approx(R)
    assert face[:, 1].min() == pytest.approx(ring.min_gap_m) and ring.min_gap_m > 0
    assert len(ring.cavity_edges) == len(ring.hole)


def test_a_ring_case_reloads_from_its_filled_config():
    """pipeline.response rebuilds a run's model from its full config (every section filled,
    the velum's defaults among them)."""
    case = load_case(CASE)
    again = load_case(raw=json.loads(json.dumps(case.config)))
    assert again.config == case.config


def test_the_invitro_report_draws_and_tabulates(tmp_path, monkeypatch):
    """verification/invitro.py (rule invitro_figures) on short coarse runs and a made-up
    sweep: Fig. 7 with both flow models, the map, the report's tables."""
    from verification import invitro

    short = ["ring.mesh_size_m=0.0006", "drive.duration_s=0.05",
             "output.shape_interval_s=0.025"]
    original = invitro.load_case
    monkeypatch.setattr(invitro, "load_case",
                        lambda path, overrides=(): original(path, overrides=[*short,
                                                                             *overrides]))
    runs = invitro.figure7_runs()
    assert set(runs) == {"low", "high", "low_viscous", "high_viscous"}
    assert runs["high_viscous"].case.get("flow.model") == "viscous"
    invitro.write_figure7(runs, tmp_path / "figure7.png", tmp_path / "figure7.csv")
    rows = [{"status": "ok", "ring.internal_pressure_pa": str(p), "airway.min_gap_m": str(g),
             "volume_ratio": str(min(1.0, p * g * 2)), "classification": "normal"}
            for p in (250.0, 1000.0) for g in (2.5e-4, 1e-3)]
    invitro.limitation_map(rows, tmp_path / "map.png")
    closed = [{"material": "linear", "pressure_pa": 1500.0, "stretch_fe": 0.0276,
               "stretch_closed_form": 0.0276, "stretch_error": 1e-4,
               "hoop_force_n_per_m": 18.3, "p_r_inner": 18.3, "hoop_error": 1e-5}]
    invitro.write_report(runs, closed, rows, tmp_path / "invitro.md")
    report = (tmp_path / "invitro.md").read_text()
    assert "flow.model viscous" in report and "| 0.25 |" in report
    for name in ("figure7.png", "figure7.csv", "map.png"):
        assert (tmp_path / name).stat().st_size > 0


@pytest.mark.slow  # a long solve: make test runs it, make check does not
def test_the_ring_meets_the_wall_with_the_exact_contact():
    """A ring 10 um above the wall driven to 4 kPa closes the channel and touches the wall:
    no face vertex ever crosses it (gap >= 0, exactly 0 where the contact holds it)."""
    result = run_case(load_case(CASE, overrides=[
        "ring.mesh_size_m=0.0006", "ring.internal_pressure_pa=250", "airway.min_gap_m=1e-5",
        "drive.pmax_pa=4000", "drive.duration_s=0.125"]))
    model, records = result.model, result.run.records
    assert any(r.contact for r in records) and any(r.flow.closed for r in records)
    gaps = np.array([model.face_gaps(r.dofs)[0].min() for r in records])
    assert gaps.min() >= -1e-12
    touching = [model.face_gaps(r.dofs)[0].min() for r in records if r.contact]
    assert np.allclose(touching, 0.0, atol=1e-12)
