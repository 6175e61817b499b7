# Where the reduced model holds: error maps over the envelope's constrictions.

rule envelope_maps:
    input:
        comparisons=expand("results/cfd/{name}/small/comparison.json", name=ENVELOPE),
        code=TABLE_CODE,
    output:
        csv=report("results/envelope/envelope.csv", caption="../report/envelope.rst",
                   category="Where the reduced model holds", labels={"figure": "table"}),
        maps=report(directory("results/envelope/maps"), patterns=["{metric}.png"],
                    caption="../report/envelope_map.rst",
                    category="Where the reduced model holds", labels={"figure": "{metric}"}),
    log:
        "results/logs/envelope_maps.log",
    run:
        with steps.logged(log[0]):
            envelope_grid.write_maps(envelope_grid.collect([Path(f) for f in input.comparisons]),
                                     Path(output.csv), Path(output.maps))
