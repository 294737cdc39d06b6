"""Arrays made from matrices, kept by the bytes of those matrices: what a new system object reuses.

A system's mode tables are kept with the system (:func:`aeroelastic.solvers.exact.mode_tables`), but a
new system object at the same flight condition (``system.at(speed=...)`` again, a sweep's worker that
compiles its task's case, a user's script or CLI run per speed) is another system, whose tables would be
made again from the same matrices. What is made from a mode's matrices alone (its sampling step,
exponential and guard series) is a function of their values, so it is kept here keyed by everything it
is made from: the matrices' shapes and bytes and the parameters of the making. A key that holds every
input cannot return another input's result; two equal keys are equal inputs, to the bit.

The cache is bounded in bytes (:data:`BUDGET`), the least recently used entry dropped first, and shared
by the threads of a process (a lock around the dictionary; a result is made outside it, so two threads
may make the same one, and the second's is dropped).
"""

import threading
from collections import OrderedDict

import numpy as np

#: Bytes of arrays kept (keys included): 64 MiB, some 400 modes of a 144-state model with its guards
BUDGET = 64 * 2 ** 20


def content_key(*parts):
    """A key of arrays and plain values: each array as (dtype, shape, bytes), each other part as it is
    (floats, strings, None)."""
    key = []
    for part in parts:
        if isinstance(part, np.ndarray):
            part = np.ascontiguousarray(part)
            key.append((part.dtype.str, part.shape, part.tobytes()))
        else:
            key.append(part)
    return tuple(key)


def _size(value):
    """Bytes of the arrays of a key or a value (nested tuples of arrays, bytes and scalars)."""
    if isinstance(value, np.ndarray):
        return value.nbytes
    if isinstance(value, bytes):
        return len(value)
    if isinstance(value, tuple):
        return sum(_size(v) for v in value) + 8 * len(value)
    return 8


class ContentCache:
    """Results kept by :func:`content_key` of their inputs, at most ``budget`` bytes.

    Parameters
    ----------
    budget : int
        Bytes of keys and results kept; the least recently used go first.
    """

    def __init__(self, budget=BUDGET):
        self.budget, self.size = int(budget), 0
        self._entries = OrderedDict()
        self._lock = threading.Lock()

    def made(self, key, make):
        """The result kept for ``key``, else ``make()``'s, kept (read-only arrays: a caller copies what it
        changes). An error of ``make`` is raised and nothing kept."""
        with self._lock:
            hit = self._entries.get(key)
            if hit is not None:
                self._entries.move_to_end(key)
                return hit[0]
        value = make()
        for part in value if isinstance(value, tuple) else (value,):
            if isinstance(part, np.ndarray):
                part.setflags(write=False)
        size = _size(key) + _size(value)
        with self._lock:
            if key not in self._entries and size <= self.budget:
                self._entries[key] = value, size
                self.size += size
                while self.size > self.budget:
                    _, (_, dropped) = self._entries.popitem(last=False)
                    self.size -= dropped
        return value

    def clear(self):
        with self._lock:
            self._entries.clear()
            self.size = 0

    def __len__(self):
        return len(self._entries)
