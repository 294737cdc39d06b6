"""Polynomial (hardening / softening) springs: the law, its describing function, a
cubic pitch spring's time history against energy conservation and the Duffing
oscillator's frequency-amplitude relation, the [[nonlinear]] entry and the
SymbolicSpring equivalent."""

import math
import textwrap

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import PolynomialSpring, SymbolicSpring
from aeroelastic.periodic.describing_function import (describing_function_lco, equivalent_stiffness,
                                                      polynomial_mean_force, polynomial_stiffness)
from conftest import EPS

# Fung's bridge (cases.md section 2): with a = 0 and x_alpha = 0 pitch and plunge do not
# couple through inertia or apparent mass at V = 0, so pitch alone is a Duffing oscillator
B, MU, R_ALPHA2, RHO, OMEGA_ALPHA = 30.0, 40.0, 0.6222, 0.002378, 1.55241747
I_ALPHA = MU * np.pi * RHO * B**2 * R_ALPHA2 * B**2            # slug ft^2/ft
I_APPARENT = np.pi * RHO * B**4 / 8.0                          # Theodorsen's apparent inertia, a = 0
K_ALPHA = I_ALPHA * OMEGA_ALPHA**2                             # ft lbf/rad/ft

SECTION = """
name = "bridge-cubic-pitch"
units = "US"

[section]
b = 30.0
mu = 40.0
a = 0.0
x_alpha = 0.0
r_alpha2 = 0.6222
omega_h = 0.88034084
omega_alpha = 1.55241747
rho = 0.002378

[aero]
model = "jones"

[[nonlinear]]
type = "polynomial"
coordinate = "alpha"
{law}

[flutter]
speeds = [20.0, 300.0, 57]
"""


def section_case(tmp_path, law):
    path = tmp_path / "cubic.toml"
    path.write_text(textwrap.dedent(SECTION).format(law=law))
    return load_case(path)


def test_law_and_exact_jacobian():
    spring = PolynomialSpring("p", coefficients=[2.0, -0.5, 3.0, 0.0, -1.5])
    s = np.linspace(-1.3, 1.1, 7)
    # Horner's rule (polyval) against the sum of powers: each within 2 deg eps of the terms' magnitudes
    # sum |k_n s^n| (Higham, Accuracy and Stability of Numerical Algorithms, 2002, eq. 5.3), where the
    # terms cancel (s near the law's roots) the relative error grows as that sum over |f|
    assert np.all(np.abs(spring.force(s) - (2 * s - 0.5 * s**2 + 3 * s**3 - 1.5 * s**5))
                  <= 4 * 5 * EPS * polynomial_magnitude(spring.coefficients, s))
    force = spring.nonlinear_force()
    q, v = np.array([0.2, -0.4]), np.zeros(2)  # s = -0.6
    # the nonlinear part is the law less its linear term k1 s, on flange_b; -it on flange_a
    f = force.force(0.0, q, v)
    # the same polyval of the same s = q_b - q_a less the same k1 s, times the signs: the same IEEE
    # operations, exact (a wrong sign or a k1 s not taken off is off by the whole term)
    s = q[1] - q[0]
    np.testing.assert_array_equal(f, np.array([-1, 1]) * (spring.force(s) - 2 * s))
    # exact Jacobian against a central difference (error h^2 f'''/6 ~ 1e-12)
    h = 1e-6
    jq, jv = force.jacobian(0.0, q, v)
    numeric = np.column_stack([(force.force(0.0, q + h * e, v) - force.force(0.0, q - h * e, v)) / (2 * h)
                               for e in np.eye(2)])
    np.testing.assert_allclose(jq, numeric, rtol=1e-8, atol=1e-9)
    assert not jv.any()
    # the integrated law by Horner (degree 6: 12 half-ulps of the terms' magnitude sum |e_n s^n|, Higham eq.
    # 5.3, and polyint's -0.5 / 3 one more) against its terms written out (each power within an ulp, a
    # product or quotient, three sums: 6 half-ulps, and the literal 0.49 against 0.7^2: 3): 22 half-ulps, 11
    # eps of that magnitude (0.76, of a value 0.58); a wrong integration constant or coefficient is off by 0.1
    energy_magnitude = polynomial_magnitude(np.polynomial.polynomial.polyint([0.0, 2.0, -0.5, 3.0, 0.0, -1.5])[1:], 0.7)
    assert spring.energy(0.7) == pytest.approx(0.49 - 0.5 * 0.7**3 / 3 + 0.75 * 0.7**4 - 0.25 * 0.7**6,
                                               rel=0, abs=11 * EPS * energy_magnitude)


def test_terms_one_by_one_or_as_a_list_not_both():
    assert PolynomialSpring("p", k1=1.0, k3=2.0).coefficients.tolist() == [1.0, 0.0, 2.0]
    with pytest.raises(ae.ParameterError, match="p: give coefficients = .* or k3, not both"):
        PolynomialSpring("p", coefficients=[1.0], k3=2.0)
    with pytest.raises(ae.ParameterError, match="p: give the law"):
        PolynomialSpring("p")
    with pytest.raises(ae.ParameterError, match="p.k3 must be finite"):
        PolynomialSpring("p", k1=1.0, k3=float("inf"))


@pytest.mark.parametrize("coefficients", [[1.0, 0.0, 0.4], [2.0, 0.7, -0.3, 0.2, 0.05, -0.01, 0.003]])
def test_describing_function_against_numerical_harmonic_balance(coefficients):
    # harmonic balance of the law itself: f(A sin th) on 64 equally spaced angles, whose
    # discrete Fourier sums are exact for a polynomial of degree < 63 in sin th; the
    # first sine coefficient over A is K_eq, the constant term the mean force
    spring = PolynomialSpring("p", coefficients=coefficients)
    theta = 2 * np.pi * np.arange(64) / 64
    degree = len(coefficients)
    for A in (0.1, 0.8, 2.5):
        f = spring.force(A * np.sin(theta))
        b1, a0 = 2 * np.mean(f * np.sin(theta)), np.mean(f)
        # round-off of each side against the magnitude of what it sums, |f| ~ sum |k_n s^n|: each sample
        # 2 deg eps (Horner), sin and the product a few eps, the mean of 64 samples 64 eps; the closed form
        # (a sum of deg terms) and the library's quadrature (24 Gauss points on each of 4 quarters; their
        # truncation for this entire integrand is far below eps) as much again: 2 (2 deg + 68) eps
        magnitude = polynomial_magnitude(coefficients, A * np.sin(theta))
        tol = 2 * (2 * degree + 68) * EPS
        stiffness_tol = tol * 2 * np.mean(magnitude * np.abs(np.sin(theta))) / A
        assert polynomial_stiffness(A, coefficients) == pytest.approx(b1 / A, rel=0, abs=stiffness_tol)
        assert polynomial_mean_force(A, coefficients) == pytest.approx(a0, rel=0, abs=tol * np.mean(magnitude))
        # and the library's quadrature of any static law gives the same
        assert equivalent_stiffness(spring, A) == pytest.approx(b1 / A, rel=0, abs=stiffness_tol)
    # the cubic's textbook form k1 + 3/4 k3 A^2: the library's k3 A^2 2 binom(4, 2) / 2^4 and 0.75 k3 A^2 here
    # are both 3 k3 rounded once up to exact scalings by powers of 2 (A = 1/2), then the same sum: exact
    assert polynomial_stiffness(0.5, [1.0, 0.0, 0.4]) == 1.0 + 0.75 * 0.4 * 0.25


def polynomial_magnitude(coefficients, s):
    """sum_n |k_n s^n| of a law f = sum_n k_n s^n (coefficients k1, k2, ...): the size of what its evaluation
    sums, on which its round-off rests."""
    return np.abs(s) * np.polynomial.polynomial.polyval(np.abs(s), np.abs(np.asarray(coefficients, dtype=float)))


def pitch_duffing(tmp_path, k3_ratio):
    case = section_case(tmp_path, f"k3 = {k3_ratio * K_ALPHA!r}   # k1: the section's pitch spring")
    return case, case.compile(speed=0.0)


@pytest.mark.parametrize("k3_ratio", [0.4, -0.4])
def test_cubic_pitch_spring_conserves_energy_without_airspeed(tmp_path, k3_ratio):
    # at V = 0 the aerodynamics are Theodorsen's apparent inertia only: the pitch motion
    # conserves 1/2 (I_alpha + I_apparent) alpha'^2 + int f, f = K (alpha + k3/K alpha^3)
    case, system = pitch_duffing(tmp_path, k3_ratio)
    spring = case.extras["section"].springs["alpha"]
    assert isinstance(spring, PolynomialSpring) and spring.stiffness == pytest.approx(K_ALPHA, rel=1e-7)
    A = 0.5  # rad: k3 A^2 / k1 = +-0.1
    sol = system.simulate(40.0, {"alpha": A}, rtol=1e-11, atol=1e-14, n_output=801)
    alpha, rate = sol["alpha"], sol["alpha_dot"]
    energy = 0.5 * (I_ALPHA + I_APPARENT) * rate**2 + spring.energy(alpha)
    # CVODE's BDF loses energy in proportion to its tolerance (measured over ~10 periods:
    # 7.6e-8 at rtol 1e-10, 8.9e-9 at 1e-11); 3e-8 allowed. Leaving out the apparent
    # inertia (0.5 % of I_alpha) or a term of the law would show as 1e-3.
    assert np.abs(energy / energy[0] - 1).max() < 3e-8
    # decoupled: the plunge rows of the mass and stiffness hold exact zeros against the pitch (a = 0,
    # x_alpha = 0), so h' = h'' = 0 exactly at every step (measured 0); 1e-12 is slack, far below the
    # 1e-4 rad a coupling term of 1 % would drive
    assert np.abs(sol["h"]).max() < 1e-12


def test_cubic_pitch_spring_frequency_against_the_duffing_oscillator(tmp_path):
    # hardening Duffing oscillator I x'' + k1 x + k3 x^3 = 0 from x(0) = A, x'(0) = 0:
    # Lindstedt-Poincare gives omega = omega0 (1 + 3/8 e - 21/256 e^2 + 81/2048 e^3 + O(e^4)),
    # e = k3 A^2 / k1; the describing function gives omega0 sqrt(1 + 3/4 e), which
    # differs from it by 3/256 e^2 (+O(e^3)).
    eps = 0.1
    case, system = pitch_duffing(tmp_path, eps / 0.5**2)
    period0 = 2 * np.pi / np.sqrt(K_ALPHA / (I_ALPHA + I_APPARENT))
    sol = system.simulate(20.5 * period0, {"alpha": 0.5}, rtol=1e-11, atol=1e-14, n_output=20001)
    # period from the downward zero crossings, interpolated, over 20 cycles
    a, t = sol["alpha"], sol.t
    down = np.flatnonzero((a[:-1] > 0) & (a[1:] <= 0))
    crossings = t[down] - a[down] * (t[down + 1] - t[down]) / (a[down + 1] - a[down])
    period = (crossings[-1] - crossings[0]) / (len(crossings) - 1)
    ratio = period0 / period  # omega / omega0
    lindstedt = 1 + 3 / 8 * eps - 21 / 256 * eps**2 + 81 / 2048 * eps**3
    # the O(e^4) rest of the series and the interpolated crossings: measured -2.4e-6
    # (without the e^3 term the difference is 3.7e-5, that term's 4.0e-5); 1e-5 allowed
    assert ratio == pytest.approx(lindstedt, abs=1e-5)
    describing = np.sqrt(1 + 0.75 * eps)
    assert ratio == pytest.approx(describing, abs=3 / 256 * eps**2 + 1e-4)
    assert abs(ratio - describing) > 0.5 * 3 / 256 * eps**2  # and the second-order difference is seen


def test_the_describing_function_flutter_of_a_cubic_spring_is_that_of_its_equivalent_stiffness(tmp_path):
    # a hardening pitch spring: the limit cycle of amplitude A exists where the linear
    # section with K_alpha -> K_eq(A) = k1 + 3/4 k3 A^2 flutters. Check against the
    # linear sections built with omega_alpha^2 = K_eq / I_alpha directly.
    case, _ = pitch_duffing(tmp_path, 2.0)
    system = case.compile()
    speeds = np.linspace(100.0, 300.0, 21)
    amplitudes = np.array([0.05, 0.1, 0.2])
    lco = describing_function_lco(system, "alpha_polynomial", amplitudes, speeds=speeds)
    for A, v in zip(amplitudes, lco.speeds):
        k_eq = K_ALPHA * (1 + 0.75 * 2.0 * A**2)
        omega = np.sqrt(k_eq / I_ALPHA)
        linear = section_case(tmp_path, "k1 = 1.0").tables  # reuse the parameters of the file
        linear = dict(linear["section"], omega_alpha=float(omega))
        from aeroelastic.components import TypicalSection
        from aeroelastic.flutter import pk_method
        from aeroelastic.flutter.analysis import frequency_domain_model

        g = ae.SystemGraph("linear", units="US")
        g.add(TypicalSection("section", aero="jones", **linear))
        expected = pk_method(frequency_domain_model(g.compile(density=RHO)), speeds).flutter_speed
        # both refine the crossing to 1e-6
        assert v == pytest.approx(expected, rel=1e-5)
    assert np.all(np.diff(lco.speeds) > 0)  # stiffer with amplitude: flutter later


def test_symbolic_spring_on_a_rotation_in_a_case_file_and_in_the_describing_function(tmp_path):
    text = """
    name = "symbolic-pitch"
    units = "SI"
    connections = [["spring.flange_a", "ground"], ["spring.flange_b", "wing.alpha"]]

    [[component]]
    type = "ModalStructure"
    name = "wing"
    coordinates = ["alpha"]
    quantities = ["rotation"]
    mass = [[0.5]]
    stiffness = [[0.0]]

    [[component]]
    type = "SymbolicSpring"
    name = "spring"
    quantity = "rotation"
    force = "k1*s + k3*s**3"
    parameters = {k1 = 200.0, k3 = 800.0}

    [initial]
    alpha = "20deg"

    [simulate]
    t_end = 1.0
    rtol = 1e-10
    """
    path = tmp_path / "symbolic.toml"
    path.write_text(textwrap.dedent(text))
    case = load_case(path)
    symbolic = case.simulate(n_output=101)
    g = ae.SystemGraph("poly", units="SI")
    from aeroelastic.components import ModalStructure

    wing = g.add(ModalStructure("wing", coordinates=["alpha"], quantities=["rotation"], mass=[[0.5]],
                                stiffness=[[0.0]]))
    spring = g.add(PolynomialSpring("spring", k1=200.0, k3=800.0, quantity="rotation"))
    g.connect(spring.flange_a, g.ground)
    g.connect(spring.flange_b, wing.port["alpha"])
    poly = g.compile().simulate(1.0, {"alpha": "20deg"}, rtol=1e-10, n_output=101)
    # one law, two components: the same history to the integration tolerance
    np.testing.assert_allclose(symbolic["alpha"], poly["alpha"], atol=1e-7)
    # the symbolic law of s has a static law for the describing function
    law = case.graph.components[1]
    # the library's quadrature (4 x 24 Gauss points, truncation far below eps) against the closed form, as
    # in test_describing_function_against_numerical_harmonic_balance: 2 (2 deg + 68) eps of the magnitude,
    # here without cancellation (1.8e-14 relative), and the symbolic law's value, a few roundings (45 eps)
    assert equivalent_stiffness(law, 0.3) == pytest.approx(polynomial_stiffness(0.3, [200.0, 0.0, 800.0]),
                                                           rel=2 * (2 * 3 + 68) * EPS)
    assert math.isclose(float(law.force(0.3)), 200 * 0.3 + 800 * 0.027, rel_tol=1e-14)
