"""Describing function: the dead band's closed form, and limit cycles of the Fung and Conner sections.

References: /work/shared/reference/cases.md sections 2 (Fung's bridge), 4 (Conner et al.
1997) and 7 (the dead band's describing function and the classical LCO bounds).
"""

import json

import numpy as np
import pytest
from scipy.integrate import quad

from conftest import EPS

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import (FreeplaySpring, LinearDamper, Mass, PiecewiseLinearSpring,
                                    TypicalSection)
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.periodic.describing_function import (dead_band_stiffness, describing_function_lco,
                                                      equivalent_stiffness, lco_at_speed, lco_speed_range)

K, DELTA = 3.0, 0.02
AMPLITUDES = np.concatenate((np.linspace(0.5, 1.0, 6), np.geomspace(1.0001, 1e3, 40))) * DELTA


def closed_form(A):
    return dead_band_stiffness(A, stiffness=K, half_width=DELTA)


# -- equivalent stiffness ----------------------------------------------------------------------

@pytest.mark.parametrize("element", [
    FreeplaySpring("fp", stiffness=K, half_width=DELTA),
    PiecewiseLinearSpring("pl", breakpoints=[-DELTA, DELTA], slopes=[K, 0.0, K]),
], ids=["FreeplaySpring", "PiecewiseLinearSpring(k, 0, k)"])
def test_quadrature_equals_the_closed_form(element):
    np.testing.assert_allclose(equivalent_stiffness(element, AMPLITUDES), closed_form(AMPLITUDES),
                               rtol=0, atol=1e-10 * K)


def test_closed_form_limits_and_a_value():
    assert np.all(closed_form(np.linspace(0.1, 1.0, 10) * DELTA) == 0.0)
    big = 1e6 * DELTA
    # K_eq/K = 1 - (4/pi) delta/A + O((delta/A)^3): the series' truncation is 1e-18 (0.01 eps); the terms
    # of size r = 1e-6 carry their few roundings at 1e-6 of the result, which rounds at the difference from 1,
    # the product by K and the quotient (3 half-ulps) and at 1 - 4 r / pi here (1): 4 half-ulps, 2 eps
    assert closed_form(big) / K == pytest.approx(1 - 4 / np.pi * 1e-6, rel=2 * EPS, abs=0)
    # at A = sqrt(2) delta: asin = pi/4 and r sqrt(1 - r^2) = 1/2 in terms of order 1, absolutely: r's
    # three roundings through asin's slope sqrt(2) (3 half-ulps), asin's own (up to 4 ulp, numpy's SIMD
    # paths included: 4 of these, as ulp(pi/4) is half an eps), r sqrt(1 - r^2) (r's error twice, the
    # square, difference, root and product: 6), their sum and the product by 2/pi (2); the difference from
    # 1 is exact (Sterbenz), K's product and quotient 0.4 here, 1/pi and pi's own representation 1: 20
    # half-ulps, 10 eps absolute of a value 0.18 (a wrong slope or bound is off by 1e-2 or more)
    assert closed_form(np.sqrt(2) * DELTA) / K == pytest.approx(0.5 - 1 / np.pi, rel=0, abs=10 * EPS)


def test_bias_and_preload_against_adaptive_quadrature():
    check_rtol = 1e-7  # the library's Gauss rules on the kinks' pieces against adaptive quadrature
    fp = FreeplaySpring("fp", stiffness=K, half_width=DELTA, preload=0.05)
    for A, bias in [(0.05, 0.01), (0.015, 0.01), (0.3, -0.02)]:
        r = (np.array([-DELTA, DELTA]) - bias) / A
        r = r[np.abs(r) < 1]
        kinks = np.sort(np.concatenate((np.mod(np.arcsin(r), 2 * np.pi), np.pi - np.arcsin(r))))
        # the reference quadrature is asked for 1e-5 of the tolerance the comparison checks, so that its own
        # error does not enter it (quad's epsrel is a request on the reference, not a tolerance of the test)
        exact, _ = quad(lambda th: fp.force(bias + A * np.sin(th)) * np.sin(th), 0, 2 * np.pi, points=kinks,
                        epsabs=1e-14, epsrel=1e-5 * check_rtol, limit=200)
        assert equivalent_stiffness(fp, A, bias=bias) == pytest.approx(exact / (np.pi * A), rel=check_rtol)


def test_a_linear_law_is_its_own_equivalent():
    pl = PiecewiseLinearSpring("pl", breakpoints=[0.1], slopes=[2.0, 2.0], force_at_zero=0.4)
    # 24 Gauss points a panel between kinks (their error on sin^2 and sin is far below eps), at most 3 panels:
    # the round-off of a sum of 72 terms, each up to |F| / (k A) times the result (the constant force's part
    # cancels over the cycle: 29 times at A = 0.01)
    A = np.array([0.01, 0.5, 5.0])
    rtol = 72 * EPS * (0.4 + 2.0 * (0.08 + A)) / (2.0 * A)
    assert np.all(np.abs(equivalent_stiffness(pl, A, bias=0.08) / 2.0 - 1) <= rtol)


def test_equivalent_stiffness_checks_its_input():
    with pytest.raises(ae.ParameterError, match="has no static force law"):
        equivalent_stiffness(LinearDamper("d", damping=1.0), 0.1)
    with pytest.raises(ae.ParameterError, match="amplitude must be positive"):
        equivalent_stiffness(FreeplaySpring("fp", stiffness=K, half_width=DELTA), [0.1, 0.0])


# -- limit cycles -----------------------------------------------------------------------------------

def section_params(name):
    return dict(load_case(name).tables["section"])


def fung_with_pitch_freeplay(delta):
    p = section_params("fung-bridge")
    m = p["mu"] * np.pi * p["rho"] * p["b"] ** 2
    k_alpha = m * p["r_alpha2"] * p["b"] ** 2 * p["omega_alpha"] ** 2  # I_alpha omega_alpha^2
    g = ae.SystemGraph("fung-freeplay", units="US")
    g.add(TypicalSection("section", **p, aero="theodorsen", n_lags=1, k_max=0.5, springs={
        "alpha": FreeplaySpring("alpha_fp", stiffness=k_alpha, half_width=delta, quantity="rotation")}))
    return g.compile(density=p["rho"])


def conner_with_flap_freeplay(delta):
    p = section_params("conner-3dof")
    m = p["mu"] * np.pi * p["rho"] * p["b"] ** 2
    k_beta = m * p["r_beta2"] * p["b"] ** 2 * p["omega_beta"] ** 2  # the section's own beta spring
    g = ae.SystemGraph("conner-freeplay", units="SI")
    sec = g.add(TypicalSection("section", **p, aero="jones", springs={
        "beta": FreeplaySpring("beta_fp", stiffness=k_beta, half_width=delta, quantity="rotation")}))
    support = g.add(Mass("support", mass=1.832))  # the support blocks move in plunge only
    g.connect(support.flange, sec.port["h"])
    return g.compile(density=p["rho"])


FUNG_SPEEDS = np.linspace(5.0, 300.0, 25)
CONNER_SPEEDS = np.linspace(1.0, 40.0, 14)
RANGE_SPEEDS = np.linspace(1.0, 40.0, 25)  # soft flaps track better with finer steps
# A/delta on both sides of the fold of the Conner branch (its minimum speed near A = 1.1 delta)
RATIOS = np.array([1.02, 1.1, 1.3, 2.0, 10.0])


@pytest.fixture(scope="module")
def conner():
    gaps = np.radians([1.15, 2.12])  # two of the tested gaps (cases.md section 4)
    return [describing_function_lco(conner_with_flap_freeplay(d), "beta_fp", RATIOS * d, speeds=CONNER_SPEEDS)
            for d in gaps]


def test_fung_branch_tends_to_the_linear_flutter_speed():
    delta = np.radians(0.2)
    r = describing_function_lco(fung_with_pitch_freeplay(delta), "alpha_fp", np.array([10, 100, 1e4]) * delta,
                                speeds=FUNG_SPEEDS)
    assert r.linear_speed == pytest.approx(161.76, rel=2e-3)  # cases.md section 2
    assert np.all(np.diff(r.speeds) > 0) and np.all(r.stable)
    # V_F(A) approaches the linear value as K_eq/K = 1 - (4/pi) delta/A
    assert r.speeds[-1] == pytest.approx(r.linear_speed, rel=1e-3)
    assert r.speeds[-1] < r.linear_speed


def test_conner_amplitudes_scale_with_the_gap(conner):
    small, large = conner
    np.testing.assert_allclose(small.amplitudes / small.half_width, large.amplitudes / large.half_width)
    np.testing.assert_allclose(small.speeds, large.speeds, rtol=1e-9)
    np.testing.assert_array_equal(small.stable, large.stable)


def test_conner_branch_is_unstable_near_the_gap_and_stable_beyond(conner):
    r = conner[0]
    assert np.all(np.isfinite(r.speeds))
    # the speed first falls as A grows past delta (unstable), then rises to the linear value (stable)
    assert not r.stable[0] and r.stable[-1]
    assert list(r.stable) == sorted(r.stable)
    # the lowest onset passes from the soft-flap plunge mode (near 4.4 Hz) to other modes;
    # the last branch is the linear flutter mode
    assert r.branch[0] == 0 and r.frequencies_hz[0] == pytest.approx(4.4, rel=0.1)
    last = r.branch == r.branch[-1]
    np.testing.assert_allclose(r.frequencies_hz[last], r.linear_frequency_hz, rtol=0.02)


def test_conner_lco_range_lies_below_linear_flutter(conner):
    r = conner[0]
    linear = case_flutter(load_case("conner-3dof"), "pk", speeds=CONNER_SPEEDS)
    assert r.linear_speed == pytest.approx(linear.flutter_speed, rel=1e-6)
    assert np.all(r.speeds < r.linear_speed)
    bounds = lco_speed_range(conner_with_flap_freeplay(np.radians(1.15)), "beta_fp", speeds=RANGE_SPEEDS,
                             n_stiffness=5, xtol=1e-2)
    assert bounds.upper == pytest.approx(r.linear_speed, rel=1e-5)
    assert bounds.lower < r.onset_speed <= r.speeds.max() < bounds.upper


def test_state_space_sweep_agrees_with_pk_on_rational_aerodynamics(conner):
    # R.T. Jones aerodynamics are of Roger's form: both methods solve the same model
    d = np.radians(1.15)
    r = describing_function_lco(conner_with_flap_freeplay(d), "beta_fp", RATIOS[[1, 3]] * d,
                                speeds=CONNER_SPEEDS, method="statespace")
    np.testing.assert_allclose(r.speeds, conner[0].speeds[[1, 3]], rtol=1e-5)
    np.testing.assert_allclose(r.frequencies_hz, conner[0].frequencies_hz[[1, 3]], rtol=1e-5)


def test_the_cycles_at_one_speed_are_the_amplitudes_whose_onset_is_that_speed(conner):
    # two routes through one neutral-stability condition: the onset speed of each amplitude (p-k; the
    # R.T. Jones aerodynamics are of Roger's form, so it solves the state space's model, see above), and at
    # one of those speeds the amplitude of each neutral root of the state space, located to round-off
    d = np.radians(1.15)
    system = conner_with_flap_freeplay(d)
    onset = conner[0]
    for i in (1, 3, 4):  # 2 is a branch of one amplitude, without a slope
        cycles = lco_at_speed(system, "beta_fp", d * np.geomspace(1.001, 20.0, 41), speed=onset.speeds[i])
        match = min(cycles, key=lambda c: abs(c.amplitude - onset.amplitudes[i]))
        # each onset is located to crossing_rtol = 1e-6 of the speed, which moves the amplitude by
        # 1e-6 V / (A dV/dA); twice that is allowed (measured 1e-9 ... 1.5e-6, largest at 10 delta, where the
        # branch is flattest)
        V, A = onset.speeds[i], onset.amplitudes[i]
        assert match.amplitude == pytest.approx(A, rel=2e-6 * V / (A * abs(onset.slope[i]))), i
        assert match.frequency_hz == pytest.approx(onset.frequencies_hz[i], rel=1e-5), i
        assert match.stable == onset.stable[i], i
    with pytest.raises(ae.ParameterError, match="speed"):
        lco_at_speed(system, "beta_fp", [0.1, 0.2], speed=-1.0)


def test_result_is_json_and_plots(conner):
    r = conner[0]
    out = json.loads(json.dumps(r.to_dict()))
    assert out["element"] == "section.beta_fp" and out["stable"] == [bool(s) for s in r.stable]
    ax = r.plot(normalized=True)
    assert ax.get_ylabel() == "A / delta [-]"
    styles = {line.get_linestyle() for line in ax.lines}
    assert {"-", "--", ":"} <= styles
    ax = r.plot()
    assert ax.get_ylabel() == "A [deg]" and ax.get_xlabel() == "airspeed [m/s]"


def test_lco_functions_check_their_input():
    system = conner_with_flap_freeplay(np.radians(1.15))
    with pytest.raises(ae.ParameterError, match="element 'gap' is not in"):
        describing_function_lco(system, "gap", [0.1, 0.2, 0.3], speeds=CONNER_SPEEDS)
    with pytest.raises(ae.ParameterError, match="method = 'k'"):
        describing_function_lco(system, "beta_fp", [0.1, 0.2, 0.3], speeds=CONNER_SPEEDS, method="k")
    with pytest.raises(ae.ParameterError, match="at least two increasing"):
        describing_function_lco(system, "beta_fp", [0.2, 0.1, 0.3], speeds=CONNER_SPEEDS)
    with pytest.raises(ae.ParameterError, match="not a two-flange spring"):
        describing_function_lco(system, "support", [0.1, 0.2, 0.3], speeds=CONNER_SPEEDS)
    with pytest.raises(ae.ParameterError, match="n_stiffness"):
        lco_speed_range(system, "beta_fp", speeds=CONNER_SPEEDS, n_stiffness=2)
