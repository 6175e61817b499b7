# One CFD run of a channel at a level: mesh (gmsh), solve (OpenFOAM), post-process (pyvista).
# results/cfd/NAME/LEVEL/ holds the primary reference (the model of model: auto, steady, or
# transient laminar time-averaged where steady laminar does not converge);
# results/cfd/NAME/LEVEL/laminar/ the second one, transient laminar time-averaged on the same
# mesh (the reference's model-form uncertainty where the flow is transitional).

rule mesh:
    """A channel's gmsh mesh at a level, imported into OpenFOAM."""
    input:
        channel=channel_file,
        code=code_digest("mesh", MESH_CODE),
    output:
        msh="results/cfd/{name}/{level}/mesh.msh",
        info="results/cfd/{name}/{level}/mesh.json",
    params:
        settings=lambda wildcards: json.dumps({"mesh": changed_from_defaults(
            "mesh", channel_mesh_config(config, wildcards.name))}),
        python=sys.executable,
    resources:
        mem_mb=2000,
    log:
        "results/logs/cfd/{name}/{level}/mesh.log",
    # a command of its own (pipeline.steps.mesh.main), so that a refused channel prints its
    # one-line reason, not a traceback
    shell:
        "{params.python:q} -m pipeline.steps mesh {input.channel:q} {wildcards.level} "
        "{output.msh:q} {output.info:q} --settings {params.settings:q} --log {log:q}"


rule solve:
    """A channel's OpenFOAM run at a level (steady, or transient time-averaged where no steady solution converges), judged from its log."""
    input:
        channel=channel_file,
        msh="results/cfd/{name}/{level}/mesh.msh",
        info="results/cfd/{name}/{level}/mesh.json",
        initial=coarser_case(),
        code=code_digest("solve", SOLVE_CODE),
    output:
        case=directory("results/cfd/{name}/{level}/case"),
        report="results/cfd/{name}/{level}/solve.json",
    params:
        settings={"solver": config["solver"], "transient": config["transient"]},
        reference="auto",
    threads: THREADS
    resources:
        mem_mb=4000,
        runtime=120,
    log:
        "results/logs/cfd/{name}/{level}/solve.log",
    run:
        with steps.logged(log[0]):
            steps.case_step(Path(input.channel), Path(input.msh), Path(input.info),
                            Path(output.case), threads, params.settings, params.reference,
                            first(input.initial))
            steps.solve_step(Path(input.channel), Path(output.case), threads,
                             Path(output.report), params.settings)


rule post:
    """A channel's wall pressure, shear, separation points and flow rate (pyvista)."""
    input:
        channel=channel_file,
        case="results/cfd/{name}/{level}/case",
        report="results/cfd/{name}/{level}/solve.json",
        info="results/cfd/{name}/{level}/mesh.json",
        code=code_digest("post", POST_CODE),
    output:
        summary="results/cfd/{name}/{level}/summary.json",
        walls="results/cfd/{name}/{level}/walls.csv",
        velocity=report("results/cfd/{name}/{level}/velocity.png",
                        caption="../report/velocity.rst", category="Velocity fields",
                        labels={"channel": "{name}", "level": "{level}",
                                "reference": "primary"}),
    params:
        settings=lambda wildcards: {"mesh": channel_mesh_config(config, wildcards.name),
                                    "transient": config["transient"]},
    log:
        "results/logs/cfd/{name}/{level}/post.log",
    run:
        with steps.logged(log[0]):
            steps.post_step(Path(input.channel), Path(input.case), Path(input.report),
                            Path(input.info), wildcards.level, Path(output.summary),
                            Path(output.walls), Path(output.velocity), params.settings)


use rule solve as solve_laminar with:
    input:
        channel=channel_file,
        msh="results/cfd/{name}/{level}/mesh.msh",
        info="results/cfd/{name}/{level}/mesh.json",
        initial=coarser_case("laminar/"),
        code=code_digest("solve", SOLVE_CODE),
    output:
        case=directory("results/cfd/{name}/{level}/laminar/case"),
        report="results/cfd/{name}/{level}/laminar/solve.json",
    params:
        settings={"solver": config["solver"], "transient": second_reference_transient(config)},
        reference="laminar_transient",
    log:
        "results/logs/cfd/{name}/{level}/laminar/solve.log",


use rule post as post_laminar with:
    input:
        channel=channel_file,
        case="results/cfd/{name}/{level}/laminar/case",
        report="results/cfd/{name}/{level}/laminar/solve.json",
        info="results/cfd/{name}/{level}/mesh.json",
        code=code_digest("post", POST_CODE),
    output:
        summary="results/cfd/{name}/{level}/laminar/summary.json",
        walls="results/cfd/{name}/{level}/laminar/walls.csv",
        velocity=report("results/cfd/{name}/{level}/laminar/velocity.png",
                        caption="../report/velocity.rst", category="Velocity fields",
                        labels={"channel": "{name}", "level": "{level}",
                                "reference": "laminar"}),
    params:
        settings=lambda wildcards: {"mesh": channel_mesh_config(config, wildcards.name),
                                    "transient": second_reference_transient(config)},
    log:
        "results/logs/cfd/{name}/{level}/laminar/post.log",
