"""Benchmark rows ``summary-reading-48`` and ``summary-reading-144`` (imported by run.py, which prints them):
``classify`` alone on the records a summary's verdict reads.

The stabilator's freeplay batch of ``summary-batches`` (2 s at 500 m/s, starts 2 to 10 deg in pitch, 64
histories, ``record="summary"``) is run once with the records caught on their way to ``classify`` (the
start and the second half's samples: some 3 700 a history at 48 states). Each record is then read by
``classify`` with the options the summary reads it with, with the library's reading (the coordinates
made and read together as one set of piecewise cubics, aeroelastic.transient.tracks) against the same
verdict logic reading one scipy ``CubicHermiteSpline`` per coordinate (its extrema by ``PPoly.solve`` of
the slope over the record, its averages by ``PPoly.integrate``: the reading before issue 19's change, kept
here as the plain-scipy baseline). CPU time per history, interleaved; error = the largest relative
difference of the two Responses' numbers (amplitudes, means, frequency, growth rate, equilibrium), and the
note says whether every verdict's kind, reason and event pattern agree.
"""

import os
import time

import numpy as np
from scipy.interpolate import CubicHermiteSpline, CubicSpline

from aeroelastic.transient.tracks import Track


class SplineTrack:
    """One coordinate as scipy's C1 cubic through its samples: CubicHermiteSpline with its rate state,
    CubicSpline without one, read by PPoly's own root finder and integral."""

    crossings = Track.crossings  # PPoly.solve of the pieces whose hull reaches the level: on self.t, self.c

    def __init__(self, tracks, row, solution, name):
        self.tracks, self.row = tracks, row
        i = solution.index(name)
        self.name, self.quantity = solution.state_names[i], solution.quantities[i]
        keep = np.concatenate(([True], np.diff(solution.t) > 0))
        self.t, self.x = solution.t[keep], solution.y[keep, i]
        self.h = np.diff(self.t)
        if self.name + "_dot" in solution.state_names:
            self.v = solution.y[keep, solution.state_names.index(self.name + "_dot")]
            self.curve = CubicHermiteSpline(self.t, self.x, self.v)
        else:
            self.curve = CubicSpline(self.t, self.x)
            self.v = self.curve(self.t, 1)
        self.c, self.slope = self.curve.c, self.curve.derivative()
        roots = self.slope.solve(0.0, discontinuity=False, extrapolate=False)
        roots = np.unique(roots[np.isfinite(roots)])
        curvature = self.curve(roots, 2)
        roots = roots[curvature != 0]
        self.turns = roots, self.curve(roots), np.where(curvature[curvature != 0] < 0, 1, -1)

    def __call__(self, t, nu=0):
        return self.curve(t, nu)

    def extrema(self, t0, t1):
        roots, values, sign = self.turns
        inside = (roots > t0) & (roots < t1)
        return roots[inside], values[inside], sign[inside]

    def span(self, t0, t1):
        values = np.concatenate((self.extrema(t0, t1)[1], self.curve([t0, t1])))
        return float(values.min()), float(values.max())

    def average(self, t0, t1):
        return float(self.curve(t0)) if t1 <= t0 else float(self.curve.integrate(t0, t1) / (t1 - t0))

    def rate_span(self, t0, t1):
        inside = (self.t >= t0) & (self.t <= t1)
        values = np.concatenate((self.v[inside], self.slope([t0, t1])))
        return float(values.max() - values.min())


class SplineTracks(list):
    """The coordinates of a solution as SplineTracks, read one by one."""

    def __init__(self, solution, names):
        super().__init__(SplineTrack(self, j, solution, n) for j, n in enumerate(names))

    def __call__(self, t, nu=0):
        return np.array([tr(t, nu) for tr in self])

    def spans(self, t0, t1):
        lo, hi = zip(*(tr.span(t0, t1) for tr in self))
        return np.array(lo), np.array(hi)

    def rate_spans(self, t0, t1):
        return np.array([tr.rate_span(t0, t1) for tr in self])

    def averages(self, t0, t1):
        return np.array([tr.average(t0, t1) for tr in self])

    def tops(self, edges):
        """Each coordinate's largest value over each [edges[k], edges[k + 1]]: its extrema inside, by index
        ranges of its sorted extrema, and its values at the edges."""
        from aeroelastic.transient.response import _inside, _per_cycle

        out = []
        for tr in self:
            times, values, _ = tr.extrema(edges[0], edges[-1])
            ends = tr(edges)
            inner = _per_cycle(values, *_inside(times, edges), np.maximum, -np.inf)
            out.append(np.maximum(np.maximum(inner, ends[:-1]), ends[1:]))
        return np.array(out)


def summary_records(system, starts):
    """The records the summaries of simulate_batch(system, 2 s, starts, record="summary") read, each with the
    options it is read with."""
    from aeroelastic.transient import response
    from aeroelastic.transient.simulation import simulate_batch

    caught, classify = [], response.classify

    def catch(solution, **options):
        caught.append((solution, options))
        return classify(solution, **options)

    response.classify = catch
    try:
        simulate_batch(system, 2.0, starts, record="summary")
    finally:
        response.classify = classify
    return caught


def numbers(r):
    """A Response's numbers by name."""
    out = {"frequency_hz": r.frequency_hz, "growth_rate": r.growth_rate}
    for field in ("amplitude", "mean", "equilibrium"):
        out.update({f"{field}.{k}": v for k, v in (getattr(r, field) or {}).items()})
    return {k: v for k, v in out.items() if v is not None}


def bench_summary_reading(repeat):
    from stabilator import SPEED, burkhart_case

    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.transient import response

    starts = [{"pitch": f"{a}deg"} for a in np.linspace(2.0, 10.0, 64)]
    rows = {}
    for label, case in (("48", load_case("stabilator-freeplay")), ("144", burkhart_case())):
        records = summary_records(case.compile().at(speed=SPEED), starts)
        ours = response.Tracks

        def read(tracks):
            def run():
                response.Tracks = tracks
                try:
                    c0 = time.process_time()
                    out = [response.classify(r, **options) for r, options in records]
                    return time.process_time() - c0, out
                finally:
                    response.Tracks = ours
            return run

        t_ours = t_base = np.inf
        for _ in range(repeat):  # interleaved, the best CPU time of each
            (cpu, new), (cpu_base, old) = read(ours)(), read(SplineTracks)()
            t_ours, t_base = min(t_ours, cpu), min(t_base, cpu_base)
        same = all((a.kind, a.reason, a.event_pattern, a.period_multiplicity) == (b.kind, b.reason, b.event_pattern,
                                                                                 b.period_multiplicity)
                   for a, b in zip(new, old))
        err = max(abs(a[k] - b[k]) / max(abs(b[k]), np.finfo(float).tiny)
                  for a, b in zip(map(numbers, new), map(numbers, old)) for k in b)
        samples = np.mean([len(r.t) for r, _ in records])
        rows[f"summary-reading-{label}"] = dict(
            ours_s=t_ours / len(records), baseline_s=t_base / len(records), error=err, baseline_error=0.0,
            note=f"{records[0][0].y.shape[1]} states, classify CPU s per history on the batch's 64 records "
                 f"({samples:.0f} samples of {len(records[0][0].info['coordinates'])} coordinates each); baseline "
                 f"one scipy CubicHermiteSpline per coordinate; kinds, reasons and event patterns "
                 f"{'all the same' if same else 'DIFFER'}; verdicts {sorted({r.kind for r in new})}; load average "
                 f"{os.getloadavg()[0]:.1f}")
    return rows


GROUPS = {"summary-reading": bench_summary_reading}
