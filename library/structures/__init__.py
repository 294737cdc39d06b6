"""Structural models a surface is built from: the beam-rod finite elements of a
planform (:mod:`~aeroelastic.structures.beam_rod`), a hinged trailing-edge control
surface on it (:mod:`~aeroelastic.structures.trailing_edge_flap`) and the normal modes
of a structure with their plots (:mod:`~aeroelastic.structures.modes`)."""
