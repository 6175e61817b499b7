# The second CFD code (pipeline/fe_cfd/): steady laminar Navier-Stokes by finite elements and
# Newton's method, on the same domains and with the same boundary conditions as the OpenFOAM
# reference. results/fe_cfd/NAME/LEVEL/ holds the files results/cfd/NAME/LEVEL/ does
# (summary.json, walls.csv, the comparison) and fields.vtu; any cases/channels/ file is a
# target:  snakemake results/fe_cfd/NAME/LEVEL/summary.json --cores 2

rule fe_solve:
    """A channel's steady laminar run by the finite-element Newton code at a level."""
    input:
        channel=channel_file,
        code=code_digest("fe_solve", FE_SOLVE_CODE),
        initial=coarser_fe_state,
    output:
        summary="results/fe_cfd/{name}/{level}/summary.json",
        walls="results/fe_cfd/{name}/{level}/walls.csv",
        fields="results/fe_cfd/{name}/{level}/fields.vtu",
        state="results/fe_cfd/{name}/{level}/state.npz",
    params:
        settings=lambda wildcards: {"mesh": channel_mesh_config(config, wildcards.name)},
    threads: THREADS
    resources:
        mem_mb=4000,
    log:
        "results/logs/fe_cfd/{name}/{level}/solve.log",
    run:
        with steps.logged(log[0]):
            steps.fe_solve_step(Path(input.channel), wildcards.level, Path(output.summary),
                                Path(output.walls), Path(output.fields), params.settings,
                                state_npz=Path(output.state),
                                initial_npz=Path(input.initial[0]) if input.initial else None)


use rule compare as compare_fe with:
    input:
        channel=channel_file,
        summary="results/fe_cfd/{name}/{level}/summary.json",
        walls="results/fe_cfd/{name}/{level}/walls.csv",
        states=velum_states,
        code=code_digest("compare", COMPARE_CODE),
    output:
        comparison="results/fe_cfd/{name}/{level}/comparison.json",
        errors="results/fe_cfd/{name}/{level}/errors.csv",
        pressure=report("results/fe_cfd/{name}/{level}/wall_pressure.png",
                        caption="../report/wall_pressure.rst",
                        category="Wall pressure: CFD vs reduced model",
                        labels={"channel": "{name}", "level": "{level}",
                                "reference": "fe_newton"}),
    log:
        "results/logs/fe_cfd/{name}/{level}/compare.log",


CROSSCODE = list(config["crosscode_channels"])


rule crosscode_table:
    """OpenFOAM against the finite-element code on the laminar channels, each code's grid
    uncertainty beside the difference (results/crosscode/errors.*)."""
    input:
        channels=lambda wildcards: [channel_file_named(n) for n in CROSSCODE],
        openfoam=expand("results/cfd/{name}/{level}/{file}", name=CROSSCODE, level=LEVELS,
                        file=["summary.json", "walls.csv"]),
        fe=expand("results/fe_cfd/{name}/{level}/{file}", name=CROSSCODE, level=LEVELS,
                  file=["summary.json", "walls.csv"]),
        code=code_digest("tables", TABLE_CODE),
    output:
        csv=report("results/crosscode/errors.csv", caption="../report/crosscode.rst",
                   category="Error tables", labels={"table": "OpenFOAM vs finite elements"}),
        md="results/crosscode/errors.md",
    params:
        settings={"gci": config["gci"]},
        levels=list(config["crosscode_levels"]),
    log:
        "results/logs/crosscode_table.log",
    run:
        with steps.logged(log[0]):
            runs = {(code, n, lv): Path(f"results/{folder}/{n}/{lv}")
                    for code, folder in (("openfoam", "cfd"), ("fe_newton", "fe_cfd"))
                    for n in CROSSCODE for lv in LEVELS}
            steps.crosscode_step({n: channel_path(n) for n in CROSSCODE}, runs, params.levels,
                                 params.settings, Path(output.csv), Path(output.md))
