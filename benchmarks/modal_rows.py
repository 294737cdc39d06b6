"""Benchmark rows ``modal-basis`` (imported by run.py, which prints them): the stabilator's batch of 64 with its
modes stepped in their modal bases (the default from MODAL_STATES states on) against the same batch in the
physical basis, in one process, interleaved, CPU time per history: the summary path (``record="summary"``, as
``summary-batches``) and its step loop alone (as ``gemm-steps``), at 48 and 144 states. Error: the largest
switch-time difference between the two bases (s)."""

import os
import time

import numpy as np


def _systems(case, starts):
    """Two system objects of ``case`` at the benchmark's speed, each with its own mode tables made by one summary
    batch: the first stepped in the physical basis, the second in the modes' modal bases."""
    from stabilator import SPEED

    from aeroelastic.solvers import propagate
    from aeroelastic.transient.simulation import simulate_batch

    default, out = propagate.MODAL_STATES, []
    try:
        for threshold in (10 ** 9, default):
            propagate.MODAL_STATES = threshold  # read when a system's tables are made
            system = case.compile().at(speed=SPEED)
            simulate_batch(system, 2.0, starts, record="summary")  # every mode the batch enters made
            out.append(system)
    finally:
        propagate.MODAL_STATES = default
    return out


def _cpu(func):
    def run():
        c0 = time.process_time()
        out = func()
        return time.process_time() - c0, out
    return run


def _loops(system, starts):
    """The step loop alone of the batch on the system's summary tables (its end only), as gemm-steps runs it."""
    from aeroelastic.solvers.exact import mode_tables
    from aeroelastic.solvers.propagate import Propagator

    bounds = (np.zeros((0, system.n_states)), np.zeros(0))
    table = mode_tables(system, bounds, span=2.0, sampling="motion")
    ys = [system.initial_state(s) for s in starts]
    requests = [(0.0, y, system.initial_mode(0.0, y), 2.0, np.array([2.0])) for y in ys]
    propagator = Propagator(system, bounds, span=2.0, table=table)
    return table, _cpu(lambda: propagator.run_batch(requests))


def bench_modal_basis(repeat):
    from exact_rows import interleaved
    from stabilator import burkhart_case

    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.solvers.threads import blas_threads
    from aeroelastic.transient.simulation import simulate_batch

    starts = [{"pitch": f"{a}deg"} for a in np.linspace(2.0, 10.0, 64)]
    rows = {}
    for label, case in (("48", load_case("stabilator-freeplay")), ("144", burkhart_case())):
        physical, modal = _systems(case, starts)
        (_, _), (ours, base) = interleaved(
            repeat, *(_cpu(lambda s=s: simulate_batch(s, 2.0, starts, record="summary")) for s in (modal, physical)))
        err = max(float(np.abs(a.event_times() - b.event_times()).max()) if a.n_events == b.n_events else np.inf
                  for a, b in zip(ours[1], base[1]))
        same = [a.verdict.kind for a in ours[1]] == [b.verdict.kind for b in base[1]]
        table = _loops(modal, starts)[0]
        conds = [np.linalg.cond(table.TT[m]) for m in np.flatnonzero(table.modal[:len(table.keys)])]
        rows[f"stabilator-{label}-modal-summary-64"] = dict(
            ours_s=ours[0] / len(starts), baseline_s=base[0] / len(starts), error=err, baseline_error=0.0,
            note=f"{modal.n_states} states, CPU s per history of the summary batch, modal basis (cond(T) "
                 f"{min(conds):.2g} to {max(conds):.2g}, {len(conds)} modes) against physical; "
                 f"{len(starts) / ours[0]:.0f} against {len(starts) / base[0]:.0f} histories/s per core; verdicts "
                 f"{'the same' if same else 'DIFFERENT'}; load average {os.getloadavg()[0]:.1f}")
        with blas_threads(modal.n_states):  # as simulate_batch runs it: one BLAS thread
            (_, _), (ours, base) = interleaved(repeat, _loops(modal, starts)[1], _loops(physical, starts)[1])
        err = max(float(np.abs(np.subtract([i[0][0] for i in a.instants], [i[0][0] for i in b.instants])).max())
                  if len(a.instants) == len(b.instants) else np.inf for a, b in zip(ours[1], base[1]))
        rows[f"stabilator-{label}-modal-steps-64"] = dict(
            ours_s=ours[0] / len(starts), baseline_s=base[0] / len(starts), error=err, baseline_error=0.0,
            note=f"{modal.n_states} states, CPU s per history of the step loop alone, modal basis against "
                 f"physical; load average {os.getloadavg()[0]:.1f}")
    return rows


GROUPS = {"modal-basis": bench_modal_basis}
