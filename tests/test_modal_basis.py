"""Modal stepping in the exact propagator (aeroelastic.solvers.modal_basis, aeroelastic.solvers.propagate): a
mode's exponential in its real modal basis against expm, the refusal of a defective or ill-conditioned basis,
and runs stepped in modal coordinates against the same runs in physical ones, on both paths of the kernel."""

import math

import numpy as np
import pytest
import scipy.linalg

from aeroelastic.casefiles.loader import load_case
from aeroelastic.solvers import propagate
from aeroelastic.solvers.modal_basis import MODAL_CONDITION, band_dot, band_exponential, band_matrix, modal_basis
from aeroelastic.transient.simulation import simulate_batch
from conftest import EPS
from test_cvode_backend import DELTA, X, analytic_switch_times, freeplay_oscillator

SPEED = 500.0  # m/s: the 48-state stabilator's +-1 deg freeplay limit cycle


@pytest.fixture(scope="module")
def stabilator():
    return load_case("stabilator-freeplay")


def exponential_bound(T, Ab, lam, h):
    """Round-off of T exp(L h) T^-1 against exp(A h) in A's balanced coordinates (Ab = D^-1 A D, D the powers of
    2 that modal_basis balances by), relative to its largest entry: the eigenvectors are those of Ab + E with
    |E| <= n eps |Ab| (the eigensolver's backward error), which moves exp(Ab h) by cond(T) n eps ||Ab h||
    e^(max Re lam h) at most (the first-order perturbation of the exponential of a diagonalizable matrix, Van
    Loan 1977), and the two products with T and T^-1 round by n eps cond(T) each."""
    n, Ah = len(Ab), np.linalg.norm(Ab * h, 2)
    return np.linalg.cond(T) * n * EPS * (2.0 + Ah * math.exp(max(0.0, lam.real.max() * h)))


def test_a_modes_exponential_in_its_modal_basis_is_expm(stabilator):
    # the stabilator's three freeplay modes at 48 states, at their summary step and its eighth, and a random
    # real matrix with a zero, a real and complex eigenvalues: Phi and Gamma c from the eigenvalues against
    # scipy's expm of [[A, c], [0, 0]] h, within the basis's round-off (exponential_bound: 3.7e-9 to 5e-9 of the
    # largest entry for the stabilator, measured 2e-12 to 6e-12; a pair's rotation of
    # the wrong sign or a wrong phi1 is off by |A h|, order one)
    system = stabilator.compile().at(speed=SPEED)
    rng = np.random.default_rng(3)
    Q = rng.normal(size=(6, 6))
    cases = [system.state_matrix((m,)) + (4.9e-4,) for m in range(3)]
    B = np.zeros((6, 6))
    B[:2, :2], B[2:4, 2:4], B[4, 4], B[5, 5] = [[-0.1, 7.0], [-7.0, -0.1]], [[0.5, 2.0], [-2.0, 0.5]], 0.0, -2.0
    cases.append((Q @ B @ np.linalg.inv(Q), rng.normal(size=6), 0.25))
    for A, c, h in cases:
        n = len(A)
        T, Ti, L, cond = modal_basis(A)
        assert cond <= MODAL_CONDITION
        np.testing.assert_allclose(band_matrix(L), Ti @ A @ T, rtol=0,
                                   atol=cond * n * EPS * np.abs(A).max() * 4)  # block-diagonal: L = T^-1 A T
        Ab, (d, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
        lam = np.linalg.eigvals(Ab)
        for tau in (h, h / 8):
            aug = np.zeros((n + 1, n + 1))
            aug[:n, :n], aug[:n, n] = A, c
            X = scipy.linalg.expm(aug * tau)
            E, G = band_exponential(L, tau)
            bound = exponential_bound(T, Ab, lam, tau)
            phi, ref = (T @ band_matrix(E) @ Ti) * d[None, :] / d[:, None], X[:n, :n] * d[None, :] / d[:, None]
            assert np.abs(phi - ref).max() <= bound * np.abs(ref).max()
            gamma = T @ band_dot(G, Ti @ c)
            scale = max(np.abs(X[:n, n] / d).max(), np.abs(c / d).max() * tau)
            assert np.abs((gamma - X[:n, n]) / d).max() <= bound * scale


def test_a_defective_or_ill_conditioned_matrix_has_no_modal_basis():
    # a free body's Jordan block (x'' = 0), alone and beside an oscillator, and a pair of eigenvalues 1e-9
    # apart with nearly parallel eigenvectors (cond ~ 1e9): refused, the modes stepped in the physical basis
    jordan = np.array([[0.0, 1.0], [0.0, 0.0]])
    assert modal_basis(jordan) is None
    assert modal_basis(scipy.linalg.block_diag(jordan, [[0.0, 1.0], [-4.0, -0.1]])) is None
    near = np.array([[-1.0, 1.0], [0.0, -1.0 - 1e-9]])
    assert modal_basis(near) is None
    assert modal_basis(near, limit=1e12) is not None  # the limit alone refuses it
    assert modal_basis(np.array([[0.0, 1.0], [-4.0, -0.1]])) is not None


def summaries(case, starts, modal, monkeypatch, span=2.0, compiled=None):
    """A batch of summaries of ``case`` at SPEED on a new system (its own tables), every mode of at least one
    state stepped in its modal basis where it has one (``modal``) or none (the physical basis)."""
    monkeypatch.setattr(propagate, "MODAL_STATES", 1 if modal else 10 ** 9)
    system = case.compile().at(speed=SPEED)
    out = simulate_batch(system, span, starts, record="summary", solver="exact", compiled=compiled)
    return system, out


def basis_conditions(system):
    """cond(T) of the modes of ``system`` its runs entered, stepped in their modal basis."""
    tables = next(iter(propagate_tables(system).values()))
    built = np.flatnonzero(tables.modal[:len(tables.keys)])
    return [np.linalg.cond(tables.TT[m]) for m in built]


def propagate_tables(system):
    from aeroelastic.solvers.exact import _TABLES

    return _TABLES[system]


def test_stabilator_summaries_in_the_modal_basis_are_the_physical_ones(stabilator, monkeypatch):
    # the 64 starts of the benchmark's batch (2 to 10 deg of pitch, 2 s, about 187 switches each) stepped in the
    # modes' modal bases (cond(T) 7e4 to 1e5) against the physical basis. Each basis rounds the state by about
    # cond eps of its size (modal_basis.MODAL_CONDITION), which moves a switch by that times the pitch's size
    # over its rate at the edge (0.17 rad / 27 rad/s): 1.4e-13 s per switch; the limit cycle attracts, so
    # that does not build up from switch to switch (tests/test_propagate_halvings.py), and 100 times that is
    # the bound (measured 3.6e-14 s; a switch missed or made at the wrong state is off by a fraction of the
    # step, 4.9e-4 s). The final states, the coordinates' peaks and the verdicts' amplitudes agree to 100 cond
    # eps of their size (measured 1.1e-10, 1.8e-12, 7.7e-12 relative), the verdicts are the same, and the other
    # states' peaks are NaN (not tracked in the modal basis) rather than a wrong number
    starts = [{"pitch": f"{a}deg"} for a in np.linspace(2.0, 10.0, 64)]
    _, physical = summaries(stabilator, starts, False, monkeypatch)
    system, modal = summaries(stabilator, starts, True, monkeypatch)
    conds = basis_conditions(system)
    assert len(conds) == 3 and max(conds) < 1e6
    rel = 100 * max(conds) * EPS
    pitch = system.state_index("pitch")
    for a, b in zip(physical, modal):
        assert b.n_events == a.n_events
        y = np.abs(a.y[-1]).max()
        np.testing.assert_allclose(b.event_times(), a.event_times(), rtol=0, atol=rel * 0.17 / 27.0)
        np.testing.assert_allclose(b.y[-1], a.y[-1], rtol=0, atol=rel * y)
        assert b.verdict.kind == a.verdict.kind == "limit_cycle"
        for name in system.coordinates:
            assert math.isclose(b.info["peaks"][name], a.info["peaks"][name], rel_tol=rel)
            assert math.isclose(b.verdict.amplitude[name], a.verdict.amplitude[name], rel_tol=rel, abs_tol=rel * y)
        others = [name for name in system.state_names if name not in system.coordinates and
                  not (name.endswith("_dot") and name[:-4] in system.coordinates)]
        assert all(math.isnan(b.info["peaks"][name]) for name in others)
        assert all(np.isfinite(a.info["peaks"][name]) for name in others)
    assert np.abs(physical[-1].y[-1, pitch]) > 0.0


@pytest.mark.parametrize("compiled", [True, False])
def test_a_freeplay_oscillator_in_its_modal_basis_switches_at_the_analytic_times(compiled, monkeypatch):
    # the dead-band oscillator: its free mode (x'' = 0, a Jordan block) is refused and stepped in the physical
    # basis, its contact modes (x'' = -K/M (x -+ delta)) in their modal ones; the switch times are the analytic
    # ones (tests/test_cvode_backend.py) to round-off of the clock over 1 s (some 30 switches, each a root to
    # 2 eps of a step and a basis change of cond eps: 1e-12 s), the swings' peaks delta + v0 / w to 1e-12, and
    # the same on both kernels' paths
    monkeypatch.setattr(propagate, "MODAL_STATES", 1)
    system = freeplay_oscillator()
    x0 = DELTA + X
    sol = system.simulate(1.0, {"body.x": x0}, record="summary", compiled=compiled)
    tables = next(iter(propagate_tables(system).values()))
    kinds = {str(system.mode_names(key)): bool(tables.modal[m]) for key, m in tables.ids.items() if tables.built[m]}
    assert sorted(kinds.values()) == [False, True, True], kinds
    expected = analytic_switch_times(1.0)
    np.testing.assert_allclose(sol.event_times(), expected[:sol.n_events], rtol=0, atol=1e-12)
    assert sol.n_events == len(expected)
    assert math.isclose(sol.info["peaks"]["body.x"], x0, rel_tol=1e-12)


def test_the_modal_kernels_numba_and_numpy_paths_agree(stabilator, monkeypatch):
    # one source for both: the same arithmetic up to the order of summation in the products, so the switch
    # times agree to round-off (1e-10 s, the batch tests' bound) over 0.25 s from 10 deg (some 25 switches)
    # and so do the coordinates' peaks (1e-9, as tests/test_record.py)
    runs = [summaries(stabilator, [{"pitch": "10deg"}], True, monkeypatch, span=0.25, compiled=c)
            for c in (True, False)]
    (system, [fast]), (_, [plain]) = runs
    lag = next(name for name in system.state_names if name not in system.coordinates and not name.endswith("_dot"))
    assert math.isnan(fast.info["peaks"][lag]) and math.isnan(plain.info["peaks"][lag])  # stepped modally, both
    assert fast.n_events == plain.n_events > 10
    np.testing.assert_allclose(plain.event_times(), fast.event_times(), rtol=0, atol=1e-10)
    for name in system.coordinates:
        assert math.isclose(plain.info["peaks"][name], fast.info["peaks"][name], rel_tol=1e-9)
