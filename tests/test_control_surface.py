"""A hinged control surface on a Nastran deck's wing: geometry, inertia, flutter limits, freeplay homogeneity."""

import numpy as np
import pytest

from conftest import EPS, dot_atol, form_atol

from aeroelastic.transient.bounded_force import outer_flutter_speed
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import ControlSurface
from aeroelastic.periodic.describing_function import lco_at_speed
from aeroelastic.model.condition import FlightCondition
from aeroelastic.errors import FileFormatError, ParameterError
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.periodic import find_cycle


def test_inertia_is_the_kinetic_energy_of_the_hinged_masses():
    rng = np.random.default_rng(4)
    masses, arms, w = rng.uniform(1, 3, 5), rng.uniform(0.1, 0.6, 5), rng.normal(size=(5, 3))
    block = ControlSurface("flap", coordinates=["a", "b", "c"], masses=masses, displacements=w, hinge_arms=arms,
                           inertia=0.7)
    M = block.contribution(None).M
    q_dot, delta_dot = rng.normal(size=3), 0.4
    # each mass moves by w q (with the structure) and -arm delta (trailing edge down is positive delta)
    speeds = w @ q_dot - arms * delta_dot
    energy = 0.5 * masses @ speeds**2 + 0.5 * 0.7 * delta_dot**2
    v = np.r_[q_dot, delta_dot]
    # two groupings of the same products: the form's rounding (conftest.form_atol) and that of M's sums over
    # the 5 masses and of the speeds, squared: 16 eps of sum m (|w| |q'| + |arm| |delta'|)^2
    size = np.abs(w) @ np.abs(q_dot) + arms * abs(delta_dot)
    bound = 0.5 * form_atol(v, M, v) + 8 * EPS * (masses @ size**2 + 0.7 * delta_dot**2)
    assert 0.5 * v @ M @ v == pytest.approx(energy, rel=0, abs=bound)
    assert block.static_moment == pytest.approx(masses @ arms, rel=0, abs=dot_atol(masses, arms))  # 5 terms


def test_the_built_in_aileron_spans_the_outer_third_aft_of_75_percent_chord():
    case = load_case("bah-aileron")
    from aeroelastic.nastran.deck_aero import read_panels

    panels = read_panels(case.extras["nastran_deck"])
    boxes, hinge = panels.control_surface(601, 0.25, (2 / 3, 1.0))
    assert boxes.size == 7 * 2  # 7 of the 21 spanwise strips, 2 of the 8 chordwise boxes
    # the hinge at 75 % of the local chord: leading edge x = -2 + 0.89 eta, chord 5.7 - 3.2 eta (m); the
    # deck's corners a1 + eta (a4 - a1) + xi (c1 + eta (c4 - c1)) from its decimals (the differences of the
    # deck's -2, -1.11, 5.7 and 2.5 against the 0.89 and 3.2 here, eta against the strips' division), at most
    # 16 roundings of values under 6 m on the two sides: 48 eps m absolute; the span station eta 12.7 one
    # product each side and eta's division: 2 eps. The aileron's mass is its 14 boxes' area shares of the
    # 60 kg (2 roundings each) summed (14): 16 half-ulps, 8 eps. A wrong station or fraction is off by cm
    for point, eta in zip(hinge, (2 / 3, 1.0)):
        assert point[0] == pytest.approx(-2 + 0.89 * eta + 0.75 * (5.7 - 3.2 * eta), rel=0, abs=48 * EPS)
        assert point[1] == pytest.approx(12.7 * eta, rel=2 * EPS, abs=0)
    aileron = case.extras["control_surfaces"]["aileron"]
    assert aileron.mass == pytest.approx(60.0, rel=8 * EPS, abs=0)
    # an even surface: its centre of mass lies aft of the hinge by about half its chord (0.7-0.9 m)
    assert 0.3 < aileron.static_moment / aileron.mass < 0.45


def _edited(**surface):
    def edit(data):
        data["control_surface"][0].update(surface)
        data["flutter"]["speeds"] = [250.0, 450.0, 21]
        data["aero"].update(reduced_frequencies=[0.001, 0.05, 0.1, 0.2, 0.4], n_lags=2)  # p-k reads the table
    return edit


def test_a_stiff_massless_hinge_gives_the_wings_own_flutter_speed(tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    quiet = dict(progress=lambda text: None)

    def without_surface(data):
        _edited()(data)
        del data["control_surface"], data["output"]

    wing = case_flutter(load_case("bah-aileron", edit=without_surface), "pk", **quiet).flutter_speed
    speeds = [case_flutter(load_case("bah-aileron", edit=_edited(mass=0.0, inertia=1.0, hinge_stiffness=k)), "pk",
                           **quiet).flutter_speed for k in (3e6, 3e7)]
    # a massless surface held stiffly adds no inertia and its deflection under the hinge moment
    # vanishes like 1/K: the flutter speed tends to the wing's (no surface) about 10 x a decade
    # (measured: 0.32 % at 3e6 N m/rad, 0.034 % at 3e7, against the clamped wing's 295.5 m/s)
    errors = [abs(v - wing) / wing for v in speeds]
    assert errors[1] < errors[0] / 5 and errors[1] < 1e-3, (wing, speeds)


def test_the_state_space_fit_flutters_where_p_k_on_the_table_does():
    # p-k reads the doublet-lattice table; the state space its Roger fit (3 lags over k <= 1.0). The flutter
    # sits at k = 0.136, where the fit is within its table's points: the speed moves about 1.4 x the fit's
    # force error there (a fit over k <= 1.5 of the free aircraft missed it by 2.5 % and fluttered 3.6 % off);
    # 0.5 % bounds that with margin (measured 277.317 against 277.303 m/s, 5e-5)
    case = load_case("bah-aileron")
    assert max(case.extras["gaf"].k) == pytest.approx(1.0)
    quiet = dict(progress=lambda text: None)
    pk, ss = (case_flutter(case, method, **quiet) for method in ("pk", "statespace"))
    assert ss.flutter_speed == pytest.approx(pk.flutter_speed, rel=5e-3)
    assert ss.flutter_frequency_hz == pytest.approx(pk.flutter_frequency_hz, rel=5e-3)


def test_freeplay_alone_makes_the_history_homogeneous_in_the_gap():
    # a linear system with a dead band and no preload: doubling the gap and the start doubles the
    # motion at every time (the switching times are the same)
    runs = []
    for gap in (0.5, 1.0):
        def edit(data, gap=gap):
            data["control_surface"][0]["freeplay"] = f"{gap}deg"
        case = load_case("bah-aileron", edit=edit)
        system = case.compile(speed=300.0)
        # the exact propagator named: its switches are homogeneous to round-off; the default by cost for this
        # short 54-state run is CVODE, whose error control (an absolute tolerance) is not scale-free
        runs.append(system.simulate(t_end=1.0, initial={"aileron.delta": np.radians(4 * gap)}, solver="exact"))
    small, large = runs
    np.testing.assert_allclose(large.event_times(), small.event_times(), atol=1e-9)
    end_small, end_large = small.y[-1], large.y[-1]
    np.testing.assert_allclose(end_large, 2.0 * end_small, rtol=1e-7, atol=1e-9 * np.abs(end_large).max())


def _free_root(data):
    """The deck's own constraint set: the root free in plunge and pitch, the aircraft's rigid-body freedoms."""
    del data["nastran"]["spc"]


def test_the_free_aircraft_diverges_statically_at_every_speed_and_boundary_says_so():
    # the deck holds the root free in plunge and pitch: its pitch is statically unstable, a real root whose
    # rate grows like the speed (Nastran's own PK of the deck has it too: +8.69e-3 1/s at 30 m/s, in
    # proportion to V). With the hinge's outer spring no speed is free of it, so the bounded-force theorem
    # proves no divergence speed, and a boundary must say why instead of "none" or "lower the scan"
    system = load_case("bah-aileron", edit=_free_root).compile(speed=100.0)
    rates = []
    for speed in (5.0, 10.0, 100.0):
        lam = np.linalg.eigvals(system.at(speed=speed).linearize())
        rates.append(lam[np.abs(lam.imag) < 1e-9 * np.abs(lam).max()].real.max())
    assert rates[0] > 0
    # proportional to the speed, but for the wing's static flexibility under the load, a correction in
    # proportion to the dynamic pressure: 2.4 % of the rate per speed at 100 m/s against 10 m/s, so between
    # 5 and 10 m/s it is 100 times smaller (0.02 %)
    assert 0.0 < rates[2] / rates[1] / 10.0 - 1.0 < 0.05
    assert rates[1] / rates[0] == pytest.approx(2.0, rel=1e-3)
    with pytest.raises(ParameterError, match="static instability at every speed"):
        outer_flutter_speed(system, np.linspace(5.0, 450.0, 60))


def test_the_clamped_wing_is_stable_up_to_its_flutter_where_the_theorem_proves_divergence():
    # the built-in case clamps the root (the deck's free plunge and pitch would diverge at every speed): with
    # the hinge's outer spring every root is damped from 1 m/s up to the linear flutter, so the bounded-force
    # theorem applies and proves unbounded growth from the outer system's flutter speed, which is the state
    # space method's flutter on the same matrices (two root finders on one crossing: the sweep's crossing_rtol
    # 1e-6; measured 1.7e-10)
    case = load_case("bah-aileron")
    modes = case.extras["nastran_modes"]
    assert modes.frequencies[0] > 1.0  # no rigid-body mode left
    system = case.compile(speed=100.0)
    flutter = case_flutter(case, "statespace", progress=lambda text: None).flutter_speed
    largest = [np.linalg.eigvals(system.at(speed=v).linearize()).real.max() for v in (1.0, 5.0, 20.0, 100.0, 250.0)]
    assert max(largest) < 0.0
    assert outer_flutter_speed(system, np.linspace(20.0, 450.0, 44)) == pytest.approx(flutter, rel=1e-6)
    # the restrained wing and its aileron: flutter of the wing's second mode (bending-torsion, 3.0 Hz) at
    # 277.3 m/s, 6 % below the clamped wing's own 295.4 m/s without the aileron (measured)
    assert 250.0 < flutter < 300.0


def test_a_bad_case_side_constraint_set_is_named():
    with pytest.raises(FileFormatError, match=r"\[nastran\] spc entry \[1, '1237'\]: components"):
        load_case("bah-aileron", edit=lambda d: d["nastran"].update(spc=[[1, "1237"]]))
    with pytest.raises(FileFormatError, match=r"\[nastran\] spc = '101': give an SPC set of the deck"):
        load_case("bah-aileron", edit=lambda d: d["nastran"].update(spc="101"))


def test_a_run_continued_to_the_escape_amplitude_starts_wherever_the_wing_is():
    # the unstable mode (the free pitch) hardly moves the aileron: its share of the escape amplitude is
    # 3e-6 deg, so the run that goes on to the escape used to be refused its own start (the aileron at
    # 4 deg is past 1e3 times that share) and the boundary row failed; its guard is now 1e3 x the start too
    from aeroelastic.transient.bounded_force import bounded_force_theorem
    from aeroelastic.transient.verdicts import _run_to_escape

    system = load_case("bah-aileron", edit=_free_root).compile(speed=20.0)
    theorem = bounded_force_theorem(system)
    index = system.state_index("aileron.delta")
    assert 1e3 * theorem.escape_amplitude(index) < np.radians(4.0)
    start = system.simulate(t_end=0.01, initial={"aileron.delta": np.radians(4.0)}, solver="exact")
    # 0.5 s is far short of the escape (ln(escape / |w^H y|) / sigma, hundreds of seconds at 20 m/s)
    assert _run_to_escape(system, start, theorem, 0.5) is None


def test_the_describing_function_predicts_the_aileron_cycle_the_shooting_finds():
    # at 250 m/s the dead band's describing function holds one cycle, the aileron's 14.0 Hz rotation, which
    # bounds the motion (the wing's 3.0 Hz flutter needs 277 m/s; at 200 m/s an 8 Hz cycle lies inside it).
    # The lowest-onset branch of describing_function_lco jumps between modes; lco_at_speed follows each root
    # at the one speed
    case = load_case("bah-aileron")
    system = case.compile(speed=250.0)
    half_width = np.radians(0.5)
    cycles = lco_at_speed(system, "aileron_hinge", half_width * np.geomspace(1.0001, 20.0, 41), speed=250.0)
    outer = max((c for c in cycles if c.stable), key=lambda c: c.amplitude)
    assert 13.0 < outer.frequency_hz < 15.5
    # the periodic orbit of the exact flow, by shooting from the describing function's neutral oscillation
    orbit = find_cycle(system, outer.state, 1.0 / outer.frequency_hz, phase="aileron.delta")
    t, Y = orbit.orbit()
    delta = Y[:, system.state_index("aileron.delta")]
    theta = 2 * np.pi * t / orbit.period
    first = 2 * np.trapezoid(delta * np.exp(-1j * theta), t) / orbit.period
    rest = delta - (first * np.exp(1j * theta)).real
    # the describing function's first-harmonic error: the dead band's force is K-Lipschitz, so by Bessel's
    # inequality the first harmonic of its force on the orbit differs from K_eq(A) A by at most K times the
    # RMS-combined other harmonics of delta (ratio h to the first, 3.8 % here); K_eq(A)/K moves by A dK/dA / K
    # = (4/pi) sqrt(1 - u^2) u (u = delta/A) per relative change of A, so A is right to h / that (6.0 %)
    h = np.sqrt(2 * np.trapezoid(rest**2, t) / orbit.period) / abs(first)
    u = half_width / outer.amplitude
    assert h < 0.1
    assert abs(first) == pytest.approx(outer.amplitude, rel=h / (4 / np.pi * np.sqrt(1 - u**2) * u))
    # the frequency of that root moves 3.2 Hz per unit of K_eq/K at this speed (roots at K_eq/K = 0.15, 0.2)
    assert 1.0 / orbit.period == pytest.approx(outer.frequency_hz, abs=5.0 * h)
    # measured: describing function 0.7167 deg at 14.009 Hz; the orbit's first harmonic 0.7023 deg (2.0 %), its
    # half peak-to-peak 0.7305 deg, 13.996 Hz


def test_a_control_surface_needs_a_deck_and_known_keys(tmp_path):
    path = tmp_path / "case.toml"
    path.write_text('units = "SI"\n[[control_surface]]\nname = "flap"\n')
    with pytest.raises(FileFormatError, match="needs|add the \\[nastran\\]"):
        load_case(path)
    with pytest.raises(FileFormatError, match="not on a box edge"):
        load_case("bah-aileron", edit=lambda d: d["control_surface"][0].update(chord_fraction=0.3))
