# The coupled answer against a CFD-coupled one (pipeline/coupled.py): `snakemake coupled`. One
# job per imposed pressure drop (its CFD fixed point), merged with every reduced model's
# equilibria (milliseconds each) into the collapse curves.

COUPLED = config["coupled"]
COUPLED_POINTS = [f"{float(dp):g}" for dp in COUPLED["dp_pa"]]


rule coupled_point:
    """One imposed pressure drop of the static collapse: the CFD-coupled fixed point."""
    input:
        case=COUPLED["case"],
        code=code_digest("coupled", COUPLED_CODE),
    output:
        point="results/coupled/points/dp_{dp}/point.json",
        iterations="results/coupled/points/dp_{dp}/iterations.csv",
    params:
        overrides=COUPLED["overrides"],
        level=COUPLED["level"],
        max_iterations=COUPLED["max_iterations"],
        tolerance=COUPLED["tolerance_fraction"],
    threads: config["threads_per_case"]
    resources:
        mem_mb=2000,
    log:
        "results/logs/coupled/dp_{dp}.log",
    run:
        with steps.logged(log[0]):
            coupled.point_step(Path(input.case), params.overrides, float(wildcards.dp),
                               params.level, Path(output.point).parent, config,
                               threads=threads, max_iterations=params.max_iterations,
                               tolerance_fraction=params.tolerance)


rule coupled_collapse:
    """The static collapse curves and table (results/coupled/collapse.*)."""
    input:
        points=expand("results/coupled/points/dp_{dp}/point.json", dp=COUPLED_POINTS),
        case=COUPLED["case"],
        code=code_digest("coupled", COUPLED_CODE),
    output:
        csv="results/coupled/collapse.csv",
        md="results/coupled/collapse.md",
        png=report("results/coupled/collapse.png", caption="../report/collapse.rst",
                   category="The coupled answer", labels={"figure": "collapse curves"}),
    log:
        "results/logs/coupled/collapse.log",
    run:
        with steps.logged(log[0]):
            coupled.collapse_step([Path(p) for p in input.points], Path(output.csv),
                                  Path(output.png), Path(output.md), Path(input.case),
                                  COUPLED["overrides"], COUPLED["tolerance_fraction"])
