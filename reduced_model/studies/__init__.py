"""Studies of many runs: sweeps and sampled studies (:mod:`.sweep`), their plots
(:mod:`.sweep_plots`) and the measures a run is judged by (:mod:`.metrics`: the flow's
limitation, the classification).

May import: everything below it (:mod:`reduced_model.runner`, :mod:`reduced_model.io` and what
they import); only the command line imports it.
"""
