"""The time window of a run when none is given: a stated number of periods of the
lowest natural frequency of the structure.

A response is read from its cycles (decay, growth, a settled limit cycle), and
the slowest motion of a structure is its lowest elastic mode, so the window is
counted in periods of that mode: ``PERIODS`` of them, omega_min from the
in-vacuo structure with every switching element in its reference mode (a
freeplay engaged, its linear counterpart).
"""

import weakref

import numpy as np
import scipy.linalg

from ..errors import ParameterError

__all__ = ["PERIODS", "elastic_frequencies", "observation_window"]

PERIODS = 100
_ELASTIC = weakref.WeakKeyDictionary()  # system -> its elastic_frequencies, gone with the system


def observation_window(system, *, periods=PERIODS):
    """``periods`` periods of the lowest elastic mode of a compiled system (time unit).

    Parameters
    ----------
    system : CompiledSystem
    periods : float
        Number of periods, > 0.

    Returns
    -------
    float
        ``periods * 2 pi / omega_min``, omega_min the lowest nonzero natural
        frequency of the structure without air (rad/time).
    """
    if not periods > 0:
        raise ParameterError(f"periods must be positive, got {periods!r}")
    omega = elastic_frequencies(system)
    if omega.size == 0:
        raise ParameterError(f"{system.name!r} has no elastic mode (no stiffness in its reference modes) "
                             "from which to choose a time window: give t_end")
    return float(periods * 2.0 * np.pi / omega[0])


def elastic_frequencies(system):
    """The nonzero natural frequencies of the structure without air, increasing (rad/time): every
    switching element in its reference mode (a freeplay engaged, its linear counterpart). Computed
    once per system (a compiled system's matrices do not change), as every run checks its window by
    them (and by systems at another flight condition made from it, which share its structure without air,
    :meth:`~aeroelastic.model.equations.CompiledEquations.still_air`): a read-only array."""
    system = system.still_air()
    if system not in _ELASTIC:
        M, _, K = system.second_order(None)
        lam = scipy.linalg.eigvals(K, M)
        lam = np.abs(lam[np.isfinite(lam)].real)
        elastic = np.sqrt(np.sort(lam[lam > 1e-12 * max(lam.max(initial=0.0), np.finfo(float).tiny)]))
        elastic.setflags(write=False)
        _ELASTIC[system] = elastic
    return _ELASTIC[system]
