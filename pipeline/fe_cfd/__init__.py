"""A second CFD code: steady incompressible Navier–Stokes by finite elements (Taylor–Hood
P2–P1, scikit-fem) and Newton's method with continuation, on the same channel domains as the
OpenFOAM reference and with its outputs (:mod:`.forms` the equations, :mod:`.newton` the
solver)."""
