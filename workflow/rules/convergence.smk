# Grid convergence of the CFD (Celik et al. 2008) and the verification table set against it and
# against the second (laminar, time-averaged) reference of the reduced solver's shapes.

rule gci_table:
    """The grid-convergence table (results/convergence/gci.csv, gci.md)."""
    input:
        channels=[str(channel_path(n)) for n in CONVERGENCE],
        summaries=expand("results/cfd/{name}/{level}/summary.json", name=CONVERGENCE,
                         level=LEVELS),
        code=code_digest("tables", TABLE_CODE),
    output:
        csv=report("results/convergence/gci.csv", caption="../report/gci.rst",
                   category="Grid convergence", labels={"table": "GCI (Celik et al. 2008)"}),
        md="results/convergence/gci.md",
    params:
        settings={"gci": config["gci"]},
    log:
        "results/logs/gci_table.log",
    run:
        with steps.logged(log[0]):
            steps.gci_step(dict(zip(CONVERGENCE, map(Path, input.channels))),
                           {(n, lv): Path(f"results/cfd/{n}/{lv}/summary.json")
                            for n in CONVERGENCE for lv in LEVELS},
                           params.settings, Path(output.csv), Path(output.md))


rule uncertainty_table:
    """The verification table set against the CFD's grid uncertainty (results/convergence/errors.*)."""
    input:
        comparisons=expand("results/cfd/{name}/{level}/comparison.json", name=VERIFY,
                           level=LEVEL),
        gci="results/convergence/gci.csv",
        code=code_digest("tables", TABLE_CODE),
    output:
        csv=report("results/convergence/errors.csv", caption="../report/errors_uncertainty.rst",
                   category="Error tables",
                   labels={"table": "reduced vs CFD against the CFD's grid uncertainty"}),
        md="results/convergence/errors.md",
    log:
        "results/logs/uncertainty_table.log",
    run:
        with steps.logged(log[0]):
            steps.uncertainty_step([Path(f) for f in input.comparisons], Path(input.gci),
                                   Path(output.csv), Path(output.md))


rule model_form_table:
    """The verification table against both CFD references (results/model_form/errors.*)."""
    input:
        comparisons=expand("results/cfd/{name}/{level}/comparison.json", name=VERIFY,
                           level=MODEL_FORM_LEVEL),
        laminar=expand("results/cfd/{name}/{level}/laminar/comparison.json",
                       name=BASELINE_NAMES, level=MODEL_FORM_LEVEL),
        gci="results/convergence/gci.csv",
        code=code_digest("tables", TABLE_CODE),
    output:
        csv=report("results/model_form/errors.csv", caption="../report/errors_model_form.rst",
                   category="Error tables",
                   labels={"table": "reduced vs both CFD references, with their uncertainties"}),
        md="results/model_form/errors.md",
    log:
        "results/logs/model_form_table.log",
    run:
        with steps.logged(log[0]):
            steps.uncertainty_step([Path(f) for f in input.comparisons], Path(input.gci),
                                   Path(output.csv), Path(output.md),
                                   [Path(f) for f in input.laminar])


rule bfs_table:
    """The backward-facing steps' reattachment against Erturk (2008), both CFD codes
    (results/benchmarks/bfs.*): OpenFOAM at bfs_level, the finite-element code at every level."""
    input:
        channels=sorted({str(channel_path(n))
                         for n in config["bfs_channels"] + config["bfs_fe_channels"]}),
        openfoam=expand("results/cfd/{name}/{level}/summary.json",
                        name=config["bfs_channels"], level=config["bfs_level"]),
        fe=expand("results/fe_cfd/{name}/{level}/summary.json",
                  name=config["bfs_fe_channels"], level=LEVELS),
        code=code_digest("tables", TABLE_CODE),
    output:
        csv=report("results/benchmarks/bfs.csv", caption="../report/bfs.rst",
                   category="Validation", labels={"table": "backward-facing step vs Erturk"}),
        md="results/benchmarks/bfs.md",
    params:
        settings={"gci": config["gci"]},
    log:
        "results/logs/bfs_table.log",
    run:
        with steps.logged(log[0]):
            runs = [("openfoam", channel_path(n), Path(f"results/cfd/{n}/{config['bfs_level']}"
                                                      "/summary.json"))
                    for n in config["bfs_channels"]]
            runs += [("fe_newton", channel_path(n), Path(f"results/fe_cfd/{n}/{lv}/summary.json"))
                     for n in config["bfs_fe_channels"] for lv in LEVELS]
            steps.bfs_step(runs, params.settings, Path(output.csv), Path(output.md))
