# The production reduced model against each CFD result, and the verification table. The
# comparison depends on the reduced model's source: editing it reruns the comparisons and the
# tables, never a mesh or a solve of a channel file.

rule compare:
    input:
        channel=channel_file,
        summary="results/cfd/{name}/{level}/summary.json",
        walls="results/cfd/{name}/{level}/walls.csv",
        states=velum_states,
        code=COMPARE_CODE,
    output:
        comparison="results/cfd/{name}/{level}/comparison.json",
        errors="results/cfd/{name}/{level}/errors.csv",
        pressure=report("results/cfd/{name}/{level}/wall_pressure.png",
                        caption="../report/wall_pressure.rst",
                        category="Wall pressure: CFD vs reduced model",
                        labels={"channel": "{name}", "level": "{level}",
                                "reference": "primary"}),
    log:
        "results/logs/cfd/{name}/{level}/compare.log",
    run:
        with steps.logged(log[0]):
            steps.compare_step(Path(input.channel), Path(input.summary), Path(input.walls),
                               Path(output.comparison), Path(output.errors),
                               Path(output.pressure),
                               states_npz=Path(input.states[0]) / response.STATES_FILE
                               if input.states else None)


use rule compare as compare_laminar with:
    input:
        channel=channel_file,
        summary="results/cfd/{name}/{level}/laminar/summary.json",
        walls="results/cfd/{name}/{level}/laminar/walls.csv",
        states=velum_states,
        code=COMPARE_CODE,
    output:
        comparison="results/cfd/{name}/{level}/laminar/comparison.json",
        errors="results/cfd/{name}/{level}/laminar/errors.csv",
        pressure=report("results/cfd/{name}/{level}/laminar/wall_pressure.png",
                        caption="../report/wall_pressure.rst",
                        category="Wall pressure: CFD vs reduced model",
                        labels={"channel": "{name}", "level": "{level}",
                                "reference": "laminar"}),
    log:
        "results/logs/cfd/{name}/{level}/laminar/compare.log",


rule verify_table:
    input:
        comparisons=expand("results/cfd/{name}/{level}/comparison.json", name=VERIFY,
                           level=LEVEL),
        code=TABLE_CODE,
    output:
        csv=report("results/verify/errors.csv", caption="../report/errors.rst",
                   category="Error tables", labels={"table": "reduced vs CFD, level " + LEVEL}),
        md="results/verify/errors.md",
    log:
        "results/logs/verify_table.log",
    run:
        with steps.logged(log[0]):
            steps.verify_tables([Path(f) for f in input.comparisons], Path(output.csv),
                                Path(output.md))
