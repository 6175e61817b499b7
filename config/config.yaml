# Settings of the CFD verification pipeline. Every key and its default is described in
# workflow/schemas/config.schema.yaml; this file holds only what a user wants to see or change.
# Override on the command line: snakemake verify --cores 2 --config threads_per_case=2

verify_level: small
verify_channels: [poiseuille, cosine_bump_re100, cosine_bump_re300, cosine_bump_re2000]

# Grid convergence (snakemake convergence): gaps of 5.0, 2.7 and 1.1 mm in an 11 mm airway
# (mildly to strongly constricted).
convergence_channels: [baseline_t0.0025, baseline_t0.0175, baseline_t0.0200]

# The paper's baseline run by the reduced solver over its first 20 ms (it closes at 21 ms); its
# shapes at these times become channels baseline_tT.
baseline:
  case: cases/paper/baseline.yaml
  shape_times_s: [0.0025, 0.0075, 0.0125, 0.0175, 0.02]

# Where the reduced model holds (snakemake envelope). The default grid (12 runs) takes about
# 10 minutes on 2 cores; for a cluster, e.g.
#   --config 'envelope={height_m: 0.01, reynolds: [100, 200, 500, 1000, 2000, 5000],
#             gap_ratio: [0.1, 0.2, 0.3, 0.5], length_ratio: [1, 2, 3, 5]}'
envelope:
  reynolds: [100, 500, 2000]
  gap_ratio: [0.2, 0.4]
  length_ratio: [1.5, 3.0]
