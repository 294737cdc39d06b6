"""Quasi-steady and steady aerodynamics of the typical section against closed forms and
flutter determinants solved here, independently of the library's aerodynamics.

Theodorsen's loads per unit span (Fung 1955 ch. 6; Bisplinghoff, Ashley & Halfman 1955
sec. 5-6), h positive down, lift L positive up, moment M_a about the elastic axis nose up:

    L   = pi rho b^2 (h'' + V a' - b a a'') + 2 pi rho V b C w,
    M_a = pi rho b^2 (b a h'' - V b (1/2 - a) a' - b^2 (1/8 + a^2) a'')
          + 2 pi rho V b^2 (a + 1/2) C w,
    w   = V alpha + h' + b (1/2 - a) alpha'      (the three-quarter-chord downwash),

with C = 1 for quasi-steady aerodynamics; steady aerodynamics keep L = 2 pi rho V^2 b alpha
and M_a = (a + 1/2) b L only (Hodges & Pierce 2002 sec. 5.2). The structure:
m h'' + S a'' + K_h h = -L, S h'' + I a'' + K_a a = M_a.
"""

import textwrap

import numpy as np
import pytest
from numpy.polynomial import polynomial as P
from scipy.optimize import brentq

from aeroelastic.casefiles.loader import load_case
from aeroelastic.flutter.analysis import case_flutter
from conftest import EPS

# Hodges & Pierce's section (cases.md section 3), nondimensional: b = omega_alpha = rho = 1
HP = dict(b=1.0, mu=20.0, a=-0.2, x_alpha=0.1, r_alpha2=0.24, omega_h=0.4, omega_alpha=1.0, rho=1.0)
# Fung's bridge (cases.md section 2)
FUNG = dict(b=30.0, mu=40.0, a=0.0, x_alpha=0.0, r_alpha2=0.6222, omega_h=0.88034084,
            omega_alpha=1.55241747, rho=0.002378)


def case(tmp_path, params, model, units, speeds):
    lines = "\n".join(f"{k} = {v!r}" for k, v in params.items() if not (units == "nondimensional" and
                                                                       k in ("b", "omega_alpha", "rho")))
    text = f"""
    name = "qs"
    units = "{units}"

    [section]
    {{lines}}

    [aero]
    model = "{model}"

    [flutter]
    speeds = {speeds!r}
    """
    path = tmp_path / f"{model}.toml"
    path.write_text(textwrap.dedent(text).replace("{lines}", lines.replace("\n", "\n")))
    return load_case(path)


def structure(p):
    m = p["mu"] * np.pi * p["rho"] * p["b"] ** 2
    S, I = m * p["x_alpha"] * p["b"], m * p["r_alpha2"] * p["b"] ** 2
    return m, S, I, m * p["omega_h"] ** 2, I * p["omega_alpha"] ** 2


def characteristic(p, V, model):
    """Coefficients (increasing powers of s) of det of the 2x2 flutter equations in
    the Laplace variable s, from the load formulas of the module docstring."""
    m, S, I, Kh, Ka = structure(p)
    rho, b, a = p["rho"], p["b"], p["a"]
    c = 2 * np.pi * rho * V * b
    # viscous structural damping as TypicalSection defines it: 2 zeta sqrt(K_ii M_ii)
    ch, ca = 2 * p.get("zeta_h", 0.0) * np.sqrt(Kh * m), 2 * p.get("zeta_alpha", 0.0) * np.sqrt(Ka * I)
    # rows: h and alpha equations; entries: polynomials in s, [s^0, s^1, s^2]
    if model == "quasi_steady":
        nc = np.pi * rho * b**2
        lift_h = [0.0, c, nc]                                   # L from h: C w(h) + nc h''
        lift_a = [c * V, nc * V + c * b * (0.5 - a), -nc * b * a]
        mom_h = [0.0, c * b * (a + 0.5), nc * b * a]
        mom_a = [c * b * (a + 0.5) * V, -nc * V * b * (0.5 - a) + c * b**2 * (a + 0.5) * (0.5 - a),
                 -nc * b**2 * (0.125 + a**2)]
    else:  # steady
        lift_h, lift_a = [0.0, 0.0, 0.0], [c * V, 0.0, 0.0]
        mom_h, mom_a = [0.0, 0.0, 0.0], [c * V * b * (a + 0.5), 0.0, 0.0]
    # m h'' + S a'' + K_h h + L = 0 ; S h'' + I a'' + K_a a - M_a = 0
    Ahh = P.polyadd([Kh, ch, m], lift_h)
    Aha = P.polyadd([0.0, 0.0, S], lift_a)
    Aah = P.polysub([0.0, 0.0, S], mom_h)
    Aaa = P.polysub([Ka, ca, I], mom_a)
    return P.polysub(P.polymul(Ahh, Aaa), P.polymul(Aha, Aah))


def growth(p, V, model):
    return np.roots(characteristic(p, V, model)[::-1]).real.max()


def flutter_speed(p, model, lo, hi):
    return brentq(lambda V: growth(p, V, model) - 0.0, lo, hi, xtol=1e-12 * hi)


@pytest.mark.parametrize("method", ["k", "pk", "statespace"])
def test_quasi_steady_flutter_of_hodges_pierce_against_its_determinant(tmp_path, method):
    # the quartic in s from the load formulas: its first root with Re s > 0 appears at
    # U/(b omega_alpha) = 0.93765 (measured; Theodorsen's C(k) gives 2.184: the lag of the
    # wake matters for this section). Every method refines its crossing to 1e-6 (measured
    # agreement 1e-10 ... 3e-9), the determinant's root is found to 1e-12.
    expected = flutter_speed(HP, "quasi_steady", 0.5, 3.0)
    assert all(growth(HP, v, "quasi_steady") < 0 for v in np.linspace(0.1, 0.999 * expected, 40))
    assert growth(HP, 1.01 * expected, "quasi_steady") > 0
    result = case_flutter(case(tmp_path, HP, "quasi_steady", "nondimensional", [0.1, 3.0, 59]), method)
    assert result.flutter_speed == pytest.approx(expected, rel=5e-6)


def test_steady_flutter_of_hodges_pierce_is_the_frequency_coalescence(tmp_path):
    # with steady aerodynamics and no damping the equations are real in s^2: flutter is
    # the speed at which the two frequencies merge, where the quadratic in l = s^2 has a
    # double root: its discriminant, a quadratic in q = rho V^2 / 2, vanishes
    m, S, I, Kh, Ka = structure(HP)
    b, a, rho = HP["b"], HP["a"], HP["rho"]
    r_a = 4 * np.pi * b**2 * (a + 0.5)   # M_a = q r_a alpha
    r_h = 4 * np.pi * b                 # L = q r_h alpha
    # det [[Kh + m l, S l + q r_h], [S l, Ka - q r_a + I l]] = 0:
    # (mI - S^2) l^2 + (Kh I + m (Ka - q r_a) - q r_h S) l + Kh (Ka - q r_a) = 0
    A2 = m * I - S**2
    B0, B1 = Kh * I + m * Ka, -(m * r_a + r_h * S)
    C0, C1 = Kh * Ka, -Kh * r_a
    # discriminant (B0 + B1 q)^2 - 4 A2 (C0 + C1 q) = 0
    roots = np.roots([B1**2, 2 * B0 * B1 - 4 * A2 * C1, B0**2 - 4 * A2 * C0])
    q = min(r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0)  # a selector of the real roots
    coalescence = np.sqrt(2 * q / rho)  # 1.8425 U/(b omega_alpha)
    # the library's state-space model with [aero] model = "steady": neutral just below, one
    # root unstable just above, and its frequency there that of the merged pair
    system = case(tmp_path, HP, "steady", "nondimensional", [0.1, 3.0, 59]).compile()
    below = system.at(speed=coalescence * (1 - 1e-4)).eigenvalues()
    above = system.at(speed=coalescence * (1 + 1e-4)).eigenvalues()
    assert np.abs(below.real).max() < 1e-9 and above.real.max() > 1e-3
    l_double = -(B0 + B1 * q) / (2 * A2)  # s^2 of the double root
    unstable = above[np.argmax(above.real)]
    assert abs(unstable.imag) == pytest.approx(np.sqrt(-l_double), rel=1e-3)
    # the p-k and state-space sweeps find it as the neutral roots' onset: the damping leaves
    # its round-off band as sqrt(U - U_c), so the refined onset lies within (1e-8)^2 of U_c;
    # 1e-6 is the sweeps' own crossing tolerance (measured 1e-9 .. 1e-8)
    for method in ("pk", "statespace"):
        with pytest.warns(RuntimeWarning, match="ambiguous"):  # the merged pair has one shape
            result = case_flutter(case(tmp_path, HP, "steady", "nondimensional", [0.1, 3.0, 59]), method)
        assert result.flutter_speed == pytest.approx(coalescence, rel=1e-6)


@pytest.mark.parametrize("method", ["pk", "statespace"])
def test_steady_flutter_with_structural_damping_against_its_determinant(tmp_path, method):
    # with damping the coalescence becomes an ordinary crossing the sweeps refine (to 1e-6);
    # the determinant with the same damping terms gives it to 1e-12.
    damped = dict(HP, zeta_h=0.01, zeta_alpha=0.01)
    expected = flutter_speed(damped, "steady", 1.0, 2.8)
    result = case_flutter(case(tmp_path, damped, "steady", "nondimensional", [0.1, 3.0, 59]), method)
    assert result.flutter_speed == pytest.approx(expected, rel=5e-6)


@pytest.mark.parametrize("model", ["steady", "quasi_steady", "theodorsen"])
def test_divergence_is_the_same_closed_form_for_every_aerodynamic_model(tmp_path, model):
    # static divergence depends on the steady loads only: K_alpha = q_D 4 pi b^2 (a + 1/2),
    # U_D = sqrt(mu r_alpha2 / (1 + 2a)) b omega_alpha (cases.md section 2: 232.3 ft/s)
    result = case_flutter(case(tmp_path, FUNG, model, "US", [20.0, 300.0, 57]), "statespace")
    exact = np.sqrt(FUNG["mu"] * FUNG["r_alpha2"] / (1 + 2 * FUNG["a"])) * FUNG["b"] * FUNG["omega_alpha"]
    assert result.divergence_speed == pytest.approx(exact, rel=1e-6)
    assert result.divergence_speed == pytest.approx(232.3, rel=2e-4)  # the published rounding


def test_quasi_steady_and_steady_are_rational_without_lags(tmp_path):
    for model in ("steady", "quasi_steady"):
        section = case(tmp_path, FUNG, model, "US", [20.0, 300.0, 57]).extras["section"]
        assert len(section.rational.lags) == 0 and section.aero.states == ()
    steady = case(tmp_path, FUNG, "steady", "US", [20.0, 300.0, 57]).extras["section"]
    # Q is the same at every k: the lift slope 2 pi on the chord 2b, no rate terms
    Q = steady.aero.gaf(np.array([0.0, 0.3, 2.0]))
    np.testing.assert_allclose(Q, np.broadcast_to(Q[0], Q.shape), rtol=0, atol=0)
    # r s0^T's 4 pi b x 1 (4 pi exact, the product by b one rounding) over 2 b (one more) against 2 pi
    # (exact of the same pi): 2 half-ulps, 1 eps; a wrong lift slope or chord is off by percents
    assert -Q[0][0, 1].real / (2 * FUNG["b"]) == pytest.approx(2 * np.pi, rel=EPS, abs=0)
