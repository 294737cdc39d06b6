"""TypicalSection: structure against the textbook matrices, divergence against its closed form."""

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.components import FreeplaySpring, TypicalSection
from aeroelastic.flutter.statespace import statespace_method
from conftest import EPS, eig_atol

FUNG = dict(b=30.0, mu=40.0, a=0.0, x_alpha=0.0, r_alpha2=0.6222, omega_h=np.sqrt(0.775),
            omega_alpha=np.sqrt(2.41), rho=0.002378)


def compiled(**kw):
    g = ae.SystemGraph("section", units="US")
    sec = g.add(TypicalSection("sec", **{**FUNG, **kw}))
    return g.compile(speed=1.0, density=FUNG["rho"]), sec


def test_mass_and_stiffness_are_the_textbook_ones():
    _, sec = compiled(x_alpha=0.2, a=-0.3)
    m = 40.0 * np.pi * 0.002378 * 30.0**2
    S, I = m * 0.2 * 30.0, m * 0.6222 * 30.0**2
    # the section forms m = mu pi rho b^2, S = m x_alpha b and I = m r_alpha2 b^2 by these products in this
    # order: the same IEEE operations, exact. Its stiffnesses are m omega^2 of omega = sqrt(0.775): the square
    # root's rounding doubled by the square, the square's and the product's against one product here: 5
    # half-ulps, 2.5 eps (a wrong frequency or mass is off by percents)
    np.testing.assert_array_equal(sec.mass_matrix, [[m, S], [S, I]])
    np.testing.assert_allclose(np.diag(sec.stiffness_matrix), [m * 0.775, I * 2.41], rtol=2.5 * EPS)


def test_in_vacuo_frequencies_are_the_uncoupled_ones_when_x_alpha_is_zero():
    system, _ = compiled()
    still = system.at(speed=0.0, density=0.0)
    ev = still.eigenvalues()
    # the eigensolver's bound on the first-order matrix (conftest.eig_atol, 4.6e-15 with the idle lag
    # states) and an ulp of each sqrt (measured: equal)
    expected = np.array([np.sqrt(0.775), np.sqrt(2.41)])
    np.testing.assert_allclose(np.sort(ev.imag[ev.imag > 1e-9]), expected,
                               rtol=0, atol=eig_atol(still.state_matrix()[0]) + EPS * expected.max())


@pytest.mark.parametrize("a", [0.0, -0.2, 0.3])
def test_static_divergence_matches_the_closed_form(a):
    # U_D / (b omega_alpha) = sqrt(mu r_alpha^2 / (1 + 2a)) for a section on springs
    system, _ = compiled(a=a)
    exact = np.sqrt(40.0 * 0.6222 / (1 + 2 * a)) * 30.0 * np.sqrt(2.41)
    result = statespace_method(system, np.linspace(20.0, 1.3 * exact, 40))
    assert result.divergence_speed == pytest.approx(exact, rel=1e-5)  # refined to 1e-6


def test_flap_adds_a_coordinate_with_its_inertia_coupling():
    _, sec = compiled(a=-0.5, c=0.5, x_beta=0.02, r_beta2=0.013, omega_beta=5.0)
    m, b = 40.0 * np.pi * 0.002378 * 900.0, 30.0
    I_b, S_b = m * 0.013 * b**2, m * 0.02 * b
    assert sec.coordinate_names == ["h", "alpha", "beta"]
    # the section's I_b = m r_beta2 b^2, S_b = m x_beta b, I_b + (c - a) b S_b and I_b omega_beta^2 (5^2 = 25
    # exactly) are these operations in this order: exact
    assert sec.mass_matrix[1, 2] == I_b + (0.5 - (-0.5)) * b * S_b
    assert sec.stiffness_matrix[2, 2] == I_b * 25.0


def test_a_spring_can_be_replaced_by_a_nonlinear_element():
    m = 40.0 * np.pi * 0.002378 * 30.0**2
    k_alpha = m * 0.6222 * 30.0**2 * 2.41  # I_alpha omega_alpha^2
    fp = FreeplaySpring("alpha_freeplay", stiffness=k_alpha, half_width=np.radians(0.2), quantity="rotation")
    system, sec = compiled(springs={"alpha": fp})
    assert sec.springs["alpha"] is fp and system.switching.names == ["sec.alpha_freeplay"]
    # in its reference mode the freeplay spring is the linear spring: same eigenvalues. Its stiffness
    # I_alpha x 2.41 and the section's I_alpha sqrt(2.41)^2 are 3 half-ulps apart, well inside the
    # nonsymmetric solver's backward error, which eig_atol bounds for each eigenvalue of either matrix (its
    # factor 8 covers both solves); a wrong stiffness in the reference mode moves the pitch pair by half its
    # relative error, 1e-3 of it for 0.2 %
    linear, _ = compiled()
    np.testing.assert_allclose(np.sort_complex(system.eigenvalues()), np.sort_complex(linear.eigenvalues()),
                               rtol=0, atol=eig_atol(linear.state_matrix()[0]))


@pytest.mark.parametrize("bad, message", [
    (dict(mu=-1.0), "sec.mu must be positive"),
    (dict(a=1.5), "must lie between -1 and 1"),
    (dict(c=0.5), "needs r_beta2 and omega_beta"),
    (dict(aero="vortex"), "use one of theodorsen, jones, roger"),
    (dict(aero="roger"), "needs lags"),
    (dict(springs={"theta": None}), "unknown coordinate"),
])
def test_bad_parameters(bad, message):
    with pytest.raises(ae.ParameterError, match=message):
        compiled(**bad)
