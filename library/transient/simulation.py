"""Hybrid time integration: continuous segments between located mode switches.

Each back end (:mod:`aeroelastic.solvers`) integrates one segment in a fixed
mode until the end time or the first guard falling through zero, located as a
root by the integrator (the interface: :mod:`aeroelastic.solvers.segment`).
The loop here drives any of them: it switches the mode, restarts the back end
at the switching point, applies the limits on chattering and keeps the event
log and the output.
"""

import time
import weakref

import numpy as np

from .bounds import bound_rows, refuse_bounds_at_start
from ..budget import STEPS_PER_CYCLE, check_memory, check_steps
from ..validation import as_state
from ..errors import AeroelasticError, ChatteringError, ParameterError
from .solution import Event, EventLog, Solution
from ..solvers.cvode import CvodeBackend
from ..solvers.cost import cheaper
from ..solvers.exact import ExactBackend, stepwise_linear
from ..solvers.guards import bouncing, chatter_tolerances, violated
from ..solvers.ida import IdaBackend
from ..solvers.propagate import turning_pairs
from ..solvers.scipy_ivp import ScipyBackend
from ..solvers.threads import small_blas
from ..units import SYSTEMS
from ..validation import bound_table, checked, finite_scalar, output_times, tolerances, whole_number
from .window import elastic_frequencies

BACKENDS = {"cvode": CvodeBackend, "scipy": ScipyBackend, "exact": ExactBackend, "ida": IdaBackend}
SOLVERS = tuple(BACKENDS)
#: What a run keeps of its samples (``record`` of :func:`simulate`)
RECORDS = ("full", "outputs", "events", "summary")


class _Limits:
    """Stop conditions |rows @ y| <= bound (a state's row picks it; a physical output's combines
    the modes, :func:`~aeroelastic.transient.bounds.linear_bound`), as guards appended after the modes' own:
    positive while the motion stays within its bounds."""

    def __init__(self, system, limits):
        limits = bound_table(limits, "limits")
        self.keys = list(limits)  # as given ("alpha"); names: the states' full names ("section.alpha")
        self.names, self.rows, self.bound, self.quantities = bound_rows(system, limits)
        self.n = 2 * len(self.names)

    def values(self, y):
        cy = self.rows @ y
        return np.concatenate((self.bound - cy, self.bound + cy))



def _resolve(system, key, slots, t, y, events, chatter=None):
    """Apply the transitions of the fallen guards, and go on while the new mode's
    own guards are already negative (a friction element that sticks and must slip
    at once, two band edges crossed together); log every switch. ``chatter``:
    the guards' chatter tolerances (:func:`~aeroelastic.solvers.guards.chatter_tolerances`),
    below which a bounce off a surface is sliding on it (:func:`_slide_on_bounce`)."""
    comps = system.switching.components
    start, y_start, logged = key, y, len(events)
    for _ in range(2 * len(comps) + 2):
        if not len(slots):
            return _slide_on_bounce(system, start, key, t, y, events, logged, chatter)
        for slot in slots:
            new, j = system.transition(key, int(slot), t, y)
            events.append(Event(t, comps[j].name, comps[j].modes[key[j]], comps[j].modes[new[j]]))
            key = new
        y = system.settle(t, y, key)
        slots = violated(system, t, y, key)
    # both sides of the surface push the motion into it: the element's sliding mode holds it there, if it has
    # one that holds (Filippov's sliding motion); the switches to and fro at this instant were none
    held = comps[j].sliding_mode(start[j], *system._local(j, t, y_start))
    if held is not None:
        key = start[:j] + (held,) + start[j + 1:]
        y = system.settle(t, y_start, key)
        if not len(violated(system, t, y, key)):
            del events[logged:]
            events.append(Event(t, comps[j].name, comps[j].modes[start[j]], comps[j].modes[held]))
            return key, y
    raise ChatteringError(
        f"no consistent mode at t = {t:.9g}: {comps[j].name!r} keeps switching without the state moving. "
        "Both sides of its switching surface push the motion into it (sliding motion along the surface, "
        "as a force law that jumps at a band edge can make)"
        + (", and its sliding mode does not hold either" if held is not None else
           ": use a continuous law (freeplay law='dead_band') or add damping"), t=t)


def _slide_on_bounce(system, start, key, t, y, events, logged, chatter):
    """(key, y) after a switch, or the sliding mode of an element whose guard the
    motion leaves by a bounce below its chatter tolerance, where that mode holds.

    A motion that approaches a sliding motion on a surface where the force jumps
    does so through bounces across it that shrink without end: geometrically
    (a Zeno point, as a contact with friction) or only as fast as the motion is
    damped (an aerodynamically damped section chattering on its band edge, whose
    switches then grow exponentially in number). Where both sides push the motion
    back into the surface (the element's sliding mode holds: Filippov's
    condition) and the bounce ahead would leave the surface by less than the
    tolerance, the motion slides: velocity across the surface projected to zero,
    the sliding mode's guards deciding its exit. The sliding motion stays within
    the chatter's excursion of the bouncing one (in the coordinate, and in the
    other states through it); the switches logged at this instant become one,
    from the mode before it to the sliding mode."""
    if chatter is None:
        return key, y
    comps = system.switching.components
    for slot in bouncing(system, t, y, key, chatter):
        j = system.guard_owner(int(slot))[0]
        held = comps[j].sliding_mode(key[j], *system._local(j, t, y))
        if held is None:
            continue
        trial = key[:j] + (held,) + key[j + 1:]
        y_held = system.settle(t, y, trial)
        if len(violated(system, t, y_held, trial)):
            continue
        del events[logged:]
        events.extend(Event(t, c.name, c.modes[a], c.modes[b]) for c, a, b in zip(comps, start, trial) if a != b)
        return trial, y_held
    return key, y


def _check_work(system, span, max_step):
    """Refuse a window whose time steps exceed the budget's limit: at least STEPS_PER_CYCLE a cycle
    of the structure's fastest elastic mode (a lower bound: every solver follows that oscillation),
    and at least span / max_step."""
    try:
        omega = elastic_frequencies(system)
    except AeroelasticError:  # no structure to read (a model without a second-order form)
        omega = np.empty(0)
    steps = span * omega[-1] / (2 * np.pi) * STEPS_PER_CYCLE if omega.size else 0.0
    if max_step is not None:
        steps = max(steps, span / max_step)
    unit = SYSTEMS.get(system.units or "", {}).get("time", "time units")
    check_steps(steps, f"a window of {span:.6g} {unit}", "shorten t_end (or raise max_step)")


def default_solver(system, method=None, linear_solver=None, **cost):
    """The solver :func:`simulate` takes when none is given; see :func:`solver_choice`."""
    return solver_choice(system, method, linear_solver, **cost)[0]


def solver_choice(system, method=None, linear_solver=None, *, span=None, record="full", rtol=1e-8, members=1,
                  max_step=None):
    """(solver, reason) of :func:`simulate` when none is given: "ida" for a
    system with massless coordinates (a DAE); the solver of ``method`` when
    one is given, CVODE when a ``linear_solver`` is; "cvode" for a system that
    is not stepwise linear (loads in time, nonlinear force laws, prescribed
    motion); for a stepwise-linear one (every mode y' = A y + c) the cheaper
    of the exact propagator (the switches to round-off) and compiled CVODE by
    the cost model of :mod:`aeroelastic.solvers.cost` for a run of ``span``
    keeping ``record``, with ``members`` runs of a batch sharing the exact
    propagator's tables (without a span, or without numba for CVODE's
    compiled callbacks: the exact propagator)."""
    if system.is_dae:
        return "ida", "ida: the system has massless coordinates (a DAE)"
    if method:
        name = next((name for name, b in BACKENDS.items() if method in b.methods), "cvode")
        return name, f"{name}: the solver of method {method!r}"
    if linear_solver is not None:
        return "cvode", f"cvode: linear_solver {linear_solver!r} is CVODE's"
    if not stepwise_linear(system):
        return "cvode", "cvode: the model is not stepwise linear (loads in time, nonlinear laws or prescribed motion)"
    from ..solvers.kernels import use_numba
    from ..solvers.exact import tables_kept

    if span is None or not use_numba():
        return "exact", "exact: the model is stepwise linear" + ("" if span is None else
                                                                 " (CVODE's compiled callbacks need numba)")
    options = (span, record, rtol, members, tables_kept(system), max_step)
    choices = _CHOICES.setdefault(system, {})
    if options not in choices:  # the cost model's figures and words: 60 us of Fig. 2's 4 ms run, made once
        choices[options] = cheaper(system, span, record=record, rtol=rtol, members=members,
                                   tables_kept=options[4], max_step=max_step)
    return choices[options]


_CHOICES = weakref.WeakKeyDictionary()  # system -> {(span, record, rtol, members, tables kept, max_step): choice}


@checked
@small_blas(lambda system, *args, **kwargs: system.n_states)
def simulate(system, t_end, initial=None, *, t_start=0.0, solver=None, method=None, rtol=1e-8,
             atol=None, max_step=None, t_eval=None, n_output=None, mode=None, max_events=100000,
             min_dwell=None, max_rapid_events=50, limits=None, progress=None, linear_solver=None,
             compiled=None, record="full", confirm=False):
    """Integrate a :class:`CompiledSystem`; see :meth:`CompiledSystem.simulate`.

    Parameters
    ----------
    t_end, t_start : float
        Time span (model time unit).
    initial : dict or array, optional
        Initial state by name, or a full state vector.
    solver : {"cvode", "scipy", "exact", "ida"}
        Default: :func:`solver_choice`'s (by cost for a stepwise-linear model),
        its reason in ``info["solver_choice"]``. "exact" propagates stepwise-linear
        systems by matrix exponentials (:mod:`aeroelastic.solvers.exact`) without
        tolerances (``atol`` unused, ``rtol`` only as below), ``max_step`` its sampling step.
    method : str, optional
        "auto" (default: by the model's stiffness, see
        :mod:`aeroelastic.solvers.cvode`), "BDF" or "Adams" for CVODE; a solve_ivp method for
        scipy (default Radau).
    rtol, atol : float
        Tolerances; ``atol`` defaults to ``rtol`` times a state scale of 1e-3.
        On every solver ``rtol`` times a freeplay's half-width is also the
        bounce below which a motion bouncing on an edge where the force jumps
        slides on it (:meth:`~aeroelastic.model.component.Component.chatter_tolerance`).
    max_step : float, optional
        Largest step (time unit).
    t_eval : array, optional
        Output times; ``n_output`` evenly spaced points instead; default: the
        integrator's own steps.
    mode : dict, optional
        Initial mode by switching component, instead of the one the initial
        state implies.
    max_events : int
        The most switches in all (default 100000, a bound on work: chattering
        itself is caught by ``min_dwell``): one more is a :class:`ChatteringError`
        naming the component that switched last, the time, the rate of the last
        switches and what the rest of the run would take at it, inside the exact
        propagator's segments too.
    min_dwell, max_rapid_events : float, int, optional
        The limit on the switching rate: ``max_rapid_events`` successive
        switching instants, each less than ``min_dwell`` (time unit) after the
        one before (a rate above ``1/min_dwell`` sustained over them), are
        chattering; the :class:`ChatteringError` names the component that
        switched last, the time and the rate. The switches logged together at
        one time (a slip reversed through stick, two elements on one edge) are
        one instant. Default 1e-9 of the time span and 50.
    limits : dict, optional
        ``state name -> bound``: stop as soon as ``|y| > bound`` (values may
        carry deg); or ``name -> linear_bound(row, bound)``
        (:func:`~aeroelastic.transient.bounds.linear_bound`): stop where ``|c . y|``, a
        combination of states such as a tip deflection, passes it
        (:func:`~aeroelastic.transient.outputs.output_limits` makes these from a case's
        outputs). The solution's status is then "exceeded" and
        ``info["exceeded"]`` names the bound and time: a divergence found
        without integrating the blow-up.
    progress : callable, optional
        Called as ``progress(t)`` after each segment.
    linear_solver : {"dense", "gmres"}, optional
        CVODE's linear solver in its Newton iteration (default: by the
        number of states, see :mod:`aeroelastic.solvers.cvode`); with compiled
        callbacks also "fixedpoint" (no linear solver: the corrector iterated
        on the right-hand side alone, for a non-stiff model).
    compiled : bool, optional
        Compiled kernels (True) or plain Python (False): for CVODE, numba C callbacks
        driving the SUNDIALS library directly (:mod:`aeroelastic.solvers.cvode_compiled`:
        no Python runs inside a step; modes y' = A y + c only) or scikit-sundae's Python
        callbacks; for the exact propagator its numba loop or the numpy path. Default:
        compiled where it applies and numba is importable (the environment variable
        ``AEROELASTIC_NUMBA`` not 0); True where it does not apply is a
        :class:`ParameterError` saying why.
    record : {"full", "outputs", "events", "summary"}
        What the Solution keeps of the samples, always with the start, the end and every
        switching event: "full" (default) every sample (the integrator's steps, or
        ``t_eval``/``n_output`` and the switching points); "outputs" the requested
        ``t_eval``/``n_output`` times alone; "events" the state at each switch (before it);
        "summary" no samples: the verdict in ``Solution.verdict`` and as data in
        ``info["verdict"]`` (:func:`aeroelastic.transient.response.classify` of the second
        half of the run without spectra, settled as a full record's decisive reading is,
        by :func:`aeroelastic.transient.verdicts.decide` with the system's bounded-force
        theorem, kept per system, and the run's ``limits``, and carrying its
        :class:`~aeroelastic.transient.verdicts.Evidence`), the largest magnitude of every
        state over the samples (``info["peaks"]``, by name) and the final state: 2 rows
        instead of one a step, for a study of many runs. With "summary" and "events" the
        exact propagator's default step samples the least-damped oscillation of each mode,
        not every one (:class:`~aeroelastic.solvers.exact.ExactBackend`): the switches are
        found at any step. A coordinate's peak (one with a rate state) is the largest of its samples
        and its turns between them found on the exact trajectory (where its rate changes sign):
        exact to round-off unless a swing is sampled about twice a cycle or less; the other states'
        are sample maxima (low by at most ``1 - cos(pi / 40)`` = 0.3 % of the motion at that
        frequency, more of faster components: on the 48-state stabilator a rate or a lag up to 7 %).
    confirm : bool
        With ``record="summary"``: settle a limit cycle, non-periodic or
        growing reading by shooting a periodic orbit from the run's last
        return as well, and a non-periodic one by its Lyapunov exponent or a
        torus (``decide``'s ``shoot``; some 70 ms and 300 ms on the 48-state
        stabilator, several times the run); default False: the theorem and
        the window's reading alone.

    Raises
    ------
    ChatteringError
        With the time in ``t``: on the ``max_events`` and ``min_dwell`` limits, or
        when a switch leads to no mode whose guards hold ("no consistent mode": both
        sides of a switching surface push the motion into it, and the element has no
        sliding mode that holds it there; where it has one, as a freeplay whose force
        jumps at its edge, the motion goes on in it, also after a Zeno motion's bounces).
    SolverError
        When the integrator fails, with the time in ``t``.
    AeroelasticError
        Any, once the run has begun, with the :class:`Solution` computed up
        to it in ``partial`` (status "incomplete", the error as its message).
    """
    run = _Member(system, t_end, initial, t_start=t_start, solver=solver, method=method, rtol=rtol, atol=atol,
                  max_step=max_step, t_eval=t_eval, n_output=n_output, mode=mode, max_events=max_events,
                  min_dwell=min_dwell, max_rapid_events=max_rapid_events, limits=limits, progress=progress,
                  linear_solver=linear_solver, compiled=compiled, record=record, confirm=confirm)
    return run.alone()


@small_blas(lambda systems, *args, **kwargs: max((s.n_states for s in (
    systems if isinstance(systems, (list, tuple)) else [systems])), default=0))
@checked(forwards=simulate)
def simulate_batch(systems, t_end, initials, *, t_start=0.0, modes=None, errors="raise", **options):
    """Many runs of :func:`simulate` stepped together: initial conditions,
    speeds (one system per speed) or both.

    Members that share a system (the same object) and run on the exact
    propagator share its mode tables and are stepped as one (B, n) state array
    by its compiled loop (:meth:`aeroelastic.solvers.propagate.Propagator.run_batch`),
    each with its own mode, switches and output; on any other solver the
    members run one after the other. Each member's Solution is the one
    :func:`simulate` gives for it alone.

    Parameters
    ----------
    systems : CompiledSystem or sequence of them
        One system for every member, or one per member (``systems[b]`` with
        ``initials[b]``).
    t_end, t_start : float or sequence of float
        Time span (model time unit), shared or one per member.
    initials : sequence
        Initial state of each member (dict by name or state vector, as
        ``initial`` of :func:`simulate`).
    modes : sequence of dict or None, optional
        Initial mode of each member (``mode`` of :func:`simulate`).
    errors : {"raise", "return"}
        "raise": the first member's error (an :class:`AeroelasticError`, with
        ``partial``) is raised once every member has run; "return": it takes
        the member's place in the list returned.
    **options
        The other keywords of :func:`simulate`, shared by all members.

    Returns
    -------
    list of Solution
        In the order of ``initials``.
    """
    if errors not in ("raise", "return"):
        raise ParameterError(f"errors = {errors!r}: use 'raise' or 'return'")
    initials = list(initials)
    B = len(initials)
    systems = list(systems) if isinstance(systems, (list, tuple)) else [systems] * B
    per_member = {name: list(v) if isinstance(v, (list, tuple, np.ndarray)) else [v] * B
                  for name, v in (("t_end", t_end), ("t_start", t_start), ("mode", modes))}
    for name, values in (("systems", systems), *per_member.items()):
        if len(values) != B:
            raise ParameterError(f"{name} has {len(values)} entries for {B} initial states: give one per member "
                                 "or one for all")
    shared = {}  # one exact back end per system (its mode tables), by the system object
    members, out = [], [None] * B
    for b in range(B):
        try:
            member = _Member(systems[b], per_member["t_end"][b], initials[b], t_start=per_member["t_start"][b],
                             mode=per_member["mode"][b], shared=shared, members=B, **options)
        except AeroelasticError as exc:  # bad input is everyone's; a start without a consistent mode is one's
            if isinstance(exc, ParameterError):
                raise
            out[b] = exc
            continue
        members.append((b, member))
    while True:
        by_backend = {}
        for b, member in members:
            if not member.done and out[b] is None:
                by_backend.setdefault(id(member.backend), []).append((b, member))
        if not by_backend:
            break
        for group in by_backend.values():
            segments = group[0][1].segments([member for _, member in group])
            for (b, member), seg in zip(group, segments):
                try:
                    if isinstance(seg, AeroelasticError):
                        raise seg
                    member.advance(seg)
                except AeroelasticError as exc:
                    out[b] = member.failed(exc)
    for b, member in members:
        if out[b] is None:
            out[b] = member.solution()
    failed = [x for x in out if isinstance(x, AeroelasticError)]
    if failed and errors == "raise":
        raise failed[0]
    return out


class _Member:
    """The loop state of one run of :func:`simulate`: the request of its next
    segment, what a segment does to it (switches logged, chattering limits,
    restarts) and its Solution. ``shared`` (a dict) lets members on the same
    system share an exact back end."""

    def __init__(self, system, t_end, initial, *, t_start, solver=None, method=None, rtol=1e-8, atol=None,
                 max_step=None, t_eval=None, n_output=None, mode=None, max_events=100000, min_dwell=None,
                 max_rapid_events=50, limits=None, progress=None, linear_solver=None, compiled=None,
                 shared=None, record="full", members=1, confirm=False):
        t_start = finite_scalar(t_start, "t_start")
        t_end = finite_scalar(t_end, "t_end")
        if t_end <= t_start:
            raise ParameterError(f"t_end = {t_end} must be greater than t_start = {t_start}")
        limits = bound_table(limits, "limits")
        if progress is not None and not callable(progress):
            raise ParameterError(f"progress must be a callable progress(t), got {progress!r}")
        rtol, atol = tolerances(rtol, atol, n_states=system.n_states)
        if max_step is not None:
            max_step = finite_scalar(max_step, "max_step", positive=True)
        self.choice = None
        if solver is None:
            solver, self.choice = solver_choice(system, method, linear_solver, span=t_end - t_start, record=record,
                                                rtol=rtol, members=members, max_step=max_step)
        if solver not in SOLVERS:
            raise ParameterError(f"unknown solver {solver!r}: use one of {', '.join(SOLVERS)}")
        if system.is_dae != (solver == "ida"):
            raise ParameterError(f"solver {solver!r} cannot integrate {system.name!r}: "
                                 + ("it has massless coordinates (a DAE): use solver='ida'" if system.is_dae else
                                    "IDA is for systems with massless coordinates: use solver='cvode'"))
        if record not in RECORDS:
            raise ParameterError(f"record = {record!r}: use one of {', '.join(map(repr, RECORDS))}")
        requested = t_eval is not None or n_output is not None
        if record == "outputs" and not requested:
            raise ParameterError("record='outputs' keeps the requested output times: give t_eval or n_output")
        if record in ("events", "summary") and requested:
            raise ParameterError(f"record={record!r} keeps no output times: drop t_eval and n_output, or use "
                                 "record='outputs'")
        atol = rtol * 1e-3 if atol is None else atol
        if isinstance(initial, dict) or initial is None:
            y = system.initial_state(initial)
        else:
            y = as_state(system, initial).copy()
        if n_output is not None and t_eval is None:
            n_output = whole_number(n_output, "n_output", least=2)
            # the times and the states, each held twice (the segments and their concatenation)
            check_memory(2 * 8.0 * n_output * (len(system.state_names) + 1), f"n_output = {n_output}", "lower n_output")
        _check_work(system, t_end - t_start, max_step)
        if t_eval is not None:
            t_out = output_times(t_eval, t_start, t_end)
        elif n_output is not None:
            t_out = np.linspace(t_start, t_end, n_output)
        else:
            t_out = np.empty(0)
        min_dwell = 1e-9 * (t_end - t_start) if min_dwell is None else finite_scalar(min_dwell, "min_dwell",
                                                                                     positive=True)
        self.max_events = whole_number(max_events, "max_events", least=0)
        self.max_rapid_events = whole_number(max_rapid_events, "max_rapid_events")
        self.min_dwell = min_dwell

        key = system.initial_mode(t_start, y) if mode is None else system.mode_key(mode)
        events = EventLog()
        self.chatter = chatter_tolerances(system, float(np.max(rtol)))
        key, y = _resolve(system, key, violated(system, t_start, y, key), t_start, y, events, self.chatter)
        refuse_bounds_at_start(system, limits, y)
        backend_class = BACKENDS[solver]
        if method and method not in backend_class.methods:
            allowed = backend_class.methods
            raise ParameterError(f"method {method!r} is not one of solver {solver!r}: "
                                 + (f"use {', '.join(allowed)}" if allowed else "it takes no method"))
        extra = {}
        if linear_solver is not None:
            if solver != "cvode":
                raise ParameterError(f"linear_solver applies to solver='cvode' only, not {solver!r}")
            extra["linear_solver"] = linear_solver
        if compiled is not None:
            if solver not in ("cvode", "exact"):
                raise ParameterError(f"compiled applies to solver='cvode' or 'exact', not {solver!r}")
            extra["compiled"] = bool(compiled)
        if solver == "exact" and record in ("events", "summary"):
            extra["sampling"] = "motion"  # no record to read: the step samples the motion the verdict reads
        share = shared is not None and backend_class.shared
        tag = (id(system), solver, max_step, t_end - t_start, repr(sorted((limits or {}).items())), compiled,
               extra.get("sampling"))
        if share and tag in shared:
            self.backend, self.bounds = shared[tag]
        else:
            self.bounds = _Limits(system, limits)
            self.backend = backend_class(system, self.bounds, rtol=rtol, atol=atol, max_step=max_step,
                                         span=t_end - t_start, method=method, **extra)
            if share:
                shared[tag] = self.backend, self.bounds
        self.system, self.method, self.rtol, self.atol, self.progress = system, method, rtol, atol, progress
        self.t_end, self.t_out, self.key, self.events = t_end, t_out, key, events
        self.record, self.t_read, self.peak, self.span = record, 0.5 * (t_start + t_end), None, None
        self.limits, self.confirm = limits, bool(confirm)
        if solver == "exact" and record == "events":
            self.t_out = np.array([t_end])  # no samples between switches: the switching points and the end
        self.status, self.exceeded, self.names = "completed", None, {}
        y = self.backend.initial_state(t_start, y, key)
        if record == "summary":
            self.peak = np.abs(y)
        self.window = _window_states(system, self.backend, record, self.confirm)
        self.y0 = y
        self.ts, self.ys, self.nfev = [np.array([t_start])], [self._row(y)], 0
        self.t, self.y, self.rapid, self.wall = t_start, y, 0, time.perf_counter()
        # the rate limit counts switching instants, not logged switches: the switches one _resolve logs
        # at one time (a slip reversed through stick, two elements on one edge) are one instant
        self.last_switch = t_start if events else None
        self.done = False

    def _row(self, y):
        """A state as the run's record keeps it: whole, or a summary's window's states (:func:`_window_states`)."""
        return y[None, :] if self.window is None else y[None, self.window]

    def request(self):
        """The arguments of the next segment: (t0, y0, key, t_stop, t_out, switches), the last what
        is left of max_events."""
        return self.t, self.y, self.key, self.t_end, self.t_out, self.max_events - len(self.events)

    def segments(self, members):
        """The next segment of each of ``members`` (sharing this member's back end), or the error in its
        place: a summary's on the exact propagator without its first half's samples (their peaks kept)."""
        if self.record == "summary" and self.backend.name == "exact":
            return self.backend.segments([m.request() for m in members], keep_from=[m.t_read for m in members],
                                         narrow=self.window is not None)
        return self.backend.segments([m.request() for m in members])

    def _too_many(self, t):
        """The message of a run past max_events at t: the count, the rate of the last switches, what the rest
        of the run would take at it, and how to go on."""
        times = self.events.times
        last = min(1000, times.size - 1)
        span = times[-1] - times[-1 - last] if last else 0.0
        rate = last / span if span > 0.0 else np.inf
        left = self.t_end - t
        return (f"more than {self.max_events} switches by t = {t:.9g} (last: {self.events[-1].component!r}); raise "
                f"max_events (simulate's, or [simulate] max_events of a case) if they are real: the last {last} came "
                f"at {rate:.3g} a unit time, and at that rate the {left:.4g} left to t_end = {self.t_end:g} would "
                f"take {rate * left:.3g} more. A motion bouncing onto a band edge where the force jumps slides on "
                "it once its bounces fall below rtol times the half-width: the tighter rtol, the more bounces. "
                "The history up to here is the error's partial solution")

    def switched(self, t):
        """The limits on chattering after the switches of one instant at t."""
        events = self.events
        if len(events) > self.max_events:
            raise ChatteringError(self._too_many(t), t=t)
        self.rapid = self.rapid + 1 if self.last_switch is not None and t - self.last_switch < self.min_dwell else 0
        self.last_switch = t
        if self.rapid >= self.max_rapid_events:
            min_dwell = self.min_dwell
            raise ChatteringError(
                f"{events[-1].component!r} chatters: {self.rapid} successive switches less than {min_dwell:.3g} "
                f"apart by t = {t:.9g}: a switching rate above 1/min_dwell = {1.0 / min_dwell:.3g} per unit "
                f"time sustained over max_rapid_events = {self.max_rapid_events} switches. The motion is stuck "
                "on a switching surface (a zero-width band or a sticking contact): widen the band or add "
                "damping, or lower min_dwell if switching this fast is real", t=t)

    def advance(self, seg):
        """Take one segment: log the switches made on the way, then end the
        run, stop it at a bound, or make the switch at its end."""
        try:
            self._advance(seg)
        except AeroelasticError as exc:
            raise self.failed(exc)

    def alone(self):
        """This run stepped by itself, segment after segment, to its end: its Solution."""
        while not self.done:
            try:
                seg = self.segments([self])[0]
                if isinstance(seg, AeroelasticError):
                    raise seg
            except AeroelasticError as exc:
                raise self.failed(exc)
            self.advance(seg)
        return self.solution()

    def _advance(self, seg):
        system, events = self.system, self.events
        ng = system.switching.n_guards
        self.nfev += seg.nfev
        # copies of views: a back end's output may be a view of a buffer sized for many more steps
        # (scikit-sundae preallocates one per solve, 16 KB for two states), which a view keeps alive
        t_seg = seg.t[1:] if seg.t.base is None else seg.t[1:].copy()
        y_seg = seg.y[1:] if seg.y.base is None else seg.y[1:].copy()
        if self.record != "full":
            t_seg, y_seg = self._kept(seg, t_seg, y_seg)
        try:
            self._log(seg.instants)
        except ChatteringError as exc:  # the output stops where the run did
            self.ts.append(t_seg[t_seg <= exc.t])
            self.ys.append(y_seg[t_seg <= exc.t])
            raise
        if self._whole(seg, t_seg):
            self.ts, self.ys = [seg.t], [seg.y]
        else:
            self.ts.append(t_seg)
            self.ys.append(y_seg)
        t, y = float(seg.t[-1]), (seg.y[-1] if seg.end is None else seg.end).copy()
        self.t, self.y = t, y
        if seg.key is not None:
            self.key = seg.key
        if self.progress is not None:
            self.progress(t)
        if seg.slots is None or t >= self.t_end:
            self.done = True
            return
        if (seg.slots >= ng).any():
            bounds = self.bounds
            self.status, self.done = "exceeded", True
            k = (int(seg.slots[seg.slots >= ng][0]) - ng) % len(bounds.names)
            self.exceeded = {"state": bounds.names[k], "t": t, "value": float(bounds.rows[k] @ y),
                             "bound": float(bounds.bound[k]), "quantity": bounds.quantities[k],
                             "name": bounds.keys[k]}
            return
        self.key, self.y = _resolve(system, self.key, seg.slots, t, y, events, self.chatter)
        self.switched(t)

    def _whole(self, seg, t_seg):
        """Whether the run's record so far is its start alone, and ``seg`` (its arrays its own, not views) starts
        there, to the bit, and is kept whole: the record is then the segment's arrays as they are, instead of
        the start and the rest concatenated into a copy (2.3 MB a 144-state summary)."""
        return (len(self.ts) == 1 and seg.t.base is None and seg.y.base is None and len(t_seg) == len(seg.t) - 1
                and seg.t[:1].tobytes() == self.ts[0].tobytes() and seg.y[:1].tobytes() == self.ys[0].tobytes())

    def _log(self, instants):
        """Log the switches a back end resolved on its way (an :class:`~aeroelastic.solvers.instants.Instants`)
        under the limits on chattering (:meth:`switched`'s after each instant): their counts of switches and
        of successive rapid instants (each less than min_dwell after the one before) made for all instants at
        once, the switches logged whole up to the first instant past a limit, where :meth:`switched` raises
        (Fig. 2's last hundred instants come in pairs 6e-7 s apart, within its min_dwell)."""
        n = len(instants)
        if not n:
            return
        times = instants.t[instants.first]
        counts = len(self.events) + np.cumsum(instants.sizes())
        rapid_gap = np.diff(times, prepend=-np.inf if self.last_switch is None else self.last_switch) < self.min_dwell
        i = np.arange(n)
        reset = np.maximum.accumulate(np.where(rapid_gap, -1, i))  # the last instant that was not rapid
        rapid = np.where(reset >= 0, i - reset, self.rapid + i + 1)
        past = np.flatnonzero((counts > self.max_events) | (rapid >= self.max_rapid_events))
        k = int(past[0]) if len(past) else n - 1  # the last instant logged
        self._add(instants, 0, int(instants.first[k + 1]) if k + 1 < n else len(instants.t))
        if k:
            self.rapid, self.last_switch = int(rapid[k - 1]), float(times[k - 1])
        if len(past):
            self.switched(float(times[k]))  # raises: past max_events, or the max_rapid_events-th rapid instant
        else:
            self.rapid, self.last_switch = int(rapid[k]), float(times[k])

    def _add(self, instants, lo, hi):
        """Log the switches lo:hi of ``instants``, their names looked up once for each (slot, modes)."""
        if hi <= lo:
            return
        keys, n_keys = instants.keys, len(instants.keys)
        code = (instants.slot[lo:hi] * n_keys + instants.before[lo:hi]) * n_keys + instants.after[lo:hi]
        unique, which = np.unique(code, return_inverse=True)
        names = [self._names(slot, keys[b], keys[a]) for slot, b, a in
                 zip((unique // n_keys // n_keys).tolist(), (unique // n_keys % n_keys).tolist(),
                     (unique % n_keys).tolist())]
        self.events.add_many(instants.t[lo:hi], names, which)

    def _names(self, slot, before, after):
        """(component, mode before, mode after) of a switch of guard ``slot`` between modes ``before`` and
        ``after`` (keys), kept for the run's later switches."""
        logged = self.names.get((slot, before, after))
        if logged is None:
            j = self.system.guard_owner(slot)[0]
            comp = self.system.switching.components[j]
            logged = self.names[slot, before, after] = (comp.name, comp.modes[before[j]], comp.modes[after[j]])
        return logged

    def _kept(self, seg, t_seg, y_seg):
        """The samples of a segment that ``record`` keeps (see :func:`simulate`);
        a summary's peaks taken from all of them first."""
        if self.record == "outputs":
            keep = np.isin(t_seg, self.t_out)
        elif self.record == "events":
            times = list(seg.instants.t) if len(seg.instants) else []
            if seg.slots is not None and len(seg.t) > 1:
                times.append(seg.t[-1])
            keep = np.isin(t_seg, times)
        else:
            if seg.peak is not None:  # the back end's, over samples it did not keep
                np.maximum(self.peak, seg.peak, out=self.peak)
                if self.span is None:
                    self.span = seg.span.copy()
                else:  # NaN where not exact, which np.minimum and np.maximum keep
                    np.minimum(self.span[0], seg.span[0], out=self.span[0])
                    np.maximum(self.span[1], seg.span[1], out=self.span[1])
            elif len(y_seg):
                np.maximum(self.peak, np.abs(y_seg).max(axis=0), out=self.peak)
            # the second half, what the verdict reads: the times ascend, so a slice (not a copy, 0.7 MB of a
            # 48-state history's)
            first = int(np.searchsorted(t_seg, self.t_read, side="left"))
            return t_seg[first:], y_seg[first:]
        return t_seg[keep], y_seg[keep]

    def failed(self, exc):
        """``exc`` with what was computed before it kept, marked incomplete, in
        ``exc.partial`` for the caller to save."""
        self.done = True
        exc.partial = self._solution("incomplete", str(exc), None)
        return exc

    def solution(self):
        return self._solution(self.status, "", self.exceeded)

    def _solution(self, status, message, exceeded):
        ts, ys = self.ts, self.ys
        if self.record != "full" and ts[-1][-1:].tolist() != [self.t]:  # the end, which a filter may have dropped
            ts, ys = ts + [np.array([self.t])], ys + [self._row(self.y)]
        sol = _solution(self.system, ts, ys, self.events, status, message, self.backend, self.method, self.nfev,
                        self.key, self.rtol, self.atol, exceeded, time.perf_counter() - self.wall, self.window)
        if self.record != "full":
            sol.info["record"] = self.record
        if self.choice is not None:
            sol.info["solver_choice"] = self.choice
        if self.record != "summary":
            return sol
        return _summary(sol, self.peak, self.span, self.system, self.limits, self.confirm, self.t_read,
                        (self.y0, self.y))


_THEOREMS = weakref.WeakKeyDictionary()  # system -> its bounded-force theorem, for the summaries' verdicts


def _theorem(system):
    """The bounded-force theorem of ``system``, made once (a summary's verdict is settled by it)."""
    from .bounded_force import bounded_force_theorem

    if system not in _THEOREMS:
        _THEOREMS[system] = bounded_force_theorem(system)
    return _THEOREMS[system]


def _window_states(system, backend, record, confirm):
    """The states a summary's samples keep on the exact propagator, where they are all its reading reads and
    fewer than the states: its coordinates, then their rates (:func:`~aeroelastic.solvers.propagate.turning_pairs`);
    else None, the whole states. Shooting an orbit from a return (``confirm``) and, above the outer flutter speed,
    the escape test (the modal amplitude of every sample) read whole states, and so does the reading of a
    coordinate without a rate state, which the window does not hold. The window is a third (48-state
    stabilator) to a ninth (144) of the memory the whole states take, written, copied and read once each."""
    if record != "summary" or backend.name != "exact" or confirm:
        return None
    pairs = turning_pairs(system)
    if len(pairs) != len(system.coordinates) or not 0 < 2 * len(pairs) < system.n_states:
        return None
    try:
        theorem = _theorem(system)
    except AeroelasticError:  # raised again where the summary is settled, if it comes to that
        return None
    if theorem.applies and theorem.escape is not None:
        return None
    return pairs.T.ravel()


def _summary(sol, peak, span, system, limits, confirm, t_read, ends):
    """A summary Solution from one holding the start and the samples from
    ``t_read`` on (whole states, or a window's, :func:`_window_states`): its
    verdict read from those samples (the coordinates' scales their exact
    peaks, their amplitudes from their exact least and largest values
    ``span`` over those samples' time where the back end gave them) and
    settled by ``decide``, its peaks, and the whole states ``ends`` at the
    start and the end."""
    from .response import classify
    from .verdicts import decide

    # the reading's record starts at the first sample kept: a curve through the start and it, a second half
    # apart, is no motion (its overshoot read 43 % of a fast mode's amplitude into one stabilator summary)
    kept = int(np.searchsorted(sol.t, t_read, side="left"))
    settled, t_settled = sol, None  # a run stopped before t_read: read whole, as it ended
    if kept < len(sol.t) - 1:
        settled = Solution(sol.t[kept:], sol.y[kept:], sol.state_names, events=sol.events, status=sol.status,
                           message=sol.message, solver=sol.solver, info=sol.info, quantities=sol.quantities)
        t_settled = settled.t[0]
    names, quantities, coordinates, _ = _labels(system)
    index = [names.index(name) for name in coordinates]  # peak and span hold every state
    scale = dict(zip(coordinates, peak[index]))
    exact = {}
    if span is not None and t_settled is not None:
        lo, hi = span[:, index]
        exact = {name: (a, b) for name, a, b, finite in zip(coordinates, lo, hi, np.isfinite(lo) & np.isfinite(hi))
                 if finite}
    try:
        verdict = classify(settled, spectra=False, t_transient=t_settled, scale=scale, span=exact)
    except AeroelasticError as exc:  # a record the reading refuses (too short): said, not hidden
        verdict, sol.info["verdict_error"] = None, str(exc)
    if verdict is not None:
        theorem = _theorem(system)
        try:
            verdict = decide(system, sol, verdict, theorem=theorem, shoot=confirm, limits=limits)
        except AeroelasticError as exc:  # the reading stands, without its evidence, and why
            sol.info["evidence_error"] = str(exc)
    info = {**sol.info, "peaks": dict(zip(names, peak.tolist())),
            "verdict": None if verdict is None else verdict.to_dict()}
    out = Solution(sol.t[[0, -1]], np.vstack(ends), names, events=sol.events, status=sol.status,
                   message=sol.message, solver=sol.solver, wall_s=sol.wall_s, info=info, quantities=quantities)
    out.verdict = verdict
    return out


_LABELS = weakref.WeakKeyDictionary()  # system -> what each of its Solutions carries of it, made once


def _labels(system):
    """The state names, their quantities, the coordinates and the bands of ``system`` (a compiled system
    does not change), made once instead of for each Solution (a quantity a state: 48 calls a stabilator
    history)."""
    labels = _LABELS.get(system)
    if labels is None:
        labels = _LABELS[system] = (system.state_names, [system.quantity(i) for i in range(system.n_states)],
                                    system.coordinates, system.bands())
    return labels


def _solution(system, ts, ys, events, status, message, backend, method, nfev, key, rtol, atol, exceeded, wall,
              states=None):
    names, quantities, coordinates, bands = _labels(system)
    if states is not None:  # the rows hold these states alone (a summary's window)
        names, quantities = [names[i] for i in states], [quantities[i] for i in states]
    info = {"speed": system.condition.speed, "density": system.condition.density, "nfev": int(nfev),
            "final_mode": system.mode_names(key), "rtol": rtol, "atol": float(np.max(atol)),
            "units": system.units, "coordinates": list(coordinates), "bands": dict(bands),
            "title": system.name, "exceeded": exceeded}
    joined = (ts[0], ys[0]) if len(ts) == 1 else (np.concatenate(ts), np.vstack(ys))  # a run's one segment, whole
    return Solution(*joined, names, events=events, status=status,
                    message=message, solver=backend.name + (f"/{getattr(backend, 'method', method)}" if method else ""),
                    wall_s=wall, info=info, quantities=quantities)
