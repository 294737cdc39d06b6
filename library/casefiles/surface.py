"""Case-file tables for a flexible lifting surface: ``[beam]``, ``[pitch]`` and its ``[aero]``.

``[beam]`` builds a :class:`~aeroelastic.components.BeamRodStructure` named
``wing``; ``[pitch]`` a :class:`~aeroelastic.components.RigidPitchMode` named
``spindle`` (coordinate ``spindle.pitch``, short name ``pitch``) held by a
``LinearSpring`` ``actuator`` or by the ``[[nonlinear]]`` element on ``pitch``;
``[[control_surface]]`` hinges parts of its trailing edge
(:func:`~aeroelastic.casefiles.control_surface.beam_control_surfaces`);
``[aero]`` tabulates the generalized aerodynamic forces of the modes (strip
theory or the doublet lattice), fits them by a rational form for the time
domain and keeps the table as the reference Q(k) of the k and p-k methods.
"""

import numpy as np

from .registry import register_table
from ..errors import FileFormatError, ParameterError
from .control_surface import beam_control_surfaces
from .piston import PISTON_KEYS, piston_options
from ..conditions.flight import check_mach
from .section import _attach, _check_keys, _nonlinear_elements
from ..validation import finite_array, finite_scalar

BEAM_KEYS = ("semispan", "chord", "root_chord", "tip_chord", "sweep_deg", "elastic_axis", "mass_axis", "mass",
             "inertia", "EI", "GJ", "elements", "modes", "damping_g")
PITCH_KEYS = ("spindle", "spindle_sweep_deg", "stiffness", "inertia", "actuator")
ACTUATOR_KEYS = ("crank_radius", "actuator_length", "rod_stiffness", "transmission_angle_deg", "rod_damping",
                 "crank_inertia", "rod_mass", "cylinder_mass")
AERO_KEYS = ("model", "density", "mach", "chordwise_boxes", "spanwise_boxes", "reduced_frequencies", "rational",
             "lags", "n_lags", "circulation", *PISTON_KEYS)
RATIONAL = ("roger", "burkhart", "minimum_state")
_SPANWISE = ("elastic_axis", "mass_axis", "mass", "inertia", "EI", "GJ")


def _beam_parameters(builder, table):
    _check_keys(builder, "beam", table, BEAM_KEYS)
    params = dict(table)
    if "chord" in params:
        if "root_chord" in params or "tip_chord" in params:
            raise FileFormatError(f"{builder.source}: [beam] gives chord and root_chord/tip_chord: give chord "
                                  "(uniform) or root_chord and tip_chord")
        params["root_chord"] = params.pop("chord")
    elif "root_chord" not in params or "tip_chord" not in params:
        raise FileFormatError(f"{builder.source}: [beam] needs chord, or root_chord and tip_chord")
    missing = [k for k in ("semispan", *_SPANWISE, "elements", "modes") if k not in params]
    if missing:
        raise FileFormatError(f"{builder.source}: [beam] is missing {', '.join(missing)}")
    for key in _SPANWISE:
        value = params[key]
        if isinstance(value, dict) and set(value) != {"eta", "value"}:
            raise FileFormatError(f"{builder.source}: [beam] {key} must be a number or a table "
                                  f"{{eta = [...], value = [...]}}; got the keys {', '.join(value)}")
    return params


def _surface(builder, table):
    from aeroelastic.components import BeamRodStructure, LinearSpring, RigidPitchMode

    wing = builder.add(BeamRodStructure("wing", **_beam_parameters(builder, table)))
    builder.extras["beam"] = wing
    coordinates = [wing.port[c] for c in wing.coordinates]
    modes = wing.planform_modes
    pitch_table = builder.data.get("pitch")
    if pitch_table is not None:
        _check_keys(builder, "pitch", pitch_table, PITCH_KEYS)
        if "spindle" not in pitch_table:
            raise FileFormatError(f"{builder.source}: [pitch] is missing spindle")
        if ("stiffness" in pitch_table) == ("actuator" in pitch_table):
            raise FileFormatError(f"{builder.source}: [pitch] needs the actuator's stiffness (moment per radian) or "
                                  "its crank and rod (actuator = {crank_radius = ..., actuator_length = ..., "
                                  "rod_stiffness = ...}), one of the two")
        spindle = builder.add(RigidPitchMode("spindle", structure=wing, spindle=pitch_table["spindle"],
                                             spindle_sweep_deg=pitch_table.get("spindle_sweep_deg", 0.0),
                                             inertia=pitch_table.get("inertia", 0.0)))
        builder.graph.connect(spindle.port, wing.port)
        mechanism = _actuator_mechanism(builder, pitch_table.get("actuator"))
        stiffness = (finite_scalar(pitch_table["stiffness"], f"{builder.source}: [pitch] stiffness", positive=True)
                     if mechanism is None else mechanism(True).stiffness)
        springs, parallel = _nonlinear_elements(builder, {}, coords=["pitch"],
                                                linear_stiffness=lambda coordinate: stiffness)
        if mechanism is None:
            actuator = springs.get("pitch") or LinearSpring("actuator", stiffness=stiffness, quantity="rotation")
            elements = [actuator]
        else:  # a [[nonlinear]] spring on pitch (freeplay) takes the mechanism's stiffness; its inertia stays
            elements = [mechanism("pitch" not in springs)] + ([springs["pitch"]] if "pitch" in springs else [])
        for element in elements + [e for _, e in parallel]:
            builder.add(element)
            _attach(builder.graph, element, spindle.pitch)
        builder.extras["pitch"] = spindle
        coordinates.append(spindle.pitch)
        modes = spindle.planform_modes
    elif builder.data.get("nonlinear"):
        raise FileFormatError(f"{builder.source}: [[nonlinear]] on a [beam] acts on the pitch coordinate: add a "
                              "[pitch] table (the spindle and its actuator)")
    modes, coordinates = beam_control_surfaces(builder, wing, modes, coordinates)
    if "aero" in builder.data:
        _aerodynamics(builder, builder.data["aero"], wing, modes, coordinates)


def _actuator_mechanism(builder, table):
    """``spring -> ExudynActuator`` for a ``[pitch] actuator`` table (crank and rod), or None without one."""
    from aeroelastic.components import ExudynActuator

    if table is None:
        return None
    if not isinstance(table, dict):
        raise FileFormatError(f"{builder.source}: [pitch] actuator must be a table {{crank_radius = ..., "
                              f"actuator_length = ..., rod_stiffness = ...}}; got {table!r}")
    unknown = [key for key in table if key not in ACTUATOR_KEYS]
    missing = [key for key in ACTUATOR_KEYS[:3] if key not in table]
    if unknown or missing:
        raise FileFormatError(f"{builder.source}: [pitch] actuator: "
                              + (f"unknown key {', '.join(map(repr, unknown))}; " if unknown else "")
                              + (f"missing {', '.join(missing)}; " if missing else "")
                              + f"it takes {', '.join(ACTUATOR_KEYS)}")

    def mechanism(spring):
        try:
            return ExudynActuator("actuator", **table, spring=spring)
        except ParameterError as exc:
            raise FileFormatError(f"{builder.source}: [pitch] {exc}") from None
    return mechanism


def require_density(builder, table):
    """The case's [flight] table, once [aero] or [flight] is known to give the air density."""
    flight = builder.data.get("flight", {})
    if "density" not in table and not {"density", "altitude"} & set(flight):
        raise FileFormatError(f"{builder.source}: [aero] needs the air density (density = ..., e.g. 1.225 kg/m^3 "
                              "at sea level in SI), or [flight] density or altitude")
    return flight


def _aerodynamics(builder, table, wing, modes, coordinates):
    from ..aero.dlm import beam_surface_gaf
    from ..aero.strip import DEFAULT_K, strip_gaf

    _check_keys(builder, "aero", table, AERO_KEYS)
    model = table.get("model")
    if model not in ("strip", "dlm", "piston"):
        raise FileFormatError(f"{builder.source}: [aero] model = {model!r} for a [beam]: use \"strip\", \"dlm\" or "
                              "\"piston\"")
    flight = require_density(builder, table)
    if model == "piston":
        if modes.control_surfaces:
            raise FileFormatError(f"{builder.source}: [aero] model = \"piston\" with a [[control_surface]]: piston "
                                  "theory here has no hinged surfaces; use model = \"strip\" or \"dlm\"")
        return _piston_surface(builder, table, wing, modes, coordinates)
    piston_options(builder, {key: value for key, value in table.items() if key != "mach"}, model)
    if model == "strip" and "chordwise_boxes" in table:
        raise FileFormatError(f"{builder.source}: [aero] chordwise_boxes = {table['chordwise_boxes']!r} is a "
                              "doublet-lattice key: strip theory has no chordwise boxes (each strip is one "
                              "Theodorsen section; spanwise_boxes sets the strips); remove it or use model = \"dlm\"")
    where = f"{builder.source}: [aero] "
    k = finite_array(table.get("reduced_frequencies", DEFAULT_K), where + "reduced_frequencies", shape=(None,))
    mach = finite_scalar(check_mach(table.get("mach"), flight, "[aero] mach", builder.source) or 0.0,
                         where + "mach", nonnegative=True)
    if "circulation" in table and (model != "strip" or table["circulation"] not in ("theodorsen", "rt_jones")):
        raise FileFormatError(f"{builder.source}: [aero] circulation = {table['circulation']!r}: strip theory takes "
                              "theodorsen or rt_jones (the doublet lattice has no lift-deficiency function)")
    try:
        if model == "dlm":
            gaf = beam_surface_gaf(modes, wing.beam, k, mach=mach, chordwise=table.get("chordwise_boxes", 8),
                                   spanwise=table.get("spanwise_boxes", 20))
        else:
            gaf = strip_gaf(modes, wing.beam, k, mach=mach, strips=table.get("spanwise_boxes", 40),
                            circulation=table.get("circulation", "theodorsen"))
    except ParameterError as exc:  # of the [aero] keys, or of the [beam]'s modes and planform they act on
        raise FileFormatError(f"{builder.source}: [aero]: {exc} (the aerodynamics of the [beam] modes)") from None
    attach_rational(builder, table, gaf, coordinates, mach)


def attach_rational(builder, table, gaf, coordinates, mach):
    """Fit `gaf` by the [aero] table's rational form and connect its block to the coordinate ports.

    The table is kept as the reference Q(k) of the k and p-k methods; an
    [aero] density and mach become the flight condition's defaults.
    """
    from ..aero.burkhart import fit_burkhart
    from ..aero.minimum_state import fit_minimum_state
    from ..aero.roger import fit_roger
    from aeroelastic.components import BurkhartAero, MinimumStateAero, RogerAero

    flight = builder.data.get("flight", {})
    rational = table.get("rational", "roger")
    if rational not in RATIONAL:
        raise FileFormatError(f"{builder.source}: [aero] rational = {rational!r}: use {', '.join(RATIONAL)}")
    if rational == "minimum_state":
        fit = fit_minimum_state(gaf, lags=table.get("lags"),
                                n_lags=None if "lags" in table else table.get("n_lags", 4),
                                optimize_lags="lags" not in table)
        aero = builder.add(MinimumStateAero("aero", model=fit, reference=gaf))
    elif rational == "burkhart":
        if "lags" in table or "n_lags" in table:
            raise FileFormatError(f"{builder.source}: [aero] Burkhart's form fits its own two lags per element: "
                                  "remove lags / n_lags")
        fit = fit_burkhart(gaf)
        aero = builder.add(BurkhartAero("aero", model=fit, reference=gaf))
    else:
        fit = fit_roger(gaf, lags=table.get("lags"), n_lags=None if "lags" in table else table.get("n_lags", 4),
                        optimize_lags="lags" not in table)
        aero = builder.add(RogerAero("aero", model=fit, reference=gaf))
    for port, coordinate in zip(aero.port, coordinates):
        builder.graph.connect(port, coordinate)
    if "density" in table:
        builder.flight_defaults["density"] = table["density"]
        builder.flight_sources["density"] = "[aero] density"
    if "mach" not in flight:
        builder.flight_defaults["mach"] = mach
        builder.flight_sources["mach"] = "[aero] mach"
    builder.extras["gaf"] = gaf
    builder.extras["rational"] = fit


def _piston_surface(builder, table, wing, modes, coordinates):
    """[aero] model = "piston" on a [beam]: piston theory on streamwise strips (exact, or its tabulated Q(k)
    fitted with rational = "roger" | "minimum_state")."""
    from ..aero.piston import piston_strips
    from ..aero.strip import DEFAULT_K
    from aeroelastic.components.piston_aero import piston_block

    table = dict(table)
    unknown = [key for key in ("chordwise_boxes", "circulation") if key in table]
    if unknown:
        raise FileFormatError(f"{builder.source}: [aero] {', '.join(unknown)}: not a key of piston theory (each "
                              "strip is one piston-theory section; spanwise_boxes sets the strips)")
    options = piston_options(builder, table, "piston")
    rational = options.pop("rational", None)
    try:
        theory = piston_strips(modes, wing.beam, strips=table.get("spanwise_boxes", 40), **options)
        aero = builder.add(piston_block("aero", theory, rational=rational, lags=table.get("lags"),
                                        n_lags=table.get("n_lags"),
                                        k=np.asarray(table.get("reduced_frequencies", DEFAULT_K), dtype=float)))
    except ParameterError as exc:
        raise FileFormatError(f"{builder.source}: [aero]: {exc}") from None
    for port, coordinate in zip(aero.port, coordinates):
        builder.graph.connect(port, coordinate)
    if "density" in table:
        builder.flight_defaults["density"] = table["density"]
        builder.flight_sources["density"] = "[aero] density"
    if theory.mach is not None and "mach" not in builder.data.get("flight", {}):
        builder.flight_defaults["mach"] = theory.mach
        builder.flight_sources["mach"] = "[aero] mach"
    builder.extras["piston"] = theory
    builder.extras["rational"] = aero.model if rational is not None else None


def _pitch(builder, table):
    if "beam" not in builder.data:
        raise FileFormatError(f"{builder.source}: [pitch] is the rigid pitch of a [beam] surface: add the [beam]")


register_table("beam", _surface, before_components=True)
register_table("pitch", _pitch)
