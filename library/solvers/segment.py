"""The interface between the simulation loop and a back end: one segment.

A back end is a class with a ``name``, the ``methods`` it offers (first the
default) and::

    Backend(system, limits, *, rtol, atol, max_step, span, method=None)
    backend.segment(t0, y0, key, t_stop, t_out, switches) -> Segment
    backend.segments([(t0, y0, key, t_stop, t_out, switches), ...]) -> [Segment or error, ...]
    backend.initial_state(t0, y0, key) -> y0

``system`` is the :class:`~aeroelastic.model.equations.CompiledEquations`;
``limits`` the stop conditions the loop appends to the guards (an object with
``n``, the number of its event functions, and ``values(y)``, positive while
they hold); ``span`` the length of the run (time unit); options a back end
has no use for it ignores (the exact propagator has no tolerances).

``segment`` integrates from the state ``y0`` at ``t0`` in the fixed mode
``key`` (a mode tuple, :meth:`CompiledEquations.mode_key`) until ``t_stop``
or the first event function of :func:`~aeroelastic.solvers.guards.switching_functions`
(the mode's guards, then the limits) falls through zero, whichever comes first.
It returns the :class:`Segment` from ``t0`` (first row ``y0``) to its end:
at the output times ``t_out`` inside the segment (the integrator's own steps
when ``t_out`` is empty), and at its last time, the switch or ``t_stop``.
A back end that makes switches itself on the way (``instants``) stops, where
it is, once it has made more than ``switches`` of them (the loop's limit on
switches, ``max_events``, left for this segment; None: no limit), so that the
limit holds inside a segment too. A root at the start of the segment that is no switch is the back end's to
skip (:class:`~aeroelastic.solvers.guards.StartRoots`). Everything else,
the transitions, restarts, chattering limits and the output, is the loop's
(:func:`aeroelastic.transient.simulation.simulate`). ``initial_state`` gives the state
the run starts from (consistent algebraic rates for a DAE).
"""

from ..errors import AeroelasticError


class Segment:
    """Output of one integration segment.

    Attributes
    ----------
    t : (m,) array
        Times (time unit), ``t[0]`` the segment's start, ``t[-1]`` its end.
    y : (m, n_states) array
        States at ``t`` (or some of them: see ``end``).
    slots : int array or None
        The event slots that fell through zero at ``t[-1]`` (guards first,
        then the limits' functions), or None when the segment reached ``t_stop``.
    nfev : int
        Right-hand-side evaluations spent.
    instants : Instants or ()
        Switches the back end made itself on the way (the exact propagator's
        tabulated transitions, :class:`~aeroelastic.solvers.instants.Instants`):
        per switching instant a list of ``(t, slot, key_before, key_after)`` in
        the order applied, for the loop to log and to count against its
        chattering limits; empty for the integrators.
    key : tuple or None
        The mode at the end when the back end switched (else None: ``key``).
    peak : (n_states,) array or None
        The largest magnitude of each state over the segment's samples, when
        the back end kept only the later ones (the exact propagator's
        ``keep_from``); else None.
    span : (2, n_states) array or None
        With ``peak``: each state's least and largest value over the kept
        samples' time, NaN where not exact; else None.
    end : (n_states,) array or None
        The state at ``t[-1]`` when ``y`` holds only some states (a summary's
        window on the exact propagator: its coordinates and their rates);
        else None, and it is ``y[-1]``.
    """

    def __init__(self, t, y, slots=None, nfev=0, instants=(), key=None, peak=None, span=None, end=None):
        self.t, self.y, self.slots, self.nfev = t, y, slots, nfev
        self.instants, self.key, self.peak, self.span, self.end = instants, key, peak, span, end


class Backend:
    """Base of the back ends: the defaults of the interface above.

    ``shared``: True when one instance may serve many runs of the same system
    at once (:func:`aeroelastic.transient.simulation.simulate_batch`), each request of
    :meth:`segments` being independent of the others; the integrators keep
    per-run state between segments and are not."""

    name = ""
    methods = ()
    shared = False

    def segment(self, t0, y0, key, t_stop, t_out, switches=None):
        raise NotImplementedError

    def segments(self, requests):
        """One :class:`Segment` per request ``(t0, y0, key, t_stop, t_out, switches)``,
        or the :class:`~aeroelastic.errors.AeroelasticError` that request
        raised; a back end that can step many at once overrides this."""
        out = []
        for request in requests:
            try:
                out.append(self.segment(*request))
            except AeroelasticError as exc:
                out.append(exc)
        return out

    def initial_state(self, t0, y0, key):
        return y0


class CurrentMode:
    """The mode a back end's callbacks read: integrators fix their callbacks
    at construction, the mode changes from segment to segment. ``guards`` is
    the mode's guard matrix (:meth:`CompiledEquations.guard_matrix`) or None."""

    def __init__(self, system):
        self.system, self.key = system, None

    def set(self, key):
        if key == self.key:
            return
        self.key = key
        if self.system.is_dae:
            self.E, self.A, self.c = self.system.descriptor(key)
        else:
            m = self.system._mode_matrices(key)
            self.A, self.c = m.A, m.c
        self.guards = self.system.guard_matrix(key)

