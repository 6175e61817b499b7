"""Input and output: case files and their validation (:mod:`.case`, the keys declared in
:mod:`reduced_model.keys`), a run's outputs (:mod:`.output`: CSV, JSON, VTU series, channels,
figures) and the drawing of an outline with its edges (:mod:`.outline_plot`).

May import: the bodies, the flow, the dynamics and the package's spine; nothing of the studies
or the command line.
"""
