"""The default solver of a stepwise-linear model by cost: the exact propagator or compiled CVODE.

Both find every switch (the exact propagator to round-off, CVODE to its
tolerance); which is cheaper depends on the number of states n, the steps each
takes and whether the exact propagator's mode tables are already made. Costs
are counted in n x n matrix-vector products, measured on this code (CPU time
over the time of one ``A @ y`` of the same size, the stabilator's 48- and
144-state freeplay histories, 2 s, random modal wings of 48 to 600 states,
10 s, and Fung's bridge, 600 s; the performance page of the user guide):

* the exact propagator makes each mode's table once per system and step
  (exponential, balancing, eigenvectors, guard series): 30 n to 126 n
  products a mode, :data:`TABLE_PER_MODE` n taken; then about
  :data:`EXACT_PER_STEP` products a step (0.9 to 2.9 measured), with
  :data:`RECORD_PER_CYCLE` samples a cycle of the fastest oscillation of the
  reference mode's matrix for a full record and, for a summary or events
  record, :data:`MOTION_PER_CYCLE` a cycle of the fastest structural mode
  (8.1 measured on the 144-state stabilator, whose step the Taylor series'
  growth halves twice; fewer elsewhere);
* compiled CVODE takes :data:`RHS_PER_CYCLE` right-hand sides a cycle of the
  fastest structural mode at rtol 1e-8 (101 and 126 on the stabilators, stiff
  by their lags; 41 to 50 on the wings), each 1 + 40 / n products (1.3
  measured at n = 144, 1.9 at 48: the call's overhead), scaled by
  (1e-8 / rtol)^(1/5), the step of a fifth-order method.

The fastest structural frequency is the largest of the undamped structure
(``second_order``'s K and M, a small eigenproblem), the fastest oscillation
the largest imaginary part of the reference mode's eigenvalues (one
eigensolve, a percent of a 144-state history), both kept per system. The
figures are estimates good to a factor of two; the choice matters where the
costs differ by more: the 144-state stabilator's full record of 2 s costs
CVODE 1.3 x less than a first exact run (estimated 1.1 x), its summary the
exact propagator 5 x less (estimated 2.4 x); Fung's bridge section and a
48-state model the exact propagator at any record.
"""

import math
import weakref

import numpy as np

from .content_cache import ContentCache, content_key

_MADE = ContentCache(2 ** 20)  # frequencies by their matrices' bytes
_FREQUENCIES = weakref.WeakKeyDictionary()  # system -> (fastest structural, fastest oscillation) Hz

TABLE_PER_MODE = 90.0
EXACT_PER_STEP = 2.0
RECORD_PER_CYCLE = 40.0
MOTION_PER_CYCLE = 8.0
RHS_PER_CYCLE = 100.0


def frequencies(system):
    """(fastest structural frequency, fastest oscillation of the reference mode's matrix), cycles per time
    unit, 0 where there is none; computed once per system."""
    import scipy.linalg

    if system not in _FREQUENCIES:
        M, _, K = system.second_order()
        A = system.state_matrix()[0]

        def made():
            w2 = scipy.linalg.eigvals(K, M).real if len(M) else np.zeros(0)
            structural = np.sqrt(np.abs(w2[np.isfinite(w2)]).max(initial=0.0)) / (2 * np.pi)
            fastest = np.abs(np.linalg.eigvals(A).imag).max(initial=0.0) / (2 * np.pi)
            return float(structural), float(max(fastest, structural))

        # by the matrices' bytes too: a new system object at the same condition has the same (content_cache)
        _FREQUENCIES[system] = _MADE.made(content_key("frequencies", M, K, A), made)
    return _FREQUENCIES[system]


def costs(system, span, *, record="full", rtol=1e-8, members=1, tables_kept=False, max_step=None):
    """Estimated cost (matrix-vector products) of one history of ``span`` by
    the exact propagator and by compiled CVODE: ``{"exact": .., "cvode": ..}``.

    ``members`` histories of one batch share the exact propagator's tables;
    ``tables_kept`` when the system's tables are already made; a ``max_step``
    sets the exact propagator's step."""
    n = system.n_states
    structural, fastest = frequencies(system)
    modes = math.prod(len(c.modes) for c in system.switching.components) if system.switching.components else 1
    build = 0.0 if tables_kept else min(modes, 8) * TABLE_PER_MODE * n / max(members, 1)
    samples = span * (fastest * RECORD_PER_CYCLE if record in ("full", "outputs") else structural * MOTION_PER_CYCLE)
    if max_step is not None:
        samples = span / max_step
    exact = build + EXACT_PER_STEP * max(samples, 200.0)  # at least the span / 200 steps
    cvode = RHS_PER_CYCLE * (1e-8 / rtol) ** 0.2 * max(span * structural, 1.0) * (1.0 + 40.0 / n)
    return {"exact": exact, "cvode": cvode}


def cheaper(system, span, **options):
    """(solver, reason): the cheaper of "exact" and "cvode" by :func:`costs`, and why, in words."""
    est = costs(system, span, **options)
    name = "exact" if est["exact"] <= est["cvode"] else "cvode"
    other = "cvode" if name == "exact" else "exact"
    from ..units import SYSTEMS

    time_unit = SYSTEMS.get(system.units, {}).get("time", "time units")
    return name, (f"{name}: estimated {est[name]:.3g} matrix-vector products against {est[other]:.3g} for {other} "
                  f"({system.n_states} states, {span:g} {time_unit}, fastest structural mode "
                  f"{frequencies(system)[0]:.4g} Hz, record {options.get('record', 'full')!r}"
                  f"{', tables kept' if options.get('tables_kept') else ''}"
                  f"{', ' + str(options['members']) + ' members sharing tables' if options.get('members', 1) > 1 else ''})")
