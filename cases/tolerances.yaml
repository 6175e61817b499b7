# Reduced-vs-CFD tolerance gate (pipeline/gate.py, pytest -m tolerances): a regression lock.
# The CI set: the paper baseline's shapes at 2.5, 7.5 and 17.5 ms (kOmegaSST, wall-resolved
# structured meshes, Re 2.6k-4.7k, gap 5.0 to 2.7 mm) and the laminar cosine bump at Re 100, all
# at level small.
# How each tolerance was set: the error measured at level small on 2026-12-14 with the
# structured reference (python -m pipeline.gate --propose) plus a margin of 0.02 (absolute, in
# the metric's own unit: fractions of the CFD flow rate, of dp, of dp L w, or minimum gaps). The
# CFD runs are deterministic for a given mesh and converged to 0.2 % in their outputs, so the
# margin covers that and floating-point differences between machines, and no more: it is
# smaller than the change any of the broken models of tests/test_tolerances.py makes (they
# fail 12 to 19 checks). These tolerances claim no physics: they lock today's errors so that a
# change of the model or of the reference shows.
level: small
margin: 0.02
channels:
  baseline_t0.0025:
    flow_rate_error: 0.123  # measured +0.1028, + 0.02
    separation_error_gaps: 0.647  # measured +0.6264, + 0.02
    pressure_rms_error: 0.107  # measured +0.0862, + 0.02
    pressure_max_error: 0.181  # measured +0.1609, + 0.02
    velum_force_error: 0.027  # measured +0.0064, + 0.02
  baseline_t0.0075:
    flow_rate_error: 0.088  # measured +0.0672, + 0.02
    separation_error_gaps: 0.766  # measured +0.7454, + 0.02
    pressure_rms_error: 0.100  # measured +0.0792, + 0.02
    pressure_max_error: 0.182  # measured +0.1611, + 0.02
    velum_force_error: 0.050  # measured +0.0298, + 0.02
  baseline_t0.0175:
    flow_rate_error: 0.157  # measured +0.1364, + 0.02
    separation_error_gaps: 0.559  # measured +0.5390, + 0.02
    pressure_rms_error: 0.116  # measured +0.0960, + 0.02
    pressure_max_error: 0.215  # measured +0.1950, + 0.02
    velum_force_error: 0.062  # measured -0.0412, + 0.02
  cosine_bump_re100:
    flow_rate_error: 0.558  # measured +0.5378, + 0.02
    separation_error_gaps: 0.415  # measured -0.3949, + 0.02
    pressure_rms_error: 0.200  # measured +0.1798, + 0.02
    pressure_max_error: 0.438  # measured +0.4172, + 0.02
    velum_force_error: 0.059  # measured -0.0390, + 0.02
