"""Conner, Tang, Dowell & Virgin 1997: the pitch-flap-plunge section with flap freeplay.

The built-in case ``conner-3dof-freeplay`` is ``conner-3dof`` with a dead band
of +-2.12 deg in the flap hinge (cases.md section 4). What is checked:

(a) the scaling with the gap: the dead-band law and its switching surfaces
    are homogeneous of degree 1 in (state, gap), so runs with the gaps of the
    paper from initial states proportional to the gap give the same
    ``x(t)/delta``, to the integration tolerance;
(b) inside the limit-cycle range the motion settles onto a symmetric period-1
    limit cycle that crosses both band edges, four switches per cycle, at a
    frequency bracketed by the section's natural frequencies;
(c) below the describing function's lower bound of limit cycles the motion
    comes to rest in the band;
(d) above the linear flutter speed it diverges, in the flutter mode.
"""

import math

import numpy as np
import pytest

from aeroelastic.casefiles.loader import load_case
from aeroelastic.periodic.describing_function import lco_speed_range
from aeroelastic.flutter.analysis import frequency_domain_model
from aeroelastic.transient.nonlinear_flutter import set_band
from aeroelastic.transient.response import classify

CASE = "conner-3dof-freeplay"
GAPS_DEG = (1.15, 1.83, 2.12)      # the paper's flap gaps
RTOL = 1e-8                        # the integration tolerance of every run here (the library default)
COORDINATES = ["alpha", "beta", "h"]


def gap_case(gap_deg):
    return load_case(CASE, edit=lambda data: set_band(data, "beta", math.radians(gap_deg)))


@pytest.fixture(scope="module")
def case():
    return load_case(CASE)


@pytest.fixture(scope="module")
def bounds(case):
    """(lower, upper) speeds of describing-function limit cycles, m/s; upper is U_F."""
    return lco_speed_range(case.compile(), "beta_freeplay", speeds=np.linspace(1.0, 31.0, 31), method="pk",
                           n_stiffness=11)


@pytest.fixture(scope="module")
def frequencies(case):
    """In-vacuo natural frequencies (Hz, ascending) with the flap spring and with the hinge free."""
    model = frequency_domain_model(case.compile())
    free = model.K.copy()
    free[2, 2] = 0.0

    def hz(K):
        lam = np.sort(np.linalg.eigvals(np.linalg.solve(model.M, K)).real)
        return np.sqrt(np.clip(lam, 0.0, None)) / (2 * np.pi)

    return {"sprung": hz(model.K), "free": hz(free)}


def test_case_is_the_linear_case_with_a_flap_gap(case, bounds):
    element = next(c for c in case.compile().components if c.name.endswith("beta_freeplay"))
    # half_width_deg read as np.radians does it: 2.12 times the double pi/180, the one product math.radians
    # makes (no other rounding on either side): exact
    assert element.half_width == math.radians(2.12)
    # the stiffness defaults to the flap spring K_beta = I_beta omega_beta^2 = 3.9 N m/rad/m (Table A.1)
    assert element.stiffness == pytest.approx(3.895, rel=1e-3)
    # with the full spring the describing function's upper bound is the linear flutter speed
    assert bounds.upper == pytest.approx(23.87, rel=1e-3)
    assert 0.0 < bounds.lower < bounds.upper


@pytest.mark.parametrize("speed_ratio", [0.2, 0.754], ids=["decaying", "limit-cycle"])
def test_motion_scales_with_the_gap(bounds, speed_ratio):
    """x(t)/delta from x(0)/delta = (beta = 2) is the same for the three gaps.

    The absolute tolerance is scaled with the gap too (rtol x 1e-3 rad at
    2.12 deg, the library default there), so each run solves the same scaled
    problem to the same relative accuracy: CVODE keeps every local error
    below rtol |y| + atol. The runs then differ by the global errors of the
    integration, which over these 3 s (about 35 cycles, up to 140 band
    crossings, each located to the same tolerance) we bound by 100 rtol of
    each coordinate's peak. Measured: 1.1e-7 (11 rtol) for the decaying
    motion, 3e-12 for the limit cycle (whose step sequences coincide).
    """
    t_eval = np.linspace(0.0, 3.0, 3001)
    scaled = {}
    for gap_deg in GAPS_DEG:
        delta = math.radians(gap_deg)
        sol = gap_case(gap_deg).simulate(speed=speed_ratio * bounds.upper, t_end=3.0, t_eval=t_eval,
                                         initial={"alpha": 0.0, "beta": 2.0 * delta}, rtol=RTOL,
                                         atol=RTOL * 1e-3 * delta / math.radians(2.12))
        assert sol.status == "completed"
        # the output holds t_eval and the switching instants: keep the grid times
        rows = np.searchsorted(sol.t, t_eval)
        assert np.array_equal(sol.t[rows], t_eval)
        scaled[gap_deg] = {c: sol[c][rows] / delta for c in COORDINATES}
        assert sol.n_events >= (100 if speed_ratio > 0.5 else 2)   # the band edges are crossed
    reference = scaled[2.12]
    for gap_deg in GAPS_DEG[:2]:
        for c in COORDINATES:
            peak = np.abs(reference[c]).max()
            error = np.abs(scaled[gap_deg][c] - reference[c]).max() / peak
            assert error < 100 * RTOL, (gap_deg, c, error)


@pytest.mark.parametrize("speed_ratio, reference, bracket", [
    # The plunge-flap branch: a motion led by h, at a frequency between the
    # plunge-flap mode of the free hinge (4.51 Hz) and the pitch mode (9.21 Hz);
    # the coupling with pitch through the air raises it above the former.
    (0.35, "section.structure.h", ("free", 1, "sprung", 1)),
    # The case's own speed, 18 m/s: the pitch-flap branch, led by beta. The hinge is
    # free inside the band and on its spring outside, so its equivalent stiffness lies
    # between 0 and K, and so does the frequency between the pitch-flap mode of the free
    # hinge (10.14 Hz) and the flap mode on its spring (19.43 Hz).
    (0.754, "section.structure.beta", ("free", 2, "sprung", 2)),
], ids=["plunge-flap", "pitch-flap"])
def test_limit_cycle_inside_the_range(bounds, frequencies, speed_ratio, reference, bracket):
    """A symmetric period-1 cycle through both band edges: 4 switches per cycle.

    Read over the last 6 s of 12 with classify's tol = 1 %: the cycle is reached
    through a slowly decaying modulation that a 0.1 % tolerance would still see.
    """
    delta = math.radians(2.12)
    sol = load_case(CASE).simulate(speed=speed_ratio * bounds.upper, t_end=12.0, n_output=3001)
    response = classify(sol, coordinates=COORDINATES, t_transient=6.0, tol=1e-2)
    assert response.kind == "limit_cycle", response.reason
    assert response.period_multiplicity == 1
    assert response.reference == reference
    lo, hi = frequencies[bracket[0]][bracket[1]], frequencies[bracket[2]][bracket[3]]
    assert lo < response.frequency_hz < hi
    # above, back inside, below, back inside: each band edge crossed twice per cycle
    assert response.events_per_cycle == pytest.approx(4.0)
    pattern = [label.split(":")[1] for label in response.event_pattern]
    assert len(pattern) == 4 and sorted(pattern) == ["above", "below", "inside", "inside"]
    assert pattern[1] == pattern[3] == "inside" or pattern[0] == pattern[2] == "inside"
    # the flap leaves the band on both sides, symmetrically about its centre
    amplitude = response.amplitude["section.structure.beta"]
    assert 1.0 < amplitude / delta < 2.0
    assert abs(response.mean["section.structure.beta"]) < 1e-3 * delta


def test_rest_below_the_lower_bound(bounds):
    """At 0.8 times the lowest flutter speed over hinge stiffnesses 0 ... K no
    describing-function cycle exists: released on its spring (beta = 2 delta),
    the flap falls into the band and the section comes to rest there."""
    delta = math.radians(2.12)
    sol = load_case(CASE).simulate(speed=0.8 * bounds.lower, t_end=8.0, n_output=2001)
    response = classify(sol, coordinates=COORDINATES, t_transient=4.0, tol=1e-2)
    assert response.kind in ("decayed", "static_offset"), response.reason
    assert response.growth_rate < 0.0
    assert abs(response.equilibrium["section.structure.beta"]) < delta     # at rest in the band
    assert sol.events[-1].after == "inside"                                # and never left it again


def test_divergence_above_flutter(bounds):
    """At 1.05 U_F the large-amplitude (linear) section is unstable: the motion
    grows steadily, at about the flutter frequency (6.07 Hz at U_F)."""
    case = load_case(CASE)
    sol = case.simulate(speed=1.05 * bounds.upper, t_end=4.0, n_output=1001)
    response = classify(sol, coordinates=COORDINATES, tol=1e-2)
    # growth inside every bound is read, not judged: the verdict waits for a bound
    assert response.kind == "undecided" and response.pending == "growing" and response.steady_growth
    assert response.growth_rate > 0.0
    assert 5.5 < response.frequency_hz < 7.0
    # with a bound of 4 times the initial flap angle (the flap reaches 19.2 deg by 4 s) the run stops there
    sol = case.simulate(speed=1.05 * bounds.upper, t_end=4.0, limits={"beta": "16.96deg"})
    assert classify(sol, coordinates=COORDINATES).kind == "divergent" and sol.t[-1] < 4.0
