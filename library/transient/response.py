"""Reading a time history: what the motion settles into, and its measures.

:func:`classify` looks at the settled part of a :class:`~aeroelastic.Solution`
(after ``t_transient``) and says which of five kinds of motion it is:

``"decayed"``
    The motion dies out and comes to rest about zero.
``"static_offset"``
    It comes to rest at a nonzero equilibrium (at a freeplay band edge, say,
    or anywhere inside a band without restoring force).
``"limit_cycle"``
    It repeats: the Poincaré returns (the state at the upward crossings of
    the mean by a reference coordinate) repeat after n crossings, and so does
    the pattern of switching events between them. n is the period
    multiplicity; n > 1 is a period-n (subharmonic) cycle.
``"divergent"``
    A state passed a bound the caller set: ``max_amplitude`` here, or the
    ``limits`` of the run, which then stopped there (status "exceeded").
    Nothing else is divergence: a growing envelope is not proof that the
    motion is unbounded (it may be the slow approach to a large limit cycle).
``"non_periodic"``
    Bounded and oscillating over many cycles without a growing or decaying
    envelope, but no period repeats (quasi-periodic or chaotic).
``"exceeded"``
    Only from :func:`aeroelastic.transient.verdicts.decide`: the run passed its bound
    where the bounded-force theorem proves every motion bounded (below the
    outer flutter speed): the bound was an allowable, not divergence.
``"undecided"``
    The record does not settle the question; ``Response.pending`` says why:
    ``"too few cycles"`` (under two whole cycles in the settled part, and no
    monotone approach to rest), ``"growing"`` (the envelope grows without
    passing a bound), ``"drifting"`` (a coordinate runs away without
    oscillating, inside its bounds), ``"failed"`` (the integration stopped
    early or gave non-finite states). Lengthen the run (see
    :func:`aeroelastic.transient.settle.settled_run`) or set a bound.

The output times of an adaptive integrator are not uniform: each coordinate is
represented by the piecewise cubic through its samples (Hermite with the
coordinate's rate state, so it is C1 and exact at every sample), its
crossings and extrema are roots of that cubic, and it is resampled uniformly
only for the Fourier spectrum.

Phase portraits, Poincaré sections and bifurcation diagrams
(:func:`plot_phase_portrait`, :func:`poincare_section`,
:func:`plot_poincare`, :func:`plot_bifurcation`) use the same machinery.
Rotations are radians in every returned number and degrees on every plot.
"""

import math
from dataclasses import dataclass

import numpy as np

from .bounds import passed_bound
from .tracks import Tracks, ranges_reduce as _per_cycle
from ..errors import AnalysisError, ParameterError
from ..plotting import axes_or_new, unit_label
from ..units import SYSTEMS
from ..validation import checked, finite_scalar

__all__ = ["KINDS", "PENDING", "PoincareSection", "Response", "Spectrum", "classify", "plot_bifurcation", "plot_phase_portrait",
           "plot_poincare", "poincare_section", "spectrum"]

KINDS = ("decayed", "static_offset", "limit_cycle", "divergent", "exceeded", "non_periodic", "undecided")
PENDING = ("too few cycles", "growing", "drifting", "failed", "non_periodic")
SECTIONS = ("crossing", "maximum", "minimum")

# fewest upward crossings in the settled part that make an oscillation (two whole cycles)
_MIN_CROSSINGS = 3
# an approach to rest counts as exponential when the rates' ratio over two equal steps matches the
# positions' to this (two real modes of an overdamped pair differ by a few parts in a thousand once
# the slow one dominates; a swing slowing to its turn differs by order one)
_GEOMETRIC = 0.05
# an envelope whose log the exponential fit explains to this fraction (R^2) changes steadily
_STEADY = 0.9


def _is_solution(obj):
    """A :class:`~aeroelastic.Solution` told by its data, not its class: the
    solution module looks up here (``Solution.response``), so this one does
    not import it."""
    return all(hasattr(obj, name) for name in ("t", "y", "state_names", "events", "index"))


def _check_solution(solution):
    if not _is_solution(solution):
        raise ParameterError(f"expected an aeroelastic.Solution, got {type(solution).__name__}")
    if len(solution.t) < 4:
        raise AnalysisError(f"the solution has {len(solution.t)} output times: at least 4 are needed "
                            "to read its motion; integrate longer or ask for more output points")


def _coordinate_names(solution, coordinates):
    if coordinates is None:
        coordinates = (solution.info.get("coordinates")
                       or [s for s in solution.state_names if not s.endswith("_dot")])
    if isinstance(coordinates, str):
        coordinates = [coordinates]
    names = [solution.state_names[solution.index(c)] for c in coordinates]
    if not names:
        raise ParameterError("coordinates is empty: name at least one coordinate of the solution")
    return names


def _window(solution, t_transient):
    """(t_start, t_end) of the settled part; the second half of the record by default."""
    t0, t1 = float(solution.t[0]), float(solution.t[-1])
    if t_transient is None:
        return 0.5 * (t0 + t1), t1
    t_s = finite_scalar(t_transient, "t_transient")
    if not t0 <= t_s < t1:
        raise ParameterError(f"t_transient = {t_s:g} must lie in the record, [{t0:g}, {t1:g}); "
                             "it is the time after which the motion counts as settled")
    return t_s, t1


# -- spectrum -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Spectrum:
    """One-sided amplitude spectrum of a coordinate over the settled part.

    Attributes
    ----------
    frequency : ndarray
        Frequencies (Hz, i.e. cycles per model time unit), from 0 in steps of
        1/duration.
    amplitude : ndarray
        Amplitude of the sinusoid at each frequency (coordinate unit; rad for
        rotations): a component ``a sin(2 pi f t)`` shows as a peak of height a.
        Hann-windowed, mean removed.
    peaks : list of (float, float)
        Dominant peaks (frequency Hz, amplitude), largest first, each refined
        to the maximum of the windowed Fourier transform between bins (exact
        for an isolated sinusoid).
    """

    frequency: np.ndarray
    amplitude: np.ndarray
    peaks: list

    def to_dict(self, *, full=False):
        out = {"peaks": [{"frequency_hz": f, "amplitude": a} for f, a in self.peaks]}
        if full:
            out["frequency_hz"] = self.frequency.tolist()
            out["amplitude"] = self.amplitude.tolist()
        return out


def _spectrum(track, t0, t1, *, n_peaks, threshold, floor):
    inside = track.t[(track.t >= t0) & (track.t <= t1)]
    step = np.median(np.diff(inside)) if inside.size > 2 else (t1 - t0) / 256
    # half the typical solver step resolves whatever the solver resolved
    n = int(np.clip(2 * (t1 - t0) / step, 256, 2**16))
    t = np.linspace(t0, t1, n, endpoint=False)
    x = track(t)
    x = x - x.mean()
    w = np.hanning(n + 1)[:-1]  # periodic Hann window
    amp = 2.0 * np.abs(np.fft.rfft(x * w)) / w.sum()
    freq = np.fft.rfftfreq(n, d=(t1 - t0) / n)
    return Spectrum(freq, amp, _peaks(freq, amp, t - t0, x * w, n_peaks=n_peaks, threshold=threshold,
                                      floor=floor))


def _peaks(freq, amp, t, xw, *, n_peaks, threshold, floor):
    """Local maxima of the spectrum, each moved to the maximum of the windowed
    Fourier transform between its neighbouring bins, where a sinusoid's
    amplitude is read without the loss between bins."""
    from scipy.optimize import minimize_scalar

    if amp.size < 3 or amp.max() <= floor:
        return []
    a = amp[1:-1]
    k = 1 + np.flatnonzero((a > amp[:-2]) & (a >= amp[2:]) & (a >= threshold * amp.max()) & (a > floor))
    k = k[np.argsort(-amp[k])][:n_peaks]
    norm = 2.0 / np.hanning(len(t) + 1)[:-1].sum()

    def magnitude(f):
        return norm * abs(np.dot(xw, np.exp(-2j * np.pi * f * t)))

    out = []
    for i in k:
        best = minimize_scalar(lambda f: -magnitude(f), bounds=(freq[i - 1], freq[i + 1]), method="bounded",
                               options={"xatol": 1e-6 * (freq[1] - freq[0])})
        out.append((float(best.x), float(-best.fun)))
    out.sort(key=lambda fa: -fa[1])
    return out


@checked
def spectrum(solution, coordinate, *, t_transient=None, n_peaks=5, threshold=0.05):
    """Amplitude spectrum of one coordinate over the settled part.

    Parameters
    ----------
    solution : Solution
    coordinate : str
        State name (full, or a unique suffix such as ``"alpha"``).
    t_transient : float, optional
        Start of the settled part (model time unit); default the middle of the record.
    n_peaks : int
        Largest number of dominant peaks reported.
    threshold : float
        A peak counts when it is at least this fraction of the largest one (-).

    Returns
    -------
    Spectrum
    """
    _check_solution(solution)
    t0, t1 = _window(solution, t_transient)
    n_peaks, threshold = _peak_options(n_peaks, threshold)
    return _spectrum(Tracks(solution, [coordinate])[0], t0, t1, n_peaks=n_peaks, threshold=threshold, floor=0.0)


def _peak_options(n_peaks, threshold):
    if isinstance(n_peaks, bool) or not isinstance(n_peaks, (int, np.integer)) or n_peaks < 1:
        raise ParameterError(f"n_peaks must be a positive integer, got {n_peaks!r}")
    threshold = finite_scalar(threshold, "threshold", positive=True)
    if threshold >= 1:
        raise ParameterError(f"threshold = {threshold} must be a fraction of the largest peak, below 1")
    return int(n_peaks), threshold


# -- Poincaré sections ------------------------------------------------------------------------------

@dataclass(frozen=True)
class PoincareSection:
    """States at the successive returns to a section.

    Attributes
    ----------
    coordinate : str
        The coordinate that defines the section.
    kind : {"crossing", "maximum", "minimum"}
        Returns are the crossings of ``level`` in ``direction``, or the
        coordinate's successive maxima or minima.
    level : float or None
        Section level (coordinate unit, rad for rotations); None for extrema.
    direction : int
        +1 upward, -1 downward crossings (extrema: +1 maxima, -1 minima).
    times : ndarray
        Return times (model time unit).
    values : dict
        ``state name -> ndarray`` of every coordinate and its rate
        (``"<name>_dot"``) at the returns.
    quantities : dict
        ``state name -> quantity`` for labels.
    units : str or None
        Unit system of the solution.
    """

    coordinate: str
    kind: str
    level: float | None
    direction: int
    times: np.ndarray
    values: dict
    quantities: dict
    units: str | None

    def __len__(self):
        return len(self.times)


def _section_times(track, kind, level, direction, t0, t1):
    if kind == "crossing":
        return track.crossings(level, direction, t0, t1)
    times, _, sign = track.extrema(t0, t1)
    return times[sign == (1 if kind == "maximum" else -1)]


def _section_values(tracks, times):
    values = {}
    for tr in tracks:
        values[tr.name] = tr(times)
        values[tr.name + "_dot"] = tr(times, 1)
    return values


@checked
def poincare_section(solution, coordinate, *, kind="crossing", level=None, direction=1, t_transient=None,
                     coordinates=None):
    """The states at the successive returns of the motion to a section.

    Parameters
    ----------
    solution : Solution
    coordinate : str
        Coordinate defining the section (full state name or unique suffix).
    kind : {"crossing", "maximum", "minimum"}
        ``"crossing"``: the times ``coordinate`` passes ``level`` in
        ``direction``; ``"maximum"``/``"minimum"``: its successive maxima or
        minima (the section ``rate = 0``).
    level : float, optional
        Section level for crossings (coordinate unit, rad for rotations);
        default the time average over the settled part.
    direction : {1, -1}
        Upward (+1) or downward (-1) crossings.
    t_transient : float, optional
        Returns before this time (model time unit) are left out; default
        the middle of the record.
    coordinates : list of str, optional
        Coordinates whose values are recorded; default the solution's.

    Returns
    -------
    PoincareSection
    """
    _check_solution(solution)
    if kind not in SECTIONS:
        raise ParameterError(f"kind = {kind!r}: use one of {', '.join(SECTIONS)}")
    if direction not in (1, -1):
        raise ParameterError(f"direction = {direction!r}: use +1 (upward) or -1 (downward)")
    t0, t1 = _window(solution, t_transient)
    names = _coordinate_names(solution, coordinates)
    name = solution.state_names[solution.index(coordinate)]
    if name not in names:
        names = [name] + names
    tracks = list(Tracks(solution, names))
    track = tracks[names.index(name)]
    if kind == "crossing":
        level = track.average(t0, t1) if level is None else finite_scalar(level, "level")
    else:
        level, direction = None, 1 if kind == "maximum" else -1
    times = _section_times(track, kind, level, direction, t0, t1)
    quantities = {}
    for tr in tracks:
        quantities[tr.name] = quantities[tr.name + "_dot"] = tr.quantity
    return PoincareSection(track.name, kind, level, direction, times, _section_values(tracks, times),
                           quantities, solution.info.get("units"))


# -- classification -------------------------------------------------------------------------------------

@dataclass
class Response:
    """What a time history settled into; see :func:`classify`.

    Attributes
    ----------
    kind : str
        One of :data:`KINDS`.
    reason : str
        The criterion that decided the kind, with its numbers.
    period_multiplicity : int or None
        n of a period-n limit cycle (1 for a simple cycle); None otherwise.
    frequency_hz : float or None
        Fundamental frequency (Hz, cycles per model time unit): 1/period of a
        limit cycle, the mean oscillation frequency otherwise; None without
        oscillation.
    period : float or None
        1/frequency_hz (model time unit).
    amplitude : dict
        Half peak-to-peak over the settled part, per coordinate (coordinate
        unit; rad for rotations).
    mean : dict
        Time average over the settled part (over whole cycles of a limit
        cycle), per coordinate.
    equilibrium : dict or None
        Rest position per coordinate for "decayed" and "static_offset"
        (extrapolated when the decay is not complete); None otherwise.
    growth_rate : float or None
        Exponential growth rate of the envelope of the reference coordinate
        (1/time unit; negative = decaying); None when nothing moves.
    spectra : dict
        :class:`Spectrum` per coordinate.
    events_per_cycle : float or None
        Switching events per period (limit cycle) or per oscillation cycle.
    event_pattern : tuple of str or None
        ``"component:mode entered"`` in order over one period of a limit cycle.
    reference : str or None
        The coordinate whose crossings define cycles and returns: the one
        that moves most relative to its own scale.
    window : (float, float)
        The settled part analysed (model time unit).
    quantities : dict
        Quantity per coordinate ("displacement", "rotation", ...).
    units : str or None
        Unit system of the solution.
    pending : str or None
        Why an "undecided" reading is undecided, one of :data:`PENDING`; None
        for every other kind.
    growth_law : {"exponential", "linear"} or None
        How a growing envelope grows: the fit (exponential in time, or linear)
        that explains it better; ``growth_rate`` is the exponential fit's.
    steady_growth : bool
        The envelope grows by more than ``tol`` per cycle at a steady
        exponential rate, or by more than ``divergence_factor`` over the
        settled part: what a fixed-window reading (the seed's) calls
        divergence. Still "undecided" here.
    evidence : Evidence or None
        What settles the verdict (:class:`aeroelastic.transient.verdicts.Evidence`):
        set by :func:`aeroelastic.transient.verdicts.decide`, None for the window's
        reading alone.
    """

    kind: str
    reason: str
    period_multiplicity: int | None
    frequency_hz: float | None
    amplitude: dict
    mean: dict
    equilibrium: dict | None
    growth_rate: float | None
    spectra: dict
    events_per_cycle: float | None
    event_pattern: tuple | None
    reference: str | None
    window: tuple
    quantities: dict
    units: str | None
    pending: str | None = None
    growth_law: str | None = None
    steady_growth: bool = False
    evidence: object = None

    @property
    def period(self):
        return None if not self.frequency_hz else 1.0 / self.frequency_hz

    @property
    def coordinates(self):
        return list(self.amplitude)

    def peaks(self, coordinate=None):
        """Dominant spectral peaks (frequency Hz, amplitude) of a coordinate (default the reference)."""
        return self.spectra[self._name(coordinate)].peaks

    def _name(self, coordinate):
        if coordinate is None:
            return self.reference or self.coordinates[0]
        return _full_name(coordinate, self.amplitude, "coordinate", "response")

    def to_dict(self, *, spectra=False):
        """JSON-able plain types (NaN becomes None); full spectra only with ``spectra=True``."""
        def plain(x):
            return None if x is None or not math.isfinite(x) else float(x)

        return {"kind": self.kind, "reason": self.reason, "period_multiplicity": self.period_multiplicity,
                "frequency_hz": plain(self.frequency_hz), "period": plain(self.period),
                "amplitude": {k: plain(v) for k, v in self.amplitude.items()},
                "mean": {k: plain(v) for k, v in self.mean.items()},
                "equilibrium": None if self.equilibrium is None else
                {k: plain(v) for k, v in self.equilibrium.items()},
                "growth_rate": plain(self.growth_rate),
                "spectra": {k: s.to_dict(full=spectra) for k, s in self.spectra.items()},
                "events_per_cycle": plain(self.events_per_cycle),
                "event_pattern": None if self.event_pattern is None else list(self.event_pattern),
                "reference": self.reference, "window": [float(w) for w in self.window],
                "quantities": dict(self.quantities), "units": self.units, "pending": self.pending,
                "growth_law": self.growth_law,
                "evidence": None if self.evidence is None else self.evidence.to_dict()}

    def __repr__(self):
        n = f", period-{self.period_multiplicity}" if self.period_multiplicity else ""
        f = f", {self.frequency_hz:.6g} Hz" if self.frequency_hz else ""
        return f"Response({self.kind}{n}{f})"


def _full_name(name, names, what, owner):
    """The one of `names` that is `name` or ends in ``"." + name``.

    Parameters
    ----------
    name : str
        Full name, or a suffix after a dot (``"pitch"`` for ``"wing.pitch"``).
    names : collection of str
        The full names to choose from (a dict stands for its keys).
    what, owner : str
        What the names are and what holds them, for the message.

    Returns
    -------
    str

    Raises
    ------
    ParameterError
        If no name, or more than one, matches.
    """
    if name in names:
        return name
    hits = [n for n in names if n.endswith("." + name)]
    if len(hits) != 1:
        raise ParameterError(f"{what} {name!r} is {'ambiguous' if hits else 'not'} in the {owner}; "
                             f"it has {', '.join(names)}")
    return hits[0]


def _aitken(x0, x1, x2):
    """Limit of a geometric sequence from three terms (exact for x_k = c + B r^k)."""
    d = x0 - 2.0 * x1 + x2
    if abs(d) <= 1e-12 * (abs(x0) + abs(x1) + abs(x2)):
        return x2
    return x2 - (x2 - x1) ** 2 / d


def _inside(times, up):
    """The index ranges [i0, i1) of the sorted ``times`` strictly inside each cycle (up[k], up[k + 1])."""
    return np.searchsorted(times, up[:-1], side="right"), np.searchsorted(times, up[1:], side="left")


def _cycles(ref, up):
    """Per cycle between successive upward crossings: the time of the reference's
    maximum and its half peak-to-peak, and the indices of the cycles that hold a maximum."""
    times, values, sign = ref.extrema(up[0], up[-1])
    i0, i1 = _inside(times, up)
    peaks = np.where(sign > 0, values, -np.inf)
    top = _per_cycle(peaks, i0, i1, np.maximum, -np.inf)
    cycles = np.flatnonzero(top > -np.inf)  # a cycle without a maximum inside is skipped
    # the first of its largest maxima: the first extremum of the cycle at the cycle's top
    cycle = np.searchsorted(i0, np.arange(len(times)), side="right") - 1
    at_top = np.flatnonzero((cycle >= 0) & (np.arange(len(times)) < i1[np.maximum(cycle, 0)])
                            & (peaks == top[np.maximum(cycle, 0)]))
    first = at_top[np.unique(cycle[at_top], return_index=True)[1]]
    low = np.minimum(_per_cycle(values, i0, i1, np.minimum, np.inf), ref(up[:-1]))
    return times[first], 0.5 * (top[cycles] - low[cycles]), cycles


def _line(t, y):
    """(slope, intercept, R^2) of the least-squares line through the points (t, y): the normal equations
    about the mean time in closed form (two unknowns need no factorization; the same fit as
    ``numpy.polyfit(t, y, 1)`` to round-off), R^2 the fraction of the variance of y it explains."""
    t_mean, y_mean = t.mean(), y.mean()
    dt, dy = t - t_mean, y - y_mean
    slope = (dt @ dy) / (dt @ dt)
    residual = dy - slope * dt
    total = dy @ dy
    return slope, y_mean - slope * t_mean, (1.0 - (residual @ residual) / total if total > 0 else 0.0)


def _rate(times, half):
    """Exponential rate of the envelope by least squares of log(half) against
    time, the fraction of the variance of log(half) the fit explains (R^2), and
    the fit's log(half) at time zero."""
    good = half > 0
    if good.sum() < 2:
        return math.nan, 0.0, math.nan
    slope, intercept, explained = _line(times[good], np.log(half[good]))
    return float(slope), float(explained), float(intercept)


class _Labels:
    """The switching events of a record as "component:mode" labels with their
    times in time order, read once (a reading asks for the events of every cycle)."""

    def __init__(self, events):
        if hasattr(events, "to_arrays"):  # an EventLog: its codes read, no Event built for each
            t, codes, names = events.to_arrays()
            # one label per (component, mode entered) pair, of which a record has a few
            pairs, which = np.unique(codes[:, 0].astype(np.int64) * len(names) + codes[:, 2], return_inverse=True)
            text = [f"{names[p // len(names)]}:{names[p % len(names)]}" for p in pairs.tolist()]
            names = [text[k] for k in which.tolist()]
        else:
            t = np.array([e.t for e in events], dtype=float)
            names = [f"{e.component}:{e.after}" for e in events]
        order = np.argsort(t, kind="stable")  # a log is in time order already: kept as it is
        self.t, self.names = t[order], [names[k] for k in order.tolist()]

    def __call__(self, t0, t1):
        """The labels of the events at t0 <= t < t1, in order."""
        a, b = np.searchsorted(self.t, [t0, t1], side="left").tolist()
        return self.names[a:b]

    def between(self, times):
        """The labels of the events in each [times[k], times[k + 1]) (times increasing), as tuples."""
        at = np.searchsorted(self.t, times, side="left").tolist()
        return [tuple(self.names[a:b]) for a, b in zip(at[:-1], at[1:])]


def _periodicity(curves, up, labels, *, tol, max_period, t0, t1):
    """Smallest n for which the returns and the event pattern repeat every n crossings, or None: the returns
    are every coordinate of ``curves`` (a :class:`~aeroelastic.transient.tracks.Tracks`) and its rate at the
    times ``up``, each scaled by its range over [t0, t1]."""
    tiny = np.finfo(float).tiny
    lo, hi = curves.spans(t0, t1)
    scale = np.column_stack([np.maximum(hi - lo, tiny), np.maximum(curves.rate_spans(t0, t1), tiny)]).ravel()
    # (returns, coordinates x (value, rate)): a coordinate's value and rate side by side, as scale has them
    points = np.stack([curves(up), curves(up, 1)], axis=1).reshape(len(scale), len(up)).T / scale
    between = labels.between(up)
    for n in range(1, max_period + 1):
        if len(up) - n < 2:  # two comparisons at least
            break
        if not np.abs(points[n:] - points[:-n]).max() <= tol:  # the returns drift (or are NaN): tested first
            continue
        spans = up[n:] - up[:-n]
        jitter = np.abs(spans - spans.mean()).max() / spans.mean()
        if jitter <= tol and all(between[i] == between[i + n] for i in range(len(between) - n)):
            return n
    return None


@checked
def classify(solution, *, coordinates=None, t_transient=None, divergence_factor=10.0, tol=1e-3,
             max_amplitude=None, max_period=8, n_peaks=5, peak_threshold=0.05, spectra=True, scale=None,
             span=None):
    """Classify the settled motion of a time history and measure it.

    The criteria, in the order applied:

    1. **divergent** if the integration failed, a state is not finite, or a
       coordinate exceeds ``max_amplitude``.
    2. A coordinate is *still* when its half peak-to-peak over the settled
       part is at most ``tol`` times its largest magnitude over the record.
       If all are still, the motion is at rest (step 6).
    3. Otherwise the coordinate that moves most relative to that scale is the
       *reference*. Its upward crossings of its settled mean cut the motion
       into cycles; the envelope is the half peak-to-peak per cycle, and its
       exponential rate sigma is fitted by least squares over the settled part,
       and separately over its first and second halves. The change is
       *steady* when the fit explains at least 90 % of the variance of the log
       envelope and the later rate keeps the sign and at least half the size
       of the earlier one (a chaotic envelope is not steady, nor one that
       levels off onto a limit cycle).
       Without two whole cycles the motion does not oscillate and the rate is
       that of the RMS rate of the reference between the first and last thirds.
    4. **divergent** if the envelope grows by more than ``tol`` per cycle
       steadily, or if its largest value over the last quarter of the cycles
       exceeds ``divergence_factor`` times that over the first quarter;
       without oscillation, if the reference does not slow down.
    5. **at rest** (step 6) if the envelope decays by more than ``tol`` per
       cycle steadily, or, without oscillation, if the reference slows down.
    6. At rest, the equilibrium of each coordinate is its final value when it
       is still, else the Aitken extrapolation of its last three cycle maxima
       (or, without oscillation, of three equally spaced samples after the
       last switching event), which is exact for an exponential approach.
       **decayed** if every equilibrium is within ``tol`` times the
       coordinate's scale of zero, else **static_offset**.
    7. **limit_cycle** of multiplicity n if, for the smallest n <= max_period,
       the Poincaré returns (all coordinates and rates at the reference's
       upward crossings, each scaled by its settled range) and the time
       between returns repeat after n returns within ``tol``, and the
       sequence of switching events between returns repeats too. Where
       they do not, the other moving coordinates' sections are tried in
       the same order (a reference carrying a fast harmonic crosses its
       mean more than ``max_period`` times a period of a motion that
       repeats), and the first that repeats is the reported reference.
    8. **non_periodic** otherwise.

    Parameters
    ----------
    solution : Solution
    coordinates : list of str, optional
        Coordinates to read (full names or unique suffixes); default the
        solution's coordinates (``info["coordinates"]``).
    t_transient : float, optional
        Time after which the motion counts as settled (model time unit);
        default the middle of the record.
    divergence_factor : float
        Growth of the envelope from the first to the last quarter of the
        settled part (-, > 1) that is divergence even when it is not steady.
    tol : float
        Relative tolerance (-): stillness, per-cycle envelope change, rest at
        zero and the match of Poincaré returns. Loosen it for a cycle that
        is still converging slowly.
    max_amplitude : float or dict, optional
        Magnitude beyond which a coordinate counts as divergent (coordinate
        unit, rad for rotations), one value or ``name -> value``.
    max_period : int
        Largest period multiplicity searched.
    n_peaks, peak_threshold
        Spectral peaks reported per coordinate, see :func:`spectrum`.
    spectra : bool
        False: no spectra (``Response.spectra`` empty), which no verdict
        reads; they are most of the cost of a long record (a summary's).
    scale : dict, optional
        ``name -> magnitude``: each coordinate's largest magnitude over the
        whole run (coordinate unit), for a record that holds only part of it
        (a summary's settled part and its exact peaks); default the record's.
    span : dict, optional
        ``name -> (least, largest)``: a coordinate's exact extreme values
        over the settled part (coordinate unit), which its amplitude is then
        read from (a summary's, from its turning points on the exact
        trajectory); default the record's curve's.

    Returns
    -------
    Response
    """
    _check_solution(solution)
    divergence_factor, tol = _validate_options(divergence_factor, tol, max_period)
    n_peaks, peak_threshold = _peak_options(n_peaks, peak_threshold)
    names = _coordinate_names(solution, coordinates)
    limits = _limits(max_amplitude, names, solution)
    reading = _Reading(solution, names, _window(solution, t_transient), tol, _given_scale(scale, names),
                       _given_span(span, names))
    stopped = _divergent_or_failed(solution, names, limits, reading.result)
    if stopped is not None:
        return stopped
    curves = Tracks(solution, names)
    tracks = list(curves)
    moving = reading.measure(curves, spectra=spectra, n_peaks=n_peaks, peak_threshold=peak_threshold)
    t0, t1 = reading.t0, reading.t1
    if not moving:
        return reading.at_rest(f"every coordinate moves less than tol = {tol:g} of its scale after t = {t0:.6g}",
                               {tr.name: float(tr(t1)) for tr in tracks})
    ref = max(moving, key=lambda tr: reading.amplitude[tr.name] / reading.scale[tr.name])
    up = ref.crossings(reading.mean[ref.name], 1, t0, t1)
    if len(up) < _MIN_CROSSINGS:
        return _without_oscillation(ref, tracks, solution.events, t0, t1, tol, reading.result, reading.at_rest,
                                    reading.common, moving, len(up))
    return _oscillation(reading, ref, tracks, moving, up, _Labels(solution.events),
                        divergence_factor=divergence_factor, max_period=max_period)


def _validate_options(divergence_factor, tol, max_period):
    """(divergence_factor, tol) as floats, once :func:`classify`'s growth ratio, tolerance and period are valid."""
    divergence_factor = finite_scalar(divergence_factor, "divergence_factor")
    if divergence_factor <= 1.0:
        raise ParameterError(f"divergence_factor = {divergence_factor} must exceed 1: it is a growth ratio")
    tol = finite_scalar(tol, "tol", positive=True)
    if tol >= 1:
        raise ParameterError(f"tol = {tol} is a relative tolerance and must be below 1")
    if isinstance(max_period, bool) or not isinstance(max_period, (int, np.integer)) or max_period < 1:
        raise ParameterError(f"max_period must be a positive integer, got {max_period!r}")
    return divergence_factor, tol


class _Reading:
    """What every verdict of one :func:`classify` shares: the settled window [t0, t1], ``tol``, the
    coordinates' quantities and units, and once :meth:`measure` has run each coordinate's scale (its
    largest magnitude over the record), amplitude and mean over the window, and spectrum."""

    def __init__(self, solution, names, window, tol, scale=None, span=None):
        self.t0, self.t1 = window
        self.tol, self.given, self.given_span = tol, scale or {}, span or {}
        self.quantities = {n: solution.quantities[solution.index(n)] for n in names}
        self.units = solution.info.get("units")

    def result(self, kind, reason, **kw):
        """The Response of a verdict; the measures it does not give are None (or empty)."""
        base = dict(period_multiplicity=None, frequency_hz=None, amplitude={}, mean={}, equilibrium=None,
                    growth_rate=None, spectra={}, events_per_cycle=None, event_pattern=None, reference=None)
        base.update(kw)
        return Response(kind, reason, window=(self.t0, self.t1), quantities=self.quantities, units=self.units,
                        **base)

    def measure(self, curves, *, spectra, n_peaks, peak_threshold):
        """Measure every track of ``curves`` (a :class:`~aeroelastic.transient.tracks.Tracks`) over the window;
        the tracks that move more than ``tol`` of their scale."""
        t0, t1, tol = self.t0, self.t1, self.tol
        self.curves, tracks, mean = curves, list(curves), curves.averages(t0, t1)
        self.scale, self.amplitude, self.mean, spectrum_of = {}, {}, {}, {}
        for tr in tracks:
            lo, hi = self.given_span[tr.name] if tr.name in self.given_span else tr.span(t0, t1)
            self.amplitude[tr.name] = 0.5 * (hi - lo)
            if tr.name in self.given:
                self.scale[tr.name] = self.given[tr.name]
            else:
                full_lo, full_hi = tr.span(tr.t[0], tr.t[-1])
                self.scale[tr.name] = max(abs(full_lo), abs(full_hi))
            self.mean[tr.name] = float(mean[tr.row])
            if spectra:
                spectrum_of[tr.name] = _spectrum(tr, t0, t1, n_peaks=n_peaks, threshold=peak_threshold,
                                                 floor=tol * self.scale[tr.name])
        self.common = dict(amplitude=self.amplitude, mean=self.mean, spectra=spectrum_of)
        return [tr for tr in tracks if self.amplitude[tr.name] > tol * self.scale[tr.name]]

    def at_rest(self, reason, equilibrium, **kw):
        """"decayed" when every coordinate's equilibrium is within ``tol`` of its scale of zero, else
        "static_offset"."""
        zero = all(abs(equilibrium[n]) <= self.tol * self.scale[n] for n in equilibrium)
        where = ", ".join(f"{n} = {v:.6g}" for n, v in equilibrium.items())
        return self.result("decayed" if zero else "static_offset", f"{reason}; rests at {where}",
                           equilibrium=equilibrium, **self.common, **kw)


def _divergent_or_failed(solution, names, limits, result):
    """Step 1: the verdict on a run stopped at its bound or before its end, with a state that is not
    finite, or a coordinate beyond ``max_amplitude``; None for a run to read."""
    hit = solution.info.get("exceeded")
    if solution.status == "exceeded" and hit:
        return result("divergent", passed_bound(hit, solution.info.get("units")))
    if solution.status != "completed":
        return result("undecided", f"the run stopped before its end ({solution.status}: {solution.message})",
                      pending="failed")
    columns = [solution.index(n) for n in names]
    bad = ~np.isfinite(solution.y[:, columns])
    if bad.any():
        row, col = np.argwhere(bad)[0]
        return result("undecided", f"{names[col]} is not finite at t = {solution.t[row]:.6g}: the integration "
                                   "overflowed before any bound stopped it; give limits so that the run stops "
                                   "where it passes one", pending="failed")
    for n, c in ((n, c) for n, c in zip(names, columns) if n in limits):  # a bound's coordinates only
        peak = np.abs(solution.y[:, c]).max()
        if peak > limits[n]:
            t_hit = solution.t[np.argmax(np.abs(solution.y[:, c]) > limits[n])]
            return result("divergent", f"|{n}| = {peak:.6g} exceeds max_amplitude = {limits[n]:.6g} "
                                       f"(first at t = {t_hit:.6g})")
    return None


def _oscillation(reading, ref, tracks, moving, up, labels, *, divergence_factor, max_period):
    """Steps 3-8 for a reference with two whole cycles or more in the settled part: its envelope's rate
    and growth, read as still growing, at rest, a limit cycle or non-periodic."""
    tol = reading.tol
    t_max, half, cycles = _cycles(ref, up)
    cycle = float(np.mean(np.diff(up)))
    sigma, explained, intercept = _rate(t_max, half)
    split = len(half) // 2
    early, late = ((_rate(t_max[:split], half[:split])[0], _rate(t_max[split:], half[split:])[0])
                   if split >= 2 else (sigma, sigma))
    steady = (explained >= _STEADY and np.sign(early) == np.sign(late) and abs(late) >= 0.5 * abs(early))
    quarter = max(len(half) // 4, 1)
    first = half[:quarter].max()
    growth = half[-quarter:].max() / first if first > 0 else math.inf
    freq = 1.0 / cycle
    per_cycle = sigma * cycle
    in_cycles = len(labels(up[0], up[-1])) / (len(up) - 1)
    kw = dict(growth_rate=sigma, reference=ref.name, events_per_cycle=in_cycles, **reading.common)

    law, described = _growth_law(t_max, half, sigma, intercept, per_cycle)
    kw["growth_law"] = law
    if (per_cycle > tol and (steady or law == "linear")) or growth > divergence_factor:
        kw["steady_growth"] = bool((per_cycle > tol and steady) or growth > divergence_factor)
        return reading.result("undecided", f"still growing: the envelope of {ref.name} {described} "
                                           f"(x{growth:.3g} from the first to the last quarter of the settled part"
                                           f"{', steadily' if steady or law == 'linear' else ''}) without passing a "
                                           "bound; lengthen the window, or set the bound (max_amplitude, limits) "
                                           "whose passing is divergence", pending="growing", frequency_hz=freq, **kw)
    if per_cycle < -tol and steady:
        return _decaying_to_rest(reading, ref, tracks, moving, up, cycles, sigma=sigma, per_cycle=per_cycle,
                                 freq=freq, in_cycles=in_cycles)
    return _limit_cycle_or_non_periodic(reading, ref, tracks, moving, up, labels, max_period=max_period, freq=freq,
                                        kw=kw)


def _decaying_to_rest(reading, ref, tracks, moving, up, cycles, *, sigma, per_cycle, freq, in_cycles):
    """Steps 5-6 for an envelope decaying steadily: each coordinate's equilibrium (its final value when it
    is still, else the Aitken extrapolation of its last three maxima over the cycles ``cycles`` between the
    crossings ``up``)."""
    # each coordinate's largest extremum inside a cycle and its values at the cycle's ends: its span's top,
    # as span() gives it
    maxima = reading.curves.tops(up)[:, cycles]
    equilibrium = {}
    for tr in tracks:
        m = maxima[tr.row]
        still = tr not in moving or len(m) < 3
        equilibrium[tr.name] = float(tr(reading.t1) if still else _aitken(*m[-3:]))
    # crossings of the equilibrium itself are evenly spaced for a damped linear mode
    level = equilibrium[ref.name]
    at_level = ref.crossings(level, 1, reading.t0, reading.t1)
    if len(at_level) >= _MIN_CROSSINGS:
        freq = (len(at_level) - 1) / (at_level[-1] - at_level[0])
    return reading.at_rest(f"the envelope of {ref.name} decays steadily at {sigma:.6g} per time unit "
                           f"({per_cycle:.3g} per cycle)", equilibrium, frequency_hz=freq, growth_rate=sigma,
                           reference=ref.name, events_per_cycle=in_cycles)


def _limit_cycle_or_non_periodic(reading, ref, tracks, moving, up, labels, *, max_period, freq, kw):
    """Steps 7-8 for a bounded oscillation: a limit cycle of the smallest multiplicity whose returns and
    events repeat, else non-periodic.

    A limit cycle is the whole state's, and the returns compare the whole state, so any coordinate's
    section proves one. The reference's is tried first; where it finds none, the other moving coordinates'
    are, in the same order: a reference carrying a harmonic crosses its mean that many times a period,
    past max_period, although the motion repeats every period."""
    tol, t0, t1 = reading.tol, reading.t0, reading.t1
    n = _periodicity(reading.curves, up, labels, tol=tol, max_period=max_period, t0=t0, t1=t1)
    section, tried = ref, [ref.name]
    others = sorted((tr for tr in moving if tr is not ref),
                    key=lambda tr: reading.amplitude[tr.name] / reading.scale[tr.name], reverse=True)
    for tr in others if n is None else ():
        returns = tr.crossings(reading.mean[tr.name], 1, t0, t1)
        if len(returns) >= _MIN_CROSSINGS:
            n = _periodicity(reading.curves, returns, labels, tol=tol, max_period=max_period, t0=t0, t1=t1)
            if n is not None:
                section, up = tr, returns
                break
            tried.append(tr.name)
    if n is None:
        return reading.result("non_periodic", f"bounded oscillation of {ref.name} whose Poincaré returns repeat "
                                              f"within tol = {tol:g} for no period up to {max_period} "
                                              f"({len(up)} returns after t = {t0:.6g}) on the sections of "
                                              f"{', '.join(tried)}", frequency_hz=freq, **kw)
    periods = (len(up) - 1) // n
    span = up[periods * n] - up[0]
    pattern = tuple(labels(up[0], up[n]))
    kw.update(events_per_cycle=len(labels(up[0], up[periods * n])) / periods, reference=section.name)
    mean = reading.curves.averages(up[0], up[periods * n])
    kw["mean"] = {tr.name: float(mean[tr.row]) for tr in tracks}
    unrepeated = "" if section is ref else (f" (the returns of {', '.join(tried)} to their means repeat for no "
                                            f"period up to {max_period}: a faster motion rides on the cycle)")
    return reading.result("limit_cycle", f"the returns of {section.name} to its mean repeat every {n} crossing(s) "
                                         f"within tol = {tol:g} over {periods} period(s){unrepeated}",
                          period_multiplicity=n, frequency_hz=periods / span, event_pattern=pattern, **kw)


def _without_oscillation(ref, tracks, events, t0, t1, tol, result, at_rest, common, moving, n_up):
    """Steps 4-6 for a reference that moves without two whole cycles in the settled part."""
    turns = ref.extrema(t0, t1)[0]
    # the tail after the last switch and the last turn: one linear mode, moving one way
    start = max([t0, *turns] + [e.t for e in events if e.t < t1])
    third = (t1 - start) / 3.0
    rms = []
    for a in (start, start + third, t1 - third):
        t = np.linspace(a, a + third, 257)
        rms.append(float(np.sqrt(np.mean(ref(t, 1) ** 2))))
    sigma = math.inf if rms[0] == 0.0 else math.log(max(rms[2], np.finfo(float).tiny) / rms[0]) / (2.0 * third)
    # an exponential approach to rest: the rate falls from third to third, and three equally spaced
    # samples form a geometric sequence of ratio in [0, 1), which Aitken's extrapolation sums exactly,
    # as do the rates with the same ratio (a swing slowing to its turn does not: its rate falls faster)
    samples = [start, 0.5 * (start + t1), t1]
    x, v = ref(samples), ref(samples, 1)
    ratio = (x[2] - x[1]) / (x[1] - x[0]) if x[1] != x[0] else 0.0
    geometric = v[0] != 0.0 and v[1] != 0.0 and abs(v[1] / v[0] - ratio) <= _GEOMETRIC \
        and abs(v[2] / v[1] - ratio) <= _GEOMETRIC
    slowing = rms[2] < (1.0 - tol) * rms[1] and rms[1] < (1.0 - tol) * rms[0]
    if third > 0.0 and slowing and 0.0 <= ratio < 1.0 and geometric:
        equilibrium = {tr.name: float(_aitken(*tr(samples)) if tr in moving else tr(t1)) for tr in tracks}
        return at_rest(f"{ref.name} approaches rest without oscillating (its rate decays at {sigma:.6g} "
                       f"per time unit after t = {start:.6g})", equilibrium, growth_rate=sigma, reference=ref.name)
    if not len(turns):
        return result("undecided", f"still drifting: {ref.name} moves without oscillating and without passing a "
                                   f"bound (its rate changes at {sigma:.6g} per time unit); lengthen the window, "
                                   "or set the bound (max_amplitude, limits) whose passing is divergence",
                      pending="drifting", growth_rate=sigma, reference=ref.name, **common)
    return result("undecided", f"too few cycles: {ref.name} crosses its mean upwards {n_up} time(s) in the settled "
                               f"part [{t0:.6g}, {t1:.6g}] and turns {len(turns)} time(s), without coming to rest; "
                               f"{_MIN_CROSSINGS} crossings, two whole cycles, are needed to read an oscillation: "
                               "lengthen the window", pending="too few cycles", growth_rate=sigma, reference=ref.name,
                  **common)


def _growth_law(times, half, sigma, intercept, per_cycle):
    """("exponential" | "linear", words) for a growing envelope: the law whose
    least-squares fit explains more of the envelope's variance (a linear
    growth, as at a resonance, has no exponential rate); sigma and intercept
    are :func:`_rate`'s fit of log(half)."""
    good = half > 0
    if good.sum() >= 3:
        t, y = times[good], half[good]
        slope, _, linear = _line(t, y)
        # log-envelope variance and envelope variance are not the same measure: compare the residuals
        # of both fits on the envelope itself
        exp_fit = np.exp(sigma * t + intercept)
        total = np.sum((y - y.mean()) ** 2)
        exponential = 1.0 - np.sum((y - exp_fit) ** 2) / total if total > 0 else 0.0
        if linear > exponential and linear >= _STEADY:
            return "linear", f"grows linearly by {slope:.6g} per time unit"
    return "exponential", f"grows at {sigma:.6g} per time unit ({per_cycle:.3g} per cycle)"


def _given(table, names, key, value):
    """(full coordinate name, value) of :func:`classify`'s ``key`` (``scale`` or ``span``, a dict of
    coordinate name -> ``value``); none if not given."""
    if table is None:
        return []
    if not isinstance(table, dict):
        raise ParameterError(f"{key} must be a dict of coordinate name -> {value}, got {type(table).__name__}")
    return [(_full_name(name, names, "coordinate", "classified coordinates"), value)
            for name, value in table.items()]


def _given_scale(scale, names):
    """:func:`classify`'s ``scale`` by full coordinate name, once each value is a finite magnitude."""
    out = {}
    for name, value in _given(scale, names, "scale", "magnitude"):
        value = finite_scalar(value, f"scale[{name!r}]")
        if value < 0.0:
            raise ParameterError(f"scale[{name!r}] = {value:g} is a magnitude and cannot be negative")
        out[name] = value
    return out


def _given_span(span, names):
    """:func:`classify`'s ``span`` by full coordinate name, once each is a finite (least, largest) pair."""
    out = {}
    for name, pair in _given(span, names, "span", "(least, largest)"):
        if np.shape(pair) != (2,):
            raise ParameterError(f"span[{name!r}] must be a (least, largest) pair, got {pair!r}")
        lo, hi = (finite_scalar(v, f"span[{name!r}]") for v in pair)
        if lo > hi:
            raise ParameterError(f"span[{name!r}] = ({lo:g}, {hi:g}): the least value exceeds the largest")
        out[name] = lo, hi
    return out


def _limits(max_amplitude, names, solution):
    if max_amplitude is None:
        return {}
    if isinstance(max_amplitude, dict):
        out = {}
        for key, value in max_amplitude.items():
            full = solution.state_names[solution.index(key)]
            if full not in names:
                raise ParameterError(f"max_amplitude names {key!r}, which is not among the coordinates read: "
                                     f"{', '.join(names)}")
            out[full] = finite_scalar(value, f"max_amplitude[{key!r}]", positive=True)
        return out
    value = finite_scalar(max_amplitude, "max_amplitude", positive=True)
    return dict.fromkeys(names, value)


# -- plots -----------------------------------------------------------------------------------------------

def _scale(quantity, degrees):
    return math.degrees(1.0) if quantity == "rotation" and degrees else 1.0


def _rate_unit(quantity, units, degrees):
    time = SYSTEMS.get(units or "", {}).get("time", "s")
    time = f"({time})" if "/" in time else time
    return f"{unit_label(quantity, units, degrees=degrees)}/{time}"


def plot_phase_portrait(solution, coordinate, ax=None, *, t_transient=None, degrees=True):
    """Rate against coordinate; the transient in grey, the settled part in colour.

    Parameters
    ----------
    solution : Solution
    coordinate : str
        Full state name or unique suffix.
    ax : matplotlib axes, optional
    t_transient : float, optional
        End of the part drawn in grey (model time unit); default the middle of the record.
    degrees : bool
        Rotations in degrees and degrees per time unit.

    Returns
    -------
    matplotlib axes
    """
    _check_solution(solution)
    t0, t1 = _window(solution, t_transient)
    track = Tracks(solution, [coordinate])[0]
    units = solution.info.get("units")
    k = _scale(track.quantity, degrees)
    ax = axes_or_new(ax, width=5.0, height=4.0)
    for a, b, style in ((track.t[0], t0, dict(color="0.7", lw=0.7, label="transient")),
                        (t0, t1, dict(color="tab:blue", lw=1.0, label="settled"))):
        if b > a:
            t = _dense(track, a, b)
            ax.plot(track(t) * k, track(t, 1) * k, **style)
    for edge in solution.info.get("bands", {}).get(track.name, ()):
        ax.axvline(edge * k, ls="--", color="k", lw=0.8)
    ax.set_xlabel(f"{track.name} [{unit_label(track.quantity, units, degrees=degrees)}]")
    ax.set_ylabel(f"{track.name} rate [{_rate_unit(track.quantity, units, degrees)}]")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return ax


def _dense(track, a, b):
    """The samples in [a, b] with four points per solver step, for smooth curves."""
    knots = track.t[(track.t >= a) & (track.t <= b)]
    knots = np.unique(np.concatenate(([a], knots, [b])))
    fine = knots[:-1, None] + np.diff(knots)[:, None] * np.linspace(0.0, 1.0, 4, endpoint=False)
    return np.append(fine.ravel(), b)


def plot_poincare(section, coordinate=None, *, x=None, y=None, ax=None, degrees=True, **options):
    """Poincaré section: y against x at the returns, or the return map of one variable.

    Parameters
    ----------
    section : PoincareSection or Solution
        A section, or a solution to cut with :func:`poincare_section`
        (``coordinate`` and ``options`` are passed on).
    coordinate : str, optional
        Section coordinate when ``section`` is a solution.
    x, y : str, optional
        State names (coordinates or ``"<name>_dot"`` rates) to plot against
        each other. Without them, the return map ``P_(i+1)`` against ``P_i``
        of the natural variable: the extreme value for a "maximum"/"minimum"
        section, the rate of the section coordinate for a "crossing" one. A
        period-n cycle shows n points.
    ax : matplotlib axes, optional
    degrees : bool
        Rotations in degrees.

    Returns
    -------
    matplotlib axes
    """
    if _is_solution(section):
        if coordinate is None:
            raise ParameterError("plot_poincare of a solution needs the section coordinate")
        section = poincare_section(section, coordinate, **options)
    elif not isinstance(section, PoincareSection):
        raise ParameterError(f"plot_poincare expects a PoincareSection or a Solution, got "
                             f"{type(section).__name__}")
    ax = axes_or_new(ax, width=5.0, height=4.0)
    if (x is None) != (y is None):
        raise ParameterError("give both x and y, or neither for the return map")
    if x is None:
        var = section.coordinate if section.kind != "crossing" else section.coordinate + "_dot"
        label = _label(section, var, degrees)
        p = section.values[var] * _scale(section.quantities[var], degrees)
        ax.plot(p[:-1], p[1:], "o", ms=4)
        if len(p) > 1:
            ax.plot([p.min(), p.max()], [p.min(), p.max()], color="0.6", lw=0.8)
        ax.set_xlabel(f"{label}, return i")
        ax.set_ylabel(f"{label}, return i + 1")
    else:
        xs, ys = (_full_name(v, section.values, "state", "section") for v in (x, y))
        ax.plot(section.values[xs] * _scale(section.quantities[xs], degrees),
                section.values[ys] * _scale(section.quantities[ys], degrees), "o", ms=4)
        ax.set_xlabel(_label(section, xs, degrees))
        ax.set_ylabel(_label(section, ys, degrees))
    if section.kind == "crossing":
        level = section.level * _scale(section.quantities[section.coordinate], degrees)
        where = f"{section.coordinate} = {level:.4g} {'upward' if section.direction > 0 else 'downward'}"
    else:
        where = f"{section.kind} of {section.coordinate}"
    ax.set_title(f"Poincaré section ({where}), {len(section)} returns", fontsize="medium")
    ax.grid(alpha=0.3)
    return ax


def _label(section, name, degrees):
    qty = section.quantities[name]
    if name.endswith("_dot"):
        return f"{name[:-4]} rate [{_rate_unit(qty, section.units, degrees)}]"
    return f"{name} [{unit_label(qty, section.units, degrees=degrees)}]"


_STYLE = {"decayed": dict(marker="o", mfc="none", color="0.45", ls="none"),
          "static_offset": dict(marker="s", mfc="none", color="tab:green", ls="none"),
          "limit_cycle": dict(marker="o", color="tab:blue", ls="none"),
          "divergent": dict(marker="x", color="tab:red", ls="none", ms=8),
          "exceeded": dict(marker="^", color="tab:red", mfc="none", ls="none", ms=7),
          "non_periodic": dict(marker="*", color="tab:purple", ls="none", ms=8),
          "undecided": dict(marker="d", mfc="none", color="tab:orange", ls="none", ms=8),
          None: dict(marker=".", color="k", ls="none")}


def plot_bifurcation(speeds, amplitudes, ax=None, *, kinds=None, coordinate=None, quantity=None, units=None,
                     speed_unit=None, degrees=True):
    """Amplitude against airspeed, one marker style per kind of response.

    Parameters
    ----------
    speeds : array_like
        Airspeed of each run (speed unit).
    amplitudes : sequence
        Per run: a :class:`Response` (its amplitude of ``coordinate`` and its
        kind are used), a number, or several numbers (Poincaré values, say,
        to show the branches of a period-n cycle). Divergent runs are marked
        at the top of the axes.
    ax : matplotlib axes, optional
    kinds : sequence of str, optional
        Kind of each run when ``amplitudes`` are numbers.
    coordinate : str, optional
        Coordinate read from responses (default each one's reference); also the label.
    quantity : str, optional
        "rotation", "displacement"...: plotted in degrees for rotations;
        default from the responses.
    units : str, optional
        Unit system for the labels; default from the responses.
    speed_unit : str, optional
        Label of the speed axis; default from ``units``.
    degrees : bool

    Returns
    -------
    matplotlib axes
    """
    v = np.asarray(speeds, dtype=float)
    if v.ndim != 1 or len(v) != len(amplitudes):
        raise ParameterError(f"speeds ({np.shape(speeds)}) and amplitudes ({len(amplitudes)}) must be "
                             "one entry per run")
    if kinds is not None and len(kinds) != len(v):
        raise ParameterError(f"kinds has {len(kinds)} entries for {len(v)} runs")
    values, kind_of = [], []
    for i, a in enumerate(amplitudes):
        if isinstance(a, Response):
            kind_of.append(a.kind)
            units = a.units if units is None else units
            if not a.amplitude:  # a run that failed or ran away before it could be measured
                values.append(np.array([math.nan]))
                continue
            name = a._name(coordinate)
            values.append(np.atleast_1d(a.amplitude[name]))
            quantity = a.quantities.get(name) if quantity is None else quantity
            coordinate = coordinate or name
        else:
            values.append(np.atleast_1d(np.asarray(a, dtype=float)))
            kind_of.append(None if kinds is None else kinds[i])
    for k in kind_of:
        if k not in _STYLE:
            raise ParameterError(f"unknown kind {k!r}: use one of {', '.join(KINDS)}")
    from matplotlib.transforms import blended_transform_factory

    ax = axes_or_new(ax, width=5.0, height=4.0)
    k = _scale(quantity, degrees)
    top = blended_transform_factory(ax.transData, ax.transAxes)
    for kind in [*KINDS, None]:
        rows = [i for i, kk in enumerate(kind_of) if kk == kind]
        if not rows:
            continue
        label = kind or "run"
        if kind == "divergent":
            ax.plot(v[rows], np.full(len(rows), 0.97), transform=top, clip_on=False, label=label,
                    **_STYLE[kind])
            continue
        xs = np.concatenate([np.full(values[i].size, v[i]) for i in rows])
        ys = np.concatenate([values[i] for i in rows]) * k
        ax.plot(xs, ys, label=label, **_STYLE[kind])
    speed_unit = speed_unit or SYSTEMS.get(units or "", {}).get("speed", "speed unit")
    ax.set_xlabel(f"airspeed [{speed_unit}]")
    ax.set_ylabel(f"amplitude{' of ' + coordinate if coordinate else ''} "
                  f"[{unit_label(quantity or 'generalized', units, degrees=degrees)}]")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3)
    return ax
