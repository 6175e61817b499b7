"""The channels in three dimensions: the structured 2D mesh extruded over the depth toward the
side wall (:mod:`.mesh`), the exact laminar flow in a rectangular duct it is verified against
(:mod:`.duct`), and the fully developed duct run by OpenFOAM (:mod:`.periodic`)."""
