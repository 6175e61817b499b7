# The channels the workflow makes itself: the paper baseline's shapes and the in-vitro ring's,
# run by the reduced solver with its production defaults, and the envelope's cosine-bump
# constrictions.

checkpoint reduced_baseline:
    """The paper's baseline by the reduced solver; its shapes become the channels baseline_tT."""
    input:
        case=BASE["case"],
        code=code_digest("shapes", SHAPES_CODE),
    output:
        run=directory("results/reduced/baseline"),
        channels=[str(channel_path(n)) for n in BASELINE_NAMES],
    params:
        duration_s=BASE["duration_s"],
        shape_interval_s=BASE["shape_interval_s"],
        shape_times_s=BASE["shape_times_s"],
    log:
        "results/logs/reduced_baseline.log",
    run:
        with steps.logged(log[0]):
            steps.reduced_baseline_step(Path(input.case), params.duration_s,
                                        params.shape_interval_s, params.shape_times_s,
                                        BASELINE_NAMES, Path(output.run),
                                        [Path(f) for f in output.channels])


checkpoint reduced_ring:
    """The in-vitro ring by the reduced solver; its shapes become the channels ring_tT."""
    input:
        case=RING["case"],
        code=code_digest("shapes", SHAPES_CODE),
    output:
        run=directory("results/reduced/ring"),
        channels=[str(channel_path(n)) for n in RING_NAMES],
    params:
        duration_s=RING["duration_s"],
        shape_interval_s=RING["shape_interval_s"],
        shape_times_s=RING["shape_times_s"],
    log:
        "results/logs/reduced_ring.log",
    run:
        with steps.logged(log[0]):
            steps.reduced_baseline_step(Path(input.case), params.duration_s,
                                        params.shape_interval_s, params.shape_times_s,
                                        RING_NAMES, Path(output.run),
                                        [Path(f) for f in output.channels])


rule envelope_channel:
    """A cosine-bump constriction of the envelope or the calibration as a channel file."""
    input:
        code=code_digest("constrictions", CONSTRICTIONS_CODE),
    output:
        "results/channels/env_{spec}.yaml",
    params:
        height_m=config["envelope"]["height_m"],
    log:
        "results/logs/channels/env_{spec}.log",
    run:
        with steps.logged(log[0]):
            constrictions.write_constriction(f"env_{wildcards.spec}", params.height_m,
                                             Path(output[0]))
