"""Batched propagation: many initial conditions and speeds stepped together by the exact
propagator's batch loop (simulate_batch, settled_runs, the searches in step, run_sweep's
batch), against the same runs made one at a time and against closed forms."""

import math

import numpy as np
import pytest

from aeroelastic.casefiles.loader import load_case
from aeroelastic.errors import ChatteringError, ParameterError
from aeroelastic.transient.nonlinear_flutter import (boundary_task, boundary_tasks, nonlinear_flutter_speed,
                                                     nonlinear_flutter_speeds)
from aeroelastic.transient.simulation import simulate, simulate_batch
from aeroelastic.solvers.propagate import Propagator
from aeroelastic.transient.sweep import run_sweep
from test_chattering import GDELTA, GX, gap_oscillator
from test_exact import freeplay_switch_times

PATHS = ["1", "0"]  # AEROELASTIC_NUMBA: the compiled kernel, the plain numpy path


@pytest.fixture(scope="module")
def bridge():
    case = load_case("fung-bridge-freeplay")
    return case, case.compile()


def same_runs(one, many):
    # Members in one mode step together as one matrix-matrix product (BLAS's sums in another order than
    # a member's own matrix-vector product), and each switch is located on the member's own series, as
    # in its run: the switch times agree to 1e-10 s (the brief's bound; measured 3e-12 s on Fig. 2's 300 s),
    # the final states to 1e-12 of their size plus what a switch time off by that bound moves them
    # (a run stopped at its bound ends at a switch: rate x 1e-10 s), the modes and statuses exactly
    for a, b in zip(one, many):
        assert b.status == a.status and b.info["final_mode"] == a.info["final_mode"]
        ta, tb = a.event_times(), b.event_times()
        assert len(ta) == len(tb)
        np.testing.assert_allclose(tb, ta, rtol=0, atol=1e-10)
        assert [(e.component, e.after) for e in b.events] == [(e.component, e.after) for e in a.events]
        rate = np.abs(np.diff(a.y[-2:], axis=0)).max() / np.diff(a.t[-2:])[0]
        np.testing.assert_allclose(b.y[-1], a.y[-1], rtol=0, atol=1e-12 * np.abs(a.y[-1]).max() + 1e-10 * rate)
        assert b.t.shape == a.t.shape


@pytest.mark.parametrize("numba", PATHS)
def test_fig2_batch_over_pitches_and_speeds_equals_the_runs_one_by_one(bridge, numba, monkeypatch):
    # the seed's Fig. 2 configuration (Fung's bridge, +-0.2 deg pitch freeplay): initial pitches inside,
    # at and far outside the band, at speeds below, near and above linear flutter (162.8 ft/s); one
    # member passes its bound (exceeded) while the others finish their window
    monkeypatch.setenv("AEROELASTIC_NUMBA", numba)
    case, system = bridge
    span = 300.0 if numba == "1" else 60.0  # the numpy path is a Python loop: a shorter run
    systems = [system.at(speed=v) for v in (150.0, 175.0)]
    pitches = [np.radians(a) for a in (0.1, 0.2, 1.0, 8.0)]
    members = [(s, {"alpha": a}) for s in systems for a in pitches]
    limits = {"alpha": "9deg"}
    one = [simulate(s, span, i, limits=limits) for s, i in members]
    many = simulate_batch([s for s, _ in members], span, [i for _, i in members], limits=limits)
    same_runs(one, many)
    assert {sol.status for sol in many} == {"completed", "exceeded"}
    assert sum(len(sol.events) for sol in many) > 200 * (span / 300.0)


def test_members_past_the_kernels_buffers_log_what_their_runs_alone_log(bridge):
    # Fig. 2 (175 ft/s, 600 s, alpha(0) = 0.1 and 0.15 deg): 435 and 425 switches, 4 982 and 4 953 samples,
    # more than a batch member's buffers hold (256 events, 256 rows), so each member returns from the compiled
    # loop many times and its instants are joined from the calls' arrays and logged whole: the same events
    # (components, modes, times to the batch tests' 1e-10 s) and samples as the runs alone
    case, system = bridge
    system = system.at(speed=175.0)
    initials = [{"alpha": np.radians(a)} for a in (0.1, 0.15)]
    one = [simulate(system, 600.0, i) for i in initials]
    many = simulate_batch(system, 600.0, initials)
    same_runs(one, many)
    assert all(len(sol.events) > 400 and len(sol.t) > 4900 for sol in many)
    assert [(e.component, e.before, e.after) for e in many[0].events] == \
        [(e.component, e.before, e.after) for e in one[0].events]


@pytest.mark.parametrize("limit", [dict(max_events=300), dict(min_dwell=1e-3, max_rapid_events=1)])
def test_a_run_alone_stops_on_its_chattering_limits_where_a_batch_member_does(bridge, limit):
    # Fig. 2 stopped by a limit inside its compiled segment: past 300 switches (t = 423.4 s), or at its first
    # instant within 1e-3 s of the one before (its last hundred instants come in pairs 6e-7 s apart). A run
    # alone returns from the loop at every eighth of its record, a batch member at every 256 rows, so each
    # member's limits are counted over other pieces of its instants: both raise at the same switch, with
    # the same partial record (switch times to the batch tests' 1e-10 s)
    case, system = bridge
    system = system.at(speed=175.0)
    with pytest.raises(ChatteringError) as alone:
        simulate(system, 600.0, case.initial, **limit)
    member = simulate_batch(system, 600.0, [case.initial] * 2, errors="return", **limit)[0]
    assert isinstance(member, ChatteringError) and str(member).split(" by t = ")[0] == \
        str(alone.value).split(" by t = ")[0]
    assert member.t == pytest.approx(alone.value.t, abs=1e-10)
    same_runs([alone.value.partial], [member.partial])


@pytest.mark.parametrize("numba", PATHS)
def test_freeplay_oscillator_batch_against_the_closed_form(numba, monkeypatch):
    # mass 2 kg, stop 800 N/m (w = 20 rad/s), band +-0.01 m, released at rest at d + X: edges at pi/(2w),
    # then alternately 2 d/(w X) across the band and pi/w around the outside, for every X of the batch;
    # each switch located to round-off on the exact trajectory (test_exact.freeplay_switch_times' bound)
    monkeypatch.setenv("AEROELASTIC_NUMBA", numba)
    system = load_case("freeplay-oscillator").compile()
    t_end = 5.0
    amplitudes = [0.005, 0.01, 0.04, 0.2]
    many = simulate_batch(system, t_end, [{"body.x": 0.01 + X} for X in amplitudes])
    for X, sol in zip(amplitudes, many):
        expected, bound = freeplay_switch_times(t_end, X)
        np.testing.assert_allclose(sol.event_times(), expected, rtol=0, atol=bound)


@pytest.mark.parametrize("numba", PATHS)
def test_members_in_one_mode_step_as_one_matrix_product_and_switch_as_alone(bridge, numba, monkeypatch):
    # Fung's bridge above flutter (175 ft/s) from pitches inside and far outside the band: the members in
    # one mode advance by one product Y Phi' and leave it at their own switches, located on their own
    # series as a member stepped alone locates them: the same switches to 1e-10 s (the batch tests' bound),
    # the same samples, the states to 1e-12 of their size (the products' sums in another order) plus what
    # a switch time off by that bound moves them (rate x 1e-10 s)
    from aeroelastic.solvers import propagate
    from aeroelastic.solvers.exact import mode_tables

    case, system = bridge
    system = system.at(speed=175.0)
    span = 60.0 if numba == "1" else 20.0
    starts = [system.initial_state({"alpha": np.radians(a)}) for a in (0.05, 0.1, 1.0, 2.0, 4.0, 8.0)]
    bounds = (np.zeros((0, system.n_states)), np.zeros(0))  # no limits: no bound's row
    system.simulate(span, {"alpha": "4deg"}, solver="exact")  # its three modes' tables made: no switch handed back
    table = mode_tables(system, bounds, span=span)
    assert table.built[:len(table.keys)].sum() == 3
    requests = [(0.0, y, system.initial_mode(0.0, y), span, ()) for y in starts]
    alone, step = [], propagate.run
    if numba == "0":  # the plain path's steps of a member alone (at its switches), counted
        monkeypatch.setattr(propagate, "run", lambda *args: alone.append(1) or step(*args))

    def batch(gemm):
        return Propagator(system, bounds, span=span, compiled=numba == "1", table=table, gemm=gemm).run_batch(requests)

    gemm = batch(True)
    calls = len(alone)
    single = batch(False)
    for a, b in zip(single, gemm):
        assert len(a.instants) == len(b.instants) and a.key == b.key and a.t.shape == b.t.shape
        np.testing.assert_allclose([i[0][0] for i in b.instants], [i[0][0] for i in a.instants], rtol=0,
                                   atol=1e-10)
        dt = np.diff(a.t)
        rate = (np.abs(np.diff(a.y, axis=0))[dt > 0] / dt[dt > 0, None]).max()
        np.testing.assert_allclose(b.y, a.y, rtol=0, atol=1e-12 * np.abs(a.y).max() + 1e-10 * rate)
    switches, steps = sum(len(r.instants) for r in gemm), sum(len(r.t) - 1 for r in gemm)
    assert switches > 50 * span / 20.0 and all(r.outcome == "done" for r in gemm)
    if numba == "0":  # a member is handed to run at its start and around its switches only
        assert len(starts) <= calls <= len(starts) + 3 * switches < steps / 3


def test_a_member_that_chatters_fails_alone():
    # the freeplay oscillator of test_chattering capped at 5 switches: the member run to 3 s ends in
    # ChatteringError at its sixth switch (0.4677 s), with its partial run; a member of the same batch
    # stopping before it (0.4 s) completes, and each is what simulate gives alone
    system = gap_oscillator()
    options = dict(solver="exact", t_end=[3.0, 0.4], max_events=5)
    initial = {"body.x": GDELTA + GX}
    out = simulate_batch(system, initials=[initial, initial], errors="return", **options)
    assert isinstance(out[0], ChatteringError) and "more than 5 switches" in str(out[0])
    with pytest.raises(ChatteringError) as alone:
        simulate(system, 3.0, initial, solver="exact", max_events=5)
    np.testing.assert_array_equal(out[0].partial.t, alone.value.partial.t)
    same_runs([simulate(system, 0.4, initial, solver="exact", max_events=5)], [out[1]])
    with pytest.raises(ChatteringError):
        simulate_batch(system, initials=[initial, initial], **options)
    with pytest.raises(ParameterError, match="t_end has 2 entries for 3"):
        simulate_batch(system, [1.0, 2.0], [None] * 3)


def test_searches_in_step_equal_the_searches_alone(bridge):
    # the scan and every bisection step of three searches run as one batch per round; each search
    # visits the same speeds and reads the same runs as alone (a 60 s window keeps it short)
    case, system = bridge
    initials = [{"alpha": f"{a}deg"} for a in (0.1, 0.5, 3.0)]
    options = dict(speeds=(150.0, 220.0), t_end=60.0, limits={"alpha": "10deg"}, criterion="window", rtol=1e-2)
    together = nonlinear_flutter_speeds(system, initials, **options)
    for initial, search in zip(initials, together):
        alone = nonlinear_flutter_speed(system, initial, **options)
        same_readings(search.to_dict(), alone.to_dict())
    assert all(s.outcome == "found" for s in together)


def same_readings(a, b, where="result", scale=0.0):
    # the same verdicts, texts and speeds; the readings of the runs (amplitudes, frequencies) to round-off:
    # the batch's matrix-matrix steps sum in another order than a run's own (measured 1.5e-14 relative after
    # the 60 s windows); 1e-10 is the switch times' bound over the window's length, which they follow, of
    # each value or of the largest of the values it is read with (a mean at rest, 4e-9 of a 1e-2 motion)
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        values = [abs(v) for v in a.values() if isinstance(v, float) and math.isfinite(v)]
        for k in a:
            same_readings(a[k], b[k], f"{where}.{k}", max(values, default=0.0))
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            same_readings(x, y, f"{where}[{i}]", scale)
    elif isinstance(a, float) and not isinstance(a, bool):
        np.testing.assert_allclose(b, a, rtol=1e-10, atol=1e-10 * scale, err_msg=where)
    else:
        assert a == b, where


def fig3_points():
    # three points of the seed's Fig. 3 map (two bands, pitch inside and outside the band), growth
    # criterion on a 60 s window, bisected to 2 ft/s
    return [{"case": "fung-bridge-freeplay", "initial": {"alpha": np.radians(a)}, "band": np.radians(d),
             "band_coordinate": "alpha", "speeds": [100.0, 230.0], "t_end": 60.0,
             "limits": {"alpha": np.radians(200 * d)}, "criterion": "growth", "rtol": 2.0 / 230.0,
             "lco_speeds": None} for d, a in ((0.2, 0.1), (0.2, 2.0), (1.0, 0.5))]


def test_boundary_points_in_a_batch_equal_the_points_alone():
    tasks = fig3_points()
    alone = [boundary_task(task) for task in tasks]
    assert boundary_tasks(tasks) == alone
    assert all(r["divergence_outcome"] == "found" for r in alone)
    # the sweep engine's batch: the same results per task, and an error stays its own task's
    bad = dict(tasks[0], case="no-such-case")
    sweep = run_sweep(boundary_task, [*tasks, bad], engine="serial", progress=False, batch=4)
    assert [r.result for r in sweep.results[:3]] == alone
    assert not sweep.results[3].ok and "no-such-case" in sweep.results[3].error["message"]
    with pytest.raises(ParameterError, match="func.batch"):
        run_sweep(len, [{}], engine="serial", progress=False, batch=2)


def test_a_batchs_records_through_many_small_buffers_are_its_records_in_one_call_to_the_bit(bridge):
    # Fig. 2 (175 ft/s) from six pitches, four members stopped at 30 s (226 to 244 samples) and two run to
    # 300 s (about 2 500): in buffers of 16 rows each member returns from the compiled loop 14 to 157 times;
    # while most of them go on, the loop writes into new buffers and their rows are read where they are; once
    # only the two long ones go on (a third of the batch), theirs are copied out and the buffers reused.
    # Stepped member by member (no matrix-matrix product, whose sums could depend on which members share a
    # step), every member's samples, switches, mode and end are those of the same batch in buffers that hold
    # each record whole, to the bit: a return from the loop and the restart from where it stopped change no
    # arithmetic, only where the rows are kept
    from aeroelastic.solvers.exact import mode_tables

    case, system = bridge
    system = system.at(speed=175.0)
    bounds = (np.zeros((0, system.n_states)), np.zeros(0))
    table = mode_tables(system, bounds, span=300.0)
    starts = [system.initial_state({"alpha": np.radians(a)}) for a in (0.05, 0.1, 0.15, 1.0, 2.0, 4.0)]
    ends = [30.0, 300.0, 30.0, 30.0, 300.0, 30.0]
    requests = [(0.0, y, system.initial_mode(0.0, y), t_end, ()) for y, t_end in zip(starts, ends)]
    prop = Propagator(system, bounds, span=300.0, table=table, gemm=False)
    whole = prop.run_batch(requests, capacity=1 << 14)
    pieces = prop.run_batch(requests, capacity=16)
    assert [len(r.t) > 100 * 16 for r in whole] == [t_end > 30.0 for t_end in ends]
    assert min(len(r.t) for r in whole) > 14 * 16 and max(len(r.t) for r in whole) < 1 << 14
    for a, b in zip(whole, pieces):
        assert a.t.tobytes() == b.t.tobytes() and a.y.tobytes() == b.y.tobytes()
        assert (a.key, a.outcome) == (b.key, b.outcome) and len(a.instants) == len(b.instants) > 0
        for name in ("t", "slot", "before", "after", "first"):
            assert getattr(a.instants, name).tobytes() == getattr(b.instants, name).tobytes()
