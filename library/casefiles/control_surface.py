"""Case-file table ``[[control_surface]]``: hinged control surfaces on a ``[nastran]`` deck or a ``[beam]``.

Every route gives a surface ``name``, ``mass``, ``inertia`` (hinge inertia
added to its mass's own, default 0), ``hinge_stiffness`` (moment per radian)
and ``freeplay`` (the half-width of a dead band at the hinge, an angle such as
``"0.5deg"``; a linear hinge spring without it), and adds a
:class:`~aeroelastic.components.ControlSurface` named ``NAME`` with the
coordinate ``NAME.delta`` (rad, trailing edge down), held by the hinge element
``NAME_hinge`` (a ``FreeplaySpring`` or ``LinearSpring``) whose force is the
hinge moment. Where the surface lies is the route's: a deck's panel boxes or
AESURF (:mod:`~aeroelastic.casefiles.deck`), or on a ``[beam]`` the trailing
``chord_fraction`` of the chord over ``span = [inboard, outboard]`` fractions
of the semispan (:func:`beam_control_surfaces`). On a ``[beam]`` the surface's
``mass`` is spread evenly over its area and comes in addition to the beam's
``mass`` per length, which is then the wing's without its control surfaces; a
mass balance ``balance_mass`` lies evenly along the span ``balance_arm`` ahead
of the hinge line and turns with the surface; ``delta`` is the rotation in the
streamwise section.
"""

from .registry import register_table
from ..errors import FileFormatError, ParameterError
from .section import _angle, _attach, _check_keys

COMMON_KEYS = ("name", "mass", "inertia", "hinge_stiffness", "freeplay")
BEAM_KEYS = (*COMMON_KEYS, "chord_fraction", "span", "balance_mass", "balance_arm")
DECK_ONLY_KEYS = ("panel", "aesurf")


def surface_tables(builder, tables, keys, place):
    """The [[control_surface]] tables checked for what every route needs: ``(where, name, table)`` each.

    `keys` are the route's accepted keys; ``place(table)`` the keys that say where
    the surface lies, which the route requires beside name, mass and hinge_stiffness.
    """
    if not isinstance(tables, list):
        raise FileFormatError(f"{builder.source}: control_surface must be an array of tables ([[control_surface]])")
    names = set()
    for index, table in enumerate(tables):
        where = f"[[control_surface]] {index + 1}"
        if not isinstance(table, dict):
            raise FileFormatError(f"{builder.source}: {where} must be a table of keys; got {table!r}")
        _check_keys(builder, "control_surface", table, keys)
        missing = [k for k in ("name", *place(table), "mass", "hinge_stiffness") if k not in table]
        if missing:
            raise FileFormatError(f"{builder.source}: {where} is missing {', '.join(missing)}")
        name = table["name"]
        if not isinstance(name, str) or not name.isidentifier() or name in names:
            raise FileFormatError(f"{builder.source}: {where} name = {name!r} must be a new identifier")
        span = table.get("span", [0.0, 1.0])
        if not (isinstance(span, list) and len(span) == 2):
            raise FileFormatError(f"{builder.source}: {where} span must be [inboard, outboard] fractions; got {span!r}")
        names.add(name)
        yield where, name, table


def hinge_element(builder, where, name, table, block):
    """The hinge spring of a surface (a FreeplaySpring with ``freeplay``), added and attached to ``block.delta``."""
    from aeroelastic.components import FreeplaySpring, LinearSpring

    try:
        if "freeplay" in table:
            hinge = FreeplaySpring(f"{name}_hinge", stiffness=table["hinge_stiffness"], quantity="rotation",
                                   half_width=_angle(table["freeplay"], "rotation", f"{where} freeplay"))
        else:
            hinge = LinearSpring(f"{name}_hinge", stiffness=table["hinge_stiffness"], quantity="rotation")
    except (ParameterError, TypeError, ValueError) as exc:
        raise FileFormatError(f"{builder.source}: {where}: {exc}") from None
    builder.add(hinge)
    _attach(builder.graph, hinge, block.delta)
    return hinge


def beam_control_surfaces(builder, wing, modes, coordinates):
    """The [[control_surface]] blocks of a [beam] and their hinges.

    Parameters
    ----------
    builder : CaseBuilder
    wing : BeamRodStructure
    modes : PlanformModes
        The surface's modes (with the [pitch] rotation where there is one).
    coordinates : list of Port
        The ports of those modes' coordinates, in order.

    Returns
    -------
    modes : PlanformModes
        `modes` and every surface's rotation, for the aerodynamics.
    coordinates : list of Port
        `coordinates` and every surface's ``delta``.
    """
    from aeroelastic.components import ControlSurface
    from ..structures.trailing_edge_flap import TrailingEdgeFlap

    flaps, blocks = [], []
    tables = builder.data.get("control_surface", [])
    for where, name, table in surface_tables(builder, tables, (*BEAM_KEYS, *DECK_ONLY_KEYS),
                                             lambda table: ("chord_fraction", "span")):
        deck_only = [key for key in DECK_ONLY_KEYS if key in table]
        if deck_only:
            raise FileFormatError(f"{builder.source}: {where} {deck_only[0]} = {table[deck_only[0]]!r} names a "
                                  "[nastran] deck's panel or AESURF: on a [beam] the surface is chord_fraction and "
                                  "span = [inboard, outboard] (fractions of the semispan); remove "
                                  f"{' and '.join(deck_only)}")
        try:
            flap = TrailingEdgeFlap(wing.beam, chord_fraction=table["chord_fraction"], span=table["span"], name=name)
            overlap = next((f for f in flaps if f.span[0] < flap.span[1] and flap.span[0] < f.span[1]), None)
            if overlap is not None:
                raise ParameterError(f"{name}.span = {list(flap.span)} overlaps {overlap.name}'s "
                                     f"{list(overlap.span)}: one hinged surface on each part of the span")
            beam = wing.beam
            x, y, masses, arms = flap.mass_points(table["mass"], breaks=beam.nodes * beam.e[1],
                                                  balance_mass=table.get("balance_mass", 0.0),
                                                  balance_arm=table.get("balance_arm"))
            shapes, _ = modes.shapes(x, y)
            block = builder.add(ControlSurface(name, coordinates=modes.names, masses=masses, displacements=shapes.T,
                                               hinge_arms=arms, inertia=table.get("inertia", 0.0)))
        except (ParameterError, TypeError, ValueError) as exc:
            raise FileFormatError(f"{builder.source}: {where}: {exc}") from None
        for port, coordinate in zip(block.port, coordinates):
            builder.graph.connect(port, coordinate)
        hinge_element(builder, where, name, table, block)
        flaps.append(flap)
        blocks.append(block)
    builder.extras["control_surfaces"] = {block.name: block for block in blocks}
    builder.extras["flaps"] = {flap.name: flap for flap in flaps}
    if not flaps:
        return modes, coordinates
    return modes.with_control_surfaces(flaps), [*coordinates, *(block.delta for block in blocks)]


def _control_surface(builder, table):
    if "nastran" not in builder.data and "beam" not in builder.data:
        raise FileFormatError(f"{builder.source}: [[control_surface]] hinges part of a [nastran] deck's panel or of "
                              "a [beam] surface: add the [nastran] or the [beam] table")


register_table("control_surface", _control_surface)
