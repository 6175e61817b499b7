"""One channel by the finite-element code: its mesh, the boundary conditions of the OpenFOAM
case, the Newton run, and the outputs an OpenFOAM run has (the summary's numbers and the wall
profiles), with the same conventions (:mod:`pipeline.post`).

Boundary conditions, as :mod:`pipeline.foam.case` sets them: no slip on both walls; a
prescribed flow rate enters with its channel's inlet profile (uniform, or the parabola
u = 6 U s/h (1 − s/h), whose flux P2 carries exactly), a prescribed pressure drop as a total
pressure p₀ = Δp/ρ on the inlet with no tangential inflow (OpenFOAM's ``totalPressure`` with
``pressureInletOutletVelocity``); the outlet is do-nothing (ν ∂u/∂n − p n = 0: zero pressure
where the flow leaves fully developed, OpenFOAM's p = 0 with zero-gradient velocity). The
equations are made nondimensional with the throat's gap L and a velocity U (the throat's
mean for a prescribed flow, √(2Δp/ρ) for a prescribed drop).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skfem import ElementTriP1, FacetBasis, MeshTri

from channel_format import Channel
from pipeline.fe_cfd.mesh import ChannelMesh, channel_mesh
from pipeline.fe_cfd.discrete import SteadyFlow
from pipeline.fe_cfd.newton import NewtonReport
from pipeline.foam.case import sizing_flow_rate
from pipeline.post import profile_of_faces, wall_summary
from pipeline.settings import MeshSettings


@dataclass
class FeRun:
    channel: Channel
    mesh: ChannelMesh
    flow: SteadyFlow
    state: np.ndarray
    report: NewtonReport
    length_m: float
    velocity_m_s: float


def scales(channel: Channel) -> tuple[float, float]:
    """(L, U): the throat's gap, and the throat's mean velocity for a prescribed flow or the
    Bernoulli velocity √(2|Δp|/ρ) for a prescribed pressure drop."""
    length = channel.min_gap_m
    if channel.flow_rate_m3s is not None:
        return length, abs(channel.flow_rate_m3s) / (channel.depth_m * length)
    return length, float(np.sqrt(2 * abs(channel.pressure_drop_pa) / channel.density_kg_m3))


def inlet_velocity(channel: Channel, length_m: float, velocity_m_s: float):
    """The prescribed inflow (nondimensional), as a function of nondimensional points."""
    mean = channel.flow_rate_m3s / (channel.depth_m * channel.inlet_height_m) / velocity_m_s
    y0, h = channel.lower[0, 1] / length_m, channel.inlet_height_m / length_m

    def values(x: np.ndarray) -> np.ndarray:
        if channel.inlet_profile == "uniform":
            return np.vstack([np.full(x.shape[1], mean), np.zeros(x.shape[1])])
        s = np.clip((x[1] - y0) / h, 0.0, 1.0)
        return np.vstack([6 * mean * s * (1 - s), np.zeros(x.shape[1])])
    return values


#: The Reynolds number (q/ν) Newton's method reaches from Stokes flow in one step on these
#: channels: on the expansion-ratio-2 step at level small q/ν = 50 converged from the Stokes
#: flow in 5 iterations, q/ν = 100 did not.
FIRST_REYNOLDS = 50.0


def first_drive_step(channel: Channel) -> float:
    """The continuation's first step: the drive fraction that brings q/ν to about
    :data:`FIRST_REYNOLDS` (the flow rate, or the pressure drop, whose flow grows about as
    its square root once inertia rules, sized as the OpenFOAM case sizes it)."""
    reynolds = channel.reynolds_number(abs(sizing_flow_rate(channel)))
    if reynolds <= FIRST_REYNOLDS:
        return 1.0
    ratio = FIRST_REYNOLDS / reynolds
    return ratio if channel.flow_rate_m3s is not None else ratio**2


def zero(x: np.ndarray) -> np.ndarray:
    return np.zeros_like(x)


def build(channel: Channel, level: str, settings: MeshSettings) -> FeRun:
    """The discretized problem of ``channel`` at ``level``, not yet solved."""
    if (channel.flow_rate_m3s if channel.flow_rate_m3s is not None
            else channel.pressure_drop_pa) <= 0:
        raise ValueError(f"{channel.name}: the finite-element code runs forward flow only "
                         "(a positive flow rate or pressure drop)")
    cm = channel_mesh(channel, level, settings)
    length, velocity = scales(channel)
    mesh = MeshTri(cm.mesh.p / length, cm.mesh.t).with_boundaries(cm.mesh.boundaries)
    nu = channel.kinematic_viscosity_m2_s / (velocity * length)
    walls = [("lowerWall", (0, 1), zero), ("upperWall", (0, 1), zero)]
    if channel.flow_rate_m3s is not None:
        flow = SteadyFlow(mesh, nu, [("inlet", (0, 1), inlet_velocity(channel, length,
                                                                        velocity)), *walls],
                          outflow_on="outlet")
    else:
        p0 = channel.pressure_drop_pa / channel.density_kg_m3 / velocity**2
        flow = SteadyFlow(mesh, nu, [("inlet", (1,), zero), *walls],
                          total_pressure_on="inlet", inlet_p0=p0, outflow_on="outlet")
    return FeRun(channel, cm, flow, np.zeros(flow.n_u + flow.n_p),
                 NewtonReport(status="not_run"), length, velocity)


def _midpoint_basis(mesh: MeshTri, element, facets: np.ndarray) -> FacetBasis:
    """Values at each facet's midpoint (one quadrature point of weight 1)."""
    return FacetBasis(mesh, element, facets=facets,
                      quadrature=(np.array([[0.5]]), np.array([1.0])))


def wall_profiles(run: FeRun) -> dict:
    """Each wall's profile (:func:`pipeline.post.profile_of_faces`) at its facets' midpoints,
    in SI units, the pressure gauge not yet set."""
    channel, flow = run.channel, run.flow
    rho, nu = channel.density_kg_m3, channel.kinematic_viscosity_m2_s
    walls = {"lowerWall": run.mesh.lower, "upperWall": run.mesh.upper}
    out = {}
    for name, polyline in walls.items():
        facets = flow.mesh.boundaries[name]
        ub = _midpoint_basis(flow.mesh, flow.u_basis.elem, facets)
        pb = _midpoint_basis(flow.mesh, ElementTriP1(), facets)
        u = ub.interpolate(flow.velocity(run.state))
        p = np.asarray(pb.interpolate(flow.pressure(run.state)))[:, 0]
        g = u.grad[:, :, :, 0]                         # (2, 2, facets): du_i/dx_j
        n_in = -ub.normals[:, :, 0]                    # into the fluid
        strain = g + g.transpose(1, 0, 2)
        scale = rho * nu * run.velocity_m_s / run.length_m
        shear = scale * np.einsum("ijf,jf->if", strain, n_in).T
        centres = np.asarray(ub.global_coordinates())[:, :, 0].T * run.length_m
        lengths = np.linalg.norm(np.diff(flow.mesh.p[:, flow.mesh.facets[:, facets]], axis=1),
                                 axis=0)[0] * run.length_m
        out[name] = profile_of_faces(centres, lengths * channel.depth_m,
                                     p * rho * run.velocity_m_s**2, shear, polyline, name,
                                     np.full(len(p), np.nan), np.zeros(len(p)))
    return out


def section_pressure(run: FeRun, x_m: float) -> float:
    """Mean pressure (Pa) over the cross-section at x, on 200 points (as
    :func:`pipeline.post.section_pressure`)."""
    channel = run.channel
    lo = float(np.interp(x_m, channel.lower[:, 0], channel.lower[:, 1]))
    hi = float(np.interp(x_m, channel.upper[:, 0], channel.upper[:, 1]))
    eps = 1e-6 * (hi - lo)
    y = np.linspace(lo + eps, hi - eps, 200)
    points = np.vstack([np.full_like(y, x_m), y]) / run.length_m
    p = run.flow.p_basis.interpolator(run.flow.pressure(run.state))(points)
    return float(np.mean(p)) * channel.density_kg_m3 * run.velocity_m_s**2


def inlet_flow_rate(run: FeRun) -> float:
    """Q (m³/s over the depth) through the inlet, + into the channel."""
    flow = run.flow
    fb = FacetBasis(flow.mesh, flow.u_basis.elem, facets=flow.mesh.boundaries["inlet"],
                    intorder=4)
    u = np.asarray(fb.interpolate(flow.velocity(run.state)))
    q = float(np.sum(-(u[0] * fb.normals[0] + u[1] * fb.normals[1]) * fb.dx))
    return q * run.velocity_m_s * run.length_m * run.channel.depth_m


def outputs(run: FeRun) -> tuple[dict, dict]:
    """(the summary's results, the wall profiles) of a solved run, as
    :func:`pipeline.post.postprocess` gives them for an OpenFOAM run."""
    channel = run.channel
    p_in = section_pressure(run, channel.x_inlet)
    p_out = section_pressure(run, channel.x_outlet)
    profiles = wall_profiles(run)
    walls = {}
    for wall, prof in profiles.items():
        prof["p_pa"] = prof["p_pa"] - p_out
        walls[wall.replace("Wall", "")] = wall_summary(prof, channel, p_in - p_out)
    flow = inlet_flow_rate(run)
    return ({"flow_rate_m3s": flow, "pressure_drop_pa": p_in - p_out,
             "p_inlet_section_pa": p_in - p_out, "reynolds": channel.reynolds_number(flow),
             "walls": walls}, profiles)
