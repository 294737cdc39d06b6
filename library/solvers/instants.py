"""The switching instants a back end made on its way, held as arrays.

The exact propagator makes most of a run's switches inside its compiled loop
(a freeplay history of the stabilator some 190 in 2 s, the seed's Fig. 2 435
in 600 s). As Python objects, a tuple a switch and a list an instant, a batch
of 64 such histories made 24 000 containers that lived until the loop logged
them, long enough for the garbage collector to promote them: a full
collection of the process's objects (85 ms with sympy and numba loaded) came
every other batch, 0.65 ms a history on average, and the tuples and their
logging one by one 0.3 ms more. :class:`Instants` keeps the kernel's arrays;
the loop logs them whole (:meth:`aeroelastic.transient.solution.EventLog.add_many`),
and the tuples are made only for a caller that reads them.
"""

from collections.abc import Sequence

import numpy as np


class Instants(Sequence):
    """A sequence of switching instants, each a list of ``(t, slot,
    key_before, key_after)`` in the order applied (made when read).

    Attributes
    ----------
    t : (k,) float array
        Each switch's time (time unit).
    slot, before, after : (k,) int arrays
        Its guard slot, and the modes before and after it as indices into ``keys``.
    first : (m,) int array
        Index of each instant's first switch (ascending, ``first[0] == 0``).
    keys : list of tuple
        The modes by index (a :class:`~aeroelastic.solvers.propagate.ModeTable`'s, which only grows).
    """

    def __init__(self, t, slot, before, after, first, keys):
        self.t, self.slot, self.before, self.after, self.first, self.keys = t, slot, before, after, first, keys

    @classmethod
    def join(cls, chunks, keys):
        """One member's instants from the events of its calls into the kernel, each ``(t, slot, before,
        after, group)`` arrays: an instant is a run of equal ``group`` (the kernel's count of instants)
        within a call."""
        chunks = [c for c in chunks if len(c[0])]
        if not chunks:
            empty = np.empty(0, dtype=np.int64)
            return cls(np.empty(0), empty, empty, empty, empty, keys)
        t, slot, before, after, group = (np.concatenate([c[i] for c in chunks]) for i in range(5))
        new = np.empty(len(group), dtype=bool)  # an instant starts where the group changes, and at each call's start
        new[1:] = group[1:] != group[:-1]
        new[np.cumsum([0] + [len(c[4]) for c in chunks[:-1]])] = True
        return cls(t, slot, before, after, np.flatnonzero(new), keys)

    def sizes(self):
        """The number of switches of each instant, an int array."""
        return np.diff(np.append(self.first, len(self.t)))

    def __len__(self):
        return len(self.first)

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[j] for j in range(*i.indices(len(self)))]
        i = range(len(self))[i]
        lo, hi = int(self.first[i]), int(self.first[i + 1]) if i + 1 < len(self) else len(self.t)
        keys = self.keys
        return [(t, slot, keys[b], keys[a]) for t, slot, b, a in
                zip(self.t[lo:hi].tolist(), self.slot[lo:hi].tolist(), self.before[lo:hi].tolist(),
                    self.after[lo:hi].tolist())]

    def __repr__(self):
        return f"Instants({len(self)} instants, {len(self.t)} switches)"
