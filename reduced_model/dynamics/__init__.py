"""The coupled model in time: the generalized-alpha integrators with contact
(:mod:`.timeint`), the flow's load on the airway face (:mod:`.fluid_load`), the Craig-Bampton
reduction and its store (:mod:`.reduction`, :mod:`.reduction_cache`) and the coupled model
that joins them (:mod:`.coupling`).

May import: :mod:`reduced_model.bodies`, :mod:`reduced_model.flow`, :mod:`reduced_model.fem`,
the package's spine (defaults, keys, errors, processes); nothing of the studies or
input/output.
"""
