"""Exact propagation of stepwise-linear systems: the back end over
:mod:`aeroelastic.solvers.propagate`.

Within a mode, y' = A y + c has the solution y(t0 + tau) = Phi(tau) y(t0) +
Gamma(tau) c, both blocks of the exponential of the augmented matrix
[[A, c], [0, 0]]. Each mode's exponential over its sampling step is made once;
the compiled kernel steps by matrix-vector products, locates every switch by
Newton's method on the exact trajectory and makes the switches its transition
table knows, so one segment runs through many switches (its ``instants``).
The only errors are rounding: it needs no tolerances and serves as the
reference for the integrators.
"""

import threading
import weakref

import numpy as np

from ..errors import ParameterError
from .guards import chatter_tolerances
from .propagate import ModeTable, Propagator
from .segment import Backend, Segment

_TABLES = weakref.WeakKeyDictionary()  # system -> {(step, bounds): ModeTable}, gone with the system
_TABLES_LOCK = threading.Lock()


def stepwise_linear(system):
    """True when the exact solver applies: every mode y' = A y + c, that is no
    time-dependent loads, nonlinear force laws or prescribed motion, and no
    massless coordinate (a DAE)."""
    return not system.has_forcing and not system.is_dae


def mode_tables(system, bounds, *, span, step=None, sampling="record"):
    """The :class:`~aeroelastic.solvers.propagate.ModeTable` of ``system`` for
    these limits ``(rows, bound)`` (``|rows @ y| <= bound``) and sampling ``step``, kept with the system
    and shared by every later run of it (:func:`~aeroelastic.simulate`,
    batches, the runs of a sweep's worker on one system): a mode's
    exponential, guard series and transitions are made once, the first time a
    run enters it. The default step (None) depends on the span (at most
    ``span / 200``), which is then part of the key. A system's matrices do not
    change after compilation (another flight condition is another system,
    :meth:`~aeroelastic.model.equations.CompiledEquations.at`), so a kept table
    cannot go stale; it is freed with its system. ``sampling`` is the
    default step's (``ModeTable``'s; a summary's table also holds its coordinates' series), part of the key
    too."""
    rows, bound = (np.asarray(b, dtype=float) for b in bounds)
    key = (("step", float(step), sampling) if step is not None else ("span", float(span), sampling),
           rows.shape, rows.tobytes(), tuple(bound.tolist()))
    with _TABLES_LOCK:
        tables = _TABLES.setdefault(system, {})
        if key not in tables:
            tables[key] = ModeTable(system, (rows, bound), step=step, span=span, sampling=sampling)
        return tables[key]


def tables_kept(system):
    """True when a run has made mode tables of ``system`` that a later one reuses."""
    return bool(_TABLES.get(system))


class ExactBackend(Backend):
    """Exact propagation; see the module docstring.

    Parameters
    ----------
    system : CompiledEquations
        Stepwise linear (:func:`stepwise_linear`).
    limits : stop conditions (see :mod:`aeroelastic.solvers.segment`)
    span : float
        Length of the simulated time (time unit).
    max_step : float, optional
        Sampling step of the guards (time unit); default 1/40 of the period of
        each mode's fastest oscillation (decays, as aerodynamic lags, are exact
        in the exponential and do not set it), at most 1/200 of the span, and
        halved where the Taylor series over a step would lose digits
        (:meth:`~aeroelastic.solvers.propagate.ModeTable._sampling_step`). It sets
        the record's density when no output times are given, not what is found:
        a guard that dips below zero and back between two samples, or starts on
        its surface and falls back within a step (a short bounce), is found at
        any step from a bound of the guard's derivatives over the step
        (:mod:`~aeroelastic.solvers.propagate`), so a long step is safe for a
        study of switch times.
    compiled : bool, optional
        numba (True) or the plain numpy path (False); default numba when it is
        importable and the environment variable ``AEROELASTIC_NUMBA`` is not 0.
    sampling : {"record", "motion"}
        The default step's: 40 samples a cycle of every oscillation (the
        record), or of the least-damped one alone (a run keeping its summary,
        ``record="summary"`` or "events" of :func:`~aeroelastic.simulate`;
        :class:`~aeroelastic.solvers.propagate.ModeTable`).
    """

    name = "exact"

    def __init__(self, system, limits, *, span, max_step=None, rtol=None, atol=None, method=None, compiled=None,
                 sampling="record"):
        if not stepwise_linear(system):
            raise ParameterError("the exact solver needs a stepwise-linear system without time-dependent loads, "
                                 "nonlinear force laws or prescribed motion: use solver='cvode'")
        bounds = (limits.rows, limits.bound)
        # rtol is the resolution below which a bounce off a surface where the force jumps is sliding on it
        chatter = chatter_tolerances(system, 1e-8 if rtol is None else float(np.max(rtol)))
        self._propagator = Propagator(system, bounds, span=span, step=max_step, compiled=compiled,
                                      table=mode_tables(system, bounds, span=span, step=max_step, sampling=sampling),
                                      chatter=chatter)

    shared = True

    def segment(self, t0, y0, key, t_stop, t_out, switches=None):
        return self._segment(self._propagator.run(t0, y0, key, t_stop, t_out, switches))

    def segments(self, requests, keep_from=None, narrow=False):
        """All requests stepped together by the compiled batch loop; with
        ``keep_from`` (a time per request) the samples before it dropped in
        the loop, their peaks kept, and with ``narrow`` only the turning
        coordinates and their rates sampled (the segments' ``end`` their
        whole states: :meth:`~aeroelastic.solvers.propagate.Propagator.run_batch`)."""
        return [run if isinstance(run, Exception) else self._segment(run)
                for run in self._propagator.run_batch(requests, capacity=self._capacity(requests), keep_from=keep_from,
                                                      narrow=narrow)]

    def _capacity(self, requests):
        """Output rows of a run alone: an eighth of its output times, or of its steps to t_stop at its first
        mode's step, so that the kernel is entered about 8 times for its record (Fig. 2: 20 entries at the 256
        rows of a batch's members, each a return to Python) and the buffer stays an eighth of the record."""
        if len(requests) != 1:
            return 256
        table = self._propagator.table
        t0, _, key, t_stop, t_out, *_ = requests[0]
        m = table.build(key)  # before reading table.H, which a build may reallocate
        rows = len(t_out) if len(t_out) else (t_stop - t0) / table.H[m]
        return int(min(max(256.0, rows / 8.0 + 64.0), max(256, 2 ** 22 // table.n)))

    @staticmethod
    def _segment(run):
        return Segment(run.t, run.y, None if run.outcome == "done" else run.slots, 0, run.instants, run.key,
                       run.peak, run.span, run.end)
