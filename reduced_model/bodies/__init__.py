"""The bodies and their geometry: the velum's outline (:mod:`.velum`), the in-vitro set-up's
latex ring (:mod:`.ring`), the rigid pharyngeal wall (:mod:`.wall`) and the body's operators in
time (:mod:`.solid`: mass, damping, stiffness, the airway face's load).

May import: :mod:`reduced_model.fem`, :mod:`reduced_model.defaults`, :mod:`reduced_model.keys`,
:mod:`reduced_model.errors`; nothing of the flow, the dynamics, the studies or input/output.
"""
