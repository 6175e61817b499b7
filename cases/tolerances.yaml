# Reduced-vs-CFD tolerance gate (pipeline/gate.py, pytest -m tolerances): a regression lock.
# The CI set: the paper baseline's shapes at 2.5, 7.5 and 17.5 ms (kOmegaSST, wall-resolved
# structured meshes, y+ < 0.4, Re 2.6k-4.7k, gap 5.0 to 2.7 mm) and the laminar cosine bump at
# Re 100, all at level medium: the level whose own grid uncertainty (snakemake convergence,
# 2026-12-15) is at most 0.4 % in flow rate, 1.6 % in pressure drop and 0.06 minimum gaps in the
# separation point on these channels (small reaches 3.4-3.8 % in pressure drop).
# How each tolerance was set: the error measured at level medium on 2026-12-15 with the
# structured reference (python -m pipeline.gate --propose) plus a margin of 0.02 (absolute, in
# the metric's own unit: fractions of the CFD flow rate, of dp, of dp L w, or minimum gaps). The
# CFD runs are deterministic for a given mesh and their outputs steady to 0.2 %, so the margin
# covers that and floating-point differences between machines, and no more: it is smaller than
# the change any of the broken models of tests/test_tolerances.py makes. These tolerances claim
# no physics: they lock today's errors so that a change of the model or of the reference shows.
level: medium
margin: 0.02
channels:
  baseline_t0.0025:
    flow_rate_error: 0.105  # measured +0.0846, + 0.02
    separation_error_gaps: 0.637  # measured +0.6170, + 0.02
    pressure_rms_error: 0.104  # measured +0.0833, + 0.02
    pressure_max_error: 0.172  # measured +0.1512, + 0.02
    velum_force_error: 0.044  # measured +0.0232, + 0.02
  baseline_t0.0075:
    flow_rate_error: 0.058  # measured +0.0374, + 0.02
    separation_error_gaps: 0.759  # measured +0.7387, + 0.02
    pressure_rms_error: 0.112  # measured +0.0915, + 0.02
    pressure_max_error: 0.187  # measured +0.1662, + 0.02
    velum_force_error: 0.084  # measured +0.0633, + 0.02
  baseline_t0.0175:
    flow_rate_error: 0.154  # measured +0.1339, + 0.02
    separation_error_gaps: 0.598  # measured +0.5776, + 0.02
    pressure_rms_error: 0.113  # measured +0.0928, + 0.02
    pressure_max_error: 0.211  # measured +0.1909, + 0.02
    velum_force_error: 0.060  # measured -0.0399, + 0.02
  cosine_bump_re100:
    flow_rate_error: 0.558  # measured +0.5374, + 0.02
    separation_error_gaps: 0.412  # measured -0.3917, + 0.02
    pressure_rms_error: 0.200  # measured +0.1792, + 0.02
    pressure_max_error: 0.438  # measured +0.4175, + 0.02
    velum_force_error: 0.059  # measured -0.0382, + 0.02

