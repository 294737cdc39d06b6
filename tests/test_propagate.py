"""The compiled exact propagator's kernel (aeroelastic.propagate) against closed forms
and scipy's matrix exponential, on both of its paths (numba and plain numpy)."""

import math

import numpy as np
import pytest
import scipy.linalg

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import FreeplaySpring, LinearSpring, Mass, ModalStructure, Preload
from aeroelastic.solvers.propagate import POINTS_PER_CYCLE, Propagator
from conftest import EPS
from models import chain
from test_batch import same_runs

NO_BOUNDS = (np.zeros((0, 2)), np.zeros(0))  # rows (k, n_states) and bounds: |rows @ y| <= bound
PATHS = [True, False]  # numba, plain numpy


def spring_mass(preload=0.0, k=100.0, m=1.0):
    g = ae.SystemGraph("sdof")
    mass = g.add(Mass("m", mass=m))
    spring = g.add(LinearSpring("k", stiffness=k))
    g.connect(spring.flange_a, g.ground)
    g.connect(spring.flange_b, mass.flange)
    if preload:
        push = g.add(Preload("p", force=preload))
        g.connect(push.flange, mass.flange)
    return g.compile()


def run_all(system, y0, t_end, *, compiled, bounds=NO_BOUNDS, step=None, t_out=()):
    """Propagate with every mode built beforehand, so the kernel resolves each switch itself."""
    prop = Propagator(system, bounds, span=t_end, step=step, compiled=compiled)
    for m in range(3):
        prop.table.build((m,))
    run = prop.run(0.0, y0, system.initial_mode(0.0, y0), t_end, t_out)
    return run, np.array([inst[0][0] for inst in run.instants])


@pytest.mark.parametrize("compiled", PATHS)
def test_one_mode_matches_scipy_expm_and_the_closed_form(compiled):
    # two masses: against scipy's exponential at each output time. Each exponential's forward error is
    # its phase's, eps |lam| t for a normal matrix, times cond(V) for this one's eigenvectors, times
    # n = 4 for p(n): over 7.3 s (|lam| t = 88, cond(V) = 13) 1e-12 of the amplitude for each, 2e-12 for
    # the two (scipy's expm measured 8e-13 against 40-digit mpmath, ours 2e-13; the difference 9.6e-13
    # under OpenBLAS's Haswell, SkylakeX, Sandybridge, Prescott and Nehalem kernels alike)
    system = chain()
    A, c = system.state_matrix()
    y0 = np.array([0.1, -0.05, 0.3, 0.0])
    t = np.linspace(0.0, 7.3, 74)
    run = Propagator(system, NO_BOUNDS, span=7.3, compiled=compiled).run(0.0, y0, (), 7.3, t)
    ref = np.array([scipy.linalg.expm(A * tt) @ y0 for tt in t])
    assert run.outcome == "done"
    np.testing.assert_array_equal(run.t, t)
    lam, V = np.linalg.eig(A)
    bound = 2 * len(y0) * np.linalg.cond(V) * np.abs(lam).max() * t[-1] * EPS
    assert np.abs(run.y - ref).max() <= bound * np.abs(ref).max()
    # a preloaded spring-mass, y' = A y + c with c from the load: x = x* + (x0 - x*) cos wt + v0/w sin wt,
    # x* = P/k; the propagation's phase error as above, n = 3 for the state and the load's constant
    # (cond(V) = 10, w t = 73): 4.9e-13, and the closed form's cos and sin of w t, eps w t; measured 2.1e-13
    P, k, w = 3.0, 100.0, 10.0
    system = spring_mass(preload=P, k=k)
    x0, v0 = 0.1, -0.05
    run = Propagator(system, NO_BOUNDS, span=7.3, compiled=compiled).run(0.0, np.array([x0, v0]), (), 7.3, t)
    x = P / k + (x0 - P / k) * np.cos(w * t) + v0 / w * np.sin(w * t)
    lam, V = np.linalg.eig(system.state_matrix()[0])
    bound = (3 * np.linalg.cond(V) + 1) * w * t[-1] * EPS
    assert np.abs(run.y[:, 0] - x).max() <= bound * np.abs(x).max()


@pytest.mark.parametrize("compiled", PATHS)
def test_freeplay_oscillator_switch_times_and_period(compiled):
    # mass 2 kg, stop 800 N/m (w = 20 rad/s), band +-0.01 m, released at rest at 0.05 m (X = 0.04 m past
    # the edge): the edges are crossed at pi/(2w), then alternately after 2 delta/(w X) (across the band)
    # and pi/w (around the outside); the period is T = 2 pi/w + 4 delta/(w X)
    system = load_case("freeplay-oscillator").compile()
    w, d, X = 20.0, 0.01, 0.04
    run, times = run_all(system, system.initial_state({"body.x": d + X}), 20.0, compiled=compiled)
    expected, t = [], np.pi / (2 * w)
    while t <= 20.0:
        expected.append(t)
        t += (2 * d / (w * X), np.pi / w)[(len(expected) - 1) % 2]
    # 220 switches, each located to round-off on the exact trajectory. The clock is a sum of steps h =
    # 2 pi / (40 w) (POINTS_PER_CYCLE), each addition rounded to half an ulp of t <= 20 s, and each step's
    # exponential moves the state by ~n eps of its size, a crossing by that over the edge speed w X: over
    # the 2550 steps at most 4.6e-12 s (measured 6e-13, the roundings partly cancelling); a period's ends
    # differ by T / h = 53 of them and their two crossings, 4.8e-13 of T at most (measured 4e-14)
    h = 2 * np.pi / (POINTS_PER_CYCLE * w)
    per_step = 0.5 * np.spacing(20.0) + 2 * EPS * (d + X) / (w * X)
    np.testing.assert_allclose(times, expected, rtol=0, atol=20.0 / h * per_step)
    T = 2 * np.pi / w + 4 * d / (w * X)
    np.testing.assert_allclose(np.diff(times[::4]), T, rtol=2 * (T / h + 2) * per_step / T)
    # energy of the undamped stop is conserved at every output: 1/2 k X^2, to the exponentials' rounding of
    # the amplitude, n eps a step at most, twice that on the quadratic energy: 2.3e-12 over the 2550 steps
    # (measured 7.6e-14: the roundings of a step's rotation mostly cancel)
    energy = np.array([system.energy(y) for y in run.y])
    assert np.abs(energy / (0.5 * 800.0 * X**2) - 1).max() <= 2 * 2 * EPS * 20.0 / h


def test_both_paths_give_the_same_switch_times():
    # the seed's Fig. 2 run (435 switches in 600 s); the paths differ only in the order of summation
    # of the matrix-vector products, so the times agree to round-off amplified over the run
    case = load_case("fung-bridge-freeplay")
    system = case.compile().at(speed=175.0)
    y0 = system.initial_state(case.initial)
    (fast, t_fast), (plain, t_plain) = (run_all(system, y0, 600.0, compiled=c) for c in PATHS)
    assert len(t_fast) == len(t_plain) == 435
    # the same clock (the same additions on both paths) and states apart by each step's products, gamma_n
    # of |Phi| |y| on each path (n eps between them), carried onward by the modes' propagators at most
    # kappa-fold relatively (kappa the largest condition number of a mode's balanced eigenvectors, 57): after
    # i steps the pitch is apart by at most i n eps kappa of its size so far, which moves a crossing by that
    # over the pitch rate there; the roots' stop (2 eps of a step) and the clock (eps of t) add theirs. The
    # switching points are samples of the record, whose samples are the steps (no output times asked):
    # up to 2e-10 s at the end, measured 1.4e-13 s under OpenBLAS's Haswell, SkylakeX, Sandybridge, Prescott
    # and Nehalem kernels; a path that mislocates a switch is off by a fraction of a step (0.18 s)
    pitch = system.state_index("section.structure.alpha")
    step = np.searchsorted(plain.t, t_plain)
    kappa = max(np.linalg.cond(np.linalg.eig(scipy.linalg.matrix_balance(system.state_matrix(key)[0])[0])[1])
                for key in {inst[0][2] for inst in plain.instants})
    size = np.maximum.accumulate(np.abs(plain.y[:, pitch]))[step]
    rate = np.abs(plain.y[step, system.n_coordinates + pitch])
    n = plain.y.shape[1]
    atol = step * n * EPS * kappa * size / rate + 2 * EPS * np.diff(plain.t).max() + EPS * t_plain
    assert np.all(np.abs(t_fast - t_plain) <= atol)
    np.testing.assert_allclose(fast.y[-1], plain.y[-1], rtol=0, atol=1e-10 * np.abs(plain.y[-1]).max())


@pytest.mark.parametrize("compiled", PATHS)
def test_a_bound_touched_between_two_samples_is_found(compiled):
    # x = X sin(w t) against the bound 0.999 X, sampled every 0.375 periods: both samples around the first
    # peak are inside the bound, only the guard's minimum between them is not. The crossing is at
    # asin(0.999)/w, found to round-off.
    system = spring_mass(k=100.0)
    w, X = 10.0, 0.02
    y0 = np.array([0.0, X * w])
    period = 2 * np.pi / w
    bounds = (np.array([[1.0, 0.0]]), np.array([0.999 * X]))
    prop = Propagator(system, bounds, span=5.0, step=0.375 * period, compiled=compiled)
    run = prop.run(0.0, y0, (), 5.0)
    assert run.outcome == "exceeded" and list(run.slots) == [0]
    # round-off: the guard is the Taylor series of x over the step (terms W_k with |x| parts up to
    # X (w h)^k / k!, summed until below eps: K terms, magnitudes summing to X exp(w h)), which Horner's rule
    # evaluates to gamma_2K of that (Higham, 2002, eq. 5.3); over the guard's slope X w sqrt(1 - 0.999^2) at
    # the root this moves the instant by K eps exp(w h) / (w sqrt(1 - 0.999^2)) (9e-13 of t, measured 3e-16);
    # the Newton stop (2 eps of the step) and the clock add 2 eps h, asin's amplification 1 / sqrt(1 - 0.999^2)
    # of 0.999's rounding and its own 4 ulp 30 half-ulps of t. The state at the root is the bound, to the same
    # series' rounding and the guard's slope over the stop. A missed minimum is off by a step
    h = 0.375 * period
    K = next(k for k in range(1, 100) if (w * h) ** k / math.factorial(k) < EPS)
    slope = X * w * math.sqrt(1 - 0.999**2)
    t_atol = K * EPS * math.exp(w * h) * X / slope + 2 * EPS * h + 15 * EPS * np.arcsin(0.999) / w
    assert run.t[-1] == pytest.approx(np.arcsin(0.999) / w, rel=0, abs=t_atol)
    assert run.y[-1][0] == pytest.approx(0.999 * X, rel=0, abs=2 * K * EPS * math.exp(w * h) * X + slope * 2 * EPS * h)


@pytest.mark.parametrize("compiled", PATHS)
def test_long_steps_give_the_same_switch_times(compiled):
    # a step of 0.2 s is longer than the time around the outside (pi/w = 0.157 s): each return to the
    # edge falls within the step it started in, from the surface (the root of the guard's series over s)
    system = load_case("freeplay-oscillator").compile()
    y0 = system.initial_state({"body.x": 0.05})
    _, fine = run_all(system, y0, 5.0, compiled=compiled)
    _, coarse = run_all(system, y0, 5.0, compiled=compiled, step=0.2)
    assert len(fine) == len(coarse) == 55
    # the two clocks' rounding (test_freeplay_oscillator_switch_times_and_period: half an ulp of t <= 5 s a
    # step, 640 default steps: 2.8e-13 s) and the states' at each root, a few eps over the edge speed
    # (measured 2e-14 s); 1e-12 s is 3.5 times the clocks' bound
    np.testing.assert_allclose(coarse, fine, rtol=0, atol=1e-12)


@pytest.mark.parametrize("compiled", PATHS)
def test_a_graze_between_two_samples_with_an_extremum_of_each_sign_is_found(compiled):
    # x = X sin(w t) against the bound (1 - 1e-6) X, sampled every 0.9 periods: the first interval holds the
    # peak (above the bound for 2 sqrt(2e-6)/w = 2.8e-4 s) and the trough, the guard's samples are both positive
    # and its rates at them of the same sign, so neither the samples nor their slopes show it; the bound of the
    # guard's fourth derivative over the step does. The crossing is at asin(1 - 1e-6)/w, found to round-off
    # amplified by the shallow slope there (sqrt(2e-6) of the peak's): 1e-11 relative (measured 5e-14).
    # Touching the bound exactly (a tangency: the guard's minimum is zero to round-off) does not switch, and
    # neither does a bound 1e-3 above the peak.
    system = spring_mass(k=100.0)
    w, X = 10.0, 0.02
    y0 = np.array([0.0, X * w])
    step = 0.9 * 2 * np.pi / w
    for margin, crossed in ((1e-6, True), (0.0, False), (-1e-3, False)):
        bounds = (np.array([[1.0, 0.0]]), np.array([(1 - margin) * X]))
        run = Propagator(system, bounds, span=5.0, step=step, compiled=compiled).run(0.0, y0, (), 5.0)
        if crossed:
            assert run.outcome == "exceeded" and list(run.slots) == [0]
            assert run.t[-1] == pytest.approx(np.arcsin(1 - margin) / w, rel=1e-11)
        else:
            assert run.outcome == "done" and run.t[-1] == 5.0


@pytest.mark.parametrize("compiled", PATHS)
def test_an_excursion_past_the_edge_shorter_than_a_sample_gives_both_switches(compiled):
    # a mass (2 kg) on a spring of 50 N/m (w1 = 5 rad/s) with a stop of 800 N/m beyond +-0.01 m, undamped,
    # from the centre at the speed that carries it 1e-6 of the band past the edge: it enters the stop at
    # t1 = asin(d/X)/w1 and the stiffer mode (w2 = sqrt(850/2)) turns it back after
    # tau = 2 atan(v_e/(w2 |u*|))/w2, v_e the entry speed and u* = -k1 d/(k1 + k2) the stop's equilibrium
    # (5.7e-4 s, against samples of 0.3 s, the longest the stiff mode's series allows). Both switches fall
    # inside one sample interval of the band's mode, at the closed-form times to round-off over the
    # shallow entry: each of the t1 / h steps before it (h = min(span / 200, 2 pi / (40 w2)) by default)
    # rounds the state by ~2 eps of X, which moves the crossing by that over the entry speed
    # v_e = w1 sqrt(X^2 - d^2) = 7e-5 m/s; and asin near 1 amplifies the closed form's own rounding by
    # 1/sqrt(1 - (d/X)^2) = 707: 3.9e-12 s in all (measured 3.7e-13 s at the default step)
    m, k1, k2, d, eps = 2.0, 50.0, 800.0, 0.01, 1e-6
    g = ae.SystemGraph("graze", units="SI")
    body = g.add(ModalStructure("body", coordinates=["x"], mass=[[m]], stiffness=[[k1]], damping=[[0.0]],
                                quantities=["displacement"]))
    stop = g.add(FreeplaySpring("stop", stiffness=k2, half_width=d, quantity="displacement"))
    g.connect(stop.flange_a, g.ground)
    g.connect(stop.flange_b, body.port["x"])
    system = g.compile()
    w1, w2, X = np.sqrt(k1 / m), np.sqrt((k1 + k2) / m), d * (1 + eps)
    t1 = np.arcsin(d / X) / w1
    tau = 2 * np.arctan(w1 * np.sqrt(X**2 - d**2) / (w2 * k1 * d / (k1 + k2))) / w2
    y0 = np.array([0.0, X * w1])
    v_e = w1 * np.sqrt(X**2 - d**2)
    steps = t1 / min(1.0 / 200, 2 * np.pi / (POINTS_PER_CYCLE * w2))
    atol = steps * 2 * EPS * X / v_e + EPS / np.sqrt(1 - (d / X) ** 2) / w1
    for step in (None, 0.3):
        _, times = run_all(system, y0, 1.0, compiled=compiled, step=step)
        np.testing.assert_allclose(times[:2], [t1, t1 + tau], rtol=0, atol=atol)


def test_mode_tables_are_made_once_per_system_and_step_and_reused_bit_for_bit(monkeypatch):
    # the second run and a batch on the same system build no mode (the kept table), and step by the same
    # arrays, so the second run's switch times equal the first run's exactly (the batch's to round-off: its
    # members in one mode step as one matrix-matrix product, summed in another order); another step is
    # another table
    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.transient.simulation import simulate_batch
    from aeroelastic.solvers.propagate import ModeTable

    case = load_case("fung-bridge-freeplay")
    system = case.compile().at(speed=175.0)
    built = []
    make = ModeTable._build
    monkeypatch.setattr(ModeTable, "_build", lambda self, m, key: built.append(key) or make(self, m, key))
    first = system.simulate(60.0, case.initial)
    n_first = len(built)
    again = system.simulate(60.0, case.initial)
    batch = simulate_batch(system, 60.0, [case.initial] * 3)
    assert n_first == 3 and len(built) == n_first  # the three freeplay modes, once
    assert np.array_equal(again.event_times(), first.event_times()) and np.array_equal(again.y[-1], first.y[-1])
    same_runs([first] * 3, batch)
    system.simulate(60.0, case.initial, max_step=0.05)
    assert len(built) == 2 * n_first


def test_a_new_system_object_with_the_same_matrices_reuses_the_modes_exponentials_to_the_bit(monkeypatch):
    # system.at at the same speed again is another system (its own mode tables), with the same matrices: the
    # exponentials and guard series made from them (kept by their bytes and the step's parameters) are not
    # made again, and its run is the first system's to the bit; another speed (other matrices) or another span
    # (another default step) makes its own
    from aeroelastic.solvers import propagate

    case = load_case("fung-bridge-freeplay")
    base = case.compile()
    propagate._MADE.clear()
    made = []
    make = propagate.ModeTable._exponential
    monkeypatch.setattr(propagate.ModeTable, "_exponential", lambda self, *args: made.append(1) or make(self, *args))
    first = base.at(speed=175.0).simulate(60.0, case.initial, solver="exact")
    assert len(made) == 3  # the three freeplay modes
    again = base.at(speed=175.0).simulate(60.0, case.initial, solver="exact")
    assert len(made) == 3
    assert np.array_equal(again.event_times(), first.event_times()) and np.array_equal(again.y, first.y)
    base.at(speed=174.0).simulate(60.0, case.initial, solver="exact")
    assert len(made) == 6
    base.at(speed=175.0).simulate(1.0, case.initial, solver="exact")  # span / 200 sets the step
    assert len(made) > 6


def test_a_small_systems_modes_are_made_with_their_neighbours_and_run_the_same(monkeypatch):
    # Fig. 2's bridge (6 states) entering its band's inside makes the modes below and above with it, so the
    # kernel switches into them itself instead of handing the switch back to Python (one segment, not three);
    # the switches it resolves are those Python resolves, to the bit (the same transition, projection and
    # guards)
    from aeroelastic.solvers import exact, propagate

    case = load_case("fung-bridge-freeplay")
    base = case.compile()
    segments = []
    split = exact.ExactBackend.segments
    monkeypatch.setattr(exact.ExactBackend, "segments",
                        lambda self, *a, **k: segments.append(1) or split(self, *a, **k))
    eager = base.at(speed=175.0).simulate(60.0, case.initial, solver="exact")
    assert len(segments) == 1 and {e.after for e in eager.events} == {"below", "inside", "above"}
    monkeypatch.setattr(propagate, "NEIGHBOURS_STATES", 0)
    segments.clear()
    lazy = base.at(speed=175.0).simulate(60.0, case.initial, solver="exact")
    assert len(segments) == 3
    assert np.array_equal(lazy.event_times(), eager.event_times()) and np.array_equal(lazy.y, eager.y)


def test_a_system_nobody_holds_is_freed_with_its_kept_tables():
    # the tables kept with a system (exact.mode_tables) hold it weakly: a system no caller holds goes, tables
    # and all, at the next collection; before, each one a process ran stayed (a sweep's speeds, a script's
    # fresh systems), the cycle collector's work growing with them
    import gc
    import weakref

    from aeroelastic.solvers.exact import tables_kept

    case = load_case("fung-bridge-freeplay")
    system = case.compile().at(speed=175.0)
    system.simulate(60.0, case.initial, solver="exact")
    assert tables_kept(system)
    gone = weakref.ref(system)
    del system
    gc.collect()
    assert gone() is None


def test_the_sampling_step_read_off_one_series_is_the_step_of_a_series_summed_at_each_halving():
    # the default step is halved while the probe's Taylor terms over it grow past SERIES_GROWTH: read off the
    # sizes of one series (the terms at h / 2^j are those at h times 2^-jk) it must be the step of the series
    # summed again at each halving (ModeTable._halved), exactly: the same halvings, as each is a power of 2.
    # Random realizations, 2 to 20 states, rates 1e-3 to 1e6 with stiff decays to 1e8 (the lags' kind), so
    # that many take several halvings
    from aeroelastic.solvers.propagate import ModeTable

    rng = np.random.default_rng(7)
    table = ModeTable.__new__(ModeTable)  # only the step's parameters: span and sampling
    table.sampling, halvings = "record", []
    for trial in range(300):
        n = int(rng.integers(2, 21))
        A = rng.normal(size=(n, n)) * 10.0 ** rng.uniform(-3, 6) * 10.0 ** rng.uniform(-3, 3, size=(n, 1))
        if trial % 2:
            A -= np.diag(10.0 ** rng.uniform(0, 8, size=n))
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n] = A, rng.normal(size=n)
        table.span = 10.0 ** rng.uniform(-2, 4)
        B = scipy.linalg.matrix_balance(aug, permute=False)[0]
        fastest = np.abs(np.linalg.eigvals(B[:-1, :-1]).imag).max(initial=0.0)
        h = min(table.span / 200.0, 2 * np.pi / (POINTS_PER_CYCLE * fastest) if fastest > 0 else np.inf)
        with np.errstate(all="ignore"):  # a series past floating point (its fallback), as _build holds them
            direct = ModeTable._halved(B, np.random.default_rng(0).normal(size=n + 1), h)
            assert table._sampling_step(aug) == direct
        halvings.append(np.log2(h / direct))
    assert np.count_nonzero(np.array(halvings) > 3) > 30  # the halving is exercised, not only the first step


@pytest.mark.parametrize("compiled", PATHS)
def test_a_bounce_off_the_surface_shorter_than_a_step_that_ends_back_on_its_side_is_found(compiled):
    # a mass on a spring k1 (w1 = 1 rad/s) pushed by F = 0.02 N towards an equilibrium past the stop's edge
    # d = 0.01 m, started on the edge moving into the band at u = 1e-3 m/s: the band's motion,
    # x - F/k1 = -(F/k1 - d) cos(t) - u sin(t), is back at the edge at t = 2 atan(u / (F/k1 - d)) = 0.19934 s,
    # and the stop (k2 = 0.21 N/m) throws it back in 2 pi / w2 - 0.2 s later, again and again. At a step of
    # 2 pi + 0.1 s the band's own motion is back inside the band at the step's end: the guard that started on
    # its surface reads positive at both samples, and only the bound of its derivatives over the step shows
    # the return. Against the same run at a 100 x shorter step: every switch, to the rounding of the two
    # clocks, sums of 20 s / h steps each rounded to half an ulp of t <= 20 s (the short step 0.064 s:
    # 5.6e-13 s), of each step's exponential, ~2 eps of the state |y| <= F/k1 that moves the motion along
    # its orbit by that over the phase speed w1 (F/k1 - d) (2.8e-13 s over the short steps), and of the
    # roots, eps 2d over speeds >= u = 1e-3 m/s each: 9e-13 s (measured 4.8e-13 s; the errors grow with t,
    # an entry's mirrored at the exit)
    m, k1, k2, d, F, u = 1.0, 1.0, 0.21, 0.01, 0.02, 1e-3
    g = ae.SystemGraph("bounce", units="SI")
    body = g.add(ModalStructure("body", coordinates=["x"], mass=[[m]], stiffness=[[k1]], damping=[[0.0]],
                                quantities=["displacement"]))
    stop = g.add(FreeplaySpring("stop", stiffness=k2, half_width=d, quantity="displacement"))
    push = g.add(Preload("push", force=F))
    g.connect(stop.flange_a, g.ground)
    g.connect(stop.flange_b, push.flange, body.port["x"])
    system = g.compile()
    start, step = {"body.x": d, "body.x_dot": -u}, 2 * np.pi + 0.1
    coarse = system.simulate(20.0, start, solver="exact", max_step=step, compiled=compiled).event_times()
    fine = system.simulate(20.0, start, solver="exact", max_step=step / 100, compiled=compiled).event_times()
    assert len(coarse) == len(fine) == 7
    assert fine[0] == pytest.approx(2 * np.arctan(u / (F / k1 - d)), abs=1e-12)  # 0.2 s: a few steps
    steps = 20.0 / (step / 100) + 20.0 / step
    per_step = 0.5 * np.spacing(20.0) + 2 * EPS * (F / k1) / (np.sqrt(k1 / m) * (F / k1 - d))
    np.testing.assert_allclose(coarse, fine, rtol=0, atol=steps * per_step + len(fine) * 2 * EPS * 2 * d / u)


@pytest.mark.parametrize("rational", ["roger", "burkhart"])
def test_a_batch_members_modal_rate_carried_through_its_steps_bounds_its_turns_fourth_derivative(rational):
    # The turn test of a summary batch's member (turning_peaks) widens a coordinate's cubic by a bound of its
    # fourth derivative in s over the step from the sizes of the state's rate's blocks in the mode's modal basis,
    # carried through the steps by each block's e^(Re lambda h), with allowances for the rounding (the steps'
    # states' sizes at most the largest so far) and the basis' residual. Against the
    # fourth derivative itself, from the coordinate's exact Taylor series over each step (its rows, to
    # round-off) on 401 points of the step, over 60 steps of each of the 48-state stabilator's modes from a
    # state of its limit cycle: never below it (a bound that fell below would skip a turn that changes a peak;
    # the grid's spacing of 1/400 step misses a smooth maximum by a relative (1/800)^2 f6/f4 at most, far below
    # the 1e-3 asked of the margin), and within a factor 10 of it at the median, as tight as skipping turns
    # needs (measured 1.002 to 3.5 times it, median 1.36, over the 1 440 steps and coordinates). The same on
    # Burkhart's fit of it (144 states), whose allowances are the largest (up to 4e-6 of the bound): 1.004 to 90
    # times it, median 1.98
    from aeroelastic.solvers import exact
    from aeroelastic.solvers import propagate as P

    edit = None if rational == "roger" else (
        lambda data: (data["aero"].update(rational="burkhart"), data["aero"].pop("n_lags")))
    case = load_case("stabilator-freeplay", edit=edit)
    system = case.compile()
    start = system.simulate(0.4, case.initial, record="summary", solver="exact")
    n = system.n_states
    table = next(tab for tab in exact._TABLES[system].values() if tab.sampling == "motion")  # the summary's
    modes = [table.build(key) for key in list(table.keys)]
    assert len(modes) == 3  # the band and the two contacts
    ratios = []
    s = np.linspace(0.0, 1.0, 401)
    for m in modes:
        assert table.KM[m], "every mode of the stabilator has a modal basis"
        h, K = table.H[m], int(table.KP[m])
        Um, Ms = np.zeros((1, n)), np.zeros((1, 7))
        y, t = start.y[-1].copy(), 0.0
        P._modal_entry(0, m, y[None, :], t, table.inv_d, table.TiT, table.band, table.zc, table.KM, Um, Ms)
        reach = 0.0
        for _ in range(60):
            reach = max(reach, np.max(np.abs(y) * table.inv_d[m, :n]))
            for q in range(len(table.turning)):
                a = np.empty(P.MAX_TERMS)
                P.guard_series(table.Tp, m, q, K, y, a)
                k = np.arange(4, K)
                fourth = np.abs(((k * (k - 1) * (k - 2) * (k - 3) * a[4:K])[None, :] * s[:, None] ** (k - 4)).sum(1))
                bound = P._modal_turn_bound(table.TB, m, q, Um, Ms, 0, t, h, reach)
                assert bound >= fourth.max() * (1.0 - 1e-3), (m, q, bound, fourth.max())
                ratios.append(bound / fourth.max())
            P._modal_advance(0, m, table.MD, table.MG, Um, Ms)
            y, t = table.PhiT[m].T @ y + table.gam[m], t + h
    assert np.median(ratios) < 10.0, np.median(ratios)
