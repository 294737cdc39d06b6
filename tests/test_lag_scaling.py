"""The rational aerodynamics' lag states in the units of the coordinates they filter.

The seed's Roger realization (its eqs. 14-19: z_m' = x - (V/b) beta_m z_m, force q (V/b) beta_m A_m z_m)
is written out here by hand and compared with what RogerAero compiles: the same eigenvalues (a change
of basis of the lag states only), and on the stabilator, whose four optimized lags sit 1 % apart with
cancelling coefficients of 7.8e6 against |Q| < 15, a first-order matrix 1e15 times better conditioned.
"""

import mpmath
import numpy as np
import pytest

from aeroelastic.aero.roger import RogerFit
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import RogerAero
from aeroelastic.components.roger_aero import _chained, lag_chains
from conftest import EPS, solve_rtol

SPEED = 540.0  # m/s, near the stabilator's flutter (554 m/s) and its freeplay cycles


@pytest.fixture(scope="module")
def stabilator():
    system = load_case("stabilator").compile().at(speed=SPEED)
    aero = next(c for c in system.components if isinstance(c, RogerAero))
    return system, aero


@pytest.fixture(scope="module")
def burkhart():
    """The stabilator on Burkhart's fit (144 states)."""
    return load_case("stabilator", edit=lambda d: (d["aero"].update(rational="burkhart"),
                                                   d["aero"].pop("n_lags"))).compile().at(speed=SPEED)


def seed_matrix(system, fit):
    """The seed's first-order matrix (z_m the integral of x under the lag's decay) of the same model."""
    M, C, K = system.second_order()  # K holds -q (A0 + sum A_m): the same in both forms
    n, nl = M.shape[0], fit.lags.size
    V, rho = system.condition.speed, system.condition.density
    q, decay = 0.5 * rho * V**2, V / fit.semichord * fit.lags
    Minv = np.linalg.inv(M)
    A = np.zeros(((2 + nl) * n, (2 + nl) * n))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n], A[n:2 * n, n:2 * n] = -Minv @ K, -Minv @ C
    for m in range(nl):
        rows = slice((2 + m) * n, (3 + m) * n)
        A[n:2 * n, rows] = -Minv @ (q * decay[m] * fit.A_lags[m])
        A[rows, :n], A[rows, rows] = np.eye(n), -decay[m] * np.eye(n)
    return A


def determinant_root(system, fit, p):
    """The root near p of det(M p^2 + C p + K + q sum A_m d_m / (p + d_m)), the model's flutter
    determinant in the lags' partial fractions, by Newton's method in 40-digit arithmetic."""
    M, C, K = system.second_order()
    V, rho = system.condition.speed, system.condition.density
    mpmath.mp.dps = 40
    q, decay = mpmath.mpf(0.5 * rho * V**2), [mpmath.mpf(d) for d in V / fit.semichord * fit.lags]
    Mm, Cm, Km = (mpmath.matrix(X.tolist()) for X in (M, C, K))
    lags = [mpmath.matrix(A.tolist()) for A in fit.A_lags]

    def det(s):
        D = Mm * s**2 + Cm * s + Km
        for A, d in zip(lags, decay):
            D += q * d / (s + d) * A
        return mpmath.det(D)

    x = mpmath.mpc(p.real, p.imag)
    for _ in range(8):
        h = abs(x) * mpmath.mpf(10) ** -20
        step = det(x) * 2 * h / (det(x + h) - det(x - h))
        x -= step
        if abs(step) < abs(x) * mpmath.mpf(10) ** -25:
            return complex(x)
    raise AssertionError(f"no root of the determinant near {p}")


def test_the_lag_parts_of_q_are_the_same_in_series_and_in_parallel():
    # the identity behind the chained states, on a well-conditioned set (lags a factor 1.3 apart) and
    # a random Q: sum_m A_m p/(p + lag_m) = sum_k E_k (1 - prod_{i <= k} lag_i/(p + lag_i)), to round-off
    rng = np.random.default_rng(7)
    lags, A = np.array([0.5, 0.65, 0.85]), rng.normal(size=(3, 2, 2))
    _, E = lag_chains(lags, A, gain=0.0)  # gain 0: chain whatever the sizes
    # round-off: the computed E are exact for coefficients A + R, |R| <= 3 r eps |T^T| |E| componentwise
    # (the solve's backward error, r eps, and T's own entries, products of r ratios: 2 r eps), so the
    # series is the parallel sum of R plus the rounding of the two sums (4 r eps of their terms'
    # magnitudes); measured 1e-16..5e-16 against bounds of 1e-14..2e-14
    r = lags.size
    T = np.linalg.inv(_chained(lags, np.eye(r)[:, None, :])[:, 0, :]).T
    R = 3 * r * EPS * np.einsum("km,kij->mij", np.abs(T), np.abs(E))
    for p in (0.3j, 1.1 + 0.4j, 2.0j):
        parallel = sum(Am * p / (p + b) for Am, b in zip(A, lags))
        g = np.cumprod(lags / (p + lags))
        series = sum(Ek * (1 - gk) for Ek, gk in zip(E, g))
        terms = sum(np.abs(Ek) * abs(1 - gk) for Ek, gk in zip(E, g)) + sum(np.abs(Am) * abs(p / (p + b))
                                                                            for Am, b in zip(A, lags))
        bound = sum(Rm * abs(p / (p + b)) for Rm, b in zip(R, lags)) + 4 * r * EPS * terms
        assert np.all(np.abs(series - parallel) <= bound)


def test_widely_spaced_lags_stay_in_parallel_and_clustered_ones_are_chained(stabilator):
    # R.T. Jones's lags (0.0455, 0.3) in parallel, E = A: the seed's states scaled by their rates
    rng = np.random.default_rng(1)
    A = rng.normal(size=(2, 2, 2))
    previous, E = lag_chains(np.array([0.0455, 0.3]), A)
    assert (previous == -1).all() and np.array_equal(E, A)
    # the stabilator's four optimized lags, 1 % apart: one chain, coefficients 122 at most against 7.8e6
    system, aero = stabilator
    assert aero.previous.tolist() == [-1, 0, 1, 2]
    assert np.abs(aero.model.A_lags).max() > 1e6 and np.abs(aero._E).max() < 200


def test_the_stabilator_realization_is_well_conditioned_with_the_seeds_eigenvalues(stabilator):
    system, aero = stabilator
    A, seed = system.state_matrix()[0], seed_matrix(system, aero.model)
    # the seed's form: condition number 4.4e22, acceleration rows of 4.3e15 (measured); ours 3.3e7 and
    # 9.2e7: the structure's own spread (stiffness rows omega^2 ~ 1e7 against q' = v rows of 1)
    assert np.linalg.cond(seed) > 1e20 and np.abs(seed).sum(axis=1).max() > 1e15
    assert np.linalg.cond(A) < 1e8 and np.abs(A).sum(axis=1).max() < 2e8
    ours, theirs = (np.sort_complex(np.linalg.eigvals(X)) for X in (A, seed))
    # a similarity: the seed's eigenvalues carry its conditioning (7e-9 measured), ours are the roots of
    # the flutter determinant to the round-off of the chained coefficients (chain_round_off): measured
    # 2.4e-11 relative at most under OpenBLAS's default kernel, 3.1e-10 (Haswell), 3.7e-10 (Prescott), against
    # relative bounds of 6e-9 on the two roots near 150 rad/s and 7e-11 to 9e-10 on the others
    np.testing.assert_allclose(ours, theirs, rtol=5e-8)
    for p in ours[ours.imag > 1.0]:
        exact = determinant_root(system, aero.model, p)
        assert abs(p - exact) <= chain_round_off(system, aero, exact)


def chain_round_off(system, aero, p):
    """First-order bound of the shift of the root p of the flutter determinant D that the rounding of
    the chained coefficients E makes: they solve T^T E = A for the parallel ones (components.roger_aero),
    whose computed E is exact for coefficients A + R with |R| <= r eps |T^T| |E| componentwise (a solve's
    backward error); the root moves by q sum_m d_m/(p + d_m) u^H R_m v / (u^H D'(p) v), u and v the null
    vectors of D(p). eigvals' own round-off (eps ||A|| over the root's condition, 4e-13 here) is below it."""
    fit, r = aero.model, aero.model.lags.size
    order = np.argsort(fit.lags, kind="stable")
    assert aero.previous[order].tolist() == [-1, *order[:-1]]  # one chain, in increasing order
    T = np.linalg.inv(_chained(fit.lags[order], np.eye(r)[:, None, :])[:, 0, :]).T  # E = T^-T A
    bound = r * np.finfo(float).eps * np.einsum("km,kij->mij", np.abs(T), np.abs(aero._E[order]))
    M, C, K = system.second_order()
    V, rho = system.condition.speed, system.condition.density
    q, decay = 0.5 * rho * V**2, V / fit.semichord * fit.lags[order]
    A_lags = fit.A_lags[order]
    D = M * p**2 + C * p + K + q * sum(Am * d / (p + d) for Am, d in zip(A_lags, decay))
    dD = 2 * M * p + C - q * sum(Am * d / (p + d) ** 2 for Am, d in zip(A_lags, decay))
    U, _, Vh = np.linalg.svd(D)
    u, v = U[:, -1], Vh[-1].conj()
    shift = q * sum(abs(d / (p + d)) * np.abs(u) @ Rm @ np.abs(v) for Rm, d in zip(bound, decay))
    return shift / abs(u.conj() @ dD @ v)


def test_lag_states_in_a_history_are_the_size_of_their_coordinates():
    # 0.2 s of the freeplay case from 10 deg of pitch (8 cycles at 23-25 Hz): each lag state is the pitch
    # through up to four first-order lags with corners (V/b) beta = 917-946 rad/s, 6 times the 157 rad/s
    # of the motion, so its amplitude is that of the pitch within their gain (>= 0.94 for four in series)
    # and the phase shift (a few %); 20 % covers both. The seed's z_m were the pitch times 1e-3 s.
    system = load_case("stabilator-freeplay").compile().at(speed=SPEED)
    sol = system.simulate(0.2, {"pitch": "10deg"})
    pitch = np.abs(sol["pitch"]).max()
    for m in range(1, 5):
        assert np.abs(sol[f"aero.lag{m}.pitch"]).max() == pytest.approx(pitch, rel=0.2)


def test_lag_states_carry_their_coordinates_quantity(stabilator, burkhart):
    system, _ = stabilator
    i = system.state_index("aero.lag3.pitch")
    assert system.quantity(i) == "rotation"
    # "1deg" is 1 times the double pi/180, the one IEEE product np.radians makes: exact
    assert system.initial_state({"aero.lag3.pitch": "1deg"})[i] == np.radians(1.0)
    for name in ("aero.lag_d.mode1.pitch", "aero.lag_v.mode1.pitch"):
        assert burkhart.quantity(burkhart.state_index(name)) == "rotation"
    assert burkhart.quantity(burkhart.state_index("aero.lag_d.pitch.mode1")) == "generalized"


@pytest.mark.parametrize("rational", ["roger", "burkhart"])
def test_a_developed_wake_holds_each_lag_state_at_its_coordinate(rational, stabilator, burkhart):
    # at rest a displacement lag state is its coordinate (unit gain at zero frequency), a velocity lag zero
    system = stabilator[0] if rational == "roger" else burkhart
    y = system.initial_state({"pitch": "2deg", "wing.mode1": 0.01, "wake": "developed"})
    n = system.n_coordinates
    # the rest state solves the lag block A_zz z = -A_zx x: to n eps cond(A_zz) of |z| (conftest.solve_rtol;
    # 2.8e-15 on Roger's 32 lag states, 5.3e-13 on Burkhart's 128; measured 0 and 2e-18)
    bound = solve_rtol(system.state_matrix()[0][2 * n:, 2 * n:]) * np.linalg.norm(y[2 * n:])
    for name, value in zip(system.state_names[2 * n:], y[2 * n:]):
        coordinate = name.rsplit(".", 1)[-1]
        expected = 0.0 if ".lag_v." in name else y[system.state_index(coordinate)]
        assert value == pytest.approx(expected, abs=bound)


def test_burkhart_displacement_lags_are_scaled_by_their_rates(burkhart):
    # the seed's Lambda_ij' = x_j - d Lambda_ij with force q d L Lambda, ours lambda = d Lambda: the
    # same eigenvalues (Burkhart's stabilator fit, 144 states) and its acceleration rows 6.8e11 -> 1.4e9
    system = burkhart
    A = system.state_matrix()[0]
    n = system.n_coordinates
    aero = next(c for c in system.components if type(c).__name__ == "BurkhartAero")
    decay = (SPEED / (aero.model.semichord * aero.model.tau_d)).ravel(order="F")
    S = np.ones(A.shape[0])
    S[2 * n:2 * n + n * n] = decay
    seed = A * S[None, :] / S[:, None]  # undo lambda = d Lambda
    assert np.abs(seed).sum(axis=1).max() > 1e11 and np.abs(A).sum(axis=1).max() < 2e9
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(np.linalg.eigvals(seed)),
                               rtol=1e-8)


def test_a_roger_model_with_coinciding_lags_stays_in_parallel():
    # two equal lags (a foreign model: RogerFit refuses them) cannot be chained; in parallel the model is
    # still exact (their sum is one lag)
    class Model:
        A0, A1, A2 = np.eye(1), np.zeros((1, 1)), np.zeros((1, 1))
        A_lags, lags = np.array([[[1.0]], [[2.0]]]), np.array([0.4, 0.4])
        semichord, coordinates = 1.0, ["q"]

    assert RogerAero("aero", model=Model()).previous.tolist() == [-1, -1]
    with pytest.raises(Exception, match="distinct"):
        RogerFit(Model.A0, Model.A1, Model.A2, Model.A_lags, Model.lags, coordinates=["q"], semichord=1.0)
