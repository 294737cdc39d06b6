"""The coordinates' piecewise cubics (aeroelastic.transient.tracks) against scipy's: the same C1 Hermite
cubics (and not-a-knot spline without a rate state) built and read by CubicHermiteSpline / CubicSpline and
PPoly one coordinate at a time, on random records with uneven steps, a repeated time, a flat stretch and a
turn exactly at a sample.

Tolerances are the round-off of the cubic's arithmetic, not a print-out: a power sum of four terms rounds
by at most a few eps of the sum of its terms' magnitudes, and each side makes its coefficients from the
samples with four roundings of their own; 16 eps of the terms' magnitudes covers both sides. A turning
point's time moves by the slope's error over the curvature there; an integral summed over n pieces rounds
by n eps of the sum of the pieces' magnitudes."""

import numpy as np
import pytest
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from aeroelastic.transient.solution import Solution
from aeroelastic.transient.tracks import Tracks

EPS = np.finfo(float).eps


def record(seed, n=1500):
    """Three coordinates, two with rate states and one without, of a few sinusoids sampled unevenly."""
    rng = np.random.default_rng(seed)
    t = np.cumsum(rng.uniform(0.2, 1.8, n)) * 1e-3
    t = np.insert(t, 700, t[699])  # a restart repeats a time
    f = rng.uniform(5.0, 60.0, (3, 3))
    a = rng.uniform(0.1, 2.0, (3, 3))
    phase = rng.uniform(0.0, 2 * np.pi, (3, 3))
    arg = 2 * np.pi * f[:, :, None] * t + phase[:, :, None]
    x = (a[:, :, None] * np.sin(arg)).sum(axis=1)
    v = (a[:, :, None] * 2 * np.pi * f[:, :, None] * np.cos(arg)).sum(axis=1)
    x[0, 300:340], v[0, 300:340] = x[0, 300], 0.0  # a flat stretch: pieces without slope
    v[1, 900] = 0.0  # a turn exactly at a sample
    y = np.column_stack([x[0], v[0], x[1], v[1], x[2]])
    return Solution(t, y, ["a.x", "a.x_dot", "b.x", "b.x_dot", "c.x"])


def scipy_curves(sol):
    keep = np.concatenate(([True], np.diff(sol.t) > 0))
    t = sol.t[keep]
    y = sol.y[keep]
    return t, [CubicHermiteSpline(t, y[:, 0], y[:, 1]), CubicHermiteSpline(t, y[:, 2], y[:, 3]),
               CubicSpline(t, y[:, 4])]


def both(seed):
    """(times, scipy's curves, our Tracks) of one record."""
    sol = record(seed)
    return *scipy_curves(sol), Tracks(sol, ["a.x", "b.x", "c.x"])


def magnitude(curve, times, nu=0):
    """The sum of the magnitudes of the power sum's terms for the nu-th derivative at the times."""
    i = np.clip(np.searchsorted(curve.x, times, side="right") - 1, 0, len(curve.x) - 2)
    s = np.abs(times - curve.x[i])
    c = np.abs(curve.c[:, i])
    if nu == 0:
        return c[3] + c[2] * s + c[1] * s**2 + c[0] * s**3
    if nu == 1:
        return c[2] + 2 * c[1] * s + 3 * c[0] * s**2
    return 2 * c[1] + 6 * c[0] * s


def scipy_extrema(curve):
    roots = curve.derivative().solve(0.0, discontinuity=False, extrapolate=False)
    roots = np.unique(roots[np.isfinite(roots)])
    curvature = curve(roots, 2)
    return roots[curvature != 0], curve(roots[curvature != 0]), np.where(curvature[curvature != 0] < 0, 1, -1)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_values_rates_and_curvatures_are_scipys(seed):
    sol = record(seed)
    t, curves = scipy_curves(sol)
    tracks = Tracks(sol, ["a.x", "b.x", "c.x"])
    rng = np.random.default_rng(seed + 10)
    times = np.concatenate((rng.uniform(t[0], t[-1], 500), t[::7], [t[0], t[-1], t[-1] + 1e-4]))
    for nu in (0, 1, 2):
        ours = tracks(times, nu)
        for j, curve in enumerate(curves):
            assert np.all(np.abs(ours[j] - curve(times, nu)) <= 16 * EPS * magnitude(curve, times, nu))
            assert np.array_equal(tracks[j](times, nu), ours[j])  # one track alone reads the same


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_extrema_spans_and_averages_are_scipys(seed):
    sol = record(seed)
    t, curves = scipy_curves(sol)
    tracks = Tracks(sol, ["a.x", "b.x", "c.x"])
    windows = [(t[0], t[-1]), (0.3, 0.9), (t[300], t[340]), (0.5, 0.5 + 1e-5)]
    for j, curve in enumerate(curves):
        roots, values, sign = scipy_extrema(curve)
        times, ours, our_sign = tracks[j].extrema(-np.inf, np.inf)
        assert len(times) == len(roots) > 20 and np.array_equal(our_sign, sign)
        # a turn's time: the slope's error over the curvature, and the knot's rounding when added
        slope_error = 16 * EPS * magnitude(curve, roots, 1)
        assert np.all(np.abs(times - roots) <= slope_error / np.abs(curve(roots, 2)) + 4 * EPS * np.abs(roots))
        assert np.all(np.abs(ours - values) <= 16 * EPS * magnitude(curve, roots))
        for t0, t1 in windows:
            inside = (roots > t0) & (roots < t1)
            ends = curve([t0, t1])
            lo, hi = tracks[j].span(t0, t1)
            scale = 16 * EPS * np.abs(np.concatenate((values, ends))).max()
            assert lo == pytest.approx(min(values[inside].min(initial=np.inf), ends.min()), abs=scale)
            assert hi == pytest.approx(max(values[inside].max(initial=-np.inf), ends.max()), abs=scale)
            i0, i1 = np.searchsorted(t, [t0, t1])
            i0 = max(i0 - 1, 0)
            pieces = (np.abs(curve.c[:, i0:i1]) * np.diff(t[i0:i1 + 1]) ** np.arange(4, 0, -1)[:, None]
                      / np.arange(4, 0, -1)[:, None]).sum()
            assert tracks[j].average(t0, t1) == pytest.approx(
                curve.integrate(t0, t1) / (t1 - t0), abs=(i1 - i0 + 16) * EPS * pieces / (t1 - t0))
            inside_samples = (t >= t0) & (t <= t1)
            rates = np.concatenate((curve(t[inside_samples], 1), curve([t0, t1], 1)))
            assert tracks[j].rate_span(t0, t1) == pytest.approx(
                rates.max() - rates.min(), abs=32 * EPS * np.abs(rates).max())


def test_the_tops_of_intervals_are_their_spans_tops():
    # tops() reads every coordinate's largest value over many intervals at once: each the top of span() over
    # the interval alone, with edges at a turn (strictly inside excludes it), an interval without a turn and
    # one beyond the record's turns; max is exact, so equal
    sol = record(4)
    tracks = Tracks(sol, ["a.x", "b.x", "c.x"])
    turn = tracks[0].extrema(0.2, 0.3)[0][0]
    edges = np.array([tracks.t[0], 0.1, 0.2, turn, 0.3, 0.3 + 1e-6, 0.6, 0.61, tracks.t[-1]])
    tops = tracks.tops(edges)
    for j, track in enumerate(tracks):
        assert np.array_equal(tops[j], [track.span(a, b)[1] for a, b in zip(edges[:-1], edges[1:])])


@pytest.mark.parametrize("seed", [0, 1, 2, 5])
def test_the_compiled_curves_extrema_integrals_and_crossings_are_the_numpy_ones_to_the_bit(seed, monkeypatch):
    # the Hermite coefficients, the extrema, the windows' integrals and the crossings by numba's loops (the default) and by the array passes
    # (AEROELASTIC_NUMBA=0) do the same operations in the same order on each number; numba compiles without
    # fast-math (no reassociation, no fused multiply-add), so the two agree to the bit: on records with a flat
    # stretch, a turn exactly at a sample (a root on a shared knot, found twice), straight pieces (a linear
    # slope) and a rate that is NaN (numpy's max then puts every piece through the formula, and so must the
    # loop); windows over the record, within one piece, over two and from a knot
    pytest.importorskip("numba")
    from aeroelastic.transient.tracks import _compiled, _compiled_turns, _integrals_loop, _pieces, _turns

    sol = record(seed)
    if seed == 5:
        sol.y[1000:1010, 4] = np.linspace(0.0, 1.0, 10)  # c.x straight (its spline's cubic terms cancel)
        sol.y[1200, 3] = np.nan
    tracks = Tracks(sol, ["a.x", "b.x", "c.x"])
    with monkeypatch.context() as plain_path:
        plain_path.setenv("AEROELASTIC_NUMBA", "0")
        plain = Tracks(sol, ["a.x", "b.x", "c.x"])
    for a, b in zip(tracks.c + (tracks.v,), plain.c + (plain.v,)):
        assert np.array_equal(a, b, equal_nan=True)
    ours = _compiled_turns(*tracks.c, tracks.t, tracks.h, tracks.v)
    plain = _turns(*tracks.c, tracks.t, tracks.h, tracks.v)
    assert len(plain[1]) > 100
    for a, b in zip(ours, plain):
        assert a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)
    t = tracks.t
    for t0, t1 in ((t[0], t[-1]), (0.3, 0.9), (0.5, 0.5 + 1e-7), (t[400], t[401] + 1e-6), (t[400], t[402])):
        ia, ib = _pieces(t, [t0, t1])
        ours = np.empty(len(tracks))
        _compiled(_integrals_loop)(*tracks.c, tracks.h, ia, ib, t0 - t[ia], t1 - t[ib], ours)
        assert np.array_equal(ours, tracks._integral(ia, ib, t0 - t[ia], t1 - t[ib]), equal_nan=True)
        alone = Tracks(sol, ["b.x"])  # one coordinate: its pieces summed in order too, not pairwise
        _compiled(_integrals_loop)(*alone.c, alone.h, ia, ib, t0 - t[ia], t1 - t[ib], ours[:1])
        assert np.array_equal(ours[:1], alone._integral(ia, ib, t0 - t[ia], t1 - t[ib]), equal_nan=True)
        # the crossings of the mean (a hull's last bits may differ: not its roots), of the curves without NaN
        for track in (track for track in tracks if np.isfinite(track.v).all()):
            level = track.x.mean()
            for direction in (1, -1, 0):
                ours = track.crossings(level, direction, t0, t1)
                with monkeypatch.context() as plain_path:
                    plain_path.setenv("AEROELASTIC_NUMBA", "0")
                    assert np.array_equal(ours, track.crossings(level, direction, t0, t1))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_crossings_are_scipys(seed):
    # the root finder works only the pieces near the level (those between made one constant each) and, for
    # one direction, not those whose slope goes the other way throughout: the crossings of the whole record,
    # of a window and in each direction against PPoly.solve over every piece of scipy's curve; a crossing's
    # time moves by the value's error over the slope there, and the knot's rounding when added
    t, curves, tracks = both(seed)
    rng = np.random.default_rng(seed + 20)
    for j, curve in enumerate(curves):
        lo, hi = tracks[j].span(t[0], t[-1])
        for level in (0.0, rng.uniform(lo, hi), tracks[j].x[800], hi + 1.0):
            roots = curve.solve(level, discontinuity=False, extrapolate=False)
            roots = np.unique(roots[np.isfinite(roots)])
            rate = curve(roots, 1)
            for direction, kept in ((1, rate > 0), (-1, rate < 0), (0, rate != 0)):
                for t0, t1 in ((t[0], t[-1]), (0.3, 0.9)):
                    want = roots[kept & (roots >= t0) & (roots <= t1)]
                    ours = tracks[j].crossings(level, direction, t0, t1)
                    assert len(ours) == len(want) and (level > hi or len(want) > 0)
                    error = 16 * EPS * magnitude(curve, want) / np.abs(curve(want, 1)) + 4 * EPS * np.abs(want)
                    assert np.all(np.abs(ours - want) <= error)
