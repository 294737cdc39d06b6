"""Benchmarks: our solver against a plain baseline, run in the same process.

Each line: name, our wall time, the baseline's, their ratio (ours/baseline, < 1
means we are faster) and both errors against a reference solution. Every row's
baseline is a plain script a user could write (solve_ivp, scikit-sundae or
numpy by hand). Machines here are shared and noisy: ours and the baseline run
interleaved, ours then the baseline, ``--repeat`` times, and each keeps its
best, so a burst of load falls on both alike.

BLAS runs on one thread: for the small matrices here two OpenBLAS threads
contending for two shared cores made a 7 x 7 ``expm`` 10-50 x slower and swung
ratios between runs. With threadpoolctl installed the limit is set around
each timing; without it the environment variables are set here, before numpy
is imported (a value already in the environment is kept).

    python benchmarks/run.py [--json] [--repeat N] [--only NAME]
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402  after the BLAS thread settings

try:
    from threadpoolctl import threadpool_limits
except ImportError:  # the environment variables above hold instead
    threadpool_limits = None

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the shared test models

BENCHMARKS = {}


def benchmark(name):
    def register(func):
        BENCHMARKS[name] = func
        return func

    return register


def _timed(func):
    if threadpool_limits is None:
        t0 = time.perf_counter()
        out = func()
        return time.perf_counter() - t0, out
    with threadpool_limits(limits=1, user_api="blas"):
        t0 = time.perf_counter()
        out = func()
        return time.perf_counter() - t0, out


def best_of(repeat, func):
    """Best time of ``repeat`` runs of ``func`` alone, and its last result."""
    best, out = np.inf, None
    for _ in range(repeat):
        elapsed, out = _timed(func)
        best = min(best, elapsed)
    return best, out


def interleaved(repeat, ours, baseline):
    """(best time of ours, its result, best time of the baseline, its result),
    the two run alternately ``repeat`` times."""
    t_ours = t_base = np.inf
    out_ours = out_base = None
    for _ in range(repeat):
        elapsed, out_ours = _timed(ours)
        t_ours = min(t_ours, elapsed)
        elapsed, out_base = _timed(baseline)
        t_base = min(t_base, elapsed)
    return t_ours, out_ours, t_base, out_base


# -- freeplay oscillator ------------------------------------------------------------
M, K, DELTA, X, T_END, RTOL = 2.0, 800.0, 0.01, 0.04, 20.0, 1e-8


def freeplay_reference_times(t_end):
    w = np.sqrt(K / M)
    t, out, dwell = np.pi / (2 * w), [], [2 * DELTA / (w * X), np.pi / w]
    while t <= t_end:  # alternately across the band and around the outside
        out.append(t)
        t += dwell[(len(out) - 1) % 2]
    return np.array(out)


def freeplay_scipy_script(t_end):
    """What a user would write by hand: solve_ivp with events, restarting at each edge."""
    from scipy.integrate import solve_ivp

    def f(t, y):
        x, v = y
        force = K * (x - DELTA) if x > DELTA else K * (x + DELTA) if x < -DELTA else 0.0
        return [v, -force / M]

    def upper(t, y):
        return y[0] - DELTA

    def lower(t, y):
        return y[0] + DELTA

    upper.terminal = lower.terminal = True
    t, y, times = 0.0, np.array([DELTA + X, 0.0]), []
    while t < t_end:
        sol = solve_ivp(f, (t, t_end), y, events=[upper, lower], rtol=RTOL, atol=RTOL * 1e-3)
        if sol.status != 1:
            break
        hits = [(te[0], ye[0]) for te, ye in zip(sol.t_events, sol.y_events) if len(te)]
        t, y = min(hits, key=lambda h: h[0])
        times.append(t)
        y = y.copy()
        y[0] += np.sign(y[1]) * 1e-12  # step off the surface so the restart does not re-trigger
    return np.array(times)


@benchmark("freeplay-oscillator-20s")
def bench_freeplay(repeat):
    from aeroelastic.casefiles.loader import load_case

    case = load_case("freeplay-oscillator")
    system = case.compile()
    ref = freeplay_reference_times(T_END)

    def ours():
        return system.simulate(T_END, {"body.x": DELTA + X}, rtol=RTOL).event_times()

    t_ours, times, t_base, base = interleaved(repeat, ours, lambda: freeplay_scipy_script(T_END))
    n = min(len(ref), len(times), len(base))
    err = np.abs(times[:n] - ref[:n]).max()
    err_base = np.abs(base[:n] - ref[:n]).max()
    return dict(ours_s=t_ours, baseline_s=t_base, error=err, baseline_error=err_base,
                note=f"{n} switching times vs analytic, rtol {RTOL:g}; baseline solve_ivp RK45 script")


@benchmark("exudyn-freeplay-oscillator-20s")
def bench_exudyn(repeat):
    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.transient.exudyn_backend import simulate_exudyn

    system = load_case("freeplay-oscillator").compile()
    ref = freeplay_reference_times(T_END)
    step = 1e-3

    def ours():
        return simulate_exudyn(system, T_END, {"body.x": DELTA + X}, step=step).event_times()

    t_ours, times, t_base, base = interleaved(repeat, ours, lambda: freeplay_scipy_script(T_END))
    n = min(len(ref), len(times), len(base))
    return dict(ours_s=t_ours, baseline_s=t_base, error=float(np.abs(times[:n] - ref[:n]).max()),
                baseline_error=float(np.abs(base[:n] - ref[:n]).max()),
                note=f"Exudyn generalized-alpha at a fixed step {step:g} s ({len(times)} switches, every one seen, "
                     "step-accurate) vs the solve_ivp RK45 script; error = switch times against the analytic ones")


@benchmark("compile-150-states")
def bench_compile(repeat):
    import aeroelastic as ae
    from aeroelastic.components import ModalStructure

    n = 75
    rng = np.random.default_rng(1)
    Mm = np.eye(n) + 0.01 * np.diag(rng.uniform(0, 1, n))
    Km = np.diag(rng.uniform(1, 1e3, n))

    def ours():
        g = ae.SystemGraph("big")
        g.add(ModalStructure("wing", coordinates=[f"q{i}" for i in range(n)], mass=Mm, stiffness=Km,
                             damping_ratio=0.01))
        return g.compile().state_matrix()[0]

    def baseline():  # the same first-order matrix written out by hand
        import scipy.linalg
        w2, phi = scipy.linalg.eigh(Km, Mm)
        Mp = Mm @ phi
        C = Mp @ np.diag(0.02 * np.sqrt(w2)) @ Mp.T
        Minv = np.linalg.inv(Mm)
        return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Km, -Minv @ C]])

    t_ours, A, t_base, B = interleaved(repeat, ours, baseline)
    return dict(ours_s=t_ours, baseline_s=t_base, error=float(np.abs(A - B).max()), baseline_error=0.0,
                note="graph build + compile + state matrix vs hand-written numpy")


# -- the seed's Fig. 2 history ------------------------------------------------------
FIG2_SPEED, FIG2_T = 175.0, 600.0


def fig2_scipy_script(A, c, lo, hi, alpha, y0, t_end, rtol, method="RK45"):
    """A careful user's own script of the same equations: the three modes'
    matrices, and solve_ivp restarted at each band edge with the edges that can
    end the current mode as directional events."""
    from scipy.integrate import solve_ivp

    def edge(level, direction):
        def g(t, y):
            return y[alpha] - level

        g.terminal, g.direction = True, direction
        return g

    leave = {0: [edge(lo, 1)], 1: [edge(hi, 1), edge(lo, -1)], 2: [edge(hi, -1)]}
    after = {0: [1], 1: [2, 0], 2: [1]}
    t, y, times = 0.0, np.array(y0, dtype=float), []
    mode = 2 if y[alpha] > hi else 0 if y[alpha] < lo else 1
    while t < t_end:
        Am, cm = A[mode], c[mode]
        sol = solve_ivp(lambda t, y: Am @ y + cm, (t, t_end), y, events=leave[mode], rtol=rtol, atol=rtol * 1e-3,
                        method=method)
        if sol.status != 1:
            y = sol.y[:, -1]
            break
        i = min((k for k in range(len(sol.t_events)) if len(sol.t_events[k])), key=lambda k: sol.t_events[k][0])
        t, y = sol.t_events[i][0], sol.y_events[i][0]
        times.append(t)
        mode = after[mode][i]
    return np.array(times), y


def bench_fig2(repeat, method):
    from aeroelastic.casefiles.loader import load_case

    case = load_case("fung-bridge-freeplay")
    system = case.compile().at(speed=FIG2_SPEED)
    y0 = system.initial_state(case.initial)
    fp = system.switching.components[0]
    lo, hi = fp.edges
    alpha = system.state_index("alpha")
    A = [system.state_matrix((m,))[0] for m in range(3)]
    c = [system.state_matrix((m,))[1] for m in range(3)]
    ref = system.simulate(FIG2_T, case.initial, solver="exact")
    ref_times, ref_final = ref.event_times(), ref.y[-1]
    scale = np.abs(ref_final).max()

    def error(times, final):
        n = min(len(ref_times), len(times))
        return max(np.abs(times[:n] - ref_times[:n]).max(), np.abs(final - ref_final).max() / scale)

    rtol = 1e-8
    _, (btimes, bfinal) = _timed(lambda: fig2_scipy_script(A, c, lo, hi, alpha, y0, FIG2_T, rtol))
    err_base = error(btimes, bfinal)

    def run(ours_rtol):
        sol = system.simulate(FIG2_T, case.initial, rtol=ours_rtol, atol=ours_rtol * 1e-4, method=method)
        return sol.event_times(), sol.y[-1]

    # CVODE's BDF at the same rtol is less accurate than RK45 here; compare at equal accuracy:
    # the loosest tolerance whose error does not exceed the baseline's
    for ours_rtol in (1e-8, 1e-9, 1e-10, 1e-11, 1e-12):
        times, final = run(ours_rtol)
        err = error(times, final)
        if err <= err_base:
            break
    t_ours, _, t_base, _ = interleaved(repeat, lambda: run(ours_rtol),
                                       lambda: fig2_scipy_script(A, c, lo, hi, alpha, y0, FIG2_T, rtol))
    return dict(ours_s=t_ours, baseline_s=t_base, error=err, baseline_error=err_base,
                note=f"CVODE ({method}) at rtol {ours_rtol:g} vs a solve_ivp RK45 script at rtol {rtol:g}: equal or better "
                     f"accuracy; error = max(switch-time error s, final-state relative error) against the exact "
                     f"propagator; {len(ref_times)} switches")


# BDF, CVODE's default here, is for stiff models; this section is not stiff, and Adams is the method for it
benchmark("fig2-600s-at-175ft/s")(lambda repeat: bench_fig2(repeat, "BDF"))
benchmark("fig2-600s-at-175ft/s-adams")(lambda repeat: bench_fig2(repeat, "Adams"))


def fig2_setup():
    """Fig. 2's system at 175 ft/s, its case, and the inputs of the plain script."""
    from aeroelastic.casefiles.loader import load_case

    case = load_case("fung-bridge-freeplay")
    system = case.compile().at(speed=FIG2_SPEED)
    lo, hi = system.switching.components[0].edges
    A = [system.state_matrix((m,))[0] for m in range(3)]
    c = [system.state_matrix((m,))[1] for m in range(3)]
    script = (A, c, lo, hi, system.state_index("alpha"), system.initial_state(case.initial))
    return system, case, script


@benchmark("fig2-exact-propagator")
def bench_fig2_exact(repeat):
    system, case, script = fig2_setup()
    # the reference is CVODE named: the default solver here is the exact propagator itself, which made this
    # error read 0. CVODE's global error over 600 s and 435 restarts at rtol 1e-11 is 1e-9 to 1.3e-8 s
    # (by path and atol), the floor of what this error can show
    tight = system.simulate(FIG2_T, case.initial, solver="cvode", rtol=1e-11, atol=1e-15)

    def ours():
        return system.simulate(FIG2_T, case.initial, solver="exact").event_times()

    def baseline():  # the fastest plain script of the issue: DOP853 at rtol 1e-7
        return fig2_scipy_script(*script, FIG2_T, 1e-7, method="DOP853")[0]

    t_ours, times, t_base, base = interleaved(repeat, ours, baseline)
    ref = tight.event_times()

    def error(t):
        n = min(ref.size, t.size)
        return float(np.abs(t[:n] - ref[:n]).max())

    return dict(ours_s=t_ours, baseline_s=t_base, error=error(times), baseline_error=error(base),
                note=f"exact matrix-exponential propagation vs a solve_ivp DOP853 script at rtol 1e-7; error = "
                     f"largest switch-time difference (s) from CVODE at rtol 1e-11 (itself 1e-9 to 1e-8 s off); {ref.size} "
                     "switches")


# -- scale: random N-mode wings with 4 Roger lags (n = 6N states), tests/models.py ---------------------
def wing(n_states):
    from models import random_wing

    return random_wing(n_states // 6)


@benchmark("rhs-300-states")
def bench_rhs(repeat):
    system = wing(300)
    y = np.random.default_rng(1).standard_normal(system.n_states) * 1e-2
    key = system.initial_mode(0.0, y)
    A = system.state_matrix(key)[0].copy()
    calls = 2000

    def ours():
        for _ in range(calls):
            out = system.rhs(0.0, y, key)
        return out

    def baseline():  # the floor: one dense matrix-vector product of the same size
        for _ in range(calls):
            out = A @ y
        return out

    t_ours, f, t_base, _ = interleaved(repeat, ours, baseline)
    return dict(ours_s=t_ours / calls, baseline_s=t_base / calls, error=float(np.abs(f - (A @ y + system.state_matrix(key)[1])).max()),
                baseline_error=0.0, note=f"one right-hand side y' = A y + c at n = {system.n_states} vs A @ y alone "
                                         "(s per call); error against A y + c")


def sundae_script(A, c, G, g0, transition, key, y0, t_end, rtol, atol):
    """A user's own scikit-sundae script: BDF with the dense Jacobian, the mode's guards
    as terminal events, a fresh solver restarted at every switch."""
    import sksundae

    t, y, times = 0.0, y0.copy(), []
    while t < t_end:
        Am, cm, Gm, gm = A[key], c[key], G[key], g0[key]

        def rhs(t, y, yp):
            yp[:] = Am @ y + cm

        def jac(t, y, yp, JJ):
            JJ[:, :] = Am

        def events(t, y, ev):
            ev[:] = Gm @ y + gm

        events.terminal, events.direction = [True] * gm.size, [-1] * gm.size
        solver = sksundae.cvode.CVODE(rhs, method="BDF", rtol=rtol, atol=atol, jacfn=jac, eventsfn=events,
                                      num_events=gm.size, max_num_steps=100000)
        res = solver.solve(np.array([t, t_end]), y)
        t, y = float(res.t[-1]), res.y[-1].copy()
        if res.status != 2:
            break
        times.append(t)
        key = transition(key, int(np.flatnonzero(res.i_events[-1])[0]))
    return np.array(times), y


@benchmark("cvode-freeplay-300-states")
def bench_cvode_300(repeat):
    system = wing(300)
    initial, t_end = {"q0": 0.05}, 10.0
    keys = [(m,) for m in range(3)]
    A = {k: system.state_matrix(k)[0] for k in keys}
    c = {k: system.state_matrix(k)[1] for k in keys}
    G = {k: system.guard_matrix(k)[0] for k in keys}
    g0 = {k: system.guard_matrix(k)[1] for k in keys}
    y0 = system.initial_state(initial)

    def transition(key, slot):
        return system.transition(key, slot, 0.0, y0)[0]

    # the reference on scikit-sundae's path, so that ours is not measured against itself
    ref = system.simulate(t_end, initial, solver="cvode", rtol=1e-11, atol=1e-14, compiled=False)

    def ours():  # CVODE named: the default for this stepwise-linear model is the exact propagator
        return system.simulate(t_end, initial, solver="cvode").event_times()

    def python_callbacks():  # the same CVODE through scikit-sundae's Python callbacks (compiled=False)
        return system.simulate(t_end, initial, solver="cvode", compiled=False).event_times()

    def baseline():
        return sundae_script(A, c, G, g0, transition, system.initial_mode(0.0, y0), y0, t_end, 1e-8, 1e-11)[0]

    t_ours, times, t_base, base = interleaved(repeat, ours, baseline)
    t_python, python = best_of(repeat, python_callbacks)

    def error(t):
        n = min(ref.n_events, t.size)
        return float(np.abs(t[:n] - ref.event_times()[:n]).max()) if t.size == ref.n_events else float("inf")

    from aeroelastic.transient.simulation import _Limits
    from aeroelastic.solvers.cvode import CvodeBackend

    chosen = CvodeBackend(system, _Limits(system, None), rtol=1e-8, atol=1e-11, max_step=None, span=t_end)
    return dict(ours_s=t_ours, baseline_s=t_base, error=error(times), baseline_error=error(base),
                note=f"{t_end:g} s of the n = {system.n_states} freeplay wing, {ref.n_events} switches, rtol 1e-8: "
                     f"CVODE {chosen.method} with {chosen.callbacks} callbacks ({chosen.linear_solver}) vs a "
                     "scikit-sundae BDF script with dense Jacobian; error = largest switch-time difference (s) "
                     f"from CVODE at rtol 1e-11; scikit-sundae's Python callbacks (compiled=False): {t_python:.3g} s, "
                     f"error {error(python):.2e}")


def bench_sweep(repeat, n_states, baseline_every):
    from aeroelastic.flutter.statespace import statespace_method

    system = wing(n_states).at(speed=10.0)
    speeds = np.linspace(10.0, 1200.0, 200)
    sample = speeds[::baseline_every]

    def ours():
        return statespace_method(system, speeds)

    def baseline():  # a plain eigenvalue loop, every baseline_every-th speed (time scaled to 200 speeds)
        return [np.linalg.eigvals(system.at(speed=v).linearize()) for v in sample]

    t_ours, result, t_base, roots = interleaved(repeat, ours, baseline)
    # our tracked roots are eigenvalues of A(V): the largest distance to the plain loop's nearest one
    found = result.eigenvalues[::baseline_every]
    err = max(float(np.abs(r[:, None] - w[None, :]).min(axis=1).max()) for r, w in zip(found, roots))
    return dict(ours_s=t_ours, baseline_s=t_base * speeds.size / sample.size, error=err, baseline_error=0.0,
                note=f"200-speed state-space flutter sweep at n = {system.n_states} (tracking, crossings refined: "
                     f"{len(result.crossings)} found) vs a plain numpy eigvals loop timed on {sample.size} speeds "
                     f"and scaled to 200; error = largest distance of a tracked root to the loop's eigenvalues (1/s)")


benchmark("eigen-sweep-144-states")(lambda repeat: bench_sweep(repeat, 144, 4))
benchmark("eigen-sweep-600-states")(lambda repeat: bench_sweep(repeat, 600, 20))


def bench_tracked_sweep(repeat, system, speeds, baseline_every, label):
    """statespace_method (tracked roots, crossings refined) against a numpy loop of eigvals over
    the same state matrices, built before the timing; the loop runs on every baseline_every-th
    speed and its time is scaled to all of them (an eigvals of 600 x 600 costs about 1 s)."""
    from aeroelastic.flutter.statespace import statespace_method

    sample = speeds[::baseline_every]
    matrices = [system.at(speed=v).linearize() for v in sample]

    def ours():
        return statespace_method(system, speeds)

    def baseline():
        return [np.linalg.eigvals(A) for A in matrices]

    t_ours, result, t_base, roots = interleaved(repeat, ours, baseline)
    found = result.eigenvalues[::baseline_every]
    # every tracked root is an eigenvalue of A(V): its distance to the loop's nearest, relative to |A|'s roots
    err = max(float(np.abs(r[:, None] - w[None, :]).min(axis=1).max() / np.abs(w).max())
              for r, w in zip(found, roots))
    load = os.getloadavg()[0]
    return dict(ours_s=t_ours, baseline_s=t_base * speeds.size / sample.size, error=err, baseline_error=0.0,
                note=f"{label}: {speeds.size}-speed state-space sweep at n = {system.n_states} (tracked roots, "
                     f"{len(result.crossings)} crossings refined, flutter {result.flutter_speed:.6g} m/s) vs a numpy "
                     f"eigvals loop over the same matrices on {sample.size} speeds, scaled to {speeds.size}; "
                     f"error = largest distance of a tracked root to the loop's eigenvalues / largest |root|; "
                     f"load average {load:.1f}")


@benchmark("tracked-sweep-burkhart-144-states")
def bench_tracked_burkhart(repeat):
    from lifting_surface import burkhart_system

    graph, _, _ = burkhart_system()
    return bench_tracked_sweep(repeat, graph.compile(density=1.225), np.linspace(5.0, 300.0, 200), 1,
                               "8-mode Burkhart wing (2 (N^2 + N) states)")


@benchmark("tracked-sweep-roger-600-states")
def bench_tracked_roger(repeat):
    return bench_tracked_sweep(repeat, wing(600).at(speed=10.0), np.linspace(10.0, 1200.0, 200), 20,
                               "random 100-mode wing, 4 Roger lags")


# -- a branch of limit cycles (issue 11) -----------------------------------------------
BRANCH_CYCLES, BRANCH_TARGET_S = 100, 10.0


@benchmark("fung-freeplay-branch-100")
def bench_branch(repeat):
    """Continuation of 100 cycles of Fung's bridge with +-0.2 deg pitch freeplay (target under 10 s on one
    core) against time marching as many periods with the exact solver: what finding the same cycles by
    time histories would cost at the very least (one period each, no transient)."""
    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.periodic import continue_branch, hopf_orbit, hopf_point

    system = load_case("fung-bridge-freeplay").compile()
    band = system.bands()["section.structure.alpha"][1]
    hopf = hopf_point(system, np.linspace(20.0, 300.0, 41))
    speed = 140.0
    marched = system.at(speed=speed)

    cpu = []  # the one-core cost of each run: on a shared machine the wall time includes waiting for a core

    def ours():
        c0 = time.process_time()
        start = hopf_orbit(system, hopf, 20 * band)
        out = continue_branch(start, bounds=(20.0, 300.0), max_points=BRANCH_CYCLES, step=0.1, max_step=0.1)
        cpu.append(time.process_time() - c0)
        return out

    def baseline():
        return marched.simulate(5.3 * BRANCH_CYCLES, {"alpha": 7.5 * band}, solver="exact", n_output=20001)

    t_ours, branch, t_base, sol = interleaved(repeat, ours, baseline)
    # the same cycle both ways: the branch's at 140 ft/s (multiplier 0.79 per period: 100 periods of
    # marching leave 1e-10 of the start's distance) against the marched history's last two periods, whose
    # peaks are samples 0.027 s apart (up to (omega dt)^2 / 8 = 1.2e-4 low)
    amplitude = branch.orbit_at(speed, stable=True).amplitudes()["section.structure.alpha"]
    tail = sol["alpha"][sol.t >= sol.t[-1] - 10.6]
    marched_amplitude = 0.5 * (tail.max() - tail.min())
    return dict(ours_s=t_ours, baseline_s=t_base, error=abs(amplitude / marched_amplitude - 1), baseline_error=0.0,
                note=f"{len(branch.orbits)} cycles, {len(branch.bifurcations)} bifurcations, {min(cpu):.2f} s CPU, "
                     f"target {BRANCH_TARGET_S:g} s {'met' if min(cpu) < BRANCH_TARGET_S else 'MISSED'} (CPU); baseline exact time "
                     f"marching of as many periods; error = the {speed:g} ft/s cycle's amplitude against the "
                     "marched one (relative)")


def _exact_rows():
    """The exact propagator's rows (benchmarks/exact_rows.py), each group timed interleaved, the cost per
    step (benchmarks/cost_rows.py), the campaigns' (benchmarks/campaign_rows.py), float32 steps'
    (benchmarks/float32_rows.py) and the summaries' readings (benchmarks/reading_rows.py)."""
    from campaign_rows import GROUPS as CAMPAIGNS
    from cost_rows import GROUPS as COSTS
    from exact_rows import GROUPS
    from float32_rows import GROUPS as FLOAT32
    from reading_rows import GROUPS as READINGS

    BENCHMARKS.update(GROUPS)
    BENCHMARKS.update(COSTS)
    BENCHMARKS.update(CAMPAIGNS)
    BENCHMARKS.update(FLOAT32)
    BENCHMARKS.update(READINGS)


_exact_rows()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--repeat", type=int, default=3, help="runs per timing (best is kept)")
    parser.add_argument("--only", help="run one benchmark by name")
    args = parser.parse_args(argv)
    if args.only and args.only not in BENCHMARKS:
        parser.error(f"no benchmark {args.only!r}: use one of {', '.join(BENCHMARKS)}")
    results = {}
    for name, func in BENCHMARKS.items():
        if args.only and name != args.only:
            continue
        out = func(args.repeat)
        for row, r in (out.items() if "ours_s" not in out else [(name, out)]):  # a group gives several rows
            r["ratio"] = r["ours_s"] / r["baseline_s"]
            results[row] = r
            if not args.json:
                print(f"{row:<26} ours {r['ours_s']:9.4g} s  baseline {r['baseline_s']:9.4g} s  "
                      f"ratio {r['ratio']:6.3f}  error {r['error']:.2e} (baseline {r['baseline_error']:.2e})  "
                      f"[{r['note']}]", flush=True)
    if args.json:
        print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
