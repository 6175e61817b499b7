# Where the reduced model holds: error maps over the envelope's constrictions.

rule envelope_maps:
    """The envelope's error maps (results/envelope/)."""
    input:
        comparisons=expand("results/cfd/{name}/small/comparison.json", name=ENVELOPE),
        code=code_digest("envelope", ENVELOPE_CODE),
    output:
        csv=report("results/envelope/envelope.csv", caption="../report/envelope.rst",
                   category="Where the reduced model holds", labels={"figure": "table"}),
        maps=report(directory("results/envelope/maps"), patterns=["{figure}.png"],
                    caption="../report/envelope_map.rst",
                    category="Where the reduced model holds", labels={"figure": "{figure}"}),
    params:
        aim=max(config["aims"]["flow_rate"]["limit"],
                config["aims"]["wall_pressure"]["limit"]) / 100.0,
    log:
        "results/logs/envelope_maps.log",
    run:
        with steps.logged(log[0]):
            envelope_grid.write_maps(envelope_grid.collect([Path(f) for f in input.comparisons]),
                                     Path(output.csv), Path(output.maps), aim=params.aim)


# The calibrated flow model's fit to the CFD of the calibration bumps (pipeline/calibrate.py);
# `make calibration` installs results/calibration/calibration.yaml as the model's file.
rule calibration_fit:
    """The calibrated flow model's fit (results/calibration/calibration.yaml, fit.png)."""
    input:
        channels=expand("results/channels/{name}.yaml", name=CALIBRATION),
        summaries=expand("results/cfd/{name}/{level}/summary.json", name=CALIBRATION,
                         level=CALIBRATION_LEVEL),
        code=code_digest("calibration", CALIBRATION_CODE),
    output:
        fit="results/calibration/calibration.yaml",
        data="results/calibration/data.csv",
        plot=report("results/calibration/fit.png", caption="../report/calibration.rst",
                    category="Flow models", labels={"figure": "calibration"}),
    params:
        level=CALIBRATION_LEVEL,
    log:
        "results/logs/calibration.log",
    run:
        with steps.logged(log[0]):
            calibrate.calibration_step([Path(f) for f in input.channels],
                                       [Path(f) for f in input.summaries], params.level,
                                       Path(output.fit), Path(output.data), Path(output.plot))
