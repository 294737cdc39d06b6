"""The compiled equations: first-order equations y' = f(t, y, mode).

The bottom of the solver layer: it knows the modes, guards and matrices of a
compiled system and nothing of the integrators (:mod:`aeroelastic.solvers`
read it, :mod:`aeroelastic.transient.simulation` drives them, and
:class:`~aeroelastic.model.system.CompiledSystem` adds ``simulate`` on top).

The state is ``y = [q, v, z]``: the independent coordinates, their rates and
the components' internal states. Within a mode and at a flight condition the
linear part is exact matrices,

    y' = A_mode y + c_mode + P_mode u(t) + B (p(t) - f_nl(t, q, v)),

with ``B = [0; M^-1; 0]`` and ``u = [x, x', x'']`` of the prescribed motions.
A, c and P are built once per mode and cached; the inertia matrix is
factorized once per flight condition.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .compiler import assemble, check_inertia, collect_switching, scatter
from ..errors import ModelError, ParameterError
from ..units import parse_value
from ..validation import checked


#: initial states of the aerodynamic lags (see CompiledEquations.initial_state)
WAKES = ("impulsive", "developed")


class CompiledEquations:
    """The equations of a system graph compiled at a flight condition.

    The user's object is the subclass :class:`~aeroelastic.model.system.CompiledSystem`
    (from :meth:`SystemGraph.compile`); :meth:`at` re-evaluates the same
    structure at another flight condition without recompiling.

    Attributes
    ----------
    name : str
    state_names : list of str
        ``[coordinates..., "<coordinate>_dot"..., internal states...]``.
    coordinates : list of str
        Names of the independent coordinates.
    condition : FlightCondition
    """

    def __init__(self, name, components, coords, lay, switching, condition, units=None):
        self.name = name
        self.units = units
        self.components = components
        self._coords = coords
        self._layout = lay
        self.switching = switching
        self.condition = condition
        laws = [(c, c.nonlinear_force_at(condition)) for c in components]
        self._nonlinear = [(c, lay.ports[c.name], law) for c, law in laws if law is not None]
        self._loads = [(c, lay.ports[c.name]) for c in components if c.has_load]
        self._drivers = coords.drivers
        self._assembled = assemble(components, lay, condition)
        self.massless = check_inertia(self._assembled, coords)
        self._factorize()
        self._cache = {}
        self._descriptors = {}
        self._time_scales = {}
        self._guard_matrices = {}
        self._still_air = [None]  # this structure without air, shared with the systems at() makes (still_air)
        self._free_guards = {}  # guard_matrix of the modes that hold no constraint, shared likewise

    # -- structure ----------------------------------------------------------
    @property
    def state_names(self):
        return list(self._layout.state_names)

    @property
    def coordinates(self):
        return list(self._coords.names)

    @property
    def n_coordinates(self):
        return self._layout.n

    @property
    def n_states(self):
        return 2 * self._layout.n + self._layout.nz

    @property
    def matrices(self):
        """The assembled second-order matrices (M, C, K, ...) at this condition."""
        return self._assembled

    @property
    def has_forcing(self):
        """True when y' has terms beyond A y + c: loads, nonlinear forces or
        prescribed motions."""
        return bool(self._loads or self._nonlinear or self._drivers)

    def port_indices(self, component):
        """Indices of a component's scalar ports in the extended coordinates
        ``[q, 0, q_prescribed]`` (a grounded port points at the 0 slot, ``n``)."""
        try:
            return self._layout.ports[component]
        except KeyError:
            raise ModelError(f"no component {component!r} in {self.name!r}") from None

    @property
    def n_extended(self):
        return self._layout.n_extended

    def quantity(self, state):
        """Quantity ("displacement", "rotation", ...) of a state by index: an internal state
        carrying a free coordinate's units (a lag state, that coordinate filtered) has its quantity."""
        n = self._layout.n
        if state < 2 * n:
            return self._coords.quantities[state % n]
        carried = self._layout.state_ports[state - 2 * n]
        return self._coords.quantities[carried] if 0 <= carried < n else "generalized"

    @checked
    def at(self, *, speed=None, density=None):
        """The same system at another flight condition (structure is reused)."""
        cond = self.condition.replace(speed=speed, density=density)
        other = type(self)(self.name, self.components, self._coords, self._layout, self.switching, cond,
                           self.units)
        # the same structure: the same equations without air, and the same guards where no reaction enters them
        other._still_air, other._free_guards = self._still_air, self._free_guards
        return other

    def still_air(self):
        """This system at zero speed and density: the structure's own equations (in vacuo), made once and
        shared by every system :meth:`at` makes from this one (a flight condition is a speed and a density
        alone, so theirs is this one), so that what is read of the structure alone (its natural
        frequencies) is not made again for each new speed."""
        if self._still_air[0] is None:
            self._still_air[0] = self.at(speed=0.0, density=0.0)
        return self._still_air[0]

    def replaced(self, component):
        """The same system with the component of ``component``'s name replaced by it (same ports and
        modes, another parameter value): an FMU export's parameter sensitivities."""
        if component.name not in self._layout.ports:
            raise ModelError(f"no component {component.name!r} in {self.name!r}")
        components = [component if c.name == component.name else c for c in self.components]
        return type(self)(self.name, components, self._coords, self._layout, collect_switching(components),
                          self.condition, self.units)

    @property
    def is_dae(self):
        """True when some coordinate has no inertia: the compiled form is the
        DAE ``E y' = A y + c`` (see :meth:`descriptor`), solved by IDA."""
        return bool(self.massless.size)

    def _factorize(self):
        if self.is_dae:
            self._lu = None
            return
        M = self._assembled.M
        cond = np.linalg.cond(M)
        if not np.isfinite(cond) or cond > 1e14:
            raise ModelError(f"the inertia matrix of {self.name!r} is singular (condition number "
                             f"{cond:.3g}) at {self.condition}: check masses and apparent-mass terms")
        self._lu = scipy.linalg.lu_factor(M)

    def solve_inertia(self, rhs):
        """M^-1 rhs, with the factorization made at compile time."""
        if self._lu is None:
            names = ", ".join(self._coords.names[i] for i in self.massless)
            raise ModelError(f"{self.name!r} is a DAE (no inertia on {names}): it has no explicit first-order "
                             "form; simulate with solver='ida' and use descriptor() or eigenvalues()")
        return scipy.linalg.lu_solve(self._lu, rhs)

    def descriptor(self, mode=None):
        """(E, A, c) of the descriptor form E y' = A y + c in a mode (cached),
        with no inversion of the inertia matrix: E = diag(I, M, I)."""
        key = mode if isinstance(mode, tuple) else self.mode_key(mode)
        hit = self._descriptors.get(key)
        if hit is None:
            hit = self._descriptors[key] = self._descriptor(key)
        return hit

    def _descriptor(self, key):
        forces, forces0, _, G, _ = self._force_rows(key)
        if G is not None:
            raise ModelError("sticking (constrained) modes are not supported in the descriptor form")
        if self._drivers:
            raise ModelError("prescribed motion is not supported in the descriptor form")
        n = self._layout.n
        E = np.eye(forces.shape[1])
        E[n:2 * n, n:2 * n] = self._assembled.M
        return E, self._first_order(forces), self._constant(forces0)

    def consistent(self, t, y, mode=None):
        """y with the massless coordinates' rates (algebraic in the descriptor
        form E y' = A y + c) solved from their force balance, the row of the
        same index (Newton steps, exact in one for forces linear in the rates)."""
        _, A, c = self.descriptor(mode)
        n = self._layout.n
        alg = n + self.massless
        y = y.copy()
        for _ in range(20):
            r = A[alg] @ y + c[alg]
            forces = self.applied_forces(t, y)
            J = A[np.ix_(alg, alg)].copy()
            if forces is not None:
                r += forces[alg - n]
                J -= self.nonlinear_stiffness(t, y)[1][np.ix_(alg - n, alg - n)]
            step = np.linalg.solve(J, -r)
            y[alg] += step
            if np.abs(step).max() <= 1e-14 * (1.0 + np.abs(y[alg]).max()):
                break
        return y

    def descriptor_rates(self, t, y, mode=None):
        """y' of a consistent state of E y' = A y + c (+ forces): E is singular
        in the massless coordinates' rows and columns, where least squares gives
        their rates no derivative of their own; every other rate is exact."""
        E, A, c = self.descriptor(mode)
        r = A @ y + c
        forces = self.applied_forces(t, y)
        if forces is not None:
            n = self._layout.n
            r[n:2 * n] += forces
        return np.linalg.lstsq(E, r, rcond=None)[0]

    # -- names ----------------------------------------------------------------
    def state_index(self, name):
        """Index of a state given by full name, port alias or unique suffix.

        ``"body.x"``, ``"stop.flange_b"`` (an alias of the coordinate it is
        connected to), ``"x"`` (unique suffix) and ``"x_dot"`` all work.
        """
        names = self._layout.state_names
        if name in names:
            return names.index(name)
        base, rate = (name[:-4], True) if name.endswith("_dot") else (name, False)
        n = self._layout.n
        if base in self._coords.aliases:
            k = self._coords.aliases[base]
            if k < 0:
                raise ModelError(f"{name!r} is grounded and has no state")
            return k + n * rate
        matches = [i for i, s in enumerate(names) if s.endswith("." + name)]
        structural = [i for i in matches if i < 2 * n]  # a coordinate's short name wins over lag states
        if len(structural) == 1:
            return structural[0]
        if len(matches) == 1:
            return matches[0]
        if len(matches) > 1:
            raise ModelError(f"state name {name!r} is ambiguous: it matches "
                             f"{', '.join(names[i] for i in matches)}; give the full name")
        raise ModelError(f"unknown coordinate or state {name!r}; known states: {', '.join(names)}")

    @checked
    def initial_state(self, initial=None, t=0.0):
        """State vector from ``{name: value}``; values may carry ``deg``.

        The key ``"wake"`` (``[initial] wake`` in a case file) sets the internal
        (aerodynamic lag) states that are not named: ``"impulsive"``, the
        default, leaves them at zero, which for Roger's and R.T. Jones's lag
        states means no wake yet: the motion starts impulsively from rest, and a
        step in pitch builds the circulatory lift up as Wagner's function, from
        half its steady value. ``"developed"`` puts them where a wake developed
        at the initial displacement holds them (:meth:`developed_wake`): the
        section was held there long enough for the steady loads to build up,
        and is released at ``t``.
        """
        initial = dict(initial or {})
        wake = initial.pop("wake", "impulsive")
        if wake not in WAKES:
            raise ParameterError(f"wake = {wake!r}: use 'impulsive' or 'developed'")
        y = np.zeros(self.n_states)
        named = []
        for name, value in initial.items():
            i = self.state_index(name)
            y[i] = parse_value(value, quantity=self.quantity(i), what=f"initial value of {name!r}")
            named.append(i)
        if wake == "developed":
            n = self._layout.n
            z = self.developed_wake(y, t)
            keep = [i - 2 * n for i in named if i >= 2 * n]
            z[keep] = y[2 * n:][keep]
            y[2 * n:] = z
        return y

    def developed_wake(self, y, t=0.0):
        """Internal states at rest for the coordinates of ``y`` (and the prescribed
        positions at ``t``) held still: z' = 0 with every rate zero, i.e. for a
        Roger lag z_m = x b / (V beta_m). Then the aerodynamic loads are the steady
        ones, q Q(0) x. At zero airspeed the lag states carry no load and stay 0."""
        n = self._layout.n
        z = np.zeros(self.n_states - 2 * n)
        if not z.size:
            return z
        m = self._mode_matrices(self.initial_mode(t, y))
        Azz = m.A[2 * n:, 2 * n:]
        rhs = m.A[2 * n:, :n] @ y[:n]
        if self._drivers:
            rhs = rhs + m.P[2 * n:, :len(self._drivers)] @ self._prescribed(t)[:, 0]
        if self.condition.speed == 0.0 and not Azz.any():
            return z
        try:
            return -np.linalg.solve(Azz, rhs)
        except np.linalg.LinAlgError:
            raise ParameterError(f"{self.name!r}: its internal states have no rest state (their equations "
                                 "are singular), so no developed wake: use wake = 'impulsive'") from None

    # -- modes ----------------------------------------------------------------
    def _prescribed(self, t):
        """(n_prescribed, 3) array of x, x', x'' of the prescribed motions."""
        return np.array([d.motion(t) for d in self._drivers]).reshape(-1, 3)

    def _extended(self, t, y):
        """Coordinates and rates on ``[q, 0, q_prescribed]``, the index space of
        the components' port maps."""
        n = self._layout.n
        u = self._prescribed(t)
        return (np.concatenate((y[:n], [0.0], u[:, 0])), np.concatenate((y[n:2 * n], [0.0], u[:, 1])))

    def _local(self, comp_index, t, y):
        idx = self._layout.ports[self.switching.components[comp_index].name]
        q, v = self._extended(t, y)
        return q[idx], v[idx]

    def mode_key(self, mode=None):
        """Mode tuple from None (reference modes), a dict of names, or a tuple."""
        comps = self.switching.components
        if mode is None:
            return tuple(c.modes.index(c.reference_mode) for c in comps)
        if isinstance(mode, dict):
            key = []
            unknown = set(mode) - {c.name for c in comps}
            if unknown:
                raise ModelError(f"mode given for unknown switching component(s) {sorted(unknown)}; "
                                 f"switching components: {[c.name for c in comps]}")
            for c in comps:
                m = mode.get(c.name, c.reference_mode)
                if m not in c.modes:
                    raise ModelError(f"unknown mode {m!r} of {c.name!r}; its modes: {', '.join(c.modes)}")
                key.append(c.modes.index(m))
            return tuple(key)
        key = tuple(int(m) for m in mode)
        if len(key) != len(comps):
            raise ModelError(f"mode tuple has {len(key)} entries for {len(comps)} switching components")
        return key

    def mode_names(self, key):
        return {c.name: c.modes[m] for c, m in zip(self.switching.components, key)}

    def initial_mode(self, t, y):
        return tuple(c.initial_mode(*self._local(j, t, y)) for j, c in enumerate(self.switching.components))

    def guard_values(self, t, y, key, out=None):
        """All guards in mode ``key``; each is positive while its mode holds.

        A component that holds a constraint in this mode (a sticking friction
        element) gets its reaction force as ``reaction=``.
        """
        out = np.empty(self.switching.n_guards) if out is None else out
        q, v = self._extended(t, y)
        held = None if self.is_dae else self._mode_matrices(key).constraint
        reactions = held.reactions(self, t, y) if held is not None else None
        for j, (c, sl, m) in enumerate(zip(self.switching.components, self.switching.guard_slices, key)):
            idx = self._layout.ports[c.name]
            if held is not None and j in held.rows:
                out[sl] = c.guards(q[idx], v[idx], m, reaction=reactions[held.rows[j]])
            else:
                out[sl] = c.guards(q[idx], v[idx], m)
        return out

    def guard_matrix(self, mode=None):
        """(G, g0) with the guards of a mode ``G @ y + g0`` (cached), or None
        when they are not affine in the state alone: a switching component
        without ``affine_guards``, prescribed motion, or loads and nonlinear
        forces (which a sticking element's reaction takes up).

        The columns are the guards' changes for unit states, exact for affine
        guards up to the rounding of one subtraction. A mode that holds no
        constraint has guards of the states alone, the same at every flight
        condition: they are shared with the systems :meth:`at` makes from this
        one. A held one's take its reaction forces, which the condition's air
        loads enter: they are this system's own.
        """
        key = mode if isinstance(mode, tuple) else self.mode_key(mode)
        held = None if self.is_dae else self._mode_matrices(key).constraint
        kept = self._guard_matrices if held is not None else self._free_guards
        if key not in kept:
            comps = self.switching.components
            if not comps or self.has_forcing or not all(c.affine_guards for c in comps):
                kept[key] = None
            else:
                y = np.zeros(self.n_states)
                g0 = self.guard_values(0.0, y, key)
                G = np.empty((g0.size, y.size))
                for i in range(y.size):
                    y[i] = 1.0
                    G[:, i] = self.guard_values(0.0, y, key) - g0
                    y[i] = 0.0
                G.setflags(write=False)
                g0.setflags(write=False)
                kept[key] = (G, g0)
        return kept[key]

    def settle(self, t, y, key):
        """State on entering mode ``key``: velocities projected onto its
        constraints, so a sticking element starts with exactly zero slip."""
        held = None if self.is_dae else self._mode_matrices(key).constraint
        if held is None:
            return y
        n = self._layout.n
        y = y.copy()
        y[n:2 * n] -= held.velocity_correction @ y[n:2 * n]
        return y

    def guard_owner(self, slot):
        """(component index, local guard index) of a global guard slot."""
        for j, sl in enumerate(self.switching.guard_slices):
            if sl.start <= slot < sl.stop:
                return j, slot - sl.start
        raise IndexError(slot)

    def transition(self, key, slot, t, y):
        """Mode tuple after guard ``slot`` fell through zero, and the component index."""
        j, local = self.guard_owner(slot)
        c = self.switching.components[j]
        new = list(key)
        new[j] = c.transition(key[j], local, *self._local(j, t, y))
        return tuple(new), j

    # -- equations ---------------------------------------------------------------
    def state_matrix(self, mode=None):
        """(A, c) of the first-order form in a mode (cached)."""
        m = self._mode_matrices(mode)
        return m.A, m.c

    def _time_scale(self, mode=None):
        """A time (time unit) no longer than the fastest time scale of a mode,
        and at most 1 (cached): one over the largest row sum of abs(A) of the
        first-order form (a bound on its fastest rate), or for a DAE one over
        the largest finite generalized eigenvalue of the descriptor form."""
        key = mode if isinstance(mode, tuple) else self.mode_key(mode)
        hit = self._time_scales.get(key)
        if hit is None:
            if self.is_dae:
                E, A, _ = self.descriptor(key)
                w = scipy.linalg.eigvals(A, E)
                fastest = np.abs(w[np.isfinite(w)]).max(initial=0.0)
            else:
                fastest = np.abs(self.state_matrix(key)[0]).sum(axis=1).max()
            hit = self._time_scales[key] = 1.0 / max(1.0, fastest)
        return hit

    def _mode_parts(self, key):
        """K, C, f0 and constraint rows G of the switching elements in mode
        ``key``, on the extended coordinates; ``rows`` maps a component index to
        its slice of G."""
        lay = self._layout
        N = lay.n_extended
        K, C, f0 = np.zeros((N, N)), np.zeros((N, N)), np.zeros(N)
        G, rows = [], {}
        for j, comp in enumerate(self.switching.components):
            contrib = comp.mode_contribution(key[j], self.condition)
            if contrib is None:
                continue
            idx = lay.ports[comp.name]
            for mat, local in ((K, contrib.K), (C, contrib.C), (f0, contrib.f0)):
                if local is not None:
                    scatter(mat, idx, np.asarray(local, dtype=float))
            if contrib.G is not None:
                local = np.atleast_2d(np.asarray(contrib.G, dtype=float))
                block = np.zeros((local.shape[0], N))
                np.add.at(block, (slice(None), idx), local)
                start = sum(g.shape[0] for g in G)
                rows[j] = slice(start, start + local.shape[0])
                G.append(block)
        return K, C, f0, (np.vstack(G) if G else None), rows

    def second_order(self, mode=None):
        """(M, C, K) on the free coordinates in a mode (default: the reference
        modes, in which switching elements act as their linear counterparts)."""
        key = mode if isinstance(mode, tuple) else self.mode_key(mode)
        K, C, *_ = self._mode_parts(key)
        n, a = self._layout.n, self._assembled
        return a.M.copy(), a.C + C[:n, :n], a.K + K[:n, :n]

    def _force_rows(self, key):
        """The generalized forces of mode ``key`` as rows: F = forces @ y + forces0
        + forces_u @ u(t), with G and rows the constraints of :meth:`_mode_parts`."""
        a, lay = self._assembled, self._layout
        n, nz, N = lay.n, lay.nz, lay.n_extended
        K, C, f0, G, rows = self._mode_parts(key)
        free, driven = slice(0, n), slice(n + 1, N)
        forces = np.zeros((n, 2 * n + nz))
        forces[:, :n] = -(a.K + K[free, free])
        forces[:, n:2 * n] = -(a.C + C[free, free])
        if nz:
            forces[:, 2 * n:] = -a.Fz
        forces_u = -np.hstack((a.Kp + K[free, driven], a.Cp + C[free, driven], a.Mp))
        return forces, -(a.f0 + f0[free]), forces_u, G, rows

    def _first_order(self, acc):
        """The state matrix with ``acc`` as its acceleration rows (q' = v, z' from the blocks)."""
        a, n, nz = self._assembled, self._layout.n, self._layout.nz
        A = np.zeros((2 * n + nz, 2 * n + nz))
        A[:n, n:2 * n] = np.eye(n)
        A[n:2 * n] = acc
        if nz:
            A[2 * n:, :n], A[2 * n:, n:2 * n], A[2 * n:, 2 * n:] = a.Zq, a.Zv, a.Zz
        return A

    def _constant(self, acc0):
        n = self._layout.n
        c = np.zeros(2 * n + self._layout.nz)
        c[n:2 * n] = acc0
        return c

    def _mode_matrices(self, mode=None):
        """:class:`ModeMatrices` of a mode (cached)."""
        key = mode if isinstance(mode, tuple) else self.mode_key(mode)
        hit = self._cache.get(key)
        if hit is not None:
            return hit
        a, lay = self._assembled, self._layout
        n, npres = lay.n, lay.n_prescribed
        forces, forces0, forces_u, G, rows = self._force_rows(key)
        # unconstrained accelerations M^-1 F
        acc, acc0 = self.solve_inertia(forces), self.solve_inertia(forces0)
        acc_u = self.solve_inertia(forces_u) if npres else np.zeros((n, 0))
        constraint = None
        if G is not None:
            constraint = Constraint.build(self, G, rows, acc, acc0, acc_u)
            acc, acc0, acc_u = (constraint.project @ m for m in (acc, acc0, acc_u))
        P = np.zeros((2 * n + lay.nz, 3 * npres))
        if npres:
            P[n:2 * n] = acc_u
            P[2 * n:, :2 * npres] = np.hstack((a.Zqp, a.Zvp))
        self._cache[key] = ModeMatrices(self._first_order(acc), self._constant(acc0), P, constraint)
        return self._cache[key]

    def applied_forces(self, t, y):
        """p(t) - f_nl(t, q, v) on the free coordinates, (n,), or None when there is none."""
        if not self._loads and not self._nonlinear:
            return None
        total = np.zeros(self._layout.n_extended)
        q, v = self._extended(t, y)
        for comp, idx in self._loads:
            np.add.at(total, idx, comp.load(t))
        for comp, idx, nl in self._nonlinear:
            np.add.at(total, idx, -np.asarray(nl.force(t, q[idx], v[idx]), dtype=float))
        return total[:self._layout.n]

    def nonlinear_stiffness(self, t, y):
        """(df/dq, df/dv) of the nonlinear forces on the free coordinates, or None."""
        if not self._nonlinear:
            return None
        n, N = self._layout.n, self._layout.n_extended
        dq, dv = np.zeros((N, N)), np.zeros((N, N))
        q, v = self._extended(t, y)
        for comp, idx, nl in self._nonlinear:
            jq, jv = nl.jacobian(t, q[idx], v[idx])
            dq[np.ix_(idx, idx)] += jq
            dv[np.ix_(idx, idx)] += jv
        return dq[:n, :n], dv[:n, :n]

    def _forcing(self, t, y):
        """Unconstrained M^-1 (p(t) - f_nl) as a (n,) array, or None when there is none."""
        forces = self.applied_forces(t, y)
        return None if forces is None else self.solve_inertia(forces)

    def rhs(self, t, y, mode=None):
        """y' at time t, state y, in a mode (default: the mode the state is in,
        as at the start of a simulation)."""
        m = self._mode_matrices(self.initial_mode(t, y) if mode is None else mode)
        yp = m.A @ y + m.c
        if self._drivers:
            yp += m.P @ self._prescribed(t).T.ravel()
        extra = self._forcing(t, y)
        if extra is not None:
            n = self._layout.n
            yp[n:2 * n] += extra if m.constraint is None else m.constraint.project @ extra
        return yp

    def jacobian(self, t, y, mode=None):
        """Exact df/dy: the mode's matrix plus the nonlinear forces' Jacobians
        (default mode: the one the state is in)."""
        m = self._mode_matrices(self.initial_mode(t, y) if mode is None else mode)
        if not self._nonlinear:
            return m.A
        n = self._layout.n
        J = m.A.copy()
        dq, dv = self.nonlinear_stiffness(t, y)
        proj = np.eye(n) if m.constraint is None else m.constraint.project
        J[n:2 * n, :n] -= proj @ self.solve_inertia(dq)
        J[n:2 * n, n:2 * n] -= proj @ self.solve_inertia(dv)
        return J

    @checked
    def linearize(self, mode=None, *, state=None, t=0.0):
        """State matrix A of the linearization in a mode (about ``state`` for
        nonlinear forces; exact for stepwise-linear models). The default mode
        is the one ``state`` is in, or without a state each switching
        component's ``reference_mode`` (a freeplay spring engaged: the linear
        flutter model)."""
        if mode is None and state is not None:
            mode = self.initial_mode(t, np.asarray(state, dtype=float))
        if state is None:
            if not self._nonlinear:
                return self.state_matrix(mode)[0].copy()
            # about the rest, in the reference modes as without nonlinear laws (not the mode the rest is in:
            # inside a freeplay band, which would be the free coordinate's flutter)
            state, mode = np.zeros(self.n_states), self.mode_key(mode)
        return self.jacobian(t, np.asarray(state, dtype=float), mode).copy()

    @checked
    def eigenvalues(self, mode=None, *, vectors=False):
        """Eigenvalues (1/time) of :meth:`linearize`, sorted by imaginary part
        (for a DAE the finite generalized eigenvalues of :meth:`descriptor`)."""
        if self.is_dae:
            E, A, _ = self.descriptor(mode)
            w, V = scipy.linalg.eig(A, E)
            finite = np.isfinite(w)
            w, V = w[finite], V[:, finite]
            order = np.argsort(w.imag, kind="stable")
            return (w[order], V[:, order]) if vectors else w[order]
        A = self.linearize(mode)
        if vectors:
            w, V = np.linalg.eig(A)
            order = np.argsort(w.imag, kind="stable")
            return w[order], V[:, order]
        w = np.linalg.eigvals(A)
        return w[np.argsort(w.imag, kind="stable")]

    def bands(self):
        """Dead bands in coordinate terms: ``state name -> (lower, upper)`` for
        every switching element with ``edges`` between a coordinate and ground,
        and ``"b - a" -> (lower, upper)`` of the relative coordinate q_b - q_a
        for one between two coordinates (a gap between two bodies)."""
        n, out = self._layout.n, {}
        for comp in self.switching.components:
            edges = getattr(comp, "edges", None)
            idx = self._layout.ports[comp.name]
            if edges is None or len(idx) != 2:
                continue
            a, b = idx
            if a == n and b < n:  # s = q_b
                out[self._coords.names[b]] = tuple(edges)
            elif b == n and a < n:  # s = -q_a
                out[self._coords.names[a]] = (-edges[1], -edges[0])
            elif a < n and b < n:
                out[f"{self._coords.names[b]} - {self._coords.names[a]}"] = tuple(edges)
        return out

    def energy(self, y, mode=None):
        """Structural energy 1/2 v'Mv + 1/2 q'Kq plus the switching elements'
        potential, for conservation checks of models without aerodynamics."""
        n = self._layout.n
        a = self._assembled
        q, v = y[:n], y[n:2 * n]
        e = 0.5 * v @ a.M @ v + 0.5 * q @ a.K @ q
        key = self.initial_mode(0.0, y) if mode is None else mode
        for j, c in enumerate(self.switching.components):
            e += c.potential_energy(self._local(j, 0.0, y)[0], key[j])
        return e

    def __repr__(self):
        return (f"{type(self).__name__}({self.name!r}, {self.n_coordinates} coordinates, {self.n_states} states, "
                f"{len(self.switching.components)} switching components, {self.condition})")


@dataclass
class ModeMatrices:
    """First-order matrices of one mode: y' = A y + c + P u(t) (+ forcing)."""

    A: np.ndarray
    c: np.ndarray
    P: np.ndarray
    constraint: "Constraint | None" = None


@dataclass
class Constraint:
    """Velocity constraints G v = 0 held by switching elements in a mode.

    With unconstrained accelerations a_u = M^-1 F the constrained ones are
    ``project @ a_u``, ``project = I - M^-1 G^T S^-1 G``, ``S = G M^-1 G^T``, and
    the reactions (the flows the elements must take) are ``S^-1 G a_u``, linear
    in the state within the mode.
    """

    project: np.ndarray
    reaction: np.ndarray
    reaction0: np.ndarray
    reaction_u: np.ndarray
    solve_rows: np.ndarray
    velocity_correction: np.ndarray
    rows: dict

    @classmethod
    def build(cls, system, G, rows, acc, acc0, acc_u):
        n = system.n_coordinates
        if np.any(G[:, n + 1:]):  # column n is the ground slot, always at rest
            raise ModelError("a sticking element acts on a prescribed coordinate, which is not supported; "
                             "connect it between free coordinates or to ground")
        Gf = G[:, :n]
        if np.linalg.matrix_rank(Gf) < Gf.shape[0]:
            names = [system.switching.components[j].name for j in rows]
            raise ModelError(f"the sticking elements {names} hold the same motion more than once: how the stick "
                             "force divides between them is not determined (redundant constraints); combine "
                             "friction elements on one coordinate into one with the summed forces")
        MiGt = system.solve_inertia(Gf.T)
        S = Gf @ MiGt
        solve_rows = np.linalg.solve(S, Gf)  # S^-1 G
        correction = MiGt @ solve_rows  # M^-1 G^T S^-1 G
        return cls(np.eye(n) - correction, solve_rows @ acc, solve_rows @ acc0, solve_rows @ acc_u, solve_rows,
                   correction, rows)

    def reactions(self, system, t, y):
        lam = self.reaction @ y + self.reaction0
        if system._drivers:
            lam = lam + self.reaction_u @ system._prescribed(t).T.ravel()
        extra = system._forcing(t, y)
        return lam if extra is None else lam + self.solve_rows @ extra
