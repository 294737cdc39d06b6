"""The coordinates of a time history as smooth curves: the C1 piecewise cubics through their samples.

The output times of an adaptive integrator are not uniform: each coordinate is represented by the
piecewise cubic through its samples, Hermite with the coordinate's rate state (so it is C1 and exact at
every sample) or, without a rate state, the not-a-knot cubic spline. Its crossings and extrema are roots
of that cubic, its averages the cubic's exact integrals.

A reading asks the same questions of every coordinate over the same windows, so :class:`Tracks` makes
the coordinates of one solution together on their shared sample times and answers for all of them at
once: the Hermite coefficients in closed form, each piece's turning points as the roots of its slope (a
quadratic), the pieces' integrals in closed form, values by the power sums of each piece. The arithmetic
is that of scipy's ``CubicHermiteSpline`` and ``PPoly`` (the same power sums, quadratic formula, Newton
step and interval rules) done on arrays; the crossings of a level, roots of cubics, go to ``PPoly.solve``
piece by piece.
"""

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

__all__ = ["Track", "Tracks", "ranges_reduce"]


def ranges_reduce(values, i0, i1, ufunc, empty):
    """ufunc's reduction of values[i0[k]:i1[k]] for every range k, ``empty`` where the range is."""
    if not len(values):
        return np.full(len(i0), empty)
    ends = np.column_stack([i0, np.maximum(i1, i0)]).ravel()
    out = ufunc.reduceat(np.append(values, empty), ends)[::2]  # an index may be len(values): padded
    return np.where(i1 > i0, out, empty)


def _pieces(knots, t):
    """The piece of each time: knots[i] <= t < knots[i + 1], the last closed, the ends extended."""
    return np.searchsorted(knots[1:-1], t, side="right")


def _power_sum(c0, c1, c2, c3, s, nu):
    """Value (nu = 0), slope (1) or curvature (2) of c0 s^3 + c1 s^2 + c2 s + c3, term by term from the
    constant up as scipy's PPoly sums them."""
    if nu == 0:
        return c3 + c2 * s + c1 * (s * s) + c0 * (s * s * s)
    if nu == 1:
        return c2 + c1 * s * 2 + c0 * (s * s) * 3
    return c1 * 2 + c0 * s * 6


def _antiderivative(c0, c1, c2, c3, s):
    """The integral of the piece from 0 to s, as scipy's PPoly sums it."""
    s2 = s * s
    s3 = s2 * s
    return c3 * s + c2 * s2 * 0.5 + c1 * s3 * (1.0 / 3.0) + c0 * (s3 * s) * 0.25


def _quadratic_roots(a0, a1, a2):
    """(s, real): both roots of a0 s^2 + a1 s + a2 (arrays of polynomials), (2, n), as scipy's root finder
    gets them: the formula that avoids cancellation, the one root of a linear one, then one Newton step;
    ``real`` False where a root is complex or missing (a constant has none)."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        d = a1 * a1 - 4 * a0 * a2
        w = -a1 + np.where(a1 < 0, 1.0, -1.0) * np.sqrt(np.maximum(d, 0.0))  # -a1 -+ sqrt(d): no cancellation
        near = w / (2 * a0)
        far = np.where(d == 0, near, (2 * a2) / w)  # a double root: -a1 / (2 a0) twice
        linear = (a0 == 0) & (a1 != 0)
        s = np.stack([np.where(linear, -a2 / a1, near), far])
        real = np.stack([linear | ((a0 != 0) & (d >= 0)), (a0 != 0) & (d >= 0)])
        f = a2 + a1 * s + a0 * (s * s)
        df = a1 + a0 * s * 2
        step = f / df
        return np.where((df != 0) & (np.abs(step) < np.abs(s)), s - step, s), real


def _one_side(c1, rates, h):
    """(rows, pieces): True where the piece's slope stays on one side of zero by more than round-off.

    The slope's Bernstein coefficients over each piece are the rates at its ends and c2 + c1 h between; a
    piece whose three stay on one side of zero by more than round-off of the row's largest (1e-9 of it
    against a rounding of a few parts in 1e16) has no turn, and no root the quadratic formula could put
    inside it."""
    middle = rates[:, :-1] + c1 * h
    scale = np.maximum(np.maximum(rates.max(axis=1, initial=0.0), -rates.min(axis=1, initial=0.0)),
                       np.maximum(middle.max(axis=1, initial=0.0), -middle.min(axis=1, initial=0.0)))
    margin = 1e-9 * scale[:, None]
    above, below = rates > margin, rates < -margin
    return ((above[:, :-1] & above[:, 1:] & (middle > margin))
            | (below[:, :-1] & below[:, 1:] & (middle < -margin)))


def _turning_points(c, knots, h, rates):
    """(rows, times) of the zero slope of every piece: c the power coefficients (c0, c1, c2, c3), each (rows,
    pieces), on the knots, h their steps, rates the slopes at the knots; roots in the piece's closed interval,
    sorted by row and time, a root at a shared knot or a double root left twice.

    The slope's roots are scipy's (:func:`_quadratic_roots`); a piece whose slope is constant has none (a
    touch at a knot is the neighbour's root, and a piece without slope has no turn)."""
    one_side = _one_side(c[1], rates, h)  # the pieces left are the few the formula is worked on
    rows, pieces = np.nonzero(~one_side)  # in order of row, then of piece
    s, real = _quadratic_roots(c[0][rows, pieces] * 3.0, c[1][rows, pieces] * 2.0, c[2][rows, pieces])
    t = s + knots[pieces]
    t[~(real & (knots[pieces] <= t) & (t <= knots[pieces + 1]))] = np.inf
    t = np.column_stack([np.minimum(t[0], t[1]), np.maximum(t[0], t[1])])  # each piece's in order
    found = t < np.inf
    return np.repeat(rows, 2)[found.ravel()], t[found]


class Tracks:
    """The named coordinates of a solution as C1 piecewise cubics on its sample times, made and read
    together; ``tracks[j]`` and iteration give each one's :class:`Track`.

    Parameters
    ----------
    solution : Solution
    names : list of str
        Coordinates (full state names or unique suffixes).
    """

    def __init__(self, solution, names):
        t = np.asarray(solution.t, dtype=float)
        keep = np.flatnonzero(np.concatenate(([True], np.diff(t) > 0)))  # a restart may repeat a time
        self.t = t[keep]
        columns = [solution.index(n) for n in names]
        self.names = [solution.state_names[i] for i in columns]
        self.quantities = [solution.quantities[i] for i in columns]
        rated = [j for j, n in enumerate(self.names) if n + "_dot" in solution.state_names]
        rates = [solution.state_names.index(self.names[j] + "_dot") for j in rated]
        samples = np.asarray(solution.y, dtype=float)[:, columns + rates]
        if len(keep) < len(t):
            samples = samples[keep]
        samples = np.ascontiguousarray(samples.T)
        k, h = len(columns), np.diff(self.t)
        self.h = h
        self.x = samples[:k]
        self.v = samples[k:] if len(rated) == k else np.empty_like(self.x)
        if len(rated) < k:
            self.v[rated] = samples[k:]
        # the power coefficients of every piece, (c0, c1, c2, c3) each (coordinates, pieces): c3 and c2 are the
        # samples and rates at the piece's start, c1 and c0 of the Hermite cubic made as scipy's makes them
        c0, c1 = np.empty((k, len(h))), np.empty((k, len(h)))
        self.c = c0, c1, self.v[:, :-1], self.x[:, :-1]
        splined = [j for j in range(k) if j not in rated]
        if rated:
            self._hermite(rated if splined else slice(None))
        for j in splined:  # the spline solves for the rates
            c0[j], c1[j], self.v[j, :-1], _ = CubicSpline(self.t, self.x[j]).c
            self.v[j, -1] = _power_sum(c0[j, -1], c1[j, -1], self.v[j, -2], self.x[j, -2], h[-1], 1)
        self._tracks = [Track(self, j) for j in range(len(columns))]
        self._turns = self._integrals = None
        self._spans, self._averages, self._rate_spans = {}, {}, {}

    def _hermite(self, rows):
        """c0 and c1 of the rows' Hermite cubics through their samples with their rates for slopes, as scipy's
        CubicHermiteSpline makes them."""
        x, v, h, (c0, c1) = self.x[rows], self.v[rows], self.h, self.c[:2]
        slope = x[:, 1:] - x[:, :-1]
        slope /= h
        lean = v[:, :-1] + v[:, 1:]
        lean -= 2 * slope
        lean /= h
        c0[rows] = lean / h
        slope -= v[:, :-1]
        slope /= h
        slope -= lean
        c1[rows] = slope

    def __len__(self):
        return len(self._tracks)

    def __getitem__(self, j):
        return self._tracks[j]

    def __iter__(self):
        return iter(self._tracks)

    def __call__(self, t, nu=0):
        """Every coordinate (nu = 0), its rate (1) or its curvature (2) at the times t: (coordinates, *t.shape)."""
        t = np.asarray(t, dtype=float)
        i = _pieces(self.t, t)
        return _power_sum(*(c[:, i] for c in self.c), t - self.t[i], nu)

    def turns(self):
        """(offsets, times, values, signs) of every coordinate's local extrema over the record: those of
        coordinate j at [offsets[j], offsets[j + 1]), times increasing, +1 for a maximum, -1 for a minimum."""
        if self._turns is None:  # once: readers ask for many windows
            rows, t = _turning_points(self.c, self.t, self.h, self.v)
            new = np.ones(len(t), dtype=bool)
            new[1:] = (rows[1:] != rows[:-1]) | (t[1:] != t[:-1])
            rows, t = rows[new], t[new]
            i = _pieces(self.t, t)
            s = t - self.t[i]
            parts = [c[rows, i] for c in self.c]
            curvature = _power_sum(*parts, s, 2)
            turn = curvature != 0  # an inflection with zero slope is no extremum
            values = _power_sum(*(p[turn] for p in parts), s[turn], 0)
            offsets = np.searchsorted(rows[turn], np.arange(len(self) + 1))
            self._turns = offsets, t[turn], values, np.where(curvature[turn] < 0, 1, -1)
        return self._turns

    def spans(self, t0, t1):
        """(min, max) of every coordinate over [t0, t1]: arrays over the coordinates."""
        key = (float(t0), float(t1))
        if key not in self._spans:
            offsets, times, values, _ = self.turns()
            inside = (times > t0) & (times < t1)
            ends = self([t0, t1])
            lo = ranges_reduce(np.where(inside, values, np.inf), offsets[:-1], offsets[1:], np.minimum, np.inf)
            hi = ranges_reduce(np.where(inside, values, -np.inf), offsets[:-1], offsets[1:], np.maximum, -np.inf)
            self._spans[key] = np.minimum(lo, ends.min(axis=1)), np.maximum(hi, ends.max(axis=1))
        return self._spans[key]

    def tops(self, edges):
        """The largest value of every coordinate over each [edges[k], edges[k + 1]] (edges increasing): its
        extrema strictly inside and its values at the two edges, as :meth:`spans` gives them; (coordinates,
        len(edges) - 1)."""
        offsets, times, values, _ = self.turns()
        rows = np.repeat(np.arange(len(self)), np.diff(offsets))
        # the interval strictly holding each extremum: none for one at an edge or outside them
        before, after = np.searchsorted(edges, times, side="left"), np.searchsorted(edges, times, side="right")
        inside = (before == after) & (before > 0) & (before < len(edges))
        n = len(edges) - 1
        cell = (rows * n + before - 1)[inside]  # in increasing order: rows, then times, are
        bounds = np.searchsorted(cell, np.arange(len(self) * n + 1))
        inner = ranges_reduce(values[inside], bounds[:-1], bounds[1:], np.maximum, -np.inf).reshape(len(self), n)
        ends = self(edges)
        return np.maximum(np.maximum(inner, ends[:, :-1]), ends[:, 1:])

    def averages(self, t0, t1):
        """Time average of every coordinate over [t0, t1], the cubics' exact integrals summed piece by piece
        in order, as scipy's PPoly.integrate sums them."""
        key = (float(t0), float(t1))
        if key not in self._averages:
            if t1 <= t0:
                self._averages[key] = self(t0)
                return self._averages[key]
            if self._integrals is None:  # (pieces, coordinates): a window's rows summed in order by one reduce
                self._integrals = np.ascontiguousarray(_antiderivative(*self.c, self.h).T)
            ia, ib = _pieces(self.t, [t0, t1])
            fa = _antiderivative(*(c[:, ia] for c in self.c), t0 - self.t[ia])
            fb = _antiderivative(*(c[:, ib] for c in self.c), t1 - self.t[ib])
            if ia == ib:
                total = fb - fa
            else:
                terms = np.empty((ib - ia + 1, len(self)))
                terms[0], terms[1:-1], terms[-1] = self._integrals[ia] - fa, self._integrals[ia + 1:ib], fb
                total = np.add.reduce(terms, axis=0)  # along the outer axis: row after row, in order
            self._averages[key] = total / (t1 - t0)
        return self._averages[key]

    def rate_spans(self, t0, t1):
        """Range of every coordinate's rate over [t0, t1], from the samples and the two ends."""
        key = (float(t0), float(t1))
        if key not in self._rate_spans:
            lo, hi = np.searchsorted(self.t, t0, side="left"), np.searchsorted(self.t, t1, side="right")
            values = np.concatenate((self.v[:, lo:hi], self([t0, t1], 1)), axis=1)
            self._rate_spans[key] = values.max(axis=1) - values.min(axis=1)
        return self._rate_spans[key]


class Track:
    """One coordinate of :class:`Tracks`: its history as a C1 piecewise cubic through its samples."""

    def __init__(self, tracks, j):
        self.tracks, self.row = tracks, j
        self.name, self.quantity = tracks.names[j], tracks.quantities[j]
        self.t, self.x, self.v = tracks.t, tracks.x[j], tracks.v[j]
        self.c = tuple(c[j] for c in tracks.c)  # (c0, c1, c2, c3) of its pieces

    def __call__(self, t, nu=0):
        """The coordinate (nu = 0), its rate (1) or its curvature (2) at the times t."""
        t = np.asarray(t, dtype=float)
        i = _pieces(self.t, t)
        return _power_sum(*(c[i] for c in self.c), t - self.t[i], nu)

    def crossings(self, level, direction, t0, t1):
        """Times in [t0, t1] at which the curve passes ``level`` upward (+1),
        downward (-1) or either way (0)."""
        # the pieces over [t0, t1] only (and one beyond each end): the roots of each piece are its own
        x = self.t
        i0 = max(int(np.searchsorted(x, t0, side="right")) - 2, 0)
        i1 = min(int(np.searchsorted(x, t1, side="left")) + 1, len(x) - 1)
        c, h = np.array([c[i0:i1] for c in self.c]), np.diff(x[i0:i1 + 1])
        # a piece whose Bezier hull (its Bernstein coefficients over the piece) stays off the level
        # beyond round-off has no root there: made a constant off the level, which has none either, and
        # costs the root finder nothing (the others are the cubics it solves, each by an eigenproblem)
        a1, a2, a3 = c[2] * h, c[1] * h**2, c[0] * h**3
        hull = np.array([c[3], c[3] + a1 / 3, c[3] + (2 * a1 + a2) / 3, c[3] + a1 + a2 + a3]) - level
        margin = 1e-9 * (abs(level) + np.abs(hull).max(initial=0.0))
        off = (hull.min(axis=0) > margin) | (hull.max(axis=0) < -margin)
        c[:, off] = 0.0
        c[3, off] = level + 1.0 + abs(level)
        piece = PPoly.construct_fast(c, x[i0:i1 + 1], extrapolate=False)
        roots = piece.solve(level, discontinuity=False, extrapolate=False)
        roots = np.unique(roots[np.isfinite(roots) & (roots >= t0) & (roots <= t1)])
        rate = self(roots, 1)
        # a root where the curve only touches the level is not a crossing
        keep = rate > 0 if direction > 0 else rate < 0 if direction < 0 else rate != 0
        return roots[keep]

    def extrema(self, t0, t1):
        """Times and values of the local extrema in (t0, t1), and +1 for a maximum, -1 for a minimum."""
        offsets, times, values, sign = self.tracks.turns()
        a, b = offsets[self.row], offsets[self.row + 1]
        lo = a + int(np.searchsorted(times[a:b], t0, side="right"))
        hi = max(a + int(np.searchsorted(times[a:b], t1, side="left")), lo)
        return times[lo:hi], values[lo:hi], sign[lo:hi]

    def span(self, t0, t1):
        """(min, max) over [t0, t1]."""
        lo, hi = self.tracks.spans(t0, t1)
        return float(lo[self.row]), float(hi[self.row])

    def average(self, t0, t1):
        """Time average over [t0, t1] (exact integral of the cubic)."""
        return float(self.tracks.averages(t0, t1)[self.row])

    def rate_span(self, t0, t1):
        """Range of the rate over [t0, t1], from the samples and the two ends."""
        return float(self.tracks.rate_spans(t0, t1)[self.row])
