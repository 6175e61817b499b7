"""The CFD verification pipeline: channel files -> gmsh -> OpenFOAM -> pyvista -> error tables.

Rooms: :mod:`pipeline.settings` (configuration and its defaults), :mod:`pipeline.channels`
(where a channel's file is), :mod:`pipeline.mesh` (gmsh), :mod:`pipeline.foam` (the OpenFOAM
case as a template tree, running, judging), :mod:`pipeline.post` (pyvista),
:mod:`pipeline.compare` (the production reduced model vs CFD), :mod:`pipeline.uncertainty`
(grid convergence), :mod:`pipeline.tables` and :mod:`pipeline.plots` (what people read and
look at), :mod:`pipeline.envelope`, :mod:`pipeline.gate`, and :mod:`pipeline.steps` (what the
workflow's rules call). The channel-file format itself is :mod:`channel_format`.
"""
