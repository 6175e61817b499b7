# Settings of the CFD verification pipeline. Every key and its default is described in
# workflow/schemas/config.schema.yaml; this file holds only what a user wants to see or change.
# Override on the command line: snakemake verify --cores 2 --config threads_per_case=2

# medium: the level whose own grid uncertainty is below 2 % in flow rate and pressure drop and
# 0.5 minimum gaps in the separation point on the studied channels (docs/theory/cfd.md, grid convergence);
# small is not there on the 1.1 mm shape (pressure drop 3.8 %).
verify_level: medium
verify_channels: [poiseuille, cosine_bump_re100, cosine_bump_re300, cosine_bump_re2000]

# Channels meshed otherwise than the mesh section says. The Re 300 bump's recirculation zones
# reach 16 channel heights past its end (both codes at level small, docs/theory/cfd.md): with
# the default 8 the outlet cuts through them (the finite-element code's Newton run then stalls);
# 30 keeps them inside.
mesh_by_channel:
  cosine_bump_re300: {outlet_extension_heights: 30.0}

# Grid convergence (snakemake convergence): the gated channels (cases/tolerances.yaml: gaps of
# 5.0, 4.8 and 2.7 mm in an 11 mm airway, and the laminar cosine bump) and the 1.1 mm shape.
convergence_channels: [baseline_t0.0025, baseline_t0.0075, baseline_t0.0175, baseline_t0.0200,
                       cosine_bump_re100]

# The paper's baseline run by the reduced solver over its first 20 ms (it closes at 21 ms); its
# shapes at these times become channels baseline_tT.
baseline:
  case: cases/paper/baseline.yaml
  shape_times_s: [0.0025, 0.0075, 0.0125, 0.0175, 0.02]

# The in-vitro set-up's latex ring (cases/invitro/latex_cylinder.yaml) run by the reduced solver
# over the rise of its drive; its shapes at dp = 707 and 1000 Pa become channels ring_tT.
invitro:
  case: cases/invitro/latex_cylinder.yaml
  duration_s: 0.125
  shape_interval_s: 0.0625
  shape_times_s: [0.0625, 0.125]

# The CFD the calibrated flow model is fitted to (snakemake calibration; make calibration also
# installs the fit as reduced_model/flow/calibration.yaml): 42 bumps, about 50 minutes on 2
# cores; the envelope's 12 are among them.
calibration:
  level: small
  reynolds: [100, 200, 500, 1000, 2000, 5000, 10000]
  gap_ratio: [0.2, 0.4]
  length_ratio: [1.5, 3.0, 6.0]

# Where the reduced model holds (snakemake envelope). The default grid (12 runs) takes about
# 10 minutes on 2 cores; for a cluster, e.g.
#   --config 'envelope={height_m: 0.01, reynolds: [100, 200, 500, 1000, 2000, 5000],
#             gap_ratio: [0.1, 0.2, 0.3, 0.5], length_ratio: [1, 2, 3, 5]}'
envelope:
  reynolds: [100, 500, 2000]
  gap_ratio: [0.2, 0.4]
  length_ratio: [1.5, 3.0]

# The coupled answer checked against a CFD-coupled one (snakemake coupled, pipeline/coupled.py):
# the velum at 30x the paper's E (not saturated: its coupled run is a hypopnea) in static
# equilibrium under its CFD load at each imposed pressure drop, and under each reduced model's.
coupled:
  case: cases/paper/baseline.yaml
  overrides: ["velum.youngs_modulus_pa=3e5"]
  dp_pa: [50, 100, 200, 300, 400, 500, 600]
  level: small
  max_iterations: 15
  tolerance_fraction: 0.01

# What the reduced model is asked to get right, and how closely (the verdict,
# results/verify/verdict.md). flow_rate: the flow through a rigid channel at the CFD's pressure
# drop; wall_pressure: the RMS of the wall-pressure error up to separation, over dp;
# separation: the first separation point past the throat, in minimum gaps; velum_response:
# the velum's tip displacement under the model's load against under the CFD's (one-way), and
# the effort that closes half the gap against the CFD-coupled velum's (snakemake coupled).
aims:
  flow_rate: {limit: 10, meaning: Flow rate}
  wall_pressure: {limit: 10, meaning: Wall pressure up to separation}
  separation: {limit: 0.5, meaning: Separation point}
  velum_response: {limit: 10, meaning: Velum response}

# The verdict's groups of channels (fnmatch patterns), each summarised on its own.
verdict_groups:
  - {name: "The velum's shapes (the baseline's breath)", channels: ["baseline_t*"]}
  - {name: "Laminar cosine bumps", channels: [cosine_bump_re100, cosine_bump_re300]}
  - {name: "Transitional cosine bump", channels: [cosine_bump_re2000]}
  - {name: "The in-vitro ring", channels: ["ring_t*"]}
  - {name: "Straight channel (Poiseuille)", channels: [poiseuille]}

# What else the verdict reads, each a study of its own that it then depends on (and runs):
# convergence (the three-grid uncertainty, snakemake convergence), model_form (the spread of
# the two CFD references, snakemake model_form), coupled (the collapse effort), envelope.
# Empty: the verification table and the two-grid uncertainty of its own runs only.
verdict_with: []
