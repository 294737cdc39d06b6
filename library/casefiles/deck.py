"""Case-file table ``[nastran]``: a structure and its doublet lattice from a Nastran bulk-data deck.

``[nastran] bulk = "deck.bdf"`` solves the deck's finite-element model for its
normal modes (:func:`~aeroelastic.nastran.read_normal_modes`) and builds a
:class:`~aeroelastic.components.ModalStructure` named ``structure`` with
coordinates ``mode1 ... modeN``: unit generalized masses and stiffnesses
omega^2, as Nastran's mass-normalized modes give them. With ``[aero] model =
"dlm"`` the generalized aerodynamic forces of those modes come from the deck's
own panels and splines (:func:`~aeroelastic.nastran.deck_gaf`) at its MKAERO
reduced frequencies (or ``reduced_frequencies``) and one Mach number, and are
fitted by a rational form as for a ``[beam]``.

Keys of ``[nastran]``: ``bulk`` (the deck), ``modes`` (how many, the deck's
METHOD by default), ``spc`` (the constraint set: the number of one of the
deck's SPC sets, the case control's by default, or the set itself as
``[[grid, "components"], ...]`` pairs in place of the deck's, e.g. ``[[1,
"123456"]]`` to clamp grid 1), ``structural_damping`` (g of every mode,
default 0).

``[[control_surface]]`` hinges part of a panel: ``name``, ``panel`` (the CAERO1
EID, the deck's first by default), ``chord_fraction`` (the trailing share of
the chord it takes), ``span = [inboard, outboard]`` (fractions of the panel's
span), ``mass`` (spread evenly over its boxes), ``inertia`` (hinge inertia
added to the boxes' own, default 0), ``hinge_stiffness`` (moment per radian)
and ``freeplay`` (the half-width of a dead band at the hinge, an angle:
"0.5deg"; a linear hinge spring without it). Its coordinate is
``NAME.delta`` (rad, trailing edge down), and its hinge moment the force of
the element ``NAME_hinge``. ``aesurf = "LABEL"`` takes the boxes and hinge
lines of the deck's AESURF instead of panel, chord_fraction and span: its
coordinate is then the AESURF's rotation (right-handed about its hinge
frame's y axis).
"""

import numpy as np

from .registry import register_table
from ..errors import FileFormatError, ModelError, ParameterError
from ..conditions.flight import check_mach
from .control_surface import COMMON_KEYS, DECK_ONLY_KEYS, hinge_element, surface_tables
from .section import _check_keys

NASTRAN_KEYS = ("bulk", "modes", "spc", "structural_damping")
SURFACE_KEYS = (*COMMON_KEYS, "chord_fraction", "span", *DECK_ONLY_KEYS)
DECK_AERO_KEYS = ("model", "density", "mach", "reduced_frequencies", "rational", "lags", "n_lags")


def _deck(builder, table):
    from aeroelastic.components import ModalStructure
    from ..nastran import read_normal_modes

    _check_keys(builder, "nastran", table, NASTRAN_KEYS)
    if "bulk" not in table:
        raise FileFormatError(f"{builder.source}: [nastran] needs bulk = \"deck.bdf\", the bulk-data deck")
    if "modal" in builder.data or "beam" in builder.data or "section" in builder.data:
        raise FileFormatError(f"{builder.source}: [nastran] builds the structure from the deck: remove the "
                              "[modal], [beam] or [section] table (one structure per case)")
    deck = builder.path(table["bulk"], "[nastran] bulk")
    spc = table.get("spc")
    if spc is not None and (isinstance(spc, bool) or not isinstance(spc, (int, list))):
        raise FileFormatError(f"{builder.source}: [nastran] spc = {spc!r}: give an SPC set of the deck (spc = 101) "
                              "or the constraints themselves (spc = [[1, \"123456\"]])")
    try:
        modes = read_normal_modes(deck, n_modes=table.get("modes"), spc=spc)
    except ModelError as exc:
        raise FileFormatError(f"{builder.source}: [nastran] {exc}") from None
    n = modes.eigenvalues.size
    params = {"coordinates": [f"mode{i}" for i in range(1, n + 1)], "mass": np.diag(modes.generalized_mass),
              "stiffness": np.diag(np.clip(modes.eigenvalues, 0.0, None))}
    if "structural_damping" in table:
        params["structural_damping"] = table["structural_damping"]
    try:
        structure = builder.add(ModalStructure("structure", **params))
    except ParameterError as exc:
        raise FileFormatError(f"{builder.source}: [nastran] {exc}") from None
    builder.extras["modal"] = structure
    builder.extras["nastran_modes"] = modes
    builder.extras["nastran_deck"] = deck
    surfaces = _control_surfaces(builder, builder.data.get("control_surface", []), deck, modes, structure)
    aero = builder.data.get("aero")
    if aero is not None:
        _deck_aerodynamics(builder, aero, deck, modes, structure, surfaces)


def _control_surfaces(builder, tables, deck, modes, structure):
    """The [[control_surface]] blocks and their hinge elements; {name: (geometry, component)}."""
    from aeroelastic.components import ControlSurface
    from ..nastran.deck_aero import control_surface_inertia, read_panels

    surfaces = {}
    panels = read_panels(deck) if tables else None
    place = lambda table: ("aesurf",) if "aesurf" in table else ("chord_fraction", "span")  # noqa: E731
    for where, name, table in surface_tables(builder, tables, SURFACE_KEYS, place):
        span = table.get("span", [0.0, 1.0])
        by_route = {"panel", "chord_fraction", "span"} & set(table)
        label = table.get("aesurf")
        if "aesurf" in table and (not isinstance(label, str) or label not in panels.aesurf or by_route):
            raise FileFormatError(f"{builder.source}: {where} aesurf = {label!r} takes the deck's AESURF "
                                  f"(labels {sorted(panels.aesurf) or 'none'}) in place of panel, chord_fraction "
                                  "and span: give one or the other")
        try:
            geometry = (panels.aesurf[label] if "aesurf" in table else
                        panels.control_surface(int(table.get("panel", panels.panel[0])), table["chord_fraction"], span))
            masses, shapes, arms = control_surface_inertia(deck, geometry, table["mass"], modes=modes, panels=panels)
            block = builder.add(ControlSurface(name, coordinates=structure.coordinates, masses=masses,
                                               displacements=shapes, hinge_arms=arms,
                                               inertia=table.get("inertia", 0.0)))
        except (ParameterError, TypeError, ValueError) as exc:
            raise FileFormatError(f"{builder.source}: {where}: {exc}") from None
        builder.graph.connect(block.port, structure.port)
        hinge_element(builder, where, name, table, block)
        surfaces[name] = (geometry, block)
    builder.extras["control_surfaces"] = {n: s[1] for n, s in surfaces.items()}
    return surfaces


def _deck_aerodynamics(builder, table, deck, modes, structure, surfaces):
    from ..nastran import deck_gaf

    from .surface import attach_rational, require_density

    _check_keys(builder, "aero", table, DECK_AERO_KEYS)
    if table.get("model") != "dlm":
        raise FileFormatError(f"{builder.source}: [aero] model = {table.get('model')!r} for a [nastran] deck: "
                              "use \"dlm\" (the deck's CAERO1 panels and splines)")
    flight = require_density(builder, table)
    mach = check_mach(table.get("mach"), flight, "[aero] mach", builder.source)
    if mach is None:
        raise FileFormatError(f"{builder.source}: [aero] needs the Mach number of the doublet lattice (mach = ..., "
                              "e.g. one of the deck's MKAERO values)")
    k = table.get("reduced_frequencies")
    try:
        gaf = deck_gaf(deck, modes=modes, mach=float(mach), k=None if k is None else np.asarray(k, float),
                       cache=True, surfaces={n: s[0] for n, s in surfaces.items()})
    except (ParameterError, ModelError) as exc:
        raise FileFormatError(f"{builder.source}: [aero]: {exc}") from None
    ports = [structure.port[c] for c in structure.coordinates] + [s[1].delta for s in surfaces.values()]
    attach_rational(builder, table, gaf, ports, float(mach))


register_table("nastran", _deck, before_components=True)
