"""A switch's state in its mode's real modal basis (aeroelastic.solvers.modal_basis, aeroelastic.solvers.propagate.
modal_state and state_at): against scipy's expm of the mode's augmented matrix, on both paths of the kernel (numba
and plain numpy), the refusal of a defective or ill-conditioned basis, and a batch's switch times against the
halving tables' (the physical basis)."""

import functools
import math

import numpy as np
import pytest
import scipy.linalg

from aeroelastic.casefiles.loader import load_case
from aeroelastic.solvers import propagate
from aeroelastic.solvers.exact import mode_tables
from aeroelastic.solvers.modal_basis import MODAL_CONDITION, modal_basis
from aeroelastic.solvers.propagate import HALVING_STATES, MAX_TERMS, Propagator
from conftest import EPS
from test_propagate_halvings import SPAN, halvings, stabilator  # noqa: F401  (a fixture)


@functools.lru_cache(maxsize=None)
def kernel_state_at(compiled):
    """propagate.state_at as numba compiles it (its module's functions registered), or the plain function."""
    if not compiled:
        return propagate.state_at
    import numba

    propagate.kernel(True)
    return numba.njit(lambda *args: propagate.state_at(*args))


def expm_state(A, c, y, tau):
    """y(tau) of y' = A y + c from y: scipy's expm of [[A, c], [0, 0]] tau, balanced first by powers of 2 (exact),
    as the mode tables' exponential is made; and that balancing's d."""
    n = len(A)
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n], aug[:n, n] = A, c
    B, (d, _) = scipy.linalg.matrix_balance(aug * tau, permute=False, separate=True)
    return ((scipy.linalg.expm(B) * d[:, None] / d[None, :]) @ np.append(y, 1.0))[:n], d[:n]


def modal_bound(A, T, tau):
    """Round-off of the modal state at tau relative to the largest state (and tau c) in A's balanced coordinates
    (D^-1 A D, D the powers of 2 modal_basis balances by): the eigenvectors are those of A + E with |E| <= n eps
    |A| (the eigensolver's backward error), which moves exp(A tau) by cond(T) n eps ||A_b tau|| e^(max Re lam tau)
    at most (the first-order perturbation of the exponential of a diagonalizable matrix, Van Loan 1977), and the
    two products with T^-1 and T round by n eps cond(T) each; expm's own reference is within n eps of it, a
    cond(T)-th of that."""
    Ab = scipy.linalg.matrix_balance(A, permute=False)[0]
    lam = np.linalg.eigvals(Ab)
    return np.linalg.cond(T) * len(A) * EPS * (3.0 + np.linalg.norm(Ab * tau, 2) * math.exp(max(0.0, lam.real.max()
                                                                                                 * tau)))


def relative_error(out, ref, y, c, tau, d):
    """|out - ref| in the balanced coordinates y / d, relative to the largest of the start, the end and tau c."""
    scale = max(np.abs(y / d).max(), np.abs(ref / d).max(), tau * np.abs(c / d).max())
    return np.abs((out - ref) / d).max() / scale


FRACTIONS = np.r_[np.linspace(0.0, 1.0, 17), 1e-9, 1e-3, 0.37, 1.0 - 1e-9]


@pytest.mark.parametrize("compiled", [True, False])
def test_a_switch_state_in_the_modal_basis_is_expm_propagation(stabilator, compiled):
    # the three freeplay modes (cond(T) 7e4 to 1e5) from the 10 deg start and from a state with every state moving
    # (the lags' too), at fractions of the summary's step across it and near its ends: within modal_bound (2.2e-9 to
    # 2.3e-8 of the largest balanced state here, measured 4.4e-13: the bound's factors are worst cases; a pair's
    # rotation of the wrong sign, a wrong Gamma or the rest of the step missing is off by |A_b tau|, order one)
    system, _, table = stabilator
    n = system.n_states
    assert (table.KM[:3] == 1).all()  # 48 states, every mode diagonalizable and well conditioned
    state_at = kernel_state_at(compiled)
    y0 = system.initial_state({"pitch": "10deg"})
    W, scratch = np.zeros((MAX_TERMS, n)), np.zeros(n)
    for y in (y0, y0 + np.random.default_rng(1).normal(size=n) * np.abs(y0).max()):
        for m in range(3):
            A, c = table.AT[m].T, table.c[m]
            T = table.TT[m].T
            for s in FRACTIONS:
                out = np.zeros(n)
                assert state_at(m, y, s, table.H[m], table.PhiT, table.gam, table.AT, table.c, table.switch_arrays(),
                                W, scratch, out)
                if s == 0.0:  # the start itself: the increment's sum is exactly zero
                    np.testing.assert_array_equal(out, y)
                    continue
                tau = s * table.H[m]
                ref, d = expm_state(A, c, y, tau)
                assert relative_error(out, ref, y, c, tau, d) <= modal_bound(A, T, tau), (m, s)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_modal_state_is_expm_propagation_across_the_spectrum(compiled):
    # a 16-state matrix Q L Q^-1 (Q random, cond(T) ~ 1e2) with a zero eigenvalue (Gamma = tau), a slow real one
    # and a slow pair (|lambda tau| = 1e-9 to 1e-3, where e^(lambda tau) - 1 computed as written would keep 3 to 9
    # fewer digits: its digits are the constant's whole contribution), a fast damped pair and an unstable one,
    # and a constant c: within modal_bound of expm (in both paths of the kernel)
    rng = np.random.default_rng(4)
    blocks = [[[0.0]], [[-2e-6]], [[-1e-6, 3e-6], [-3e-6, -1e-6]], [[-40.0, 900.0], [-900.0, -40.0]],
              [[0.5, 7.0], [-7.0, 0.5]], [[-3.0]], [[-0.2, 20.0], [-20.0, -0.2]], [[-1.0, 1e3], [-1e3, -1.0]],
              [[-50.0]], [[-5.0, 60.0], [-60.0, -5.0]], [[-0.01, 0.3], [-0.3, -0.01]]]
    L = scipy.linalg.block_diag(*blocks)
    n = len(L)
    assert n >= HALVING_STATES
    Q = rng.normal(size=(n, n))
    A, c, y = Q @ L @ np.linalg.inv(Q), rng.normal(size=n), rng.normal(size=n)
    T, T_inv, band, _ = modal_basis(A)
    state_at = kernel_state_at(compiled)
    one = np.zeros((1, n, n))
    halves = (np.zeros((1, 1, n, n)), np.zeros((1, 1, n)), np.zeros(1), T.T[None], T_inv.T[None], band[None],
              (T_inv @ c)[None], np.ones(1))
    W, scratch = np.zeros((MAX_TERMS, n)), np.zeros(n)
    for tau in (1e-6, 1e-3, 0.05, 0.2):
        out = np.zeros(n)
        assert state_at(0, y, 1.0, tau, one, np.zeros((1, n)), A.T[None].copy(), c[None], halves, W, scratch, out)
        ref, d = expm_state(A, c, y, tau)
        assert relative_error(out, ref, y, c, tau, d) <= modal_bound(A, T, tau), tau


def test_the_modal_states_numba_and_numpy_paths_agree(stabilator):
    # one source for both: the same arithmetic up to the order of summation in the two products, whose rounding is
    # the basis' own (modal_bound's products: n eps cond(T) of the largest balanced state each way)
    system, _, table = stabilator
    n = system.n_states
    y = system.initial_state({"pitch": "10deg"})
    y = y + np.random.default_rng(2).normal(size=n) * np.abs(y).max()
    W, scratch = np.zeros((MAX_TERMS, n)), np.zeros(n)
    for m in range(3):
        T, d = table.TT[m].T, 1.0 / table.inv_d[m, :n]
        for s in (0.1, 0.5, 0.93):
            outs = []
            for compiled in (True, False):
                outs.append(np.zeros(n))
                kernel_state_at(compiled)(m, y, s, table.H[m], table.PhiT, table.gam, table.AT, table.c,
                                          table.switch_arrays(), W, scratch, outs[-1])
            scale = max(np.abs(y / d).max(), np.abs(outs[1] / d).max())
            assert np.abs((outs[0] - outs[1]) / d).max() <= 2 * n * EPS * np.linalg.cond(T) * scale


def test_a_defective_or_ill_conditioned_matrix_has_no_modal_basis():
    # a free body's Jordan block (x'' = 0), alone and beside an oscillator, and a pair of eigenvalues 1e-9 apart
    # with nearly parallel eigenvectors (cond ~ 1e9): refused (their switches' states from the halving tables)
    jordan = np.array([[0.0, 1.0], [0.0, 0.0]])
    assert modal_basis(jordan) is None
    assert modal_basis(scipy.linalg.block_diag(jordan, [[0.0, 1.0], [-4.0, -0.1]])) is None
    near = np.array([[-1.0, 1.0], [0.0, -1.0 - 1e-9]])
    assert modal_basis(near) is None
    assert modal_basis(near, limit=1e12) is not None  # the limit alone refuses it
    T, T_inv, band, cond = modal_basis(np.array([[0.0, 1.0], [-4.0, -0.1]]))
    assert cond <= MODAL_CONDITION and band[1, 0] > 0.0 and band[2, 1] == -band[1, 0]


def test_a_small_systems_modes_have_no_modal_basis():
    # below HALVING_STATES (Fig. 2's section, 6 states) a switch's state stays the whole step's series: the eigensolve
    # would cost more than it saves, and such a run must not change
    system = load_case("fung-bridge-freeplay").compile().at(speed=175.0)
    n = system.n_states
    assert n < HALVING_STATES
    table = mode_tables(system, (np.zeros((0, n)), np.zeros(0)), span=10.0)
    for m in range(3):
        table.build((m,))
        assert modal_basis(system.state_matrix((m,))[0]) is not None  # it has one, not used
    assert not table.KM[:3].any() and not table.KH[:3].any()


def test_switch_times_in_the_modal_basis_are_those_of_the_halving_tables(stabilator):
    # a batch of four 2 s limit-cycle histories (about 190 switches each), its switches' states in the modal bases
    # against the same batch with them from the halving tables (the physical basis), all else alike. The modal
    # state is off by modal_bound (cond(T) 1e5: 2.3e-8 of the largest balanced state at most), which moves the next
    # crossing by that times the pitch's balancing factor over the pitch rate there; the halving tables' own
    # rounding and the root's stop (2 eps of a step) add less. The limit cycle attracts, so the differences do not
    # build up from switch to switch: measured 2.4e-14 s, against bounds of 3.6e-11 to 9.5e-10 s; a switch located
    # another way would be off by a fraction of a step (2.5e-4 s)
    system, bounds, table = stabilator
    pitch = system.state_index("pitch")
    plain = halvings(table)
    ys = [system.initial_state({"pitch": f"{a}deg"}) for a in (2.0, 4.0, 7.0, 10.0)]
    requests = [(0.0, y, system.initial_mode(0.0, y), SPAN, ()) for y in ys]
    runs = [Propagator(system, bounds, span=SPAN, table=tab).run_batch(requests) for tab in (table, plain)]
    balancing = [scipy.linalg.matrix_balance(table.AT[m].T, permute=False, separate=True)[1][0] for m in range(3)]
    bound = [modal_bound(table.AT[m].T, table.TT[m].T, table.H[m]) for m in range(3)]
    for ours, theirs in zip(*runs):
        t_ours, t_theirs = (np.array([i[0][0] for i in r.instants]) for r in (ours, theirs))
        assert len(t_ours) == len(t_theirs) > 150 and ours.key == theirs.key
        at = np.searchsorted(theirs.t, t_theirs)  # the switching points (the state before each switch)
        pitch_error = np.max([b * np.abs(theirs.y[at] / d).max(axis=1) * d[pitch] for b, d in zip(bound, balancing)],
                             axis=0)
        rate = np.abs(theirs.y[at, system.n_coordinates + pitch])
        atol = pitch_error / rate + 2 * EPS * table.H[:3].max() + EPS * t_theirs
        assert np.all(np.abs(t_ours - t_theirs) <= atol)
