"""Mode tracking across a sweep, and the crossings of the imaginary axis.

A flutter method solves for a set of roots at each point of a sweep (airspeed
for p-k and state-space methods, reduced frequency for the k-method). Sorting the
roots by frequency at every point swaps modes wherever their frequencies cross;
here a root keeps its identity by the correlation (MAC) of its mode shape with
the previous point's, helped by the closeness of the roots, and when the pairing
is ambiguous the step is halved.

Crossings are sign changes of a tracked mode's damping, refined by a root finder
on a function the method supplies (which re-solves at the trial point). Static
divergence is a real root passing through ``p = 0``, i.e. a sign change of the
determinant of the aeroelastic stiffness.
"""

import contextlib
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from ..errors import AnalysisError, ParameterError

__all__ = ["ModeSet", "TrackedModes", "DampingCrossing", "TrackingWarning", "ModeSwapWarning", "mac",
           "pairing_cost", "track_modes", "find_crossings", "find_divergence", "tracking_doubts",
           "undecided", "swaps_cannot_hide_flutter"]


class TrackingWarning(RuntimeWarning):
    """The tracking or a crossing's refinement is in doubt (modes possibly swapped, a damping
    that jumps or has no value): a method that finds no crossing cannot then say "none"."""


class ModeSwapWarning(TrackingWarning):
    """Two tracked modes may have been swapped (their labels are in doubt, not the roots)."""


_SHOWN = {}


class Doubts(list):
    """The messages of the TrackingWarnings met (a list of str); ``swaps``: those of them that only
    put the labels of tracked modes in doubt (:class:`ModeSwapWarning`), and ``spans`` the
    ``(from, to)`` sweep parameters between which each of them was met."""

    def __init__(self, messages=(), swaps=(), spans=()):
        super().__init__(messages)
        self.swaps = list(swaps)
        self.spans = list(spans)

    def __add__(self, other):
        return Doubts(list(self) + list(other), self.swaps + list(getattr(other, "swaps", [])),
                      self.spans + list(getattr(other, "spans", [])))

    def prefixed(self, text):
        """The same doubts, each message after `text`."""
        return Doubts([text + m for m in self], [text + m for m in self.swaps], self.spans)


@contextlib.contextmanager
def tracking_doubts():
    """The messages of every :class:`TrackingWarning` raised inside, a :class:`Doubts` filled on
    exit (each one still reaches the caller's filters then): the flutter methods' reasons to answer
    undecided instead of "none" when they find no flutter."""
    reasons = Doubts()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", TrackingWarning)
        yield reasons
    for w in caught:  # shown once per place under the default filter, as if never caught
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno, registry=_SHOWN)
    reasons.extend(str(w.message) for w in caught if issubclass(w.category, TrackingWarning))
    swaps = [w.message for w in caught if issubclass(w.category, ModeSwapWarning)]
    reasons.swaps.extend(str(m) for m in swaps)
    reasons.spans.extend(getattr(m, "between", (-np.inf, np.inf)) for m in swaps)


def _bare(x):
    return f"{x:.6g}"


def _onset(crossings):
    return any(c.kind == "flutter" and c.direction > 0 for c in crossings)


def undecided(crossings, reasons, evidence=None):
    """A flutter result's ``undecided``: the reasons joined when no crossing is a flutter onset
    (those found all recoveries, or none), None when there is one or no reason. With `evidence`
    (:func:`swaps_cannot_hide_flutter`) the doubts about swapped modes (``reasons.swaps``) are no
    reason: they cannot change the verdict."""
    cleared = set(getattr(reasons, "swaps", ())) if evidence else set()
    kept = [r for r in reasons if r not in cleared]
    return None if _onset(crossings) or not kept else "; ".join(kept)


def settled(crossings, reasons, evidence=None, *, speed_unit=None):
    """A flutter result's ``settled``: why the doubts about swapped modes met on the way do not
    change its verdict (their messages and the `evidence`), or None.

    With a flutter onset, and `speed_unit` given (the sweep's parameter is the airspeed), the doubts
    met only above the first onset's speed do not change it either: up to it the roots were tracked
    without doubt, so its crossing was found on unambiguous labels."""
    swaps = list(dict.fromkeys(getattr(reasons, "swaps", ())))
    if not swaps:
        return None
    if _onset(crossings):
        first = min(c.speed for c in crossings if c.kind == "flutter" and c.direction > 0)
        spans = getattr(reasons, "spans", [])
        if speed_unit is None or len(spans) < len(reasons.swaps) or not all(lo >= first for lo, _ in spans):
            return None
        return (f"{'; '.join(swaps)}; all above the flutter speed {first:.6g} {speed_unit}: up to it every "
                "root was tracked without doubt, so it stands (only the labels of modes beyond it are in doubt)")
    return f"{'; '.join(swaps)}; {evidence}" if evidence else None


def swaps_cannot_hide_flutter(values, damping, eligible, threshold):
    """Why no labelling of the tracked roots has a flutter onset, or None when one may.

    An ambiguous tracking is a doubt about which mode (column) each root belongs to, not about the
    roots at a point: whatever the labels, a flutter onset needs a root of the kind a flutter
    crossing is on (oscillatory) whose damping rises above the threshold. When no such root has
    damping above it at any point, and the roots at every point are distinct (none lost to two
    modes converging on one), swapped labels cannot hide an onset, and "none" stands.

    Parameters
    ----------
    values : array_like of complex, shape (npoints, m)
        The tracked roots at every point of the sweep, inserted ones included.
    damping : array_like, shape (npoints, m)
        Their damping g (positive = unstable, -).
    eligible : array_like of bool, shape (npoints, m)
        The roots a flutter crossing may be on (the method's own choice, e.g. Im p > 0).
    threshold : float
        The methods' damping threshold (-): |g| below it is neutral.

    Returns
    -------
    str or None
    """
    p = np.asarray(values, dtype=complex)
    g = np.asarray(damping, dtype=float)
    eligible = np.asarray(eligible, dtype=bool)
    if p.ndim != 2 or g.shape != p.shape or eligible.shape != p.shape:
        raise ParameterError(f"values, damping and eligible must have one shape (npoints, m); got "
                             f"{p.shape}, {g.shape} and {eligible.shape}")
    if not np.all(np.isfinite(g[eligible])) or not np.all(np.isfinite(p)):
        return None  # a root without a value could be an unstable one
    if np.any(g[eligible] > threshold):
        return None
    scale = np.abs(p).max(axis=1, initial=0.0)
    gaps = np.abs(p[:, :, None] - p[:, None, :])
    gaps[:, np.arange(p.shape[1]), np.arange(p.shape[1])] = np.inf
    if p.shape[1] > 1 and np.any(gaps.min(axis=(1, 2)) <= 1e-9 * scale):
        return None  # two modes on one root: a root may be missing there
    largest = float(g[eligible].max(initial=-np.inf))
    return (f"no labelling of the modes has a flutter onset: at all {p.shape[0]} points the roots are distinct "
            f"and every oscillatory one has g <= {largest + 0.0:.3g} (threshold {threshold:g})")


def mac(a, b, weight=None):
    """Modal assurance criterion between the columns of two sets of mode shapes.

    ``MAC_ij = |a_i^H W b_j|^2 / ((a_i^H W a_i) (b_j^H W b_j))``, 1 for parallel
    shapes, 0 for W-orthogonal ones.

    Parameters
    ----------
    a : array_like, shape (ndof, ma)
        Mode shapes (any units; complex allowed).
    b : array_like, shape (ndof, mb)
        Mode shapes in the same coordinates.
    weight : array_like, shape (ndof, ndof), optional
        Hermitian positive-definite weight W, e.g. the mass matrix, which makes
        the MAC independent of the units of the coordinates. Identity if omitted.

    Returns
    -------
    ndarray, shape (ma, mb)
    """
    a = np.atleast_2d(np.asarray(a, dtype=complex))
    b = np.atleast_2d(np.asarray(b, dtype=complex))
    if a.shape[0] != b.shape[0]:
        raise ParameterError(f"mode shapes have {a.shape[0]} and {b.shape[0]} coordinates; "
                             "both sets must be in the same coordinates")
    wb, wa = _weighted(weight, b), _weighted(weight, a)
    cross = np.abs(a.conj().T @ wb) ** 2
    na = np.real(np.einsum("ij,ij->j", a.conj(), wa))
    nb = np.real(np.einsum("ij,ij->j", b.conj(), wb))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = cross / np.outer(na, nb)
    return np.nan_to_num(out, nan=0.0)


def _weighted(weight, x):
    """W x, with a real W applied to the real and imaginary parts (no complex copy of W)."""
    if weight is None:
        return x
    weight = np.asarray(weight)
    if np.iscomplexobj(weight):
        return weight @ x
    return weight @ x.real + 1j * (weight @ x.imag)


@dataclass
class ModeSet:
    """The roots found at one point of a sweep.

    Attributes
    ----------
    values : ndarray of complex, shape (m,)
        Roots (the method's own quantity, e.g. p in rad/s).
    vectors : ndarray of complex, shape (ndof, m)
        Mode shape of each root.
    data : dict of str to ndarray of shape (m,)
        Further per-root quantities that must follow the roots when they are
        reordered (e.g. the converged reduced frequency of each p-k root).
    """

    values: np.ndarray
    vectors: np.ndarray
    data: dict = field(default_factory=dict)

    def reordered(self, order):
        """A copy with the roots in the given order."""
        order = np.asarray(order)
        return ModeSet(self.values[order], self.vectors[:, order],
                       {key: np.asarray(val)[order] for key, val in self.data.items()})


@dataclass
class TrackedModes:
    """Roots tracked across a sweep; column ``j`` is the same mode at every point.

    Attributes
    ----------
    parameters : ndarray, shape (npoints,)
        Sweep parameter of each point, including points inserted by refinement.
    sets : list of ModeSet
        The roots at each point, in tracked order.
    requested : ndarray of bool, shape (npoints,)
        True for the points the caller asked for, False for inserted ones.
    """

    parameters: np.ndarray
    sets: list
    requested: np.ndarray

    @property
    def values(self):
        """Roots, shape (npoints, m)."""
        return np.array([s.values for s in self.sets])

    @property
    def vectors(self):
        """Mode shapes, shape (npoints, ndof, m)."""
        return np.array([s.vectors for s in self.sets])

    def data(self, key):
        """A per-root quantity, shape (npoints, m)."""
        return np.array([s.data[key] for s in self.sets])

    def only_requested(self):
        """The tracking restricted to the requested points."""
        keep = np.flatnonzero(self.requested)
        return TrackedModes(self.parameters[keep], [self.sets[i] for i in keep],
                            np.ones(keep.size, dtype=bool))


def pairing_cost(ref_values, ref_vectors, values, vectors, *, weight=None, scale=None):
    """Cost of pairing each reference root with each candidate root.

    ``cost_ij = (1 - MAC_ij) + |lambda_j - lambda_ref_i| / scale``: the shapes
    must agree and the roots must be close. The eigenvalue term is what
    separates coupled modes whose shapes are alike (their MAC can stay near 0.9
    however small the step), and it vanishes for the right pairing as the step
    shrinks.

    Parameters
    ----------
    ref_values, values : array_like of complex, shapes (m,) and (mc,)
        Reference roots and candidate roots (same unit).
    ref_vectors, vectors : array_like, shapes (ndof, m) and (ndof, mc)
        Their mode shapes.
    weight : array_like, shape (ndof, ndof), optional
        MAC weight (see :func:`mac`).
    scale : float, optional
        Root magnitude that counts as "far" (same unit as the roots); defaults to
        the largest ``|ref_values|``.

    Returns
    -------
    ndarray, shape (m, mc)
    """
    return _pairing(ref_values, ref_vectors, values, vectors, weight, scale)[0]


def _pairing(ref_values, ref_vectors, values, vectors, weight, scale=None):
    """:func:`pairing_cost` and the MAC it is made of."""
    ref_values = np.asarray(ref_values, dtype=complex)
    values = np.asarray(values, dtype=complex)
    if scale is None:
        finite = np.abs(ref_values[np.isfinite(ref_values)])
        scale = finite.max() if finite.size and finite.max() > 0 else 1.0
    # A NaN root (a method's "no solution here") leaves the pairing to the shapes.
    distance = np.nan_to_num(np.abs(values[None, :] - ref_values[:, None]) / scale, nan=0.0)
    correlation = mac(ref_vectors, vectors, weight)
    return (1.0 - correlation) + distance, correlation


def _second_best(cost, order):
    """Cost of the cheapest assignment that differs from `order` in at least one pair.

    It is the cheapest of the assignments with one of the pairs of `order`
    forbidden; infinite if there is none.
    """
    forbidden = 1e3 * (cost.max() + 1.0)
    second = np.inf
    for i in range(cost.shape[0]):
        trial = cost.copy()
        trial[i, order[i]] = forbidden
        r, c = linear_sum_assignment(trial)
        total = trial[r, c].sum()
        if total < forbidden:
            second = min(second, total)
    return second


def _assignment(previous, current, weight, min_mac, margin):
    """Pairing of `current` with `previous`: (order, clear, identity_clear).

    ``clear`` when every pair has ``MAC >= min_mac`` and every other assignment
    costs at least ``(1 + margin)`` times the best. Along smooth branches the
    best cost vanishes as the step shrinks while the others do not, so halving
    the step settles any doubt; a root that jumps raises every assignment's cost
    alike and is not taken for ambiguity. ``identity_clear`` asks the same of the
    assignments that only permute the chosen roots among the modes: a doubt
    about which of two unpaired candidates continues a mode (two real roots
    born from one complex pair) is not a doubt about which mode is which.
    """
    cost, correlation = _pairing(previous.values, previous.vectors, current.values, current.vectors, weight)
    rows, cols = linear_sum_assignment(cost)
    order = cols[np.argsort(rows)]
    m = cost.shape[0]
    if not np.all(correlation[np.arange(m), order] >= min_mac):
        return order, False, False
    own = cost[np.arange(m), order]
    best = own.sum()
    limit = (1.0 + margin) * best
    # Any other assignment changes the candidate of at least one mode, at a cost of at least that
    # mode's own pairing's margin over its next-cheapest candidate: when the smallest such margin
    # exceeds margin * best, the pairing is clear without solving the m assignment problems.
    if cost.shape[1] > 1:
        others = cost.copy()
        others[np.arange(m), order] = np.inf
        if np.min(others.min(axis=1) - own) >= margin * best:
            return order, True, True
    identity_clear = _second_best(cost[:, order], np.arange(m)) >= limit
    clear = identity_clear and (cost.shape[1] == m or _second_best(cost, order) >= limit)
    return order, clear, identity_clear


#: Largest ratio between the consecutive points of a flutter method's sweep (see track_modes).
COARSE_RATIO = 1.25


def track_modes(parameters, solve, *, weight=None, min_mac=0.5, margin=0.5, max_refinements=6,
                max_ratio=None, describe=None):
    """Solve at each point of a sweep and keep each mode's identity from point to point.

    Parameters
    ----------
    parameters : array_like, shape (npoints,)
        Sweep points in the order to visit them (e.g. increasing airspeed, or
        decreasing reduced frequency for the k-method); at least one.
    solve : callable
        ``solve(x, reference) -> ModeSet``: the roots at point ``x``.
        ``reference`` is the tracked :class:`ModeSet` of the previous point
        (None at the first point), for methods that continue from it. The
        first point's roots are the modes tracked; later points may return more
        candidates (e.g. aerodynamic lag roots), and those not paired are dropped.
    weight : array_like, shape (ndof, ndof), optional
        Weight of the MAC (see :func:`mac`); the mass matrix is a good choice.
    min_mac : float
        Smallest MAC accepted between a mode and its successor (-).
    margin : float
        A pairing is accepted when every other assignment costs at least
        ``(1 + margin)`` times as much (summed :func:`pairing_cost`, -);
        otherwise the step is halved. A root that jumps (a p-k root leaving for
        the real axis) raises the cost of every assignment alike and is not
        taken for ambiguity.
    max_refinements : int
        How many times a step may be halved when the pairing is ambiguous.
        A pairing still ambiguous after that is accepted, with a RuntimeWarning
        if two tracked modes could have been swapped.
    max_ratio : float, optional
        Between two positive points further apart than this ratio, points are
        inserted (geometrically spaced, not requested) before the step is
        taken. The flutter methods use :data:`COARSE_RATIO`: on a coarse sweep
        (0.5 to 1e6 in 5 speeds) a root continued over one step may change
        branch or lose its frequency, and the sign change of its damping
        across the step would be refined onto whichever zero lies in it, not
        the first one.
    describe : callable, optional
        ``describe(x) -> str``: a sweep point with its unit in warnings (e.g.
        ``"396.1 m/s"``); the bare number by default.

    Returns
    -------
    TrackedModes
        Columns are in the order of the roots at the first point.

    Notes
    -----
    Pairing is the assignment (:func:`scipy.optimize.linear_sum_assignment`)
    that minimises the summed :func:`pairing_cost` (1 - MAC plus the distance
    between the roots) between consecutive points, so two modes whose
    frequencies cross keep their identities as long as their shapes differ.
    """
    xs = np.asarray(parameters, dtype=float)
    if xs.ndim != 1 or xs.size < 1 or not np.all(np.isfinite(xs)):
        raise ParameterError("parameters must be a non-empty 1-D array of finite values")
    if not 0.0 <= min_mac <= 1.0:
        raise ParameterError(f"min_mac must lie in [0, 1], got {min_mac!r}")
    if not margin > 0.0:
        raise ParameterError(f"margin must be positive, got {margin!r}")
    if int(max_refinements) != max_refinements or max_refinements < 0:
        raise ParameterError(f"max_refinements must be a non-negative integer, got {max_refinements!r}")

    describe = describe or _bare
    points, sets, requested = [xs[0]], [solve(xs[0], None)], [True]

    def advance(x_to, depth, is_requested):
        x_from, ref = points[-1], sets[-1]
        current = solve(x_to, ref)
        if current.values.shape[0] < ref.values.shape[0]:
            raise AnalysisError(f"{current.values.shape[0]} roots at {x_to:.6g} but "
                                f"{ref.values.shape[0]} modes tracked from {x_from:.6g}: solve "
                                "must return at least one root per tracked mode at every point")
        order, clear, identity_clear = _assignment(ref, current, weight, min_mac, margin)
        if not clear and depth < max_refinements:
            advance(0.5 * (x_from + x_to), depth + 1, False)
            advance(x_to, depth + 1, is_requested)
            return
        if not identity_clear:
            doubt = ModeSwapWarning(f"mode tracking is ambiguous between {describe(x_from)} and {describe(x_to)} "
                                    f"even after {max_refinements} step halvings; modes may be swapped there")
            doubt.between = (float(x_from), float(x_to))
            warnings.warn(doubt, stacklevel=3)
        points.append(x_to)
        sets.append(current.reordered(order))
        requested.append(is_requested)

    if max_ratio is not None and not max_ratio > 1.0:
        raise ParameterError(f"max_ratio must be greater than 1, got {max_ratio!r}")
    for x in xs[1:]:
        x_from = points[-1]
        if max_ratio is not None and x_from > 0.0 and x > 0.0:
            steps = int(np.ceil(abs(np.log(x / x_from)) / np.log(max_ratio) - 1e-9))
            for inserted in np.geomspace(x_from, x, max(steps, 1) + 1)[1:-1]:
                advance(inserted, 0, False)
        advance(x, 0, True)
    return TrackedModes(np.array(points), sets, np.array(requested))


@dataclass(frozen=True)
class DampingCrossing:
    """A refined zero of a tracked mode's damping.

    Attributes
    ----------
    mode : int
        Column of the tracked mode.
    index : int
        The zero lies between points ``index`` and ``index + 1``.
    parameter : float
        Sweep parameter at the zero.
    direction : int
        ``+1`` if the damping goes from negative to positive along the sweep
        order, ``-1`` otherwise.
    """

    mode: int
    index: int
    parameter: float
    direction: int


def find_crossings(parameters, damping, func, *, threshold=1e-8, active=None, eligible=None,
                   rtol=1e-6, describe=None):
    """Bracket the sign changes of each mode's damping and refine them.

    Parameters
    ----------
    parameters : array_like, shape (npoints,)
        Sweep points, in sweep order.
    damping : array_like, shape (npoints, m)
        Damping of each tracked mode (any sign convention with positive = unstable).
    func : callable
        ``func(mode, index, x) -> float``: the damping of `mode` re-solved at ``x``
        between points ``index`` and ``index + 1``, continuous in ``x``.
    threshold : float
        Sign changes with ``|damping|`` below this on both sides are round-off
        on modes the air does not couple, not crossings (-).
    active : array_like of bool, shape (m,), optional
        Modes to search; e.g. False for modes without aerodynamic coupling.
    eligible : array_like of bool, shape (npoints, m), optional
        Points at which a mode's damping is meaningful for this search (e.g.
        oscillatory roots only); a bracket needs both ends eligible.
    rtol : float
        Relative tolerance of the refined parameter.
    describe : callable, optional
        ``describe(x) -> str``: a sweep point with its unit in warnings; the bare number by default.

    Returns
    -------
    list of DampingCrossing
        Sorted by mode, then by sweep order. A sign change across which the
        damping jumps (the tracked root switched branch) or has no value is
        left out with a RuntimeWarning.
    """
    describe = describe or _bare
    xs = np.asarray(parameters, dtype=float)
    g = np.asarray(damping, dtype=float)
    if g.ndim != 2 or g.shape[0] != xs.size:
        raise ParameterError(f"damping must have shape (npoints, nmodes) = ({xs.size}, m), got {g.shape}")
    if not 0.0 < rtol < 1.0:
        raise ParameterError(f"rtol must lie in (0, 1), got {rtol!r}")
    active = np.ones(g.shape[1], bool) if active is None else np.asarray(active, bool)
    eligible = np.isfinite(g) if eligible is None else np.asarray(eligible, bool) & np.isfinite(g)
    # |g| below the threshold is neutral, its sign round-off. A mode leaving a neutral stretch
    # crosses too: undamped steady aerodynamics stay exactly neutral up to a frequency
    # coalescence. There the onset is where |g| first exceeds the threshold, so the refined
    # function is shifted by it (g ~ sqrt(x - x_c) puts that within (threshold/slope)^2 of x_c).
    side = np.where(g > threshold, 1, np.where(g < -threshold, -1, 0))
    found = []
    for j in np.flatnonzero(active):
        last = 0  # the side the mode was last seen on, 0 before any
        for i in range(xs.size - 1):
            g0, g1 = g[i, j], g[i + 1, j]
            if not (eligible[i, j] and eligible[i + 1, j]):
                last = 0
                continue
            s0, s1 = side[i, j], side[i + 1, j]
            last = s0 or last
            if s1 == 0 or s1 == last:
                continue
            seen, last = last, s1
            if seen == 0 and s1 < 0:
                continue  # a neutral mode the air damps has not crossed into anything
            direction = int(s1)
            shift = threshold * direction if s0 == 0 else 0.0
            lo, hi = sorted((xs[i], xs[i + 1]))
            f = lambda x, j=j, i=i, shift=shift: func(j, i, x) - shift  # noqa: E731
            xtol = 0.25 * rtol * max(min(abs(lo), abs(hi)), np.finfo(float).tiny)
            try:
                root = brentq(f, lo, hi, xtol=xtol, rtol=max(0.25 * rtol, 4 * np.finfo(float).eps))
            except ValueError:
                warnings.warn(f"damping of mode {j} has no value (NaN) somewhere between "
                              f"{describe(xs[i])} and {describe(xs[i + 1])}; sign change not refined",
                              TrackingWarning, stacklevel=2)
                continue
            # brentq also "converges" onto a jump; a true zero has a small residual.
            if abs(f(root)) > 1e-3 * max(abs(g0), abs(g1)) + threshold:
                warnings.warn(f"damping of mode {j} jumps from {g0:.4g} to {g1:.4g} between "
                              f"{describe(xs[i])} and {describe(xs[i + 1])} instead of crossing zero; "
                              "not counted as a crossing (refine the sweep there)",
                              TrackingWarning, stacklevel=2)
                continue
            found.append(DampingCrossing(int(j), i, float(root), direction))
    return found


def find_divergence(speeds, stiffness, *, rtol=1e-6):
    """Speeds at which the aeroelastic stiffness becomes singular (a real root through 0).

    At ``p = 0`` the flutter equation reduces to ``S(V) x = 0`` with
    ``S(V) = K - q(V) Q_R(0)`` (or the equivalent of the method), so every real
    root through the origin is a sign change of ``det S``; complex pairs never
    change its sign.

    Parameters
    ----------
    speeds : array_like, shape (npoints,)
        Increasing airspeeds (speed unit).
    stiffness : callable
        ``stiffness(V) -> ndarray (ndof, ndof)``: the real aeroelastic stiffness.
    rtol : float
        Relative tolerance of the refined speed.

    Returns
    -------
    list of (float, ndarray)
        Each divergence speed with the null vector of ``S`` there (the static
        divergence shape), in increasing speed. Two zeros between the same pair
        of speeds cancel and are not found: use a finer sweep.
    """
    vs = np.asarray(speeds, dtype=float)
    if vs.ndim != 1 or np.any(np.diff(vs) <= 0):
        raise ParameterError("speeds must be a strictly increasing 1-D array for divergence search")
    if not 0.0 < rtol < 1.0:
        raise ParameterError(f"rtol must lie in (0, 1), got {rtol!r}")
    sign, logdet = np.array([np.linalg.slogdet(np.real(stiffness(v))) for v in vs]).T
    found = list(vs[sign == 0.0])
    for i in range(vs.size - 1):
        if sign[i] * sign[i + 1] >= 0.0:
            continue
        scale = max(logdet[i], logdet[i + 1])

        def det(v):
            s, ld = np.linalg.slogdet(np.real(stiffness(v)))
            return s * np.exp(ld - scale)

        found.append(brentq(det, vs[i], vs[i + 1], xtol=0.25 * rtol * vs[i + 1],
                            rtol=max(0.25 * rtol, 4 * np.finfo(float).eps)))
    out = []
    for v in sorted(found):
        _, _, vh = np.linalg.svd(np.real(stiffness(v)))
        out.append((float(v), vh[-1]))
    return out
