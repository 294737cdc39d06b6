"""Result of a time integration."""

import json
from array import array
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import ModelError, ParameterError
from ..validation import checked


@dataclass(frozen=True)
class Event:
    """One mode switch.

    Attributes
    ----------
    t : float
        Time of the switch (model time unit), located to solver precision.
    component : str
        Name of the switching component.
    before, after : str
        Its mode before and after.
    """

    t: float
    component: str
    before: str
    after: str


class EventLog(Sequence):
    """The switching events of a run, stored as arrays: 20 bytes an event.

    A sequence of :class:`Event` (indexing, slicing, iteration build them on
    demand); the times, components and modes are held as a float array and
    three int arrays of indices into one table of names, so that millions
    of switches fit in memory and in a saved solution.
    """

    def __init__(self, events=()):
        self._t, self._codes, self._names, self._index = array("d"), array("i"), [], {}
        for e in events:
            self.append(e)

    def _code(self, name):
        code = self._index.get(name)
        if code is None:
            code = self._index[name] = len(self._names)
            self._names.append(name)
        return code

    def __delitem__(self, i):
        """Drop the events from ``i`` on (``del log[i:]``), the only deletion a run makes."""
        if not isinstance(i, slice) or i.stop is not None or i.step is not None:
            raise TypeError("an event log drops its events from an index on only: del log[i:]")
        start = range(len(self))[i].start if len(self) else 0
        del self._t[start:]
        del self._codes[3 * start:]

    def append(self, event):
        self.add(event.t, event.component, event.before, event.after)

    def add(self, t, component, before, after):
        """Append the switch of ``component`` from ``before`` to ``after`` at ``t`` (what :meth:`append` of an
        :class:`Event` does, without making one: a run logs its switches by the thousand)."""
        self._t.append(t)
        index = self._index
        if component in index and before in index and after in index:  # the usual case, without three calls
            self._codes.extend((index[component], index[before], index[after]))
        else:
            self._codes.extend((self._code(component), self._code(before), self._code(after)))

    def add_many(self, times, names, which):
        """Append ``len(times)`` switches at once: switch i at ``times[i]`` of ``names[which[i]]``, a
        ``(component, before, after)`` (a run's switches made in a compiled loop, logged without a call each)."""
        codes = np.array([[self._code(c), self._code(b), self._code(a)] for c, b, a in names], dtype=np.intc)
        self._t.frombytes(np.ascontiguousarray(times, dtype=float).tobytes())
        self._codes.frombytes(codes.reshape(-1, 3)[np.asarray(which)].tobytes())

    def extend(self, events):
        for e in events:
            self.append(e)

    def __len__(self):
        return len(self._t)

    def _event(self, i):
        c, b, a = self._codes[3 * i:3 * i + 3]
        return Event(self._t[i], self._names[c], self._names[b], self._names[a])

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self._event(j) for j in range(*i.indices(len(self)))]
        n = len(self)
        if not -n <= i < n:
            raise IndexError("event index out of range")
        return self._event(i % n)

    def __eq__(self, other):
        return isinstance(other, (EventLog, list, tuple)) and list(self) == list(other)

    @property
    def times(self):
        """Switching times (model time unit), an array."""
        return np.frombuffer(self._t, dtype=float).copy() if len(self) else np.empty(0)

    def to_arrays(self):
        """(times (n,), codes (n, 3) of component, before, after, names) for saving."""
        return self.times, np.frombuffer(self._codes, dtype=np.int32).reshape(-1, 3).copy() if len(self) \
            else np.empty((0, 3), dtype=np.int32), list(self._names)

    @classmethod
    def from_arrays(cls, times, codes, names):
        log = cls()
        log._t.extend(float(t) for t in times)
        log._codes.extend(int(c) for c in np.asarray(codes).ravel())
        log._names = list(names)
        log._index = {n: i for i, n in enumerate(log._names)}
        return log

    def __repr__(self):
        return f"EventLog({len(self)} events)"


class Solution:
    """Time history of a compiled system.

    Attributes
    ----------
    t : (nt,) array
        Output times.
    y : (nt, ns) array
        States at the output times; ``solution["body.x"]`` gives one by name.
    state_names : list of str
    events : list of Event
    status : {"completed", "exceeded", "incomplete"}
        "exceeded" when a ``limits`` bound stopped the run (``info["exceeded"]``
        names the state, its bound, its value and the time); "incomplete" for
        the part computed before an error stopped the run (``message``).
    message : str
    solver : str
    wall_s : float
        Wall-clock time of the integration, s.
    info : dict
        Further facts: flight condition, counts of function evaluations,
        the final mode, units; ``record`` when the run kept less than every
        sample, and for a summary ``peaks`` and ``verdict``.
    verdict : Response or None
        A summary's (``record="summary"`` of :func:`~aeroelastic.simulate`)
        reading of its second half, made before its samples were dropped;
        None for a run that kept its record (read it with :meth:`response`).
    """

    def __init__(self, t, y, state_names, *, events=(), status="completed", message="", solver="",
                 wall_s=0.0, info=None, quantities=None):
        self.t = np.asarray(t, dtype=float)
        self.y = np.asarray(y, dtype=float).reshape(len(self.t), len(state_names))
        self.state_names = list(state_names)
        self.events = events if isinstance(events, EventLog) else EventLog(events)
        self.status = status
        self.message = message
        self.solver = solver
        self.wall_s = float(wall_s)
        self.info = dict(info or {})
        self.quantities = list(quantities or ["generalized"] * len(state_names))
        self.verdict = None

    @property
    def outcome(self):
        """"divergent" when the run stopped at a bound, else the status
        ("completed" or "incomplete")."""
        return "divergent" if self.status == "exceeded" else self.status

    @property
    def n_events(self):
        return len(self.events)

    def index(self, name):
        if name in self.state_names:
            return self.state_names.index(name)
        matches = [i for i, s in enumerate(self.state_names) if s.endswith("." + name)]
        coordinates = self.info.get("coordinates") or []
        structural = [i for i in matches if self.state_names[i] in coordinates
                      or self.state_names[i].removesuffix("_dot") in coordinates]
        if len(structural) == 1:  # a coordinate's short name wins over lag states
            return structural[0]
        if len(matches) == 1:
            return matches[0]
        if matches:
            raise ModelError(f"state name {name!r} is ambiguous in the solution: "
                             f"{', '.join(self.state_names[i] for i in matches)}")
        raise ModelError(f"unknown state {name!r}; solution states: {', '.join(self.state_names)}")

    def __getitem__(self, name):
        return self.y[:, self.index(name)]

    @property
    def final(self):
        """Final state by name."""
        return dict(zip(self.state_names, self.y[-1].tolist()))

    def event_times(self, component=None):
        if component is None:
            return self.events.times
        return np.array([e.t for e in self.events if e.component == component])

    def decimate(self, every):
        """A copy with every ``every``-th output point, the last, and both
        samples at each switch (where a time repeats); the events are kept whole.

        Parameters
        ----------
        every : int
            Keep one output point in ``every`` (>= 1).
        """
        if isinstance(every, bool) or not isinstance(every, (int, np.integer)) or every < 1:
            raise ModelError(f"every must be a positive integer, got {every!r}")
        if every == 1:
            return self
        n = len(self.t)
        keep = np.zeros(n, dtype=bool)
        keep[::every] = True
        keep[-1] = True
        repeat = np.flatnonzero(np.diff(self.t) == 0.0)
        keep[repeat] = keep[repeat + 1] = True
        return Solution(self.t[keep], self.y[keep], self.state_names, events=self.events, status=self.status,
                        message=self.message, solver=self.solver, wall_s=self.wall_s,
                        info={**self.info, "every": int(every)}, quantities=self.quantities)

    # -- persistence -------------------------------------------------------------
    def save(self, path):
        """Write to ``.npz`` (arrays plus a JSON header); :meth:`load` reads it back.

        ``path`` must end in ``.npz``: numpy would write ``run.txt`` as ``run.txt.npz``."""
        if not str(path).endswith(".npz"):
            raise ParameterError(f"Solution.save({str(path)!r}): the file name must end in .npz (the solution is "
                                 "saved as a numpy archive)")
        times, codes, names = self.events.to_arrays()
        header = {"state_names": self.state_names, "status": self.status, "message": self.message,
                  "solver": self.solver, "wall_s": self.wall_s, "info": self.info,
                  "quantities": self.quantities, "event_names": names}
        np.savez_compressed(path, t=self.t, y=self.y, event_t=times, event_codes=codes,
                            header=np.array(json.dumps(header, default=float)))

    @classmethod
    def load(cls, path):
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            t, y = data["t"], data["y"]
            if "event_t" in data:
                events = EventLog.from_arrays(data["event_t"], data["event_codes"], header.pop("event_names"))
            else:  # the per-event lists of earlier files
                events = [Event(float(a), b, c, d) for a, b, c, d in header.pop("events")]
        names = header.pop("state_names")
        return cls(t, y, names, events=events, **header)

    @checked
    def response(self, **options):
        """What the motion settled into: decayed, static offset, limit cycle
        (period-n), divergent or non-periodic, with amplitudes, frequency and
        spectrum; see :func:`aeroelastic.transient.response.classify` for the options.
        A summary gives the verdict it kept, read with the default options."""
        from .response import classify

        if self.info.get("record") == "summary":
            if options:
                raise ParameterError(f"this solution is a summary (record='summary'): its verdict was read with "
                                     f"the default options and its samples dropped, so {sorted(options)} cannot "
                                     "apply; run again with record='full' to read it another way")
            if self.verdict is None:
                raise ParameterError("this summary has no verdict: "
                                     + self.info.get("verdict_error", "it was loaded from a file"))
            return self.verdict

        return classify(self, **options)

    def plot(self, names=None, *, ax=None, bands=None, degrees=True):
        """Time histories; see :func:`aeroelastic.plotting.plot_time_history`."""
        from ..plotting import plot_time_history

        return plot_time_history(self, names, ax=ax, bands=bands, degrees=degrees)

    def __repr__(self):
        return (f"Solution({len(self.t)} points, t = {self.t[0]:g} .. {self.t[-1]:g}, "
                f"{self.n_events} events, {self.status})")
