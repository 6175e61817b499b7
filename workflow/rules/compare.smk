# The production reduced model against each CFD result, and the verification table. The
# comparison depends on the reduced model's source: editing it reruns the comparisons and the
# tables, never a mesh or a solve of a channel file.

rule compare:
    """Every reduced flow model against one CFD result (errors.csv, comparison.json, wall_pressure.png)."""
    input:
        channel=channel_file,
        summary="results/cfd/{name}/{level}/summary.json",
        walls="results/cfd/{name}/{level}/walls.csv",
        states=velum_states,
        code=code_digest("compare", COMPARE_CODE),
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
        code=code_digest("compare", COMPARE_CODE),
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
    """The verification error tables (results/verify/errors.csv, errors.md)."""
    input:
        comparisons=expand("results/cfd/{name}/{level}/comparison.json", name=VERIFY,
                           level=LEVEL),
        code=code_digest("tables", TABLE_CODE),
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


def verdict_inputs(wildcards):
    """What the verdict reads besides the verification table: every verified channel's file
    and its summaries at the verification level and the next coarser one (the two-grid
    uncertainty), and the studies named in config verdict_with."""
    names = VERIFY
    inputs = {"channels": [channel_file_named(n) for n in names],
              "level": expand("results/cfd/{name}/{level}/summary.json", name=names,
                              level=LEVEL),
              "level_walls": expand("results/cfd/{name}/{level}/walls.csv", name=names,
                                    level=LEVEL)}
    if LEVEL != "small":
        coarser = LEVELS[LEVELS.index(LEVEL) - 1]
        inputs["coarser"] = expand("results/cfd/{name}/{level}/summary.json", name=names,
                                   level=coarser)
        inputs["coarser_walls"] = expand("results/cfd/{name}/{level}/walls.csv", name=names,
                                         level=coarser)
    for study, path in VERDICT_STUDIES.items():
        if study in config["verdict_with"]:
            inputs[study] = path
    return inputs


VERDICT_STUDIES = {"convergence": "results/convergence/gci.csv",
                   "model_form": "results/model_form/errors.csv",
                   "crosscode": "results/crosscode/errors.csv",
                   "three_d": "results/three_d/errors.csv",
                   "coupled": "results/coupled/collapse.csv",
                   "envelope": "results/envelope/envelope.csv"}


rule verdict:
    """The verdict: each flow model's errors against the aims (config aims), the reference's
    uncertainty beside each, and a generated "which model where" summary."""
    input:
        unpack(verdict_inputs),
        errors="results/verify/errors.csv",
        code=code_digest("verdict", VERDICT_CODE),
    output:
        md=report("results/verify/verdict.md", caption="../report/verdict.rst",
                  category="Error tables", labels={"table": "verdict"}),
        csv="results/verify/verdict.csv",
    params:
        settings={k: config[k] for k in ("aims", "verdict_groups", "verdict_with", "gci",
                                          "verify_level", "coupled")},
    log:
        "results/logs/verdict.log",
    run:
        from pipeline.verdict import verdict_step

        with steps.logged(log[0]):
            names = VERIFY
            coarser = dict(zip(names, map(Path, input.get("coarser", []))))
            verdict_step(Path(input.errors), dict(zip(names, map(Path, input.channels))),
                         dict(zip(names, map(Path, input.level))), coarser, params.settings,
                         Path(output.md), Path(output.csv),
                         level_walls=dict(zip(names, map(Path, input.level_walls))),
                         coarser_walls=dict(zip(names, map(Path, input.get("coarser_walls",
                                                                           [])))),
                         gci_csv=first(input.get("convergence", [])),
                         model_form_csv=first(input.get("model_form", [])),
                         crosscode_csv=first(input.get("crosscode", [])),
                         three_d_csv=first(input.get("three_d", [])),
                         collapse_csv=first(input.get("coupled", [])),
                         envelope_csv=first(input.get("envelope", [])))
