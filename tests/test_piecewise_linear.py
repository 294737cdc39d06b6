"""PiecewiseLinearSpring: continuity, energy, and freeplay as a special case."""

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.components import FreeplaySpring, Mass, PiecewiseLinearSpring
from conftest import EPS


def oscillator(element, m=2.0):
    g = ae.SystemGraph("pwl")
    mass = g.add(Mass("m", mass=m))
    g.add(element)
    g.connect(element.flange_a, g.ground)
    g.connect(element.flange_b, mass.flange)
    return g.compile()


def test_force_is_continuous_and_has_the_given_slopes():
    s = PiecewiseLinearSpring("s", breakpoints=[-0.1, 0.05, 0.2], slopes=[50.0, 10.0, 20.0, 80.0],
                              force_at_zero=0.3)
    assert s.force(0.0) == pytest.approx(0.3)
    for b in s.breakpoints:
        assert s.force(b - 1e-12) == pytest.approx(s.force(b + 1e-12), abs=1e-9)
    # difference quotients of a linear law k x + c inside one segment: each f rounds its product and sum
    # (half an ulp of |k x| and of |f|; the same c in both), the differences and the quotient one each, so
    # the slope is right to (|k x_1| + |f_1| + |k x_2| + |f_2|) / |df| + 3 half-ulps (a wrong slope is off
    # by 10 or more)
    for i, (lo, hi) in enumerate([(-1, -0.1), (-0.1, 0.05), (0.05, 0.2), (0.2, 1)]):
        x = np.linspace(lo, hi, 5)[1:-1]
        f, k = s.force(x), s.slopes[i]
        terms = np.abs(k * x) + np.abs(f)
        rtol = 0.5 * EPS * ((terms[1:] + terms[:-1]) / np.abs(np.diff(f)) + 3)
        assert np.all(np.abs(np.diff(f) / np.diff(x) - k) <= rtol * abs(k))


@pytest.mark.parametrize("solver", ["cvode", "scipy"])
def test_freeplay_is_the_slopes_k_0_k_case(solver):
    k, d = 800.0, 0.01
    pwl = oscillator(PiecewiseLinearSpring("s", breakpoints=[-d, d], slopes=[k, 0.0, k]))
    fp = oscillator(FreeplaySpring("s", stiffness=k, half_width=d))
    kw = dict(rtol=1e-11, atol=1e-15, solver=solver)
    t_pwl = pwl.simulate(0.8, {"m.flange": 0.05}, **kw).event_times()
    t_fp = fp.simulate(0.8, {"m.flange": 0.05}, **kw).event_times()
    assert len(t_pwl) >= 8
    np.testing.assert_allclose(t_pwl, t_fp, rtol=1e-9)  # two models of one law, same switches


def test_bilinear_hardening_conserves_energy():
    system = oscillator(PiecewiseLinearSpring("s", breakpoints=[-0.02, 0.02], slopes=[900.0, 100.0, 900.0]))
    sol = system.simulate(3.0, {"m.flange": 0.06}, rtol=1e-10, atol=1e-14)
    e = np.array([system.energy(y) for y in sol.y])
    assert sol.n_events > 10
    assert np.abs(e / e[0] - 1).max() < len(sol.t) * 1e-10  # per-step error x steps


def test_segment_is_a_mode_with_located_breakpoints():
    system = oscillator(PiecewiseLinearSpring("s", breakpoints=[-0.02, 0.02], slopes=[900.0, 100.0, 900.0]))
    sol = system.simulate(1.0, {"m.flange": 0.06}, rtol=1e-10, atol=1e-14)
    x = sol["m.flange"]
    for e in sol.events:
        i = int(np.flatnonzero(sol.t == e.t)[0])
        assert abs(abs(x[i]) - 0.02) < 1e-10
        assert {e.before, e.after} <= {"segment0", "segment1", "segment2"}


@pytest.mark.parametrize("kw, message", [
    (dict(breakpoints=[0.1, 0.0], slopes=[1, 2, 3]), "must increase strictly"),
    (dict(breakpoints=[0.1], slopes=[1, 2, 3]), "needs 2 values"),
    (dict(breakpoints=[0.1], slopes=[1, -2]), "must be non-negative"),
    (dict(breakpoints=[], slopes=[1]), "at least one breakpoint"),
])
def test_bad_laws(kw, message):
    with pytest.raises(ae.ParameterError, match=message):
        PiecewiseLinearSpring("s", **kw)
