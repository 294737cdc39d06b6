"""FreeplaySpring: the undamped dead-band oscillator, whose switching times are analytic.

A mass m released at rest with excursion X beyond the band edge delta moves
harmonically outside the band (omega = sqrt(k/m)) and at constant speed omega X
inside it, so the edges are crossed at

    t1 = pi/(2 omega), t2 = t1 + 2 delta/(omega X), t3 = t2 + pi/omega, ...

and the period is T = 2 pi/omega + 4 delta/(omega X).
"""

import numpy as np
import pytest

from conftest import EPS, eig_atol

import aeroelastic as ae
from aeroelastic.components import FreeplaySpring, LinearDamper, ModalStructure
from aeroelastic.solvers.propagate import POINTS_PER_CYCLE

M, K, DELTA, X = 2.0, 800.0, 0.01, 0.04
OMEGA = np.sqrt(K / M)


def gap_oscillator(damping=0.0, **freeplay):
    g = ae.SystemGraph("gap")
    body = g.add(ModalStructure("body", coordinates=["x"], mass=[[M]], stiffness=[[0.0]]))
    gap = g.add(FreeplaySpring("stop", stiffness=K, half_width=DELTA, **freeplay))
    g.connect(gap.flange_a, body.port["x"])
    g.connect(gap.flange_b, g.ground)
    if damping:
        d = g.add(LinearDamper("d", damping=damping))
        g.connect(d.flange_a, body.port["x"])
        g.connect(d.flange_b, g.ground)
    return g.compile()


def analytic_switch_times(n):
    dwell_in, dwell_out = 2 * DELTA / (OMEGA * X), np.pi / OMEGA
    steps = np.tile([dwell_in, dwell_out], n)[: n - 1]
    return np.pi / (2 * OMEGA) + np.concatenate(([0.0], np.cumsum(steps)))


@pytest.mark.parametrize("solver", ["cvode", "scipy"])
def test_switching_times_and_period_to_1e_8(solver):
    system = gap_oscillator()
    sol = system.simulate(3.0, {"body.x": DELTA + X}, solver=solver, rtol=1e-11, atol=1e-15)
    times = sol.event_times()
    exact = analytic_switch_times(len(times))
    assert len(times) == 33  # 3 s at T = 0.364 s, four edge crossings per period
    # 1e-8 relative is the requirement; tolerances 1e-11 leave a margin of ~10-100
    np.testing.assert_allclose(times, exact, rtol=1e-8)
    periods = (len(times) - 1) // 4
    T = 2 * np.pi / OMEGA + 4 * DELTA / (OMEGA * X)
    assert abs((times[4 * periods] - times[0]) / periods / T - 1) < 1e-8
    assert [e.after for e in sol.events[:4]] == ["inside", "above", "inside", "below"]


def test_events_keep_coming_after_the_first_restart():
    # scikit-sundae 1.2 keeps event counters per solver object: a solver reused
    # after a terminal event must still stop at every later switch.
    sol = gap_oscillator().simulate(10.0, {"body.x": DELTA + X}, rtol=1e-9)
    times = sol.event_times()
    np.testing.assert_allclose(times, analytic_switch_times(len(times)), rtol=1e-6)
    assert len(times) > 100


@pytest.mark.parametrize("solver", ["cvode", "scipy"])
def test_energy_is_conserved_without_damping(solver):
    system = gap_oscillator()
    sol = system.simulate(2.0, {"body.x": DELTA + X}, solver=solver, rtol=1e-10, atol=1e-14)
    e0 = 0.5 * K * X**2
    energy = np.array([system.energy(y) for y in sol.y])
    # each step may err by about rtol, and the errors of a multistep method add
    # up: the drift is bounded by (number of steps) x rtol
    assert np.abs(energy / e0 - 1).max() < len(sol.t) * 1e-10


def test_energy_decays_with_damping():
    system = gap_oscillator(damping=2.0)
    sol = system.simulate(2.0, {"body.x": DELTA + X}, rtol=1e-10, atol=1e-14)
    energy = np.array([system.energy(y) for y in sol.y])
    # dissipation never adds energy: but for the integration's local error, below rtol of the state a step, so
    # 2 rtol of the energy where a step dissipates nothing (measured: it never rises); a damper of the wrong
    # sign would add c v^2 h, some 1e-3 of it a step
    assert np.all(np.diff(energy) <= 2 * 1e-10 * energy[0])
    assert energy[-1] < 0.5 * energy[0]


def test_force_law_zero_inside_and_continuous_at_edges():
    fp = FreeplaySpring("f", stiffness=K, half_width=DELTA, offset=0.003)
    lo, hi = fp.edges
    inside = np.linspace(lo, hi, 101)
    assert np.all(fp.force(inside) == 0.0)
    eps = 1e-12
    assert abs(fp.force(hi + eps)) < 2 * K * eps and abs(fp.force(lo - eps)) < 2 * K * eps
    np.testing.assert_allclose(fp.force(hi + 0.02), K * 0.02)
    np.testing.assert_allclose(fp.force(lo - 0.02), -K * 0.02)
    # the per-mode linear laws agree with the static law on both sides of each edge
    for mode, s in ((2, hi + 0.01), (0, lo - 0.01), (2, hi), (0, lo)):
        c = fp.mode_contribution(mode, None)
        flow_b = c.K[1] @ np.array([0.0, s]) + c.f0[1]
        # K s + f0 (f0 = -K edge) against K (s - edge): two roundings of each term on either side
        np.testing.assert_allclose(flow_b, fp.force(s), rtol=0, atol=4 * EPS * K * (abs(s) + max(-lo, hi)))


def test_offset_band_centres_the_motion():
    c = 0.005
    system = gap_oscillator(offset=c)
    # s = -x here, so the band on x is centred at -c
    t = np.linspace(0, 1, 101)
    sol = system.simulate(1.0, {"body.x": -c + DELTA + X}, rtol=1e-10, atol=1e-14, t_eval=t)
    centred = gap_oscillator().simulate(1.0, {"body.x": DELTA + X}, rtol=1e-10, atol=1e-14, t_eval=t)
    np.testing.assert_allclose(sol["body.x"], centred["body.x"] - c, atol=1e-8)
    assert system.bands() == {"body.x": (-c - DELTA, -c + DELTA)}


def test_preload_conserves_its_potential_energy():
    system = gap_oscillator(preload=2.0)
    sol = system.simulate(1.0, {"body.x": DELTA + X}, rtol=1e-10, atol=1e-14)
    energy = np.array([system.energy(y) for y in sol.y])
    assert np.abs(energy / energy[0] - 1).max() < len(sol.t) * 1e-10  # as without preload
    assert sol.n_events > 4


@pytest.mark.parametrize("width", [0.0, -0.01, float("nan")])
def test_band_must_be_positive(width):
    with pytest.raises(ae.ParameterError, match="stop.half_width must be"):
        FreeplaySpring("stop", stiffness=K, half_width=width)


def test_inside_the_band_the_mass_coasts():
    sol = gap_oscillator().simulate(0.5, {"body.x": 0.0, "body.x_dot": 0.001}, rtol=1e-10, n_output=11)
    t_edge = DELTA / 0.001
    assert sol.t[-1] < t_edge and sol.n_events == 0
    # no force acts: the integrators reproduce a linear motion exactly, but for the rounding of their sums over
    # the steps (a few eps of |x| <= 5e-4 m each, measured 7e-19 m); 1e-12 m is far above it
    np.testing.assert_allclose(sol["body.x"], 0.001 * sol.t, atol=1e-12)


def test_rate_switch_law_period():
    # outside the band the full spring k s acts, inside none: released at rest from X0,
    # T = 4 acos(d/X0)/w + 4 d/(w sqrt(X0^2 - d^2))
    system = gap_oscillator(law="rate_switch")
    x0 = DELTA + X
    sol = system.simulate(2.0, {"body.x": x0}, rtol=1e-11, atol=1e-15)
    times = sol.event_times()
    T = 4 * np.arccos(DELTA / x0) / OMEGA + 4 * DELTA / (OMEGA * np.sqrt(x0**2 - DELTA**2))
    assert abs((times[4] - times[0]) / T - 1) < 1e-8
    fp = FreeplaySpring("f", stiffness=K, half_width=DELTA, law="rate_switch")
    assert fp.force(DELTA * 1.5) == pytest.approx(K * DELTA * 1.5)
    assert fp.force(DELTA * 0.5) == 0.0
    energy = np.array([system.energy(y) for y in sol.y])
    assert np.abs(energy / energy[0] - 1).max() < len(sol.t) * 1e-10


def test_unknown_law_is_named():
    with pytest.raises(ae.ParameterError, match="stop.law = 'hysteresis'"):
        FreeplaySpring("stop", stiffness=K, half_width=DELTA, law="hysteresis")


@pytest.mark.parametrize("solver", ["cvode", "scipy", "exact"])
def test_starting_at_rest_exactly_on_a_band_edge(solver):
    # released at rest on the edge with a spring pulling it out of the band (a
    # linear spring beside the stop), the stop must engage at once: without the
    # look-ahead the root finder never sees a guard that starts at zero
    from aeroelastic.components import LinearSpring

    g = ae.SystemGraph("edge")
    body = g.add(ModalStructure("body", coordinates=["x"], mass=[[M]], stiffness=[[0.0]]))
    gap = g.add(FreeplaySpring("stop", stiffness=K, half_width=DELTA))
    pull = g.add(LinearSpring("pull", stiffness=10.0, unstretched=0.05))
    for e in (gap, pull):
        g.connect(e.flange_a, g.ground)
        g.connect(e.flange_b, body.port["x"])
    sol = g.compile().simulate(0.5, {"body.x": DELTA}, solver=solver, rtol=1e-10, atol=1e-14)
    # with the stop engaged, equilibrium is x* = (K delta + 10 * 0.05)/(K + 10): the motion stays near it
    x_eq = (K * DELTA + 10.0 * 0.05) / (K + 10.0)
    assert sol.events and sol.events[0].after == "above"
    assert sol["body.x"].max() < 2 * x_eq


@pytest.mark.parametrize("solver", ["cvode", "scipy", "exact"])
def test_starting_at_rest_on_the_edge_of_a_stiff_aeroelastic_system(solver):
    # The Fung section at 120 ft/s (below its linear flutter speed, 162.8 ft/s)
    # released at rest on the edge of a +-1 deg pitch band: the aerodynamic
    # moment pushes it out of the band, so the spring engages at t = 0 and the
    # motion stays bounded. Its acceleration moves alpha by less than round-off
    # over the short look-ahead, so the direction must come from the longer one;
    # before, CVODE stayed in the band and diverged past 40 deg.
    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.transient.nonlinear_flutter import set_band

    band = np.radians(1.0)
    case = load_case("fung-bridge-freeplay", edit=lambda data: set_band(data, "alpha", band))
    system = case.compile().at(speed=120.0)
    sol = system.simulate(20.0, {"alpha": band}, solver=solver, limits={"alpha": "10deg"})
    assert sol.status == "completed"
    assert (sol.events[0].t, sol.events[0].after) == (0.0, "above")
    assert np.abs(sol["section.structure.alpha"]).max() < 3 * band


def test_rhs_and_linearization_of_the_mode_the_state_is_in():
    # the stop's relative coordinate is s = -x here (flange_a on the body), so
    # its "above" and "below" are x < -delta and x > delta: the rates must
    # still be x'' = -k (x -+ delta)/m outside and 0 inside, exactly
    # (the library's -K/M x plus K delta / M, the test's K (x -+ delta) / M: M = 2 makes the quotients exact,
    # leaving the products, the sum and the difference, at most 6 half-ulps of K |x| / M, 3 eps of it; inside
    # the band the row and the offset are zero, exactly; the slope -K/M = -400 is exact on both sides)
    system = gap_oscillator()
    for x, force in [(0.05, K * (0.05 - DELTA)), (-0.05, K * (-0.05 + DELTA)), (0.004, 0.0)]:
        assert system.rhs(0.0, np.array([x, 0.3]))[1] == pytest.approx(-force / M, rel=0, abs=3 * EPS * K * abs(x) / M)
        np.testing.assert_array_equal(system.jacobian(0.0, np.array([x, 0.3])),
                                      [[0.0, 1.0], [-K / M if force else 0.0, 0.0]])
    # per mode: engaged, the eigenvalues are +-i omega; in the band a free mass (0, 0)
    engaged = system.eigenvalues(system.mode_key({"stop": "above"}))
    # to the Bauer-Fike bound of the engaged mode's matrix (conftest.eig_atol)
    np.testing.assert_allclose(engaged, [-1j * OMEGA, 1j * OMEGA], rtol=0,
                               atol=eig_atol(system.linearize({"stop": "above"})))
    np.testing.assert_allclose(system.linearize({"stop": "inside"}), [[0.0, 1.0], [0.0, 0.0]], atol=0)
    np.testing.assert_allclose(system.linearize(state=[0.004, 0.0]), [[0.0, 1.0], [0.0, 0.0]], atol=0)


def test_the_exact_propagator_conserves_energy_to_round_off():
    # each mode is propagated by its matrix exponential and the switches are located by root finding to
    # 4 eps: energy is kept to round-off over the 22 switches of 2 s. Each of the 2 s x 40 w / 2 pi = 255
    # steps rounds the state by gamma_2, eps of it, so the energy by 2 eps; the errors add (none grows):
    # 2 eps (steps + switches) = 1.2e-13 (measured 4e-15)
    system = gap_oscillator()
    sol = system.simulate(2.0, {"body.x": DELTA + X}, solver="exact")
    energy = np.array([system.energy(y) for y in sol.y])
    assert sol.n_events > 20
    bound = 2 * EPS * (2.0 * POINTS_PER_CYCLE * OMEGA / (2 * np.pi) + sol.n_events)
    assert np.abs(energy / (0.5 * K * X**2) - 1).max() <= bound
