# The seed paper's figures made by the production solver, and the baseline's verdict over the
# assumptions the paper leaves open (verification/paper_figures.py): `snakemake paper`, which
# `make verify` runs after `snakemake verify`.

PAPER_CASES = [f"cases/paper/{n}.yaml" for n in
               ("baseline", "stiffness_sweep", "constriction_sweep", "assumptions_sweep",
                "flow_model_sweep")]

rule paper_figures:
    """The seed paper's figures, the assumptions table and the flow-model table (results/paper/)."""
    input:
        cases=PAPER_CASES,
        code=code_digest("paper", PAPER_CODE),
    output:
        figure4=report("results/paper/figure4.png", caption="../report/paper.rst",
                       category="The paper's figures", labels={"figure": "Figure 4"}),
        figure4_csv="results/paper/figure4.csv",
        figure5=report("results/paper/figure5.png", caption="../report/paper.rst",
                       category="The paper's figures", labels={"figure": "Figure 5"}),
        table="results/paper/assumptions.md",
        table_csv="results/paper/assumptions.csv",
        flow_models="results/paper/flow_models.md",
        flow_models_csv="results/paper/flow_models.csv",
        sweeps=[directory(f"results/paper/{n}") for n in
                ("stiffness_sweep", "constriction_sweep", "assumptions_sweep",
                 "flow_model_sweep")],
    threads: 2
    log:
        "results/logs/paper_figures.log",
    run:
        with steps.logged(log[0]):
            paper_figures.paper_step(Path("results/paper"), jobs=threads)


# What the finite-strain velum changes (verification/materials.py): the baseline, the
# stiffness and the gap sweeps under both materials; `snakemake materials`, run by make verify.
rule materials_comparison:
    """Small against finite strain on the paper's runs (results/materials/)."""
    input:
        cases=[f"cases/paper/{n}.yaml" for n in
               ("baseline", "stiffness_sweep", "constriction_sweep")],
        code=code_digest("materials", MATERIALS_CODE),
    output:
        table="results/materials/comparison.md",
        table_csv="results/materials/comparison.csv",
        snapshots=report("results/materials/snapshots.png", caption="../report/materials.rst",
                         category="The velum's material", labels={"figure": "snapshots"}),
    threads: 2
    log:
        "results/logs/materials.log",
    run:
        with steps.logged(log[0]):
            materials.materials_step(Path("results/materials"), jobs=threads)


# A sampled study as Snakemake jobs, a slice of its runs each, merged into one table with its
# pictures: for studies one machine cannot hold, through the cluster profile.
#   snakemake study -n                                   # the plan
#   snakemake study --profile profiles/slurm --configfile my_study.yaml
rule study_chunk:
    """One chunk of the sampled study."""
    input:
        sweep=STUDY["file"],
        base=study_base(STUDY["file"]),
        code=code_digest("study", STUDY_CODE),
    output:
        directory("results/study/chunks/{chunk}"),
    params:
        chunks=STUDY["chunks"],
    log:
        "results/logs/study/chunk_{chunk}.log",
    run:
        with steps.logged(log[0]):
            study.run_chunk(Path(input.sweep), int(wildcards.chunk), params.chunks,
                            Path(output[0]))


rule study:
    """A sampled study of the reduced solver (config study.file) run as chunks and merged (results/study/)."""
    input:
        chunks=expand("results/study/chunks/{chunk}", chunk=range(STUDY["chunks"])),
        sweep=STUDY["file"],
        base=study_base(STUDY["file"]),
        code=code_digest("study", STUDY_CODE),
    output:
        table="results/study/sweep.csv",
        summary="results/study/summary.json",
        maps=report("results/study/classification_maps.png", caption="../report/study.rst",
                    category="Sampled study", labels={"figure": "classification maps"}),
        ratio=report("results/study/volume_ratio.png", caption="../report/study.rst",
                     category="Sampled study", labels={"figure": "volume ratio"}),
    log:
        "results/logs/study/merge.log",
    run:
        with steps.logged(log[0]):
            study.merge_chunks(Path(input.sweep), [Path(c) for c in input.chunks],
                               Path("results/study"))


# The global sensitivity study (reduced_model/studies/sensitivity.py) of config
# sensitivity.file: Saltelli's runs as chunks, each a process of its own, merged with their
# Sobol' indices (results/sensitivity/).
#   snakemake sensitivity --cores 2
#   snakemake sensitivity --profile profiles/slurm --config sensitivity='{chunks: 64}'
rule sensitivity_chunk:
    """One chunk of the sensitivity study's runs."""
    input:
        sweep=SENSITIVITY["file"],
        base=study_base(SENSITIVITY["file"]),
        code=code_digest("sensitivity", SENSITIVITY_CODE),
    output:
        directory("results/sensitivity/chunks/{chunk}"),
    params:
        chunks=SENSITIVITY["chunks"],
        python=sys.executable,
    log:
        "results/logs/sensitivity/chunk_{chunk}.log",
    shell:
        "{params.python:q} -m reduced_model sensitivity {input.sweep:q} --out {output:q} "
        "--chunk {wildcards.chunk}/{params.chunks} --fresh --quiet > {log:q} 2>&1"


rule sensitivity:
    """The global sensitivity study (config sensitivity.file): Sobol' indices with their intervals (results/sensitivity/)."""
    input:
        chunks=expand("results/sensitivity/chunks/{chunk}", chunk=range(SENSITIVITY["chunks"])),
        sweep=SENSITIVITY["file"],
        base=study_base(SENSITIVITY["file"]),
        code=code_digest("sensitivity", SENSITIVITY_CODE),
    output:
        indices="results/sensitivity/indices.csv",
        summary="results/sensitivity/sensitivity.json",
        chart=report("results/sensitivity/sensitivity_indices.png",
                     caption="../report/sensitivity.rst", category="Sensitivity",
                     labels={"figure": "Sobol' indices"}),
        share=report("results/sensitivity/classification_share.png",
                     caption="../report/sensitivity.rst", category="Sensitivity",
                     labels={"figure": "verdicts along each input"}),
    log:
        "results/logs/sensitivity/merge.log",
    run:
        with steps.logged(log[0]):
            study.merge_chunks(Path(input.sweep), [Path(c) for c in input.chunks],
                               Path("results/sensitivity"))
