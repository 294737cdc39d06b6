"""The initial state of the aerodynamic lag states: an impulsive start builds up the
lift as Wagner's function, a developed wake gives the steady lift at once.

cases.md section 1: R.T. Jones's approximation of Wagner's function,
phi(s) = 1 - 0.165 exp(-0.0455 s) - 0.335 exp(-0.3 s), s = V t / b, phi(0) = 1/2.

Zero lag states ("impulsive") mean the initial displacement is a step taken at t = 0 in
the stream flowing past the section at rest at zero displacement. A pitch step about the
elastic axis a changes the three-quarter-chord downwash w = V alpha + b (1/2 - a) alpha'
by a step V alpha0 and an impulse b (1/2 - a) alpha0 delta(t), so the circulatory lift,
Wagner's indicial response to w, is L_c / (q 2 pi 2b alpha0) = phi(s) + (1/2 - a) phi'(s)
for t > 0; about the three-quarter chord (a = 1/2) it is Wagner's phi(s) itself, the lift
of an impulsively started plate at angle alpha0.
"""

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import Mass, PrescribedMotion, TypicalSection
from conftest import EPS, solve_rtol

FUNG = dict(b=30.0, mu=40.0, a=0.0, x_alpha=0.0, r_alpha2=0.6222, omega_h=0.88034084,
            omega_alpha=1.55241747, rho=0.002378)
V, ALPHA0 = 150.0, 0.01  # ft/s, rad


def held_section(aero="jones", a=0.0):
    """Fung's section held at alpha = ALPHA0 from t = 0 on (a step in pitch), in plunge
    by a support 1e12 times its mass (h moves by ~1e-12 of the lift's scale: a graph needs
    a free coordinate, and the plunge is the one left free)."""
    g = ae.SystemGraph("held", units="US")
    section = g.add(TypicalSection("section", aero=aero, **{**FUNG, "a": a}))
    hold = g.add(PrescribedMotion("hold", position=f"{ALPHA0!r}", quantity="rotation"))
    support = g.add(Mass("support", mass=1e12 * FUNG["mu"] * np.pi * FUNG["rho"] * FUNG["b"] ** 2))
    g.connect(support.flange, section.port["h"])
    g.connect(hold.flange, section.port["alpha"])
    return section, g.compile(speed=V, density=FUNG["rho"])


def lift(section, system, sol):
    """Lift (positive up) on the held section from its lag states: with h and alpha
    constant the rate and apparent-mass terms vanish, and the Roger block's force is
    F = q (A0 + sum A_m) x - q sum A_m w_m, the lag state w_m the coordinates after
    lag m (R.T. Jones's two lags, 0.0455 and 0.3, are in parallel: components/roger_aero.py)."""
    fit = section.rational
    q = 0.5 * FUNG["rho"] * V**2
    assert (section.aero.previous == -1).all()
    x = np.array([0.0, ALPHA0])
    F_h = q * (fit.A0 + fit.A_lags.sum(axis=0))[0] @ x
    for m in range(len(fit.lags)):
        w = np.vstack([sol[f"section.aero.lag{m + 1}.{c}"] for c in ("h", "alpha")])
        F_h = F_h - q * (fit.A_lags[m][0] @ w)
    return -F_h


@pytest.mark.parametrize("a", [0.5, 0.0, -0.4])
def test_impulsive_start_builds_the_lift_up_as_wagners_function(a):
    section, system = held_section(a=a)
    t = np.linspace(0.0, 20.0, 201)  # s = V t / b from 0 to 100 semichords
    sol = system.simulate(20.0, {"wake": "impulsive"}, t_eval=t, rtol=1e-10, atol=1e-14)
    steady = 0.5 * FUNG["rho"] * V**2 * 2 * np.pi * 2 * FUNG["b"] * ALPHA0  # q 2 pi (2b) alpha
    s = V * t / FUNG["b"]
    # the published literals, and the derivative of the same expression
    phi = 1 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)
    dphi = 0.165 * 0.0455 * np.exp(-0.0455 * s) + 0.335 * 0.3 * np.exp(-0.3 * s)
    expected = phi + (0.5 - a) * dphi
    # the integration tolerance sets the error (measured 2e-10 at rtol 1e-10)
    np.testing.assert_allclose(lift(section, system, sol) / steady, expected, rtol=0, atol=1e-8)
    if a == 0.5:
        # phi(0): no lag state yet, the lift q (A0 + sum A_m) x of R.T. Jones's exact Roger form, whose
        # 1 - 0.165 - 0.335 = 0.5 and the products with q are a few roundings (1e-12 is 4500 eps, slack)
        assert lift(section, system, sol)[0] / steady == pytest.approx(0.5, abs=1e-12)


def test_zero_lag_states_are_the_impulsive_start():
    # the default: "zero" lag states mean no wake yet, the impulsive start
    section, system = held_section()
    t = np.linspace(0.0, 5.0, 11)
    default = system.simulate(5.0, {}, t_eval=t, rtol=1e-10, atol=1e-14)
    impulsive = system.simulate(5.0, {"wake": "impulsive"}, t_eval=t, rtol=1e-10, atol=1e-14)
    np.testing.assert_array_equal(lift(section, system, default), lift(section, system, impulsive))


def test_a_developed_wake_gives_the_steady_lift_from_the_start():
    section, system = held_section()
    t = np.linspace(0.0, 10.0, 21)
    sol = system.simulate(10.0, {"wake": "developed"}, t_eval=t, rtol=1e-10, atol=1e-14)
    steady = 0.5 * FUNG["rho"] * V**2 * 2 * np.pi * 2 * FUNG["b"] * ALPHA0
    # the lag states start at their rest values w_m = x (the seed's z_m = x b / (V beta_m)) and stay there
    np.testing.assert_allclose(lift(section, system, sol) / steady, 1.0, rtol=1e-9)
    # in the coordinate's units a lag state at rest is the coordinate itself, to the rest solve's round-off
    # (conftest.solve_rtol of the lag block, 5.9e-15); held there, its rate is round-off too, which the
    # lag's decay keeps at a few eps of it (measured: exact)
    n = system.n_coordinates
    rtol = solve_rtol(system.state_matrix()[0][2 * n:, 2 * n:]) + 4 * EPS
    for m in (1, 2):
        np.testing.assert_allclose(sol[f"section.aero.lag{m}.alpha"], ALPHA0, rtol=rtol)


def test_the_wake_of_a_free_section_in_a_case_file(tmp_path):
    # wake = "developed" (as [initial] holds it, or in the API's initial dict): a section
    # released from alpha(0) = 1 deg with its lag states at rest for that displacement
    case = load_case("fung-bridge")
    system = case.compile(speed=V)
    developed = system.initial_state({"alpha": "1deg", "wake": "developed"})
    impulsive = system.initial_state({"alpha": "1deg", "wake": "impulsive"})
    n = system.n_coordinates
    assert not impulsive[2 * n:].any()
    # z' = 0 at the developed start with the rates zero: the residual of the rest solve A_zz z = -A_zx x,
    # n eps (|A_zz| |z| + |A_zx| |x|) for a backward-stable LU (2.9e-16 here; measured 4e-19)
    A = system.state_matrix()[0]
    z, x = developed[2 * n:], developed[:n]
    residual = A.shape[0] * EPS * (np.linalg.norm(A[2 * n:, 2 * n:], 2) * np.linalg.norm(z)
                                   + np.linalg.norm(A[2 * n:, :n], 2) * np.linalg.norm(x))
    assert np.abs(system.rhs(0.0, developed)[2 * n:]).max() <= residual
    sol = case.simulate(speed=V, initial={"alpha": "1deg", "wake": "developed"}, t_end=1.0)
    # the run starts from the same rest solve of the same matrices, the same operations on the same numbers
    # in one process: exact
    np.testing.assert_array_equal(sol.y[0, 2 * n:], developed[2 * n:])
    with pytest.raises(ae.ParameterError, match="wake = 'settled': use 'impulsive' or 'developed'"):
        system.initial_state({"wake": "settled"})
