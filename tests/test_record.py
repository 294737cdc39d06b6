"""Record levels of simulate: what a run keeps of its samples, checked against the full record of the same run."""

import math

import numpy as np
import pytest

from aeroelastic.casefiles.loader import load_case
from aeroelastic.errors import ParameterError
from aeroelastic.solvers.exact import ExactBackend
from aeroelastic.transient import simulation
from aeroelastic.transient.response import classify
from aeroelastic.transient.simulation import simulate_batch
from aeroelastic.transient.verdicts import Evidence, decide
from test_batch import same_runs

T_END = 2.0  # s: 47 cycles of the 48-state stabilator's +-1 deg freeplay limit cycle at 500 m/s


@pytest.fixture(scope="module")
def stabilator():
    case = load_case("stabilator-freeplay")
    system = case.compile()
    return case, system, system.simulate(T_END, case.initial)


def test_events_keep_the_switching_points_of_the_full_run(stabilator):
    case, system, full = stabilator
    ev = system.simulate(T_END, case.initial, record="events")
    # the steps differ (the least-damped oscillation sets the events' step, every oscillation the record's);
    # both locate each crossing on the exact trajectory to round-off: 1e-9 s is a thousand times the
    # measured difference and far below the 0.04 s cycle
    assert ev.n_events == full.n_events > 80
    np.testing.assert_allclose(ev.event_times(), full.event_times(), rtol=0, atol=1e-9)
    assert ev.info["record"] == "events" and len(ev.t) == full.n_events + 2  # start, switches, end
    assert np.isin(ev.t[1:-1], ev.event_times()).all()
    at = np.searchsorted(full.t, full.event_times())  # the full record's switching points (the state before)
    scale = np.abs(full.y).max(axis=0)
    assert (np.abs(ev.y[1:-1] - full.y[at]) <= 1e-6 * scale).all()  # 1e-9 s at rates of 1e3 scale / s
    np.testing.assert_allclose(ev.y[-1], full.y[-1], rtol=0, atol=1e-6 * scale.max())


def test_a_summary_keeps_the_verdict_peaks_and_final_state_of_the_full_record(stabilator):
    case, system, full = stabilator
    summary = system.simulate(T_END, case.initial, record="summary")
    assert summary.t.tolist() == [0.0, T_END] and summary.n_events == full.n_events
    reading = classify(full, spectra=False)  # the full record's reading of the same second half
    assert summary.verdict.kind == reading.kind == "limit_cycle"
    assert summary.response() is summary.verdict and summary.info["verdict"]["kind"] == "limit_cycle"
    # the spline readings of two samplings of one trajectory: frequency to 1e-4 (at 10 samples a cycle the
    # frequency read 1.6e-4 off; these are 20 and 40). The summary's amplitudes are exact, the full record's a
    # spline through 40 samples a cycle of its fastest oscillation, 7e-5 off for the fastest mode measured
    assert math.isclose(summary.verdict.frequency_hz, reading.frequency_hz, rel_tol=1e-4)
    for name, a in reading.amplitude.items():
        assert math.isclose(summary.verdict.amplitude[name], a, rel_tol=1e-4, abs_tol=1e-9)
    # the summary's coordinates' peaks are their turning points on the exact trajectory, the full record's
    # are its samples' maxima: of the motion at the least-damped frequency (the limit cycle's, which the
    # freeplay's pitch and the reference coordinate follow) a sample 40 a cycle loses at most
    # 1 - cos(pi / 40) = 0.31 %
    dense = np.abs(full.y).max(axis=0)
    for name in ("spindle.pitch", summary.verdict.reference):
        i = full.state_names.index(name)
        assert abs(summary.info["peaks"][name] / dense[i] - 1) <= 0.0031
    np.testing.assert_allclose(summary.y[-1], full.y[-1], rtol=0, atol=1e-6 * np.abs(full.y).max())
    with pytest.raises(ParameterError, match="summary"):
        summary.response(tol=1e-2)


def test_a_summary_reads_only_its_settled_samples_and_scales_by_its_peaks(stabilator):
    # from this start the first sample kept lies 1.5 ms past the middle of the run, and the one before it is the
    # start: a curve through both is no motion, and its overshoot read 43 % into wing.mode6's amplitude. The
    # summary's reading starts at its first kept sample and scales each coordinate by its exact peak
    case, system, _ = stabilator
    start = {"spindle.pitch": "3.6508deg"}
    summary = system.simulate(T_END, start, record="summary")
    full = system.simulate(T_END, start)
    reading = classify(full, spectra=False)
    assert summary.verdict.kind == reading.kind == "limit_cycle"
    for name, a in reading.amplitude.items():  # two samplings' spline readings, as above
        assert math.isclose(summary.verdict.amplitude[name], a, rel_tol=1e-4, abs_tol=1e-9), name


def test_a_limit_cycle_is_read_at_every_sampling_of_its_summary(stabilator, monkeypatch):
    # wing.mode7 (a 304 Hz mode riding on the 23 Hz cycle) can move most relative to its scale; its mean crossings
    # are 13 a period, past max_period: the state's cycle is then read on another coordinate's section
    case, system, _ = stabilator
    from aeroelastic.solvers import propagate

    readings = []
    for points in (10.0, 20.0, 80.0):
        monkeypatch.setattr(propagate, "MOTION_POINTS_PER_CYCLE", points)
        monkeypatch.setattr(propagate, "_MADE", propagate.ContentCache())
        sols = simulate_batch(case.compile(), T_END, [{"spindle.pitch": f"{a}deg"} for a in (8.222, 8.349)],
                              record="summary")
        readings.append([s.verdict for s in sols])
    for vs in readings:
        assert [v.kind for v in vs] == ["limit_cycle"] * 2 and [v.period_multiplicity for v in vs] == [1, 1]
    # the cycle's frequency from the crossing times, roots of spline pieces: to 1e-6 at 10 samples a cycle
    for a, b in zip(readings[0], readings[2]):
        assert math.isclose(a.frequency_hz, b.frequency_hz, rel_tol=1e-6)
        # the amplitudes are exact at any sampling (turning points on the trajectory): the states of two step
        # sequences, which differ by the round-off of some 10^4 steps (1e-12 of the scale measured)
        for name, amplitude in a.amplitude.items():
            assert math.isclose(b.amplitude[name], amplitude, rel_tol=1e-10), name


@pytest.mark.parametrize("confirm", [False, True])
def test_a_summary_carries_the_evidence_of_the_full_records_decisive_reading(stabilator, confirm):
    # the full record read and settled as a decisive reading is (verdicts.decide: the bounded-force theorem,
    # and with confirm a periodic orbit shot from the last return) against the summary of the same run: the
    # same Evidence level and theorem figures (one theorem of one system: equal), the shot orbit's period to
    # the readings' 1e-4 (two samplings of one trajectory, as above) and the same statement but for its numbers
    case, system, full = stabilator
    summary = system.simulate(T_END, case.initial, record="summary", confirm=confirm)
    reading = decide(system, full, classify(full, spectra=False), shoot=confirm)
    mine, theirs = summary.verdict.evidence, reading.evidence
    assert isinstance(mine, Evidence) and mine.level == theirs.level == ("confirmed" if confirm else "observed")
    assert summary.verdict.kind == reading.kind
    assert summary.info["verdict"]["evidence"] == mine.to_dict()
    for name in ("outer_growth_rate", "ultimate_bound", "escape_amplitude"):
        assert mine.figures.get(name) == theirs.figures.get(name)
    assert "outer_growth_rate" in mine.figures
    if confirm:
        assert math.isclose(mine.figures["period"], theirs.figures["period"], rel_tol=1e-4)
    words = [w for w in mine.statement.split() if not any(ch.isdigit() for ch in w)]
    assert words == [w for w in theirs.statement.split() if not any(ch.isdigit() for ch in w)]


def test_outputs_keep_the_requested_times_of_the_same_run(stabilator):
    case, system, _ = stabilator
    t = np.linspace(0.0, T_END, 51)
    full = system.simulate(T_END, case.initial, t_eval=t)
    out = system.simulate(T_END, case.initial, t_eval=t, record="outputs")
    assert out.t.tolist() == t.tolist()
    assert np.array_equal(out.y, full.y[np.isin(full.t, t) & np.r_[np.diff(full.t) != 0, True]])
    assert np.array_equal(out.event_times(), full.event_times())


def test_a_batch_of_summaries_is_the_runs_one_by_one(stabilator):
    case, system, _ = stabilator
    starts = [{"pitch": f"{a}deg"} for a in (2, 10)]
    one = [system.simulate(T_END, s, record="summary") for s in starts]
    many = simulate_batch(system, T_END, starts, record="summary")
    same_runs(one, many)  # the same tables; the batch's products sum in another order (tests/test_batch.py)
    for a, b in zip(one, many):
        peaks = np.array(list(a.info["peaks"].values()))
        np.testing.assert_allclose(list(b.info["peaks"].values()), peaks, rtol=0, atol=1e-12 * peaks.max())
        va, vb = a.verdict, b.verdict
        assert (vb.kind, vb.reason, vb.period_multiplicity, vb.event_pattern) == \
            (va.kind, va.reason, va.period_multiplicity, va.event_pattern)
        np.testing.assert_allclose(vb.frequency_hz, va.frequency_hz, rtol=1e-10)
        for name, amplitude in va.amplitude.items():  # a mean to round-off of its coordinate's motion
            np.testing.assert_allclose(vb.amplitude[name], amplitude, rtol=1e-10)
            np.testing.assert_allclose(vb.mean[name], va.mean[name], rtol=0, atol=1e-10 * amplitude)


@pytest.fixture
def widths(monkeypatch):
    """The number of states the exact back end's segments carry, as they come."""
    seen, segments = [], ExactBackend.segments

    def spy(self, requests, **options):
        out = segments(self, requests, **options)
        seen.extend(s.y.shape[1] for s in out if not isinstance(s, Exception))
        return out

    monkeypatch.setattr(ExactBackend, "segments", spy)
    return seen


def test_a_summarys_window_keeps_what_its_reading_reads(stabilator, widths, monkeypatch):
    # a summary's samples on the exact propagator hold its 8 coordinates and their rates, 16 of the 48 states,
    # with its final state and every state's peak whole: the same runs with whole states kept give the same
    # verdicts, peaks, ends and switches to the bit, as the reading reads the same numbers of the same steps.
    # Both after a first batch has made every mode's tables: a first one hands its switches into modes not made
    # yet back to Python to make them, and its runs differ from later ones by round-off
    case, system, _ = stabilator
    starts = [{"pitch": f"{a}deg"} for a in (2, 10)]
    simulate_batch(system, T_END, starts, record="summary")
    widths.clear()
    narrow = simulate_batch(system, T_END, starts, record="summary")
    assert set(widths) == {16}
    widths.clear()
    monkeypatch.setattr(simulation, "_window_states", lambda *args: None)
    whole = simulate_batch(system, T_END, starts, record="summary")
    assert set(widths) == {system.n_states} and system.n_states == 48
    for a, b in zip(narrow, whole):
        assert repr(a.verdict) == repr(b.verdict) and a.verdict.kind == "limit_cycle"
        assert a.info["peaks"] == b.info["peaks"] and len(a.info["peaks"]) == 48
        assert a.state_names == b.state_names and np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y)
        assert np.array_equal(a.event_times(), b.event_times())


@pytest.mark.parametrize("speed, confirm", [(500.0, True), (600.0, False)])
def test_a_summary_keeps_whole_states_where_its_evidence_reads_them(stabilator, widths, speed, confirm):
    # an orbit shot from the last return (confirm) starts from a whole state, and above the outer flutter
    # speed (600 m/s: an escape amplitude) the escape test reads every sample's modal amplitude
    case, system, _ = stabilator
    summary = system.at(speed=speed).simulate(0.5, case.initial, record="summary", confirm=confirm)
    assert set(widths) == {48} and summary.y.shape == (2, 48)
    if speed > 500.0:
        assert "escape_amplitude" in summary.verdict.evidence.figures


@pytest.mark.parametrize("options, message", [({"record": "outputs"}, "t_eval or n_output"),
                                              ({"record": "summary", "n_output": 11}, "keeps no output times"),
                                              ({"record": "everything"}, "use one of")])
def test_bad_record_options_are_refused(stabilator, options, message):
    case, system, _ = stabilator
    with pytest.raises(ParameterError, match=message):
        system.simulate(T_END, case.initial, **options)


@pytest.mark.parametrize("name, speed, t_end, width", [("fung-bridge-freeplay", 150.0, 30.0, 4),
                                                        ("stabilator-freeplay", 500.0, T_END, 16)])
def test_a_summary_is_the_same_on_the_numba_and_the_numpy_path(widths, name, speed, t_end, width):
    # one source for both kernels: the same arithmetic up to the order of summation in the products, so the
    # switch times agree to round-off (1e-10 s, the batch tests' bound) and so do the peaks and the verdict;
    # on both, the bridge's summary keeps its 4 states whole (2 coordinates and their rates: nothing to drop)
    # and the stabilator's its 8 coordinates and their rates, of 48 states
    case = load_case(name)
    system = case.compile().at(speed=speed)
    fast, plain = (system.simulate(t_end, case.initial, record="summary", compiled=c) for c in (True, False))
    assert set(widths) == {width} and 2 * len(system.coordinates) == width
    np.testing.assert_allclose(plain.event_times(), fast.event_times(), rtol=0, atol=1e-10)
    assert plain.verdict.kind == fast.verdict.kind
    for name, peak in fast.info["peaks"].items():
        assert math.isclose(plain.info["peaks"][name], peak, rel_tol=1e-9)


def test_a_summarys_coordinate_peaks_are_its_turning_points_on_the_exact_trajectory():
    # the dead-band oscillator from rest in the middle of its band at v0: free across the band, then
    # x = delta + (v0 / w) sin(w t) on the spring, so every swing peaks at delta + v0 / w (undamped: energy
    # conserved). The summary's step (span / 200 = 6.5e-3 s, 12.08 steps a quarter cycle) puts no sample on
    # a peak, and the full record at that step misses it by 4e-5; the turning points between the samples
    # are found on the exact trajectory: to round-off (some 200 steps and 13 switches of a few eps each:
    # 1e-12), on the numba and the numpy path
    from test_cvode_backend import DELTA, K, M, freeplay_oscillator

    system = freeplay_oscillator()
    peak = DELTA + 0.5 / math.sqrt(K / M)
    samples = system.simulate(1.3, {"body.x_dot": 0.5}, max_step=6.5e-3)
    assert np.abs(samples.y[:, 0]).max() < peak * (1.0 - 1e-5)
    for compiled in (True, False):
        summary = system.simulate(1.3, {"body.x_dot": 0.5}, record="summary", compiled=compiled)
        assert summary.n_events == samples.n_events == 13
        assert math.isclose(summary.info["peaks"]["body.x"], peak, rel_tol=1e-12)
