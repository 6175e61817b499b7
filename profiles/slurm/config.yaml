# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm):
#   snakemake verify --profile pipeline/profiles/slurm
#   snakemake convergence --profile pipeline/profiles/slurm --config verify_level=fine
# Each rule's threads, mem_mb and runtime (minutes) become the job's request; set your
# account and partition below (or with --default-resources on the command line).
executor: slurm
jobs: 50
latency-wait: 60
rerun-incomplete: true
retries: 1
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
  mem_mb: 2000
  runtime: 30
set-threads:
  solve: 4
  # a 3D run at level medium or fine: OpenFOAM's MPI decomposition over 16 ranks
  three_d_solve: 16
  three_d_eddy_resolving: 32
set-resources:
  # a point of `snakemake coupled`: up to coupled.max_iterations CFD runs in a row
  coupled_point:
    runtime: 240
config:
  threads_per_case: 4
