"""The exact (matrix-exponential) back end against closed forms and the integrators."""

import numpy as np
import pytest

from conftest import EPS

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import ExternalForce, Mass
from aeroelastic.solvers.propagate import POINTS_PER_CYCLE


def freeplay_switch_times(t_end, X, w=20.0, d=0.01):
    """The freeplay oscillator's switch times to t_end (stop w = 20 rad/s, band +-d m) released at rest at
    d + X: the edge at pi/(2w), then alternately 2 d/(w X) across the band and pi/w around the outside; and
    the round-off bound of the exact propagator's against them. Each closed-form time is three products and
    sums (4 eps of t_end). The propagator takes t_end 40 w / 2 pi steps (40 a cycle), and each rounds its
    clock, a running sum of the steps, by eps/2 of t <= t_end, and its state by gamma_2 of |x| <= d + X,
    which moves a crossing by that over its rate w X; both add up over the steps (the oscillator is
    conservative: no error grows), with a factor 2.
    """
    k = np.arange(int(t_end / min(2 * d / (w * X), np.pi / w)) + 2)
    times = np.pi / (2 * w) + (k + 1) // 2 * (2 * d / (w * X)) + k // 2 * (np.pi / w)
    steps = t_end * POINTS_PER_CYCLE * w / (2 * np.pi)
    return times[times <= t_end], 4 * EPS * t_end + steps * EPS * (t_end + 2 * (d + X) / (w * X))


def test_freeplay_switching_times_to_rounding():
    system = load_case("freeplay-oscillator").compile()
    sol = system.simulate(20.0, {"body.x": 0.05}, solver="exact")
    # 220 switches over 20 s: only the rounding of the clock and of the state remain
    times, bound = freeplay_switch_times(20.0, 0.04)
    np.testing.assert_allclose(sol.event_times(), times, rtol=0, atol=bound)


def test_agrees_with_cvode_on_the_freeplay_bridge():
    case = load_case("fung-bridge-freeplay")
    system = case.compile().at(speed=160.0)
    t = np.linspace(0.0, 300.0, 301)
    exact = system.simulate(300.0, case.initial, solver="exact", t_eval=t)
    cvode = system.simulate(300.0, case.initial, rtol=1e-11, atol=1e-15, t_eval=t)
    alpha = exact["alpha"]
    # CVODE at rtol 1e-11 over 300 s: its global error, not the exact solver's, sets the 1e-6
    assert np.abs(cvode["alpha"][:len(alpha)] - alpha).max() < 1e-6 * np.abs(alpha).max()
    assert [e.after for e in exact.events] == [e.after for e in cvode.events]


def test_friction_sticks_exactly():
    from aeroelastic.components import CoulombFriction, LinearSpring

    g = ae.SystemGraph("dry")
    m = g.add(Mass("m", mass=1.0))
    k = g.add(LinearSpring("k", stiffness=100.0))
    f = g.add(CoulombFriction("f", slip_force=1.0))
    for e in (k, f):
        g.connect(e.flange_a, g.ground)
        g.connect(e.flange_b, m.flange)
    sol = g.compile().simulate(3.0, {"m.flange": 0.1}, solver="exact")
    ends = [e.t for e in sol.events if e.after == "stick"]
    # each end of a half cycle (v = 0) located on the propagator's clock and state: t / h steps (h the
    # default step, 40 a cycle or span / 200), each rounding the clock by eps/2 of t and the speed by gamma_2
    # of |v| <= 1 m/s, which moves the instant by that over the deceleration (>= F/m = 1 m/s^2): up to 4e-14 s
    # at the fifth (measured 3e-15 s); the root's own stop, 2 eps of the step, and k pi / 10 here add 2 eps t.
    # A switch at the wrong instant is off by a step's fraction
    t_ref = np.arange(1, 6) * np.pi / 10.0
    h = min(3.0 / 200.0, 2 * np.pi / (POINTS_PER_CYCLE * 10.0))
    assert np.all(np.abs(np.array(ends) - t_ref) <= t_ref / h * (t_ref + 2 * 1.0 / 1.0) * EPS / 2 + 2 * EPS * t_ref)


def test_time_dependent_loads_are_refused():
    g = ae.SystemGraph("forced")
    m = g.add(Mass("m", mass=1.0))
    f = g.add(ExternalForce("F", force=np.sin))
    g.connect(f.flange, m.flange)
    with pytest.raises(ae.ParameterError, match="the exact solver needs a stepwise-linear system"):
        g.compile().simulate(1.0, solver="exact")
