"""``[[nonlinear]]`` entries of a ``[section]`` case: every type, combinations, and bad entries.

Each case is written as TOML, read with :func:`load_case` and checked against
something the reader does not compute: closed-form statics and dynamics at zero
airspeed, or the same model built by hand with the component API.

At zero airspeed (no ``[flight]``: the case compiles at speed 0) the Roger block
adds only the apparent mass of Theodorsen's noncirculatory terms, pi rho b^2 on
h, pi rho b^4 (1/8 + a^2) on alpha and -pi rho b^3 a between them; the
circulatory stiffness and damping scale with V and vanish. With a = x_alpha = 0
the section then splits into two single-coordinate oscillators whose motion is
known in closed form; with a, x_alpha != 0 the statics stay uncoupled (the
springs are diagonal), so a static deflection is the load over the spring.
"""

import json
import textwrap

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.cli import main
from aeroelastic.components import CoulombFriction, FreeplaySpring, PiecewiseLinearSpring, Preload, TypicalSection
from conftest import EPS

# The section of every case (SI); a, x_alpha and the damping ratios vary by test.
B, MU, R_ALPHA2, OMEGA_H, OMEGA_ALPHA, RHO = 0.5, 20.0, 0.25, 5.0, 10.0, 1.225
M = MU * np.pi * RHO * B**2                  # section mass per span, kg/m
I_ALPHA = M * R_ALPHA2 * B**2                # pitch inertia, kg m
K_H, K_ALPHA = M * OMEGA_H**2, I_ALPHA * OMEGA_ALPHA**2


def apparent(a):
    """(plunge, pitch) apparent mass of Theodorsen's noncirculatory terms."""
    return np.pi * RHO * B**2, np.pi * RHO * B**4 * (0.125 + a**2)


SECTION = """
name = "section-nonlinear"
units = "SI"

[section]
b = {b}
mu = {mu}
a = {a}
x_alpha = {x_alpha}
r_alpha2 = {r_alpha2}
omega_h = {omega_h}
omega_alpha = {omega_alpha}
rho = {rho}
zeta_h = {zeta}
zeta_alpha = {zeta}

[aero]
model = "jones"
"""


def write_case(tmp_path, nonlinear, *, a=0.0, x_alpha=0.0, zeta=0.0, name="case.toml"):
    """A section case with the ``[[nonlinear]]`` tables ``nonlinear`` (TOML text), loaded."""
    text = SECTION.format(b=B, mu=MU, a=a, x_alpha=x_alpha, r_alpha2=R_ALPHA2, omega_h=OMEGA_H,
                          omega_alpha=OMEGA_ALPHA, rho=RHO, zeta=zeta) + textwrap.dedent(nonlinear)
    path = tmp_path / name
    path.write_text(text)
    return load_case(path)


def element(case, name):
    return next(c for c in case.graph.components if c.name == name)


def at(sol, name, t):
    """``sol[name]`` at output time t (a t_eval point; the output also holds event times)."""
    i = int(np.argmin(np.abs(sol.t - t)))
    assert abs(sol.t[i] - t) < 1e-12  # the output holds the requested time itself (a selector, not a check)
    return sol[name][i]


def test_section_at_zero_speed_is_the_closed_form_structure(tmp_path):
    # The premise of the closed-form checks below: the structure and apparent mass
    # the case compiles to at V = 0 are the textbook ones, to round-off.
    case = write_case(tmp_path, "", a=-0.2, x_alpha=0.2)
    system = case.compile()
    assert system.condition.speed == 0.0
    m_h, m_alpha = apparent(-0.2)
    S = M * 0.2 * B + np.pi * RHO * B**3 * 0.2  # static moment plus the apparent coupling -pi rho b^3 a
    # the structural terms are the library's own products in its order (mu pi rho b^2, m r_alpha2 b^2, m
    # omega^2: the same roundings); the apparent ones pi rho b^2 (1, -a b, b^2 (1/8 + a^2)) take at most 6
    # roundings here and 8 there (A2 = 2 pi [...] times rho b^2 / 2; b = 0.5 makes b's powers exact), plus
    # one sum of positive terms each side: 16 half-ulps, 8 eps of each entry; a wrong apparent term (1/8 for
    # 1/8 + a^2, or a b for -a b) is off by 1 % or more. At V = 0 the air adds no stiffness: K is the
    # structure's, by the same products as here, exactly
    np.testing.assert_allclose(system.matrices.M, [[M + m_h, S], [S, I_ALPHA + m_alpha]], rtol=8 * EPS)
    np.testing.assert_array_equal(system.matrices.K, np.diag([K_H, K_ALPHA]))


# -- preload ----------------------------------------------------------------------------

@pytest.mark.parametrize("coordinate, force, stiffness", [("alpha", 2.0, K_ALPHA), ("h", -5.0, K_H)])
def test_preload_settles_at_its_static_deflection(tmp_path, coordinate, force, stiffness):
    # A constant load P on a damped, coupled section at rest settles where the spring
    # carries it: q = P / k on the loaded coordinate, 0 on the other.
    # Measured: 1.7e-10 (relative) on q, 7e-11 of it on the other; bound 1e-8.
    case = write_case(tmp_path, f"""
        [[nonlinear]]
        type = "preload"
        coordinate = "{coordinate}"
        force = {force}
        """, a=-0.2, x_alpha=0.2, zeta=0.2)
    load = element(case, f"{coordinate}_preload")
    assert isinstance(load, Preload) and load.force == force
    assert load.flange.quantity == ("displacement" if coordinate == "h" else "rotation")
    other = "h" if coordinate == "alpha" else "alpha"
    sol = case.simulate(t_end=25.0, rtol=1e-10)
    # The slowest mode decays as exp(-zeta omega t) ~ exp(-0.2 * 4.9 * 25) = 2e-11 of
    # the deflection by t_end; the rest is the integration tolerance (rtol 1e-10).
    static = force / stiffness
    assert sol[coordinate][-1] == pytest.approx(static, rel=1e-8)
    assert abs(sol[other][-1]) < 1e-8 * abs(static)
    # Started on the equilibrium, it stays there (measured: exactly; bound 1e-10).
    still = case.simulate(t_end=5.0, initial={coordinate: static}, rtol=1e-10)
    assert np.max(np.abs(still[coordinate] - static)) < 1e-10 * abs(static)


# -- piecewise linear ---------------------------------------------------------------------

PIECEWISE = f"""
[[nonlinear]]
type = "piecewise_linear"
coordinate = "alpha"
breakpoints_deg = [-0.5, 1.0]
slopes = [{2.0 * K_ALPHA}, {0.25 * K_ALPHA}, {3.0 * K_ALPHA}]
"""
B1, B2 = np.radians(-0.5), np.radians(1.0)
SLOPES = np.array([2.0, 0.25, 3.0]) * K_ALPHA


def piecewise_law(s):
    """The continuous law with f(0) = 0 through the breakpoints B1, B2, written out."""
    k0, k1, k2 = SLOPES
    return np.where(s < B1, k1 * B1 + k0 * (s - B1), np.where(s > B2, k1 * B2 + k2 * (s - B2), k1 * s))


def test_piecewise_linear_entry_has_the_stated_force_law(tmp_path):
    case = write_case(tmp_path, PIECEWISE)
    spring = case.extras["section"].springs["alpha"]
    assert isinstance(spring, PiecewiseLinearSpring) and spring.name == "section.alpha_piecewise_linear"
    # degrees read as radians by np.radians, as B1 and B2 are: the same one product each, exact
    np.testing.assert_array_equal(spring.breakpoints, [B1, B2])
    # at the breakpoints, between and beyond them; the law is linear, so exact to round-off: the library's
    # k_i s + c_i (its intercepts c_i = f(b) - k_i b) and the law's k1 b + k0 (s - b) are each 4 roundings
    # (two products, a difference, a sum) of terms no larger than k_max (|s| + max |b|), k_max = 3 K_ALPHA:
    # 8 half-ulps, 4 eps of that; a wrong slope or breakpoint is off by 1e-2 K_ALPHA or more. At s = 0 both
    # are 0 exactly (the middle segment's intercept is f(0) = 0)
    s = np.array([B1 - 0.01, B1, 0.5 * B1, 0.0, 0.5 * B2, B2, B2 + 0.01])
    assert np.all(np.abs(spring.force(s) - piecewise_law(s)) <= 4 * EPS * SLOPES.max() * (np.abs(s) + max(-B1, B2)))


def test_piecewise_linear_entry_matches_the_hand_built_section(tmp_path):
    # The case against the same section assembled with the component API: the reader
    # must ground flange_a, put flange_b on alpha and convert the degrees. Same model,
    # same solver: bit-identical matrices (measured), so CVODE takes the same steps and the histories
    # are the same numbers (measured: equal); 1e-12 is slack, far below the integration tolerance (1e-10)
    case = write_case(tmp_path, PIECEWISE, a=-0.2, x_alpha=0.2)
    graph = ae.SystemGraph("by-hand", units="SI")
    graph.add(TypicalSection("section", b=B, mu=MU, a=-0.2, x_alpha=0.2, r_alpha2=R_ALPHA2, omega_h=OMEGA_H,
                             omega_alpha=OMEGA_ALPHA, rho=RHO, aero="jones", springs={
                                 "alpha": PiecewiseLinearSpring("pl", breakpoints=[B1, B2], slopes=SLOPES,
                                                                quantity="rotation")}))
    t = np.linspace(0.0, 3.0, 601)
    initial = {"alpha": "3deg"}
    ours = case.simulate(t_end=3.0, initial=initial, t_eval=t, rtol=1e-10)
    theirs = graph.compile(speed=0.0, density=RHO).simulate(3.0, initial, t_eval=t, rtol=1e-10)
    assert ours.n_events == theirs.n_events > 10
    for name in ("h", "alpha"):
        np.testing.assert_allclose(ours[name], theirs[name], rtol=0, atol=1e-12)
    # Undamped at V = 0, the structural energy with the spring's potential is conserved
    # but for the numerical dissipation of CVODE's BDF: measured 1.4e-7 (relative) at
    # rtol 1e-10, 2.8e-6 at 1e-8, 1.9e-9 at 1e-12 (scipy's Radau: 2e-10). Bound 1e-6.
    system = case.compile()
    energy = [system.energy(y) for y in ours.y]
    assert np.ptp(energy) < 1e-6 * energy[0]


# -- friction -----------------------------------------------------------------------------

FRICTION = """
[[nonlinear]]
type = "friction"
coordinate = "h"
slip_force = {slip}
static_force = {static}
"""


def test_friction_stick_slip_follows_the_coulomb_oscillator(tmp_path):
    # Decoupled (a = x_alpha = 0) and undamped, plunge is a mass on a spring with
    # Coulomb friction F: each half cycle lasts pi/omega, omega = omega_h/sqrt(1 + 1/mu)
    # with the apparent mass, and ends 2F/k nearer the origin; it sticks at the first
    # stop where k |h| <= F_s. From h0 = 4.81 F/k: stops at -2.81 F/k (k|h| > F_s = 1.2 F,
    # it slips back) and at 0.81 F/k, where it stays.
    F = 1.0
    case = write_case(tmp_path, FRICTION.format(slip=F, static=1.2 * F))
    friction = element(case, "h_friction")
    assert isinstance(friction, CoulombFriction) and friction.static_force == 1.2 * F
    h0 = 4.81 * F / K_H
    sol = case.simulate(t_end=3.0, initial={"h": h0}, rtol=1e-10)
    half = np.pi * np.sqrt(1.0 + 1.0 / MU) / OMEGA_H
    stops = [e.t for e in sol.events if e.after == "stick"]
    # At rtol 1e-10 the stop times come out within 3e-10 (relative) and the stop
    # positions within 5e-8 (CVODE's BDF damps a little); bounds 1e-8 and 1e-6.
    np.testing.assert_allclose(stops, [half, 2 * half], rtol=1e-8)
    assert sol["h"][-1] == pytest.approx(h0 - 4 * F / K_H, rel=1e-6)
    assert np.min(sol["h"]) == pytest.approx(-(h0 - 2 * F / K_H), rel=1e-6)
    assert np.max(np.abs(sol["alpha"])) == 0.0


@pytest.mark.parametrize("spring_force, held", [(1.1, True), (1.3, False)])
def test_friction_breakaway_is_the_static_force(tmp_path, spring_force, held):
    # Released from rest where the spring pulls with k h0 between F_k = 1 and F_s = 1.2
    # the plunge never moves; above F_s it breaks away at once.
    case = write_case(tmp_path, FRICTION.format(slip=1.0, static=1.2))
    h0 = spring_force / K_H
    sol = case.simulate(t_end=1.0, initial={"h": h0}, rtol=1e-10)
    if held:
        assert sol.n_events == 0 and np.all(sol["h"] == h0) and np.all(sol["h_dot"] == 0.0)
    else:
        assert sol.events[0].t == 0.0 and sol.events[0].after == "slip_negative"
        assert sol["h"][-1] < h0


def test_large_friction_holds_plunge_while_pitch_oscillates(tmp_path):
    # Coupled section (a = -0.2, x_alpha = 0.2), undamped, pitch released from 2 deg.
    # A slip force far above the coupling load on h (~ S omega^2 alpha0 ~ 10 N/m here)
    # holds the plunge exactly; pitch alone is then an oscillator of inertia
    # I_alpha + pi rho b^4 (1/8 + a^2): alpha = alpha0 cos(omega t).
    case = write_case(tmp_path, FRICTION.format(slip=1e3, static=1e3), a=-0.2, x_alpha=0.2)
    alpha0 = np.radians(2.0)
    t = np.linspace(0.0, 2.0, 401)
    sol = case.simulate(t_end=2.0, initial={"alpha": alpha0}, t_eval=t, rtol=1e-10)
    assert sol.n_events == 0 and np.all(sol["h"] == 0.0)
    omega = np.sqrt(K_ALPHA / (I_ALPHA + apparent(-0.2)[1]))
    # 3 cycles at rtol 1e-10: measured 4.2e-8 of the amplitude (3e-10 at rtol 1e-12); bound 5e-7
    np.testing.assert_allclose(sol["alpha"], alpha0 * np.cos(omega * t), rtol=0, atol=5e-7 * alpha0)


# -- freeplay -----------------------------------------------------------------------------

def test_freeplay_entry_follows_the_closed_form_dead_band_oscillator(tmp_path):
    # Decoupled, undamped pitch with a dead band +-delta and the section's pitch spring
    # outside it (the default stiffness), released from rest at alpha0 > delta: it
    # reaches the edge after a quarter period pi/(2 omega), crosses the band at the
    # constant rate omega (alpha0 - delta) in 2 delta/(omega (alpha0 - delta)), and
    # swings to -alpha0. At rtol 1e-10 the event times come out within 1.1e-9 (relative)
    # and the turning point within 1e-10 of alpha0; bounds 1e-8.
    case = write_case(tmp_path, """
        [[nonlinear]]
        type = "freeplay"
        coordinate = "alpha"
        half_width_deg = 0.5
        """)
    spring = case.extras["section"].springs["alpha"]
    assert isinstance(spring, FreeplaySpring)
    # the case's stiffness is I omega^2, m = mu pi rho b^2 and I = m r_alpha2 b^2 by the same products in the
    # same order as K_ALPHA here; half_width_deg = 0.5 is read by np.radians: each the same IEEE operations,
    # exact
    assert spring.stiffness == K_ALPHA
    delta, alpha0 = np.radians(0.5), np.radians(2.0)
    assert spring.half_width == delta
    omega = np.sqrt(K_ALPHA / (I_ALPHA + apparent(0.0)[1]))
    quarter, cross = np.pi / (2 * omega), 2 * delta / (omega * (alpha0 - delta))
    turn = 2 * quarter + cross
    sol = case.simulate(t_end=1.0, initial={"alpha": alpha0}, t_eval=[turn, 2 * turn, 1.0], rtol=1e-10)
    expected = [quarter, quarter + cross, 3 * quarter + cross, 3 * quarter + 2 * cross]
    np.testing.assert_allclose(sol.event_times()[:4], expected, rtol=1e-8)
    assert at(sol, "alpha", turn) == pytest.approx(-alpha0, rel=1e-8)
    assert at(sol, "alpha", 2 * turn) == pytest.approx(alpha0, rel=1e-8)


def test_freeplay_entry_keys_reach_the_component(tmp_path):
    case = write_case(tmp_path, """
        [[nonlinear]]
        type = "freeplay"
        coordinate = "h"
        name = "stop"
        stiffness = 900.0
        half_width = 0.002
        offset = 0.001
        preload = 0.5
        law = "rate_switch"
        """)
    spring = case.extras["section"].springs["h"]
    assert spring.name == "section.stop"
    assert (spring.stiffness, spring.half_width, spring.offset, spring.preload, spring.law) == (
        900.0, 0.002, 0.001, 0.5, "rate_switch")
    assert spring.flange_b.quantity == "displacement"


# -- combinations -------------------------------------------------------------------------

PRELOADED = {
    # Dead band +-delta with P = 3: the spring engages at the edge, so the section
    # settles at alpha = delta + P/k_alpha.
    "freeplay": ("""
        [[nonlinear]]
        type = "freeplay"
        coordinate = "alpha"
        half_width = "0.5deg"
        """, 3.0, lambda P: np.radians(0.5) + P / K_ALPHA),
    # f(alpha) = P solved on the top segment: alpha = b2 + (P - f(b2)) / k2, with
    # P = 0.05 k beyond f(b2) = 0.25 k b2 = 0.0044 k, so the load lands beyond b2.
    "piecewise-linear": (PIECEWISE, 0.05 * K_ALPHA, lambda P: B2 + (P - piecewise_law(B2)) / SLOPES[2]),
}


@pytest.mark.parametrize("law", PRELOADED)
def test_a_preloaded_pitch_spring_settles_where_its_law_carries_the_load(tmp_path, law):
    # Coupled and damped (zeta 0.2): the decay by t_end is exp(-0.2 * 4.9 * 25) ~ 2e-11;
    # measured 6e-12 (freeplay) and 3e-12 (piecewise) relative, bound 1e-8.
    entries, P, expected = PRELOADED[law]
    case = write_case(tmp_path, entries + f"""
        [[nonlinear]]
        type = "preload"
        coordinate = "alpha"
        force = {P}
        """, a=-0.2, x_alpha=0.2, zeta=0.2)
    sol = case.simulate(t_end=25.0, rtol=1e-10)
    assert sol.n_events >= 1
    assert sol["alpha"][-1] == pytest.approx(expected(P), rel=1e-8)
    assert abs(sol["h"][-1]) < 1e-9


def test_pitch_freeplay_with_plunge_friction_loses_what_friction_dissipates(tmp_path):
    # Coupled, undamped, at V = 0: the only loss is friction on h, so the energy (kinetic,
    # h spring, freeplay potential) falls by F_k times the path length of h. The path
    # length is summed over the output (4001 samples plus the event times); each slip
    # phase has one sign of h' and the stops are output points, so the sum is exact
    # but for the integration error. Measured 1.5e-9 (relative) at rtol 1e-11; bound 1e-7.
    F = 2.0
    case = write_case(tmp_path, f"""
        [[nonlinear]]
        type = "freeplay"
        coordinate = "alpha"
        half_width_deg = 0.5

        [[nonlinear]]
        type = "friction"
        coordinate = "h"
        slip_force = {F}
        """, a=-0.2, x_alpha=0.2)
    system = case.compile()
    sol = system.simulate(4.0, {"alpha": "3deg", "h": 0.02}, n_output=4001, rtol=1e-11)
    components = {e.component for e in sol.events}
    assert components == {"section.alpha_freeplay", "h_friction"}
    energy = np.array([system.energy(y) for y in sol.y])
    path = np.sum(np.abs(np.diff(sol["h"])))
    lost = energy[0] - energy[-1]
    assert lost > 0.5 * energy[0]  # friction does matter here
    assert lost == pytest.approx(F * path, rel=1e-7)
    assert np.all(np.diff(energy) <= 1e-9 * energy[0])  # never gains energy (measured rise: 2e-11)


def test_all_four_types_on_two_coordinates_balance_energy(tmp_path):
    # A piecewise-linear plunge spring, pitch freeplay, friction on both coordinates and
    # a plunge preload, coupled and undamped at V = 0: with the preload's potential -P h,
    # the energy falls by the two friction forces times the path lengths of h and alpha
    # (each friction takes a fair share: both are checked to matter). Measured 1.7e-9
    # (relative) at rtol 1e-11; bound 1e-7, as above.
    F_h, F_alpha, P = 2.0, 0.05, 3.0
    case = write_case(tmp_path, f"""
        [[nonlinear]]
        type = "piecewise_linear"
        coordinate = "h"
        breakpoints = [-0.005, 0.01]
        slopes = [{2 * K_H}, {K_H}, {4 * K_H}]

        [[nonlinear]]
        type = "freeplay"
        coordinate = "alpha"
        half_width_deg = 0.5

        [[nonlinear]]
        type = "friction"
        coordinate = "h"
        slip_force = {F_h}

        [[nonlinear]]
        type = "friction"
        coordinate = "alpha"
        slip_force = {F_alpha}

        [[nonlinear]]
        type = "preload"
        coordinate = "h"
        force = {P}
        """, a=-0.2, x_alpha=0.2)
    system = case.compile()
    np.testing.assert_array_equal(system.matrices.K, 0.0)  # both linear springs replaced
    sol = system.simulate(4.0, {"alpha": "3deg", "h": 0.02}, n_output=4001, rtol=1e-11)
    assert {e.component for e in sol.events} == {"section.h_piecewise_linear", "section.alpha_freeplay",
                                                 "h_friction", "alpha_friction"}
    energy = np.array([system.energy(y) for y in sol.y]) - P * sol["h"]
    by_h = F_h * np.sum(np.abs(np.diff(sol["h"])))
    by_alpha = F_alpha * np.sum(np.abs(np.diff(sol["alpha"])))
    assert min(by_h, by_alpha) > 0.05 * (by_h + by_alpha)
    assert energy[0] - energy[-1] == pytest.approx(by_h + by_alpha, rel=1e-7)


def test_audit_case_with_three_entries_runs_from_the_command_line(tmp_path, capsys):
    # The audit's reproducer: Fung's bridge with pitch freeplay, plunge friction and a
    # pitch preload (it raised AttributeError: 'Preload' object has no attribute 'flange_a').
    from importlib import resources

    text = (resources.files("aeroelastic.cases") / "fung-bridge-freeplay.toml").read_text()
    text = text.replace("[flutter]", textwrap.dedent("""
        [[nonlinear]]
        type = "friction"
        coordinate = "h"
        slip_force = 0.5

        [[nonlinear]]
        type = "preload"
        coordinate = "alpha"
        force = 10.0

        [flutter]"""))
    path = tmp_path / "combo.toml"
    path.write_text(text)
    case = load_case(path)
    system = case.compile()
    # the preload sits on pitch alone, the friction between ground and plunge
    ports = system.port_indices("alpha_preload")
    assert len(ports) == 1 and system.coordinates[ports[0]] == "section.structure.alpha"
    ports = system.port_indices("h_friction")
    assert [system.coordinates[i] if i < system.n_coordinates else "ground" for i in ports] == [
        "ground", "section.structure.h"]
    code = main(["simulate", str(path), "--json", "--t-end", "60"])
    report = json.loads(capsys.readouterr().out)
    # 175 ft/s is above flutter (162.8 ft/s): the run switches, grows and stops at the default bound
    assert code == 0 and report["n_events"] > 0
    assert report["outcome"] == "divergent" and report["exceeded"]["state"] == "section.structure.alpha"


# -- bad entries ----------------------------------------------------------------------------

BAD = [
    ('type = "backlash"\ncoordinate = "alpha"', r"#1: unknown type 'backlash': use one of freeplay"),
    ('coordinate = "alpha"\nforce = 1.0', r"#1 has no type"),
    ('type = "preload"\ncoordinate = "theta"\nforce = 1.0', r"#1 \(preload\): unknown coordinate 'theta'"),
    ('type = "friction"\ncoordinate = "beta"\nslip_force = 1.0', r"unknown coordinate 'beta'.*needs a flap"),
    ('type = "preload"\nforce = 1.0', r"#1 \(preload\) has no coordinate"),
    ('type = "preload"\ncoordinate = "alpha"', r"#1 \(preload on alpha\) is missing force"),
    ('type = "freeplay"\ncoordinate = "alpha"', r"#1 \(freeplay on alpha\) is missing half_width"),
    ('type = "piecewise_linear"\ncoordinate = "h"\nbreakpoints = [0.0]', r"is missing slopes"),
    ('type = "friction"\ncoordinate = "h"', r"#1 \(friction on h\) is missing slip_force"),
    ('type = "freeplay"\ncoordinate = "alpha"\nhalf_width = -0.01',
     r"#1 \(freeplay on alpha\): alpha_freeplay.half_width must be positive, got -0.01"),
    ('type = "freeplay"\ncoordinate = "alpha"\nhalf_width_deg = -0.5', r"#1 \(freeplay on alpha\):.*half_width"),
    ('type = "preload"\ncoordinate = "alpha"\npreload = 1.0',
     r"#1 \(preload on alpha\): unknown key 'preload'; accepted: type, coordinate, name, force"),
    ('type = "friction"\ncoordinate = "h"\nslip_force = 2.0\nstatic_force = 1.0',
     r"#1 \(friction on h\):.*stiction cannot be weaker"),
    ('type = "piecewise_linear"\ncoordinate = "h"\nbreakpoints = [0.0]\nslopes = [1.0]',
     r"#1 \(piecewise_linear on h\):.*slopes needs 2 values"),
    ('type = "freeplay"\ncoordinate = "h"\nhalf_width_deg = 0.5', r"half_width_deg: h is a displacement"),
    ('type = "freeplay"\ncoordinate = "h"\nhalf_width = "0.5deg"', r"#1 \(freeplay on h\) half_width: unit 'deg'"),
]
BAD_IDS = ["unknown-type", "no-type", "unknown-coordinate", "beta-without-flap", "no-coordinate",
           "preload-missing-force", "freeplay-missing-half-width", "piecewise-missing-slopes",
           "friction-missing-slip-force", "negative-half-width", "negative-half-width-deg", "preload-unknown-key",
           "static-below-slip", "slopes-count", "degrees-on-plunge", "degree-string-on-plunge"]


@pytest.mark.parametrize("entry, message", BAD, ids=BAD_IDS)
def test_bad_entry_is_a_parameter_error_naming_it(tmp_path, entry, message):
    with pytest.raises(ae.ParameterError, match=message) as info:
        write_case(tmp_path, "[[nonlinear]]\n" + entry + "\n")
    assert "[[nonlinear]] #1" in str(info.value)
    assert isinstance(info.value, ae.FileFormatError)  # a case-file error too, as before


def test_conflicting_entries_name_the_later_one(tmp_path):
    two = """
        [[nonlinear]]
        type = "freeplay"
        coordinate = "alpha"
        half_width = 0.01

        [[nonlinear]]
        type = "piecewise_linear"
        coordinate = "alpha"
        breakpoints = [0.0]
        slopes = [1.0, 2.0]
        """
    with pytest.raises(ae.ParameterError, match=r"#2 \(piecewise_linear on alpha\): alpha already has a "
                                                r"nonlinear spring \(alpha_freeplay\)"):
        write_case(tmp_path, two)
    same_name = """
        [[nonlinear]]
        type = "preload"
        coordinate = "alpha"
        force = 1.0

        [[nonlinear]]
        type = "preload"
        coordinate = "alpha"
        force = 2.0
        """
    with pytest.raises(ae.ParameterError, match=r"#2 \(preload on alpha\): name 'alpha_preload' is already "
                                                r"used by \[\[nonlinear\]\] #1"):
        write_case(tmp_path, same_name)
    two_frictions = """
        [[nonlinear]]
        type = "friction"
        coordinate = "h"
        slip_force = 1.0

        [[nonlinear]]
        type = "friction"
        coordinate = "h"
        name = "more"
        slip_force = 2.0
        """
    # two stick constraints on one rate would be singular: refused, with the remedy
    with pytest.raises(ae.ParameterError, match=r"#2 \(friction on h\): h already has a friction element "
                                                r"\(h_friction\).*summed slip_force"):
        write_case(tmp_path, two_frictions)


def test_single_bracket_table_is_refused(tmp_path):
    with pytest.raises(ae.ParameterError, match=r"\[\[nonlinear\]\] table \(double brackets\)"):
        write_case(tmp_path, '[nonlinear]\ntype = "preload"\ncoordinate = "alpha"\nforce = 1.0\n')
