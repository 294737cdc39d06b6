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

import functools
import math

import numpy as np
from scipy.interpolate import CubicSpline, PPoly

from ..solvers.kernels import use_numba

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


def _turns(c0, c1, c2, c3, knots, h, rates):
    """(offsets, times, values, signs) of the local extrema of every row's piecewise cubic (power coefficients
    c0..c3, each (rows, pieces), on the knots, h their steps, rates the slopes at the knots): the zero slopes
    of :func:`_turning_points`, a root found twice (at a shared knot, a double root) once, an inflection with
    zero slope (no curvature) dropped, each valued on the piece :func:`_pieces` gives its time."""
    c = c0, c1, c2, c3
    rows, t = _turning_points(c, knots, h, rates)
    new = np.ones(len(t), dtype=bool)
    new[1:] = (rows[1:] != rows[:-1]) | (t[1:] != t[:-1])
    rows, t = rows[new], t[new]
    i = _pieces(knots, t)
    s = t - knots[i]
    parts = [p[rows, i] for p in c]
    curvature = _power_sum(*parts, s, 2)
    turn = curvature != 0  # an inflection with zero slope is no extremum
    values = _power_sum(*(p[turn] for p in parts), s[turn], 0)
    offsets = np.searchsorted(rows[turn], np.arange(len(c0) + 1))
    return offsets, t[turn], values, np.where(curvature[turn] < 0, 1, -1)


def _turns_loop(c0, c1, c2, c3, knots, h, rates, offsets, times, values, signs):
    """:func:`_turns` as loops over the rows and their pieces, for numba (:func:`_compiled_turns`): the same
    operations in the same order on each number (the one-side test, the quadratic formula and its Newton step,
    the piece of each root, its curvature and value), so the same extrema to the bit; ``times``, ``values``
    and ``signs`` filled to the count returned, ``offsets`` to the rows' starts."""
    rows, n = c0.shape
    count = 0
    for j in range(rows):
        offsets[j] = count
        # the row's largest slope magnitude, at the knots and the pieces' middle Bernstein coefficients (NaN
        # if one is, as numpy's max gives it: then no piece is on one side)
        top, nan = 0.0, False
        for i in range(n + 1):
            r = abs(rates[j, i])
            nan = nan or r != r
            if r > top:
                top = r
        for i in range(n):
            r = abs(rates[j, i] + c1[j, i] * h[i])
            nan = nan or r != r
            if r > top:
                top = r
        margin = math.nan if nan else 1e-9 * top
        last = math.nan  # the row's last root, which a root at the same time repeats
        for i in range(n):
            r0, r1 = rates[j, i], rates[j, i + 1]
            middle = r0 + c1[j, i] * h[i]
            if (r0 > margin and r1 > margin and middle > margin) or (r0 < -margin and r1 < -margin
                                                                     and middle < -margin):
                continue
            a0, a1, a2 = c0[j, i] * 3.0, c1[j, i] * 2.0, c2[j, i]
            d = a1 * a1 - 4 * a0 * a2
            w = -a1 + (1.0 if a1 < 0 else -1.0) * math.sqrt(0.0 if d < 0.0 else d)
            near = w / (2 * a0)
            linear = a0 == 0 and a1 != 0
            both = a0 != 0 and d >= 0
            lo, hi = math.inf, math.inf
            for k in range(2):
                if k == 0:
                    root, real = (-a2 / a1 if linear else near), linear or both
                else:
                    root, real = (near if d == 0 else (2 * a2) / w), both
                f = a2 + a1 * root + a0 * (root * root)
                df = a1 + a0 * root * 2
                step = f / df
                if df != 0 and abs(step) < abs(root):
                    root = root - step
                at = root + knots[i]
                if not (real and knots[i] <= at and at <= knots[i + 1]):
                    at = math.inf
                if k == 0:
                    lo = at
                else:
                    lo, hi = (lo, at) if lo <= at else (at, lo)
            for at in (lo, hi):
                if at == math.inf or at == last:
                    continue
                last = at
                p = i + 1 if at == knots[i + 1] and i + 1 < n else i  # the piece _pieces gives the time
                s = at - knots[p]
                curvature = _power_sum(c0[j, p], c1[j, p], c2[j, p], c3[j, p], s, 2)
                if curvature != 0:
                    times[count] = at
                    values[count] = _power_sum(c0[j, p], c1[j, p], c2[j, p], c3[j, p], s, 0)
                    signs[count] = 1 if curvature < 0 else -1
                    count += 1
    offsets[rows] = count
    return count


def _hermite_loop(rows, x, v, h, c0, c1):
    """c0 and c1 of the rows' Hermite cubics, :meth:`Tracks._hermite` as a loop for numba (:func:`_compiled`):
    the same operations in the same order on each piece, so the same coefficients to the bit."""
    for j in rows:
        for i in range(len(h)):
            slope = (x[j, i + 1] - x[j, i]) / h[i]
            lean = ((v[j, i] + v[j, i + 1]) - 2 * slope) / h[i]
            c0[j, i] = lean / h[i]
            c1[j, i] = (slope - v[j, i]) / h[i] - lean


def _integrals_loop(c0, c1, c2, c3, h, ia, ib, sa, sb, out):
    """out[j] = row j's integral from local time sa of piece ia to sb of piece ib: :meth:`Tracks.averages`'s sum
    as a loop for numba (:func:`_compiled`), each piece's integral and the sum in the same order, so the same
    to the bit."""
    for j in range(c0.shape[0]):
        fa = _antiderivative(c0[j, ia], c1[j, ia], c2[j, ia], c3[j, ia], sa)
        fb = _antiderivative(c0[j, ib], c1[j, ib], c2[j, ib], c3[j, ib], sb)
        if ia == ib:
            out[j] = fb - fa
            continue
        total = _antiderivative(c0[j, ia], c1[j, ia], c2[j, ia], c3[j, ia], h[ia]) - fa
        for i in range(ia + 1, ib):
            total = total + _antiderivative(c0[j, i], c1[j, i], c2[j, i], c3[j, i], h[i])
        out[j] = total + fb


def _hull(c0, c1, c2, c3, h, level):
    """(least, largest) of each piece's Bernstein coefficients less ``level`` (arrays over the pieces of one
    coordinate, power coefficients c0..c3 and steps h), and the largest magnitude of them all (NaN if one is)."""
    a1, a2, a3 = c2 * h, c1 * h**2, c0 * h**3
    hull = np.array([c3, c3 + a1 / 3, c3 + (2 * a1 + a2) / 3, c3 + a1 + a2 + a3]) - level
    return hull.min(axis=0), hull.max(axis=0), np.abs(hull).max(initial=0.0)


def _hull_loop(c0, c1, c2, c3, h, level, lo, hi):
    """:func:`_hull` as a loop for numba (:func:`_compiled`), ``lo`` and ``hi`` filled. h cubed is a product
    here and numpy's power there, which may differ in the last bit: the hull then moves by round-off, which
    the margin a crossing allows it (1e-9 of the largest) covers, so the same pieces with roots are kept."""
    top, nan = 0.0, False
    for i in range(len(h)):
        a1, a2, a3 = c2[i] * h[i], c1[i] * (h[i] * h[i]), c0[i] * (h[i] * h[i] * h[i])
        least, largest, bad = math.inf, -math.inf, False
        for b in (c3[i] - level, c3[i] + a1 / 3 - level, c3[i] + (2 * a1 + a2) / 3 - level,
                  c3[i] + a1 + a2 + a3 - level):
            bad = bad or b != b
            least, largest = min(least, b), max(largest, b)
            top = max(top, abs(b))
        nan = nan or bad
        lo[i], hi[i] = (math.nan, math.nan) if bad else (least, largest)
    return lo, hi, math.nan if nan else top


_COMPILED = {}  # numba's loops by name, made once a process (and cached on disk)


def _compiled(loop):
    """numba's compilation of ``loop`` (:func:`_hermite_loop`, :func:`_turns_loop`, :func:`_integrals_loop`,
    :func:`_hull_loop`), the power sums it calls registered as their own nopython implementations (one source
    of their arithmetic for both paths)."""
    if loop.__name__ not in _COMPILED:
        import numba
        from numba.extending import overload

        if not _COMPILED:
            for func in (_power_sum, _antiderivative):
                overload(func, jit_options={"cache": True, "forceinline": True})(_itself(func))
        _COMPILED[loop.__name__] = numba.njit(cache=True, nogil=True, error_model="numpy")(loop)
    return _COMPILED[loop.__name__]


def _itself(func):
    """numba's typing function for ``func`` implemented by itself (with func's signature, as numba asks)."""
    @functools.wraps(func)
    def typing(*args):
        return func
    return typing


def _compiled_turns(c0, c1, c2, c3, knots, h, rates):
    """:func:`_turns` by numba's compilation of :func:`_turns_loop` (the extrema a reading asks for of every
    coordinate: one loop over the record's pieces instead of some twenty array passes)."""
    rows, n = c0.shape
    offsets, signs = np.empty(rows + 1, dtype=np.int64), np.empty(2 * rows * n, dtype=np.int64)
    times, values = np.empty(2 * rows * n), np.empty(2 * rows * n)
    count = _compiled(_turns_loop)(c0, c1, c2, c3, knots, h, rates, offsets, times, values, signs)
    return offsets, times[:count], values[:count], signs[:count]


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
        steps = np.diff(t)
        keep = np.flatnonzero(np.concatenate(([True], steps > 0)))  # a restart may repeat a time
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
        k, h = len(columns), steps if len(keep) == len(t) else np.diff(self.t)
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
        if rated and use_numba():
            _compiled(_hermite_loop)(np.array(rated), self.x, self.v, h, c0, c1)
        elif rated:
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
            self._turns = (_compiled_turns if use_numba() else _turns)(*self.c, self.t, self.h, self.v)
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
            ia, ib = _pieces(self.t, [t0, t1])
            sa, sb = t0 - self.t[ia], t1 - self.t[ib]
            if use_numba():
                total = np.empty(len(self))
                _compiled(_integrals_loop)(*self.c, self.h, ia, ib, sa, sb, total)
            else:
                total = self._integral(ia, ib, sa, sb)
            self._averages[key] = total / (t1 - t0)
        return self._averages[key]

    def _integral(self, ia, ib, sa, sb):
        """Every coordinate's integral from local time sa of piece ia to sb of piece ib, by arrays."""
        if self._integrals is None:  # (pieces, coordinates): a window's rows summed in order
            self._integrals = np.ascontiguousarray(_antiderivative(*self.c, self.h).T)
        fa = _antiderivative(*(c[:, ia] for c in self.c), sa)
        fb = _antiderivative(*(c[:, ib] for c in self.c), sb)
        if ia == ib:
            return fb - fa
        terms = np.empty((ib - ia + 1, len(self)))
        terms[0], terms[1:-1], terms[-1] = self._integrals[ia] - fa, self._integrals[ia + 1:ib], fb
        # row after row, in order: an accumulation is (numpy's reduce sums one column pairwise)
        return np.add.accumulate(terms, axis=0)[-1]

    def rate_spans(self, t0, t1):
        """Range of every coordinate's rate over [t0, t1], from the samples and the two ends."""
        key = (float(t0), float(t1))
        if key not in self._rate_spans:
            lo, hi = np.searchsorted(self.t, t0, side="left"), np.searchsorted(self.t, t1, side="right")
            inside, ends = self.v[:, lo:hi], self([t0, t1], 1)
            top = np.maximum(inside.max(axis=1, initial=-np.inf), ends.max(axis=1))
            self._rate_spans[key] = top - np.minimum(inside.min(axis=1, initial=np.inf), ends.min(axis=1))
        return self._rate_spans[key]


class Track:
    """One coordinate of :class:`Tracks`: its history as a C1 piecewise cubic through its samples."""

    def __init__(self, tracks, j):
        self.tracks, self.row = tracks, j
        self.name, self.quantity = tracks.names[j], tracks.quantities[j]
        self.t, self.h = tracks.t, tracks.h

    # its rows of the Tracks' arrays, made when first read: a reading reads them of a few of its coordinates
    # (the reference's and the sections' crossings), and its other questions of all of them at once
    @functools.cached_property
    def x(self):
        return self.tracks.x[self.row]

    @functools.cached_property
    def v(self):
        return self.tracks.v[self.row]

    @functools.cached_property
    def c(self):
        """(c0, c1, c2, c3) of its pieces."""
        return tuple(c[self.row] for c in self.tracks.c)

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
        c, h = [c[i0:i1] for c in self.c], self.h[i0:i1]
        # a piece whose Bezier hull (its Bernstein coefficients over the piece) stays off the level
        # beyond round-off has no root there; the root finder solves the others (each cubic by an
        # eigenproblem), each run of pieces off the level between them made one constant off the level,
        # which has none either: every piece's roots are its own, found in its own local time
        lo, hi, top = _compiled(_hull_loop)(*c, h, level, np.empty(len(h)), np.empty(len(h))) if use_numba() else \
            _hull(*c, h, level)
        margin = 1e-9 * (abs(level) + top)
        off = (lo > margin) | (hi < -margin)
        if direction:
            # a piece whose slope's Bernstein hull (its rates at the ends, c2 + c1 h between) stays on the other
            # side of zero beyond round-off (1e-9 of the window's largest) crosses only the other way: the rates
            # at its roots have the other sign, whose roots the test below drops, so none is looked for
            along = direction * np.concatenate((c[2], c[2] + c[1] * h, self.v[i0 + 1:i1 + 1]))
            slope_margin = 1e-9 * np.abs(along).max(initial=0.0)
            off |= (along < -slope_margin).reshape(3, -1).all(axis=0)
        near = np.flatnonzero(~off)
        if not len(near):
            return np.empty(0)
        # each near piece's place among the near pieces and the constants between them
        at = np.arange(len(near))
        at[1:] += np.cumsum(near[1:] > near[:-1] + 1)
        pieces = np.zeros((4, at[-1] + 1))
        pieces[3] = level + 1.0 + abs(level)
        for row, p in zip(pieces, c):
            row[at] = p[near]
        knots = np.empty(at[-1] + 2)
        knots[at], knots[at + 1] = x[i0 + near], x[i0 + near + 1]
        piece = PPoly.construct_fast(pieces, knots, extrapolate=False)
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
