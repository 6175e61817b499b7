# The CFD verification pipeline (its rules are in workflow/): run from this folder, e.g.
#   snakemake --list-target-rules
#   snakemake verify --cores 2
include: "workflow/Snakefile"
