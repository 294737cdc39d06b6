"""SUNDIALS IDA through scikit-sundae, for systems with massless coordinates."""

import numpy as np

from .sundials import SundialsBackend, sundials_events


class IdaBackend(SundialsBackend):
    """SUNDIALS IDA through scikit-sundae, for the descriptor form
    E y' = A y + c + B (p - f_nl) of systems with massless (damped) coordinates.

    The rates of massless coordinates are algebraic: at the start of every
    segment they are solved from their force balance
    (:meth:`CompiledEquations.consistent`) and IDA computes the consistent y'.
    """

    name = "ida"

    def __init__(self, system, limits, *, rtol, atol, max_step, span, method=None, max_num_steps=100000):
        import sksundae

        super().__init__(system, limits, max_num_steps)
        mode, watch = self._mode, self._watch
        n = system.n_coordinates

        def residual(t, y, yp, res):
            watch.seen(t)
            res[:] = mode.E @ yp - mode.A @ y - mode.c
            forces = system.applied_forces(t, y)
            if forces is not None:
                res[n:2 * n] -= forces

        def jac(t, y, yp, res, cj, JJ):
            J = cj * mode.E - mode.A
            stiff = system.nonlinear_stiffness(t, y)
            if stiff is not None:
                J[n:2 * n, :n] += stiff[0]
                J[n:2 * n, n:2 * n] += stiff[1]
            JJ[:, :] = J

        # IDA's own "y0" correction fails in scikit-sundae 1.2 even on linear problems: the algebraic
        # rates are made consistent here and IDA only computes y' ("yp0"). A massless coordinate's
        # rate is fixed by its own force balance, the row of the same index.
        options = dict(rtol=rtol, atol=atol, jacfn=jac, max_num_steps=max_num_steps, calc_initcond="yp0",
                       algebraic_idx=list(n + system.massless))
        if max_step:
            options["max_step"] = max_step
        options.update(sundials_events(system, mode, limits, with_rates=True, shift=self._start.shift))
        self._events = options.get("eventsfn")
        self._solver = sksundae.ida.IDA(residual, **options)
        self._system = system

    def initial_state(self, t0, y0, key):
        return self._system.consistent(t0, y0, key)

    def _solve(self, tspan, y0):
        return self._solver.solve(tspan, self._system.consistent(tspan[0], y0, self._mode.key),
                                  np.zeros(y0.size))
