"""A switch's state from a mode's halving tables (aeroelastic.solvers.propagate.state_at) against the exact
trajectory summed in extended precision and against the whole step's series it replaces, on both paths of
the kernel (numba and plain numpy)."""

import copy

import numpy as np
import pytest
import scipy.linalg

from aeroelastic.casefiles.loader import load_case
from aeroelastic.solvers import propagate
from aeroelastic.solvers.exact import mode_tables
from aeroelastic.solvers.propagate import HALVINGS, MAX_TERMS, SERIES_GROWTH, Propagator
from conftest import EPS

SPAN, SPEED = 2.0, 500.0  # m/s: the 48-state stabilator's +-1 deg freeplay limit cycle


@pytest.fixture(scope="module")
def stabilator():
    """The 48-state stabilator at 500 m/s with its three freeplay modes' tables (a summary's sampling)."""
    system = load_case("stabilator-freeplay").compile().at(speed=SPEED)
    bounds = (np.zeros((0, system.n_states)), np.zeros(0))
    table = mode_tables(system, bounds, span=SPAN, sampling="motion")
    for m in range(3):
        table.build((m,))
    return system, bounds, table


def halvings(table):
    """The same tables without their modal bases: a switch's state from the halving tables."""
    plain = copy.copy(table)
    plain.KM = np.zeros_like(table.KM)
    return plain


def whole_step(table):
    """The same tables without their modal bases and halvings: a switch's state from the whole step's series (as
    before them)."""
    plain = halvings(table)
    plain.KH = np.zeros_like(table.KH)
    return plain


def trajectory(table, m, y, s):
    """y(t0 + s h) of mode m from y: its Taylor series summed in extended precision to 80 terms (where
    numpy's longdouble is the double itself, a second sum in double)."""
    A, c = table.AT[m].T.astype(np.longdouble), table.c[m].astype(np.longdouble)
    h = np.longdouble(table.H[m]) * np.longdouble(s)
    term = h * (A @ y.astype(np.longdouble) + c)
    total = y.astype(np.longdouble) + term
    for k in range(2, 80):
        term = (A @ term) * (h / k)
        total = total + term
    return total


@pytest.mark.parametrize("compiled", [True, False])
def test_a_switch_state_from_the_halving_tables_is_the_trajectory_to_round_off(stabilator, compiled):
    system, _, table = stabilator
    n = system.n_states
    assert (table.KH[:3] == HALVINGS).all()  # 48 states: every mode has its tables
    state_at = propagate.state_at
    if compiled:
        import numba

        propagate.kernel(True)  # the module's functions registered as numba's
        state_at = numba.njit(lambda *args: propagate.state_at(*args))
    y = system.initial_state({"pitch": "10deg"})
    y = y + np.random.default_rng(1).normal(size=n) * np.abs(y).max()  # every state moving, the lags' too
    W, scratch = np.zeros((MAX_TERMS, n)), np.zeros(n)
    # the step's ends, the grid j / 8 and either side of its midpoints (the rest's series forwards, backwards)
    fractions = np.r_[np.linspace(0.0, 1.0, 37), 1 / 16 + 1e-3, 3 / 32, 0.5 - 1e-3, 15 / 16 + 1e-9, 1 - 1e-9]
    for label, tab in (("tables", halvings(table)), ("series", whole_step(table))):
        halves = tab.switch_arrays()
        for m in range(3):
            aug = np.zeros((n + 1, n + 1))
            aug[:n, :n], aug[:n, n] = table.AT[m].T, table.c[m]
            # each product rounds by n eps of |M| |x| (componentwise, whatever the balancing), each of the at most
            # MAX_TERMS + HALVINGS products of a sum of terms of |h A|^k |z| / k!: exp(|A| h) |z| over a step,
            # times 9/8 for the rest's series backwards from the next multiple of h / 8 (Higham's forward bound;
            # 3e-9 to 1e-6 of |y| here, against 2.5e4 eps = 5.6e-12 measured either way, and the whole step's
            # series 2.9e4 eps compiled, 7e3 eps by numpy's products; a wrong table, or a rest of the wrong sign,
            # is off by about |A h| |y| / 8, which is |y|)
            bound = (n + 1) * (MAX_TERMS + HALVINGS) * EPS * (
                scipy.linalg.expm(np.abs(aug) * table.H[m] * 9 / 8) @ np.abs(np.append(y, 1.0)))[:n]
            for s in fractions:
                out = np.zeros(n)
                assert state_at(m, y, s, table.H[m], tab.PhiT, tab.gam, tab.AT, tab.c, halves, W, scratch, out)
                error = np.abs(out - trajectory(table, m, y, s)).astype(float)
                assert np.all(error <= bound), (label, m, s)
                if s == 0.0:  # the start itself, untouched
                    np.testing.assert_array_equal(out, y)


def test_switch_times_from_the_halving_tables_are_those_of_the_whole_steps_series(stabilator):
    # a batch of four 2 s limit-cycle histories (about 190 switches each), its switches' states made from the
    # tables against the same batch made from the whole step's series, all else alike. Each switch's state is
    # each way a sum of at most MAX_TERMS products of length n over terms at most SERIES_GROWTH times the state
    # (the sampling step's choice), rounded by MAX_TERMS n eps SERIES_GROWTH of |y| at most: a difference of the
    # pitch that moves the next crossing by it over the pitch rate there; the root's stop (2 eps of a step) and the
    # clock (eps of t) add theirs. The limit cycle attracts, so the differences do not build up from switch to
    # switch: measured 1.8e-15 s (7e-12 of a step), against bounds of 8e-11 to 2e-10 s; a switch located another
    # way would be off by a fraction of a step (2.5e-4 s)
    system, bounds, table = stabilator
    pitch, n = system.state_index("pitch"), system.n_states
    ys = [system.initial_state({"pitch": f"{a}deg"}) for a in (2.0, 4.0, 7.0, 10.0)]
    requests = [(0.0, y, system.initial_mode(0.0, y), SPAN, ()) for y in ys]
    runs = [Propagator(system, bounds, span=SPAN, table=tab).run_batch(requests)
            for tab in (halvings(table), whole_step(table))]
    for ours, theirs in zip(*runs):
        t_ours, t_theirs = (np.array([i[0][0] for i in r.instants]) for r in (ours, theirs))
        assert len(t_ours) == len(t_theirs) > 150 and ours.key == theirs.key
        at = np.searchsorted(theirs.t, t_theirs)  # the switching points (the state before each switch)
        size = np.abs(theirs.y[at]).max(axis=1)
        rate = np.abs(theirs.y[at, system.n_coordinates + pitch])
        atol = MAX_TERMS * n * EPS * SERIES_GROWTH * size / rate + 2 * EPS * table.H[:3].max() + EPS * t_theirs
        assert np.all(np.abs(t_ours - t_theirs) <= atol)
