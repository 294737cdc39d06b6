"""The arithmetic a reading does for every history, against the library calls it replaced: the envelope's
least-squares line (closed-form normal equations about the mean time) against ``numpy.polyfit``, and the
events of every cycle (one search of the sorted event times) against a mask per cycle.

Tolerances are the round-off of a least-squares line: both are backward stable, so each slope is the exact
fit of data perturbed by a few eps, and differs from the other by eps times the slope's sensitivity to the
data, max|y| / (sqrt(n) std(t)) per unit perturbation of y (plus |slope| max|t| for t): 16 n eps of that
covers both sides' sums of n terms. R^2 = 1 - rss / tss with rss and tss each rounded by n eps relative."""

import numpy as np
import pytest

from aeroelastic.transient.solution import EventLog
from aeroelastic.transient.response import _Labels, _line

EPS = np.finfo(float).eps


def envelopes():
    """(times, values) of cycle envelopes: a limit cycle's nearly constant log envelope, a decay, a growth,
    a linear growth and a noisy one, at uneven cycle times after a second of transient."""
    rng = np.random.default_rng(7)
    for n in (2, 3, 12, 40):
        t = 1.0 + np.cumsum(rng.uniform(0.04, 0.06, n))
        yield t, np.log(0.0175) + 1e-9 * rng.standard_normal(n)
        yield t, -4.0 - 0.8 * t
        yield t, 2.0 + 3.5 * t
        yield t, 0.3 + 0.01 * (t - t[0]) + 0.002 * rng.standard_normal(n)
        yield t, rng.standard_normal(n)


@pytest.mark.parametrize("k", range(20))
def test_the_envelope_line_is_polyfits(k):
    t, y = list(envelopes())[k]
    n = len(t)
    slope, intercept, explained = _line(t, y)
    want_slope, want_intercept = np.polyfit(t, y, 1)
    sensitivity = (np.abs(y).max() + abs(want_slope) * np.abs(t).max()) / (np.sqrt(n) * t.std())
    assert abs(slope - want_slope) <= 16 * n * EPS * sensitivity
    assert abs(intercept - want_intercept) <= 16 * n * EPS * (sensitivity * np.abs(t).max() + np.abs(y).max())
    total = np.sum((y - y.mean()) ** 2)
    want = 1.0 - np.sum((y - want_slope * t - want_intercept) ** 2) / total
    if n > 2 and total > 1e6 * n * EPS * np.sum(y * y):  # a variance above the round-off of the values
        assert abs(explained - want) <= 16 * n * EPS * max(1.0, abs(want))


def test_the_events_of_each_cycle_are_those_of_a_mask_per_cycle():
    rng = np.random.default_rng(3)
    log = EventLog()
    times = np.sort(rng.uniform(0.0, 1.0, 60))
    times[10] = times[11]  # two switches at one instant: both, in their order
    for k, t in enumerate(times):
        log.add(float(t), f"gap{k % 3}", "band", "upper" if k % 2 else "lower")
    labels = _Labels(log)
    up = np.concatenate(([0.0], np.sort(rng.uniform(0.0, 1.0, 9)), [times[30], 1.0]))
    up.sort()
    names = [f"gap{k % 3}:{'upper' if k % 2 else 'lower'}" for k in range(len(times))]
    want = [tuple(names[k] for k in np.flatnonzero((times >= a) & (times < b))) for a, b in zip(up[:-1], up[1:])]
    assert labels.between(up) == want
    assert [tuple(labels(a, b)) for a, b in zip(up[:-1], up[1:])] == want
