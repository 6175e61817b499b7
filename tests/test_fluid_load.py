"""The fluid load on the face (reduced_model.dynamics.fluid_load): the cut at the separation point
and the attached flow's pressure up to it."""

import numpy as np
import pytest

from reduced_model.flow import bernoulli_flow
from reduced_model.dynamics.fluid_load import SeparationCut

#: Gauss-Legendre with 3 points on [0, 1], the face's rule (reduced_model.fem.body.INTORDER 4).
POINTS = np.array([0.5 - np.sqrt(0.15), 0.5, 0.5 + np.sqrt(0.15)])
WEIGHTS = np.array([5, 8, 5]) / 18


def facets(edges):
    """Quadrature points (facet-major) and ds weights of facets [a, b] along x."""
    a, b = edges[:-1], edges[1:]
    x = a[:, None] + (b - a)[:, None] * POINTS[None, :]
    return x.ravel(), ((b - a)[:, None] * WEIGHTS[None, :]).ravel()


@pytest.mark.parametrize("forward", [True, False])
@pytest.mark.parametrize("x_sep", [0.13, 0.4, 0.55, 0.999])
def test_the_cut_integrates_quadratics_exactly_over_the_upstream_part(forward, x_sep):
    # Moment fitting (Mueller, Kummer & Oberlack 2013): on the facet x_sep cuts, the refitted
    # weights integrate 1, x, x^2 exactly over its upstream part; the other facets keep their
    # rule or drop out.
    rng = np.random.default_rng(1)
    edges = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 9)]))
    x, w = facets(edges)
    cut = SeparationCut(len(edges) - 1, POINTS, WEIGHTS)
    factor = cut.upstream_factor(x, x_sep, forward)
    for k in range(3):
        exact = (x_sep ** (k + 1)) / (k + 1) if forward else (1 - x_sep ** (k + 1)) / (k + 1)
        assert np.sum(factor * w * x**k) == pytest.approx(exact, rel=1e-12, abs=1e-14)


def test_the_cut_load_follows_the_separation_point_continuously():
    # A sharp cut between fixed points jumps by a point's weight as x_sep passes it; the
    # moment-fitted one moves by the integral over the distance moved.
    x, w = facets(np.linspace(0, 1, 11))
    cut = SeparationCut(10, POINTS, WEIGHTS)
    load = [np.sum(cut.upstream_factor(x, s, True) * w * np.cos(x))
            for s in np.linspace(0.301, 0.399, 50)]
    assert np.max(np.abs(np.diff(load))) < 2.1e-3  # d/ds int cos = cos(s) <= 1, ds = 0.002
    sharp = [np.sum(w * np.cos(x) * (x <= s)) for s in np.linspace(0.301, 0.399, 50)]
    assert np.max(np.abs(np.diff(sharp))) > 0.02  # a point's weight: 8/18 * 0.1 * cos


def test_pressure_up_to_separation_is_the_attached_flows_own():
    # Seed eq. 4 between the last station before x_sep and x_sep itself, not a blend with the
    # jet's p2 of the next station.
    x = np.linspace(0.0, 0.03, 31)
    gap = 0.002 + 0.006 * ((x - 0.015) / 0.015) ** 2
    lower, upper = np.column_stack([x, 0 * x]), np.column_stack([x, gap])
    flow = bernoulli_flow(lower, upper, dp_pa=300.0, p_inlet_pa=300.0)
    k = np.searchsorted(x, flow.x_sep_m) - 1
    probe = 0.5 * (x[k] + flow.x_sep_m)
    area = 0.03 * np.interp([x[k], x[k + 1]], x, gap)
    rho, phi = 1.2, flow.flow_m3s
    eq4 = 300.0 + 0.5 * rho * phi**2 * (1 / (0.03 * gap[0]) ** 2 - 1 / area**2)
    expected = np.interp(probe, [x[k], x[k + 1]], eq4)
    assert flow.pressure_at([probe])[0] == pytest.approx(expected, rel=1e-12)
    assert flow.pressure_at([flow.x_sep_m + 1e-6])[0] == pytest.approx(0.0, abs=1e-9)
