"""Flutter and divergence from the eigenvalues of the compiled time-domain model.

This is the seed paper's transient solution (its eq. 21): at each airspeed the
compiled system's state matrix A(V), structure plus rational aerodynamics
with its lag states, is a constant matrix; the aeroelastic roots are the 2N
of its (2 + M) N eigenvalues that continue the structural modes, the others
are latent aerodynamic roots. Unlike the k and p-k methods the damping away
from the crossing is the true damping of the linear time-domain model.
"""

import functools
import math

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from ..errors import AeroelasticError, AnalysisError, ModelError, ParameterError
from ..solvers.kernels import use_numba
from ..progress import Ticker
from ..units import frequency_text
from ..validation import checked, finite_array
from .result import Crossing, FlutterResult, damping_from_eigenvalues
from .tracking import (COARSE_RATIO, ModeSet, find_crossings, find_divergence, pairing_cost, settled,
                       swaps_cannot_hide_flutter, track_modes, tracking_doubts, undecided)


class _StateMatrix:
    """A(V) of a compiled system at its density, in the reference or a given mode.

    The blocks of a rational aerodynamic model are polynomials in V at fixed
    density (damping ~ V, stiffness ~ V^2, lag rates ~ V, lag forces ~ V^3;
    the apparent mass, hence M^-1, does not change), so A(V) = sum V^k A_k,
    k <= 3. The coefficients are fitted through four compiled speeds over
    the sweep and checked at two more; a model whose matrices are not such a
    polynomial (a component with another law in V) is compiled at every speed.
    A speed then costs three array operations instead of a compile.
    """

    def __init__(self, system, mode, v_max):
        self.system, self.mode = system, mode
        self.v_max = v_max
        try:
            self.coefficients = self._fit()
        except ModelError:   # not defined at every node (piston theory at M = U / a below 1): compile each speed
            self.coefficients = None

    def _fit(self):
        nodes = self.v_max * np.array([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])
        samples = np.array([self._compiled(v) for v in nodes])
        self.coefficients = np.linalg.solve(np.vander(nodes / self.v_max, increasing=True),
                                            samples.reshape(4, -1)).reshape(samples.shape)
        scale = np.abs(samples).max()
        for v in self.v_max * np.array([0.17, 0.83]):
            if np.abs(self._polynomial(v) - self._compiled(v)).max() > 1e-10 * scale:
                return None
        return self.coefficients

    def _compiled(self, speed):
        return self.system.at(speed=speed).linearize(self.mode)

    def _polynomial(self, speed):
        x, c = speed / self.v_max, self.coefficients
        return c[0] + x * (c[1] + x * (c[2] + x * c[3]))

    def __call__(self, speed):
        return self._compiled(speed) if self.coefficients is None else self._polynomial(speed)


#: From this many coordinates the tracked roots are continued by chord steps (see _Reduced.chord_roots):
#: measured at N = 100 (n = 600) 30 s against 55 s for batched Newton, at N = 8 slower (1.3 against 0.9 s)
CHORD_COORDINATES = 32


def _roots(A, n):
    """Eigenvalues with Im >= 0 (one of each pair) and their coordinate parts."""
    w, X = np.linalg.eig(A)
    keep = w.imag >= -1e-12 * max(1.0, np.abs(w).max())
    w, X = w[keep], X[:, keep]
    w = np.where(np.abs(w.imag) <= 1e-12 * np.abs(w), w.real + 0j, w)
    return w, X[:n]


def _accepted(p, q):
    """Converged roots ``p`` (m,) and vectors ``q`` (m, n) as the full solve gives them (Im p >= 0,
    real roots real), with the mask of those flipped to their conjugate; None when a root is not
    finite or two coincide (the continuation has lost one: the caller falls back to the full solve).
    The vectors come back as unit columns (n, m)."""
    scale = np.maximum(np.abs(p), 1.0)
    gaps = np.abs(p[:, None] - p[None, :])
    np.fill_diagonal(gaps, np.inf)
    if not np.all(np.isfinite(p)) or np.any(gaps <= 1e-8 * scale[:, None]):
        return None
    p = np.where(np.abs(p.imag) <= 1e-12 * np.abs(p), p.real + 0j, p)
    flip = p.imag < 0
    p[flip], q[flip] = p[flip].conj(), q[flip].conj()
    q = q.T
    return p, q / np.linalg.norm(q, axis=0), flip


class _Reduced:
    """The eigenproblem of A on the n coordinates, for lag states with a
    diagonal block (each lag state decays at its own rate d, Roger's form)
    or one of chains (lags in series, below).

    With y = [q, v, z] and A = [[0, I, 0], [Aq, Av, Az], [Zq, Zv, diag(d)]] an
    eigenvalue p has v = p q and z = (p - d)^-1 (Zq + p Zv) q, so

        T(p) q = 0,  T(p) = p^2 I - p Av - Aq - sum_k (P_k + p Q_k) / (p - d_k),

    summed over the groups k of lag states of one rate d_k, with P_k = Az_k Zq_k,
    Q_k = Az_k Zv_k (built by :class:`_Reduction`), held as one stack of the
    terms of [Av, Aq, P_1..P_K, Q_1..Q_K] that are not zero (`live`, their places;
    Roger's lags driven by the displacements have Q = 0) with the rates d (K,). Newton's method on
    (T(p) q = 0, c.q = 1) continues each tracked root from the last speed's
    root and shape (c), all roots at once: a speed costs a few (n+1)-square
    solves per root instead of the whole (n + n + nz)-square eigenproblem.
    :meth:`static` is the matrix whose determinant changes sign where A has a
    root through zero (static divergence).

    Lags in series (clustered Roger lags, components/roger_aero.py's chains: group k driven by
    group k - 1 through N_k) are eliminated in their own realization: a term t runs from the group
    j where it enters to the group k where it acts, its matrix Az_k N_k .. N_j+1 Zq_j and its factor
    -1 / prod_i (p - d_i) over the groups on the way (`paths`, (terms, K), True on the way). The
    product of well-scaled factors is exact where a partial-fraction form (paths the identity)
    cancels coefficients 1e5 times larger than the sum (lags 1 % apart).
    """

    def __init__(self, stack, rates, live=None, paths=None):
        n = self.n = stack.shape[1]
        self.stack, self.rates, self.paths = stack, rates, paths
        self.terms = rates.size if paths is None else paths.shape[0]  # of P (and of Q)
        self.live = np.arange(2 + 2 * self.terms) if live is None else np.asarray(live)
        # Frobenius norms of I and the live terms: T's scale without an SVD per speed
        self._norms = np.concatenate([[math.sqrt(n)], np.sqrt(np.einsum("kij,kij->k", stack, stack))])

    @classmethod
    def of_terms(cls, terms, rates, paths=None):
        """From all the terms [Av, Aq, P_t, Q_t] (2 + 2 terms, n, n), keeping those not zero."""
        live = np.flatnonzero(np.abs(terms).reshape(terms.shape[0], -1).max(axis=1) > 0)
        return cls(terms[live], rates, live, paths)

    def _terms(self, first, count, factors=None):
        """Terms first..first + count - 1 of [Av, Aq, P_k, Q_k], zero where not live, each times
        its factor (`factors`, one a term) if given."""
        out = np.zeros((count, self.n, self.n))
        mine = (self.live >= first) & (self.live < first + count)
        at = self.live[mine] - first
        out[at] = self.stack[mine] if factors is None else factors[at, None, None] * self.stack[mine]
        return out

    @functools.cached_property
    def Av(self):
        return self._terms(0, 1)[0]

    @functools.cached_property
    def Aq(self):
        return self._terms(1, 1)[0]

    @functools.cached_property
    def P(self):
        return self._terms(2, self.terms)

    @functools.cached_property
    def R(self):
        """P_k + d_k Q_k (K, n, n): T'(p) q's lag terms are -R_k q / (p - d_k)^2 (diagonal block)."""
        return self.P + self._terms(2 + self.terms, self.terms, self.rates)

    def _path_factors(self, p):
        """Of chains: each term's 1 / prod_i (p - d_i) over its path and sum_i 1 / (p - d_i), (m, terms)."""
        inv = 1.0 / (p[:, None] - self.rates[None, :])
        phi = np.prod(np.where(self.paths[None], inv[:, None, :], 1.0), axis=2)
        return phi, inv @ self.paths.T.astype(float)

    def static(self):
        """-T(0) = Aq - sum_k P_k / d_k (lag rates nonzero; of chains prod_i (-1 / d_i) over each
        term's path): det A = det(diag(d)) det(-T(0)) up to sign, and the lag rates keep their sign."""
        if not self.rates.size:
            return self.Aq.copy()
        if self.paths is None:
            return self.Aq - np.einsum("k,kij->ij", 1.0 / self.rates, self.P)
        return self.Aq + np.einsum("t,tij->ij", self._path_factors(np.zeros(1))[0][0], self.P)

    def _coefficients(self, p, phi=None):
        """The factors of I and the live terms in T(p), shape (m, 1 + live): of [I, Av, Aq, P_k, Q_k]
        they are p^2, -p, -1, -1 / (p - d_k), -p / (p - d_k) (of chains -phi_t, -p phi_t, phi_t
        the product of 1 / (p - d_i) over term t's path, `phi` if given)."""
        if self.paths is None:
            inv = 1.0 / (p[:, None] - self.rates[None, :])
        else:
            inv = self._path_factors(p)[0] if phi is None else phi
        one = np.ones_like(p)
        return np.column_stack([p**2, -p, -one, -inv, -p[:, None] * inv])[:, np.concatenate([[0], 1 + self.live])]

    def _newton_parts(self, p, q):
        """T(p) (m, n, n), T'(p) q (m, n) and the scale of T(p) (m,), the sum of its terms'
        norms, for roots p (m,) and shapes q (m, n)."""
        n, m = self.n, p.size
        chained = self.rates.size and self.paths is not None
        phi, s = self._path_factors(p) if chained else (None, None)
        coefficients = self._coefficients(p, phi)
        # T(p) of m roots is one product: their coefficients (m, live) times the real stack
        stack, c = self.stack.reshape(-1, n * n), coefficients[:, 1:]
        T = (c.real @ stack + 1j * (c.imag @ stack)).reshape(m, n, n)
        T[:, np.arange(n), np.arange(n)] += coefficients[:, :1]
        if chained:
            # T'(p) as T(p), one product: of [Av, Aq, P_t, Q_t] the factors -1, 0 and, d/dp of
            # -phi (P + p Q) with phi' = -phi s, phi s and p phi s - phi
            one = np.ones_like(p)
            d = np.column_stack([-one, 0 * one, phi * s, p[:, None] * phi * s - phi])[:, self.live]
            dT = (d.real @ stack + 1j * (d.imag @ stack)).reshape(m, n, n)
            return T, 2 * p[:, None] * q + (dT @ q[..., None])[..., 0], np.abs(coefficients) @ self._norms
        dTq = 2 * p[:, None] * q - (q.real @ self.Av.T + 1j * (q.imag @ self.Av.T))
        if self.rates.size:
            K = self.rates.size
            inv = 1.0 / (p[:, None] - self.rates[None, :])  # (m, K)
            R = self.R.reshape(K * n, n)
            Rq = (R @ q.real.T + 1j * (R @ q.imag.T)).reshape(K, n, m)  # (P_k + d_k Q_k) q
            dTq += np.einsum("kim,mk->mi", Rq, inv**2)
        return T, dTq, np.abs(coefficients) @ self._norms

    def continue_roots(self, p0, q0, iterations=12):
        """Roots and unit shapes (n, m) continued by Newton from (p0, q0), or
        None when one does not converge or two end on the same root.

        Each root is iterated until its own step is small or its residual is
        round-off (a backward error of 1e-13 of T's terms), so a root found in
        one step costs one solve whatever the others need."""
        n, m = self.n, p0.size
        p, q = p0.astype(complex).copy(), (q0 / np.linalg.norm(q0, axis=0)).T.astype(complex)
        c = q.conj()
        active = np.arange(m)
        for _ in range(iterations):
            T, dTq, scale = self._newton_parts(p[active], q[active])
            F = np.empty((active.size, n + 1), dtype=complex)
            F[:, :n] = (T @ q[active][..., None])[..., 0]
            F[:, n] = (c[active] * q[active]).sum(axis=1) - 1.0
            small = np.linalg.norm(F[:, :n], axis=1) <= 1e-13 * scale * np.linalg.norm(q[active], axis=1)
            small &= np.abs(F[:, n]) <= 1e-13
            keep = ~small
            active, T, dTq, F = active[keep], T[keep], dTq[keep], F[keep]
            if not active.size:
                break
            J = np.empty((active.size, n + 1, n + 1), dtype=complex)
            J[:, :n, :n] = T
            J[:, :n, n] = dTq
            J[:, n, :n] = c[active]
            J[:, n, n] = 0.0
            step = np.linalg.solve(J, -F[..., None])[..., 0]
            q[active] += step[:, :n]
            p[active] += step[:, n]
            # quadratic convergence: a step of 1e-9 leaves an error of order 1e-18 after it
            done = np.abs(step[:, n]) <= 1e-9 * np.maximum(np.abs(p[active]), 1.0)
            done &= np.isfinite(step).all(axis=1)
            active = active[~done]
            if not active.size:
                break
        else:
            return None
        accepted = _accepted(p, q)
        return None if accepted is None else accepted[:2]


    def _residuals(self, p, q):
        """T(p_j) q_j (m, n) and the scale of T(p_j) (m,) for roots p (m,) and shapes q (m, n):
        the n-square matrices applied to all shapes in one real product."""
        n, m = self.n, p.size
        coefficients = self._coefficients(p)
        # laid out (m, matrix, n) so each root's sum is one contiguous batched product
        rows = self.stack.reshape(-1, n)
        Sq = (q.real @ rows.T + 1j * (q.imag @ rows.T)).reshape(m, -1, n)
        F = (coefficients[:, None, 1:] @ Sq)[:, 0, :] + coefficients[:, :1] * q
        return F, np.abs(coefficients) @ self._norms

    def _factor_into(self, lu, piv, rows, p, q, c):
        """LU factors of the bordered Jacobians [[T(p), T'(p) q], [c, 0]] of roots p (r,),
        shapes q and border rows c (r, n), written into lu[rows] and piv[rows]."""
        n = self.n
        T, dTq, _ = self._newton_parts(p, q)
        for i, j in enumerate(rows):
            J = lu[j]  # factored in single precision: the factors only set the contraction
            J[:n, :n], J[:n, n], J[n, :n], J[n, n] = T[i], dTq[i], c[i], 0.0
            lu[j], piv[j] = scipy.linalg.lu_factor(J, overwrite_a=True, check_finite=False)

    def chord_roots(self, p0, q0, factors=None, iterations=16):
        """As :meth:`continue_roots`, for many coordinates: each root's bordered Jacobian
        is factored where the root was last found and kept for the next speeds
        (`factors`, one (:class:`_FactorPool`, slot) per root or None), so a step costs two
        triangular solves a root instead of a factorization; the solves of all roots run
        in one compiled loop (:func:`_chord_solver`). A root whose step does not shrink by
        4 at least is refactored at once (Newton's own convergence from there). A root is
        found when its residual is round-off (a backward error of 1e-13 of T's terms) or
        its step is below 1e-10 of it while contracting. Steps after the first are accelerated
        (Anderson's mixing of the last two, a secant update of the kept Jacobian).

        Returns roots, unit shapes (n, m) and the factors, or None."""
        n, m = self.n, p0.size
        p = p0.astype(complex).copy()
        q = (q0 / np.linalg.norm(q0, axis=0)).T.astype(complex)
        pool, slots = _FactorPool.of(factors, m, n)
        lu, piv, c = pool.lu, pool.piv, pool.c
        need = np.flatnonzero(slots < 0)
        slots[need] = np.setdiff1d(np.arange(m), slots)[:need.size]  # a root without factors takes a free slot
        c[slots[need]] = q[need].conj()
        c = c[slots]
        q /= (c * q).sum(axis=1)[:, None]  # on each root's own border row
        if need.size:
            self._factor_into(lu, piv, slots[need], p[need], q[need], c[need])
        solve = _chord_solver()
        last, active = np.full(m, np.inf), np.arange(m)
        g_last = np.zeros((m, n + 1), dtype=complex)  # each root's last chord step and update
        u_last = np.zeros((m, n + 1), dtype=complex)
        history = np.zeros(m, dtype=bool)  # a last step to accelerate the next with
        for _ in range(iterations):
            F, scale = self._residuals(p[active], q[active])
            small = np.linalg.norm(F, axis=1) <= 1e-13 * scale * np.linalg.norm(q[active], axis=1)
            active, F = active[~small], F[~small]
            if not active.size:
                break
            step = np.empty((active.size, n + 1), dtype=complex)
            solve(lu, piv, slots[active], F, step)
            size = np.abs(step[:, n])
            slow = size > 0.25 * last[active]
            update = step.copy()
            h = np.flatnonzero(history[active])
            if h.size:
                a = active[h]
                dg = step[h] - g_last[a]
                dd = np.einsum("ij,ij->i", dg.conj(), dg).real
                theta = np.einsum("ij,ij->i", dg.conj(), step[h]) / np.where(dd > 0, dd, 1.0)
                theta[dd <= 0] = 0.0
                update[h] -= theta[:, None] * (u_last[a] + dg)
            g_last[active], u_last[active] = step, update
            history[active] = True
            q[active] += update[:, :n]
            p[active] += update[:, n]
            last[active] = size
            redo = active[slow & np.isfinite(step).all(axis=1)]
            if redo.size:
                self._factor_into(lu, piv, slots[redo], p[redo], q[redo], c[redo])
            last[redo] = np.inf
            history[redo] = False
            done = ~slow & (size <= 1e-10 * np.maximum(np.abs(p[active]), 1.0))
            active = active[~done]
            if not active.size:
                break
        else:
            return None
        accepted = _accepted(p, q)
        if accepted is None:
            return None
        p, q, flip = accepted
        kept = np.empty(m, dtype=object)  # a flipped root's factors are its conjugate's: dropped
        for j in range(m):
            kept[j] = None if flip[j] else (pool, slots[j])
        return p, q, kept


class _FactorPool:
    """The kept factors of a sweep's roots: LU factors (m, N + 1, N + 1), row interchanges and
    border rows, one slot a root. A root's factors travel with it as (pool, slot) in its
    ModeSet data (reordered with it by the tracking) and are refactored in place, so a speed
    copies no factors; a slot always holds a consistent set, of its root at some earlier speed."""

    def __init__(self, m, n):
        self.lu = np.empty((m, n + 1, n + 1), dtype=np.complex64)
        self.piv = np.empty((m, n + 1), dtype=np.int32)
        self.c = np.empty((m, n), dtype=complex)

    @classmethod
    def of(cls, factors, m, n):
        """The pool of `factors` ((pool, slot) or None per root) and the roots' slots (-1: none);
        a new pool unless all of them are (distinct) slots of one pool of m."""
        entries = [f for f in factors if f is not None] if factors is not None else []
        pools = {id(f[0]) for f in entries}
        if len(pools) == 1 and entries[0][0].lu.shape[0] == m:
            slots = np.array([-1 if f is None else f[1] for f in factors])
            if np.unique(slots[slots >= 0]).size == len(entries):
                return entries[0][0], slots
        pool = cls(m, n)
        for j, f in enumerate(factors if factors is not None else []):  # other pools: copied
            if f is not None:
                pool.lu[j], pool.piv[j], pool.c[j] = f[0].lu[f[1]], f[0].piv[f[1]], f[0].c[f[1]]
        return pool, np.array([j if factors is not None and factors[j] is not None else -1 for j in range(m)])


def _chord_solves(lu, piv, rows, F, step):
    """step[i] = J_j^-1 [-F[i], 0] for j = rows[i], J_j's LU factors lu[j] and LAPACK's
    0-based row interchanges piv[j] (:func:`scipy.linalg.lu_factor`): scipy, one call a root."""
    rhs = np.zeros(lu.shape[1], dtype=complex)
    for i, j in enumerate(rows):
        rhs[:-1] = -F[i]
        step[i] = scipy.linalg.lu_solve((lu[j], piv[j]), rhs, check_finite=False)


def _chord_solves_loops(lu, piv, rows, F, step):
    """:func:`_chord_solves` as loops for numba: the interchanges, then the unit lower and
    the upper triangle along contiguous rows."""
    size = lu.shape[1]
    for i in range(rows.size):
        j = rows[i]
        x = step[i]
        for r in range(size - 1):
            x[r] = -F[i, r]
        x[size - 1] = 0.0
        for r in range(size):
            s = piv[j, r]
            if s != r:
                x[r], x[s] = x[s], x[r]
        for r in range(size):
            total = x[r]
            for k in range(r):
                total -= lu[j, r, k] * x[k]
            x[r] = total
        for r in range(size - 1, -1, -1):
            total = x[r]
            for k in range(r + 1, size):
                total -= lu[j, r, k] * x[k]
            x[r] = total / lu[j, r, r]


_SOLVERS = {}


def _chord_solver(compiled=None):
    """The chord steps' triangular solves of all roots: :func:`_chord_solves_loops` compiled by
    numba (a scipy call a root costs 0.1 ms of overhead, 100 times the solve at N = 100), or
    scipy's per root with ``AEROELASTIC_NUMBA=0`` or without numba; the same factors, the same
    steps up to the order of summation."""
    compiled = use_numba() if compiled is None else bool(compiled)
    if compiled not in _SOLVERS:
        if compiled:
            import numba

            _SOLVERS[compiled] = numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})(_chord_solves_loops)
        else:
            _SOLVERS[compiled] = _chord_solves
    return _SOLVERS[compiled]


class _Reduction:
    """:class:`_Reduced` of A(V) at any speed, or of a given matrix.

    The lag states that decay at one rate at every speed (all of a Roger lag,
    one element of a Burkhart fit) are grouped once, padded to one size so that
    each group's P_k and Q_k are one batched product. When A(V) is a polynomial
    in V (:class:`_StateMatrix`), so are Aq, Av, the rates (degree 3) and P_k,
    Q_k (degree 6): their coefficients are formed once and a speed costs a few
    sums of n-square matrices.

    Groups in series (each driven by at most one other, no loop: Roger's chained lags) are
    eliminated along their chains (:class:`_Reduced`'s paths), their terms polynomials of a degree
    3 (1 + the groups on the way) at most; `applies` is False for any other coupling of the lag states (the sweep then solves all roots).
    """

    def __init__(self, matrices, n):
        self.n, self.matrices = n, matrices
        A, B = matrices(matrices.v_max), matrices(matrices.v_max / 3.0)
        nz = A.shape[0] - 2 * n
        keys = np.stack([np.diag(A[2 * n:, 2 * n:]), np.diag(B[2 * n:, 2 * n:])], axis=1)
        if nz:
            _, first, group = np.unique(keys, axis=0, return_index=True, return_inverse=True)
            group = group.reshape(-1)
        else:
            first, group = np.zeros(0, dtype=int), np.zeros(0, dtype=int)
        sizes = np.bincount(group, minlength=first.size)
        self.index = np.full((first.size, sizes.max(initial=0)), nz)  # nz: a zero column/row appended
        for k in range(first.size):
            members = np.flatnonzero(group == k)
            self.index[k, :members.size] = members
        self.first = first
        self.paths = self._chains(A)
        self.applies = self.paths is not False
        c = matrices.coefficients
        if c is None or self.paths is False:
            self.polynomial = None
            return
        Aq, Av, Az, Zq, Zv = (np.stack([self._blocks(ci)[i] for ci in c]) for i in range(5))
        if self.paths is not None:
            P, Q = self._chain_terms(Az, Zq, Zv, np.stack([self._couplings(ci) for ci in c]))
            stack = np.zeros((max(P.shape[0], 4), 2 + 2 * P.shape[1], n, n))
            stack[:4, 0], stack[:4, 1] = Av, Aq
            stack[:P.shape[0], 2:2 + P.shape[1]], stack[:Q.shape[0], 2 + P.shape[1]:] = P, Q
            live = np.flatnonzero(np.abs(stack).max(axis=(0, 2, 3)) > 0)
            self.polynomial = (np.ascontiguousarray(stack[:, live]), c[:, 2 * n + first, 2 * n + first], live)
            return
        K = first.size
        stack = np.zeros((7, 2 + 2 * K, n, n))  # the coefficients of _Reduced's stack in V
        stack[:4, 0], stack[:4, 1] = Av, Aq
        for i in range(4):
            for j in range(4):
                stack[i + j, 2:2 + K] += np.einsum("aks,ksb->kab", Az[i], Zq[j])
                stack[i + j, 2 + K:] += np.einsum("aks,ksb->kab", Az[i], Zv[j])
        live = np.flatnonzero(np.abs(stack).max(axis=(0, 2, 3)) > 0)
        self.polynomial = (np.ascontiguousarray(stack[:, live]), c[:, 2 * n + first, 2 * n + first], live)

    def _chains(self, A):
        """None for a diagonal lag block; for groups in series the terms' (end group, path from it
        back to the group it enters by) and `paths` (terms, K) as :class:`_Reduced` takes them;
        False for any other lag block."""
        Zz = A[2 * self.n:, 2 * self.n:]
        if not np.any(Zz - np.diag(np.diag(Zz))):
            return None
        K = self.first.size
        N = self._couplings(A)
        driver = [None] * K
        for k in range(K):
            inner = N[k, k]
            others = [j for j in range(K) if j != k and np.any(N[k, j])]
            if np.any(inner - np.diag(np.diag(inner))) or len(others) > 1:
                return False
            driver[k] = others[0] if others else None
        routes = []
        for k in range(K):
            route = [k]
            while driver[route[-1]] is not None:
                if len(route) > K:
                    return False  # a loop of groups
                route.append(driver[route[-1]])
            routes += [(k, route[:length]) for length in range(1, len(route) + 1)]
        paths = np.zeros((len(routes), K), dtype=bool)
        for t, (_, route) in enumerate(routes):
            paths[t, route] = True
        self.routes = routes
        return paths

    def _chain_terms(self, Az, Zq, Zv, N):
        """The chains' P_t and Q_t (degree, terms, n, n) as polynomials in V from the blocks' (of
        :meth:`_blocks` and :meth:`_couplings`, a leading axis of degree: one matrix, degree 0)."""
        def times(a, b):
            out = np.zeros((a.shape[0] + b.shape[0] - 1, a.shape[1], b.shape[2]))
            for i in range(a.shape[0]):
                for j in range(b.shape[0]):
                    out[i + j] += a[i] @ b[j]
            return out

        P, Q = [], []
        for k, route in self.routes:
            gq, gv = Zq[:, route[-1]], Zv[:, route[-1]]  # (s, n), into the group the term enters by
            for later, earlier in zip(route[-2::-1], route[:0:-1]):
                gq, gv = times(N[:, later, earlier], gq), times(N[:, later, earlier], gv)
            P.append(times(Az[:, :, k], gq))
            Q.append(times(Az[:, :, k], gv))
        degree = max(t.shape[0] for t in P)
        return tuple(np.stack([np.pad(t, ((0, degree - t.shape[0]), (0, 0), (0, 0))) for t in terms], axis=1)
                     for terms in (P, Q))

    def _couplings(self, A):
        """The lag block gathered by groups: N[k, j] (K, K, s, s) drives group k by group j."""
        n = self.n
        Zz = np.zeros((A.shape[0] - 2 * n + 1,) * 2)  # one zero row and column more (the padding)
        Zz[:-1, :-1] = A[2 * n:, 2 * n:]
        return Zz[self.index[:, None, :, None], self.index[None, :, None, :]]

    def _blocks(self, A):
        """Aq, Av and the lag blocks gathered by group: Az (n, K, s), Zq and Zv (K, s, n)."""
        n = self.n
        lag = np.zeros((A.shape[0] - n + 1, A.shape[1] + 1))  # rows n.., one zero row and column more
        lag[:-1, :-1] = A[n:]
        Az = lag[:n, 2 * n:][:, self.index]
        Zq = lag[n:, :n][self.index]
        Zv = lag[n:, n:2 * n][self.index]
        return A[n:2 * n, :n], A[n:2 * n, n:2 * n], Az, Zq, Zv

    def of_matrix(self, A):
        """The reduced problem of one state matrix A (lag block diagonal, grouped as A(V))."""
        Aq, Av, Az, Zq, Zv = self._blocks(A)
        n = self.n
        rates = np.diag(A[2 * n:, 2 * n:])[self.first]
        if self.paths is not None:
            P, Q = self._chain_terms(Az[None], Zq[None], Zv[None], self._couplings(A)[None])
            return _Reduced.of_terms(np.concatenate([Av[None], Aq[None], P[0], Q[0]]), rates, self.paths)
        return _Reduced.of_terms(np.concatenate([Av[None], Aq[None], np.einsum("aks,ksb->kab", Az, Zq),
                                                 np.einsum("aks,ksb->kab", Az, Zv)]), rates)

    def __call__(self, speed):
        if self.polynomial is None:
            return self.of_matrix(self.matrices(speed))
        stack, rates, live = self.polynomial
        x = (speed / self.matrices.v_max) ** np.arange(stack.shape[0])
        return _Reduced((x @ stack.reshape(stack.shape[0], -1)).reshape(stack.shape[1:]), x[:4] @ rates, live,
                        self.paths)


#: Points before the reference on which the tracked roots' predictor is a polynomial (its degree)
PREDICTOR_DEGREE = 5


def _history(reference, x, p, q):
    """The ModeSet data of roots p (m,) and shapes q (n, m) found at x continued from `reference`
    (None: found afresh): the last PREDICTOR_DEGREE + 1 parameters, roots and shapes (newest
    first) and how many of them lie on one smooth branch of each root ("known")."""
    m, size = p.size, PREDICTOR_DEGREE + 1
    past = np.full((m, size), np.nan)
    roots = np.zeros((m, size), dtype=complex)
    shapes = np.zeros((m, size, q.shape[0]), dtype=complex)
    past[:, 0], roots[:, 0], shapes[:, 0] = x, p, q.T
    known = np.ones(m, dtype=int)
    if reference is not None and "past" in reference.data:
        d = reference.data
        past[:, 1:], roots[:, 1:], shapes[:, 1:] = d["past"][:, :-1], d["past_roots"][:, :-1], d["past_shapes"][:, :-1]
        # a root that turned real or changed half-plane (a flipped pair) starts a new branch
        smooth = (p.imag > 0) & (reference.values.imag > 0) & (d["past"][:, 0] != x)
        known = np.where(smooth, np.minimum(d["known"] + 1, size), 1)
    return {"past": past, "past_roots": roots, "past_shapes": shapes, "known": known}


def _extrapolated(reference, x):
    """Roots (m,) and shapes (n, m) at x on the polynomials through each root's known past
    points (the reference's own roots where only they are known). Of each root the degree is
    taken whose last correction was the smallest: a polynomial through points bunched by the
    tracking's step halvings, or across a sharp turn of the branch, grows its corrections
    instead of shrinking them."""
    d = reference.data
    if "past" not in d:
        return reference.values, reference.vectors
    t = d["past"][0]  # the sweep's points, the same for every root
    size = t.size
    # Lagrange weights at x of the polynomials through the first 1, 2, ... points (row: its degree)
    weights = np.zeros((size, size))
    points = [float(a) for a in t]
    for degree in range(size):
        if not math.isfinite(points[degree]):
            weights[degree:] = weights[degree - 1]
            break
        for j in range(degree + 1):
            weights[degree, j] = math.prod((x - points[i]) / (points[j] - points[i])
                                           for i in range(degree + 1) if i != j)
    guesses = weights @ d["past_roots"].T  # (degree, m)
    corrections = np.abs(np.diff(guesses, axis=0))
    corrections[np.arange(1, size)[:, None] >= d["known"][None, :]] = np.inf
    degree = np.where(np.isfinite(corrections).any(axis=0), 1 + np.argmin(corrections, axis=0), 0)
    chosen = weights[degree]  # (m, points)
    return guesses[degree, np.arange(degree.size)], np.einsum("mj,mjn->nm", chosen, d["past_shapes"])


def _still_air(A, n):
    """The N structural roots without air (one of each pair, Im >= 0), their
    shapes in the coordinates and their whole eigenvectors, and the lag roots.

    Without air the lag states are driven by the structure but do not act on it
    (their forces scale with the dynamic pressure): A = [[S, 0], [Z, L]] is block
    lower triangular, the structural roots are exactly the eigenvalues of S and
    the lag roots those of L. Of a pair of real roots (a rigid or overdamped
    mode) the slower one is kept.
    """
    w, X = np.linalg.eig(A[:2 * n, :2 * n])
    tol = 1e-12 * max(1.0, np.abs(w).max())
    oscillatory = np.flatnonzero(w.imag > tol)
    real = np.flatnonzero(np.abs(w.imag) <= tol)
    real = real[np.argsort(np.abs(w[real]), kind="stable")][:n - oscillatory.size]
    pick = np.concatenate([oscillatory, real])
    pick = pick[np.argsort(np.abs(w[pick]), kind="stable")]
    w = np.where(np.abs(w.imag) <= tol, w.real + 0j, w)[pick]
    X = X[:, pick]
    Z, L = A[2 * n:, :2 * n], A[2 * n:, 2 * n:]
    if not np.any(L - np.diag(np.diag(L))):  # each lag state on its own rate (Roger, Burkhart, minimum state)
        lags = np.diag(L).astype(complex)
        z = (Z @ X) / (w[None, :] - lags[:, None])
    else:
        lags = np.linalg.eigvals(L)
        z = np.stack([np.linalg.solve(p * np.eye(L.shape[0]) - L, Z @ x) for p, x in zip(w, X.T)], axis=1) \
            if L.size else np.zeros((0, w.size))
    return ModeSet(w, X[:n]), np.vstack([X, z]), lags


def _first_density(A, still, vectors, lags):
    """The fraction of the density from which the continuation of the still-air
    roots is plain: there each root's residual under the matrix at full density,
    scaled down with the density, is 1/20 of its distance to the other roots
    without air (lag roots included). A power of two."""
    others = np.concatenate([still.values, still.values.conj(), lags])
    ratio = 0.0
    for p, x in zip(still.values, vectors.T):
        x = x / np.linalg.norm(x)
        gaps = np.abs(others - p)
        gaps = gaps[gaps > 1e-9 * max(abs(p), 1.0)]
        if gaps.size:
            ratio = max(ratio, np.linalg.norm(A @ x - p * x) / gaps.min())
    return 1.0 if ratio <= 0.05 else 2.0 ** -min(40, int(np.ceil(np.log2(ratio / 0.05))))


def _structural_roots(system, mode, speed, n, solve_at, reduction, weight, tracking):
    """The tracked roots at the first speed: the still-air structural roots,
    continued in the air density from 0 to the system's at that speed.

    Without air the structural roots and the aerodynamic lag roots (the lag
    rates, which do not depend on the density) are apart and known exactly;
    their identities are kept along the density by :func:`track_modes`. This
    holds whatever the position of the lag roots at the first speed (fast lags
    of a Burkhart fit between the structural roots, a first speed past a
    coalescence), where a pick by position or by eigenvector size does not.
    """
    rho = system.condition.density

    def matrix(density):
        return system.at(speed=speed, density=density).linearize(mode)

    still, vectors, lags = _still_air(matrix(0.0), n)
    if still.values.size < n:
        raise AnalysisError(f"only {still.values.size} still-air roots with Im >= 0: cannot pick {n} modes")
    first = _first_density(matrix(rho), still, vectors, lags)
    densities = rho * 2.0 ** np.arange(np.log2(first), 0.5)
    rigid = np.abs(still.values) <= 1e-6 * np.abs(still.values).max(initial=0.0)
    if not rigid.any():
        densities = np.concatenate([[0.0], densities])

    def solve(density, reference):
        if reference is None and not rigid.any():
            return still
        A = matrix(density)
        if reference is not None:
            return solve_at(density, lambda: A, lambda: reduction.of_matrix(A), reference)
        # A rigid mode's roots leave p = 0 as the square root of the density, its shape is any in
        # the rigid subspace: no continuation from 0. At the first density the lag roots lie at
        # their rates, so a rigid mode's roots are the ones nearest 0; the others are paired
        # with the still-air roots by shape and distance.
        w, Xq = _roots(A, n)
        cost = pairing_cost(still.values, still.vectors, w, Xq, weight=weight)
        cost[rigid] = np.abs(w)[None, :] / np.abs(still.values).max()
        rows, cols = linear_sum_assignment(cost)
        pick = cols[np.argsort(rows)]
        return ModeSet(w[pick], Xq[:, pick])

    unit = _units(system)[2]
    last = track_modes(densities, solve, weight=weight, **tracking, max_ratio=2.0,
                       describe=lambda density: f"density {density:.6g} {unit}").sets[-1]
    return ModeSet(last.values, last.vectors)  # the sweep in speed starts afresh from these


class _Continuation:
    """The roots at parameter x (speed or density) continued from a reference set on the reduced
    problem (``tracked``), or all of the state matrix's: the sweep's and the density's solver.

    The continuation starts on the polynomial through the reference and the points before it
    (:func:`_extrapolated`, the set's data "past", "past_roots", "past_shapes", "known")."""

    def __init__(self, n, tracked):
        self.n, self.tracked = n, tracked
        self.reference = None  # the last reference solved from

    def __call__(self, x, A, reduced, reference):
        if self.reference is not None and self.reference is not reference:
            # the tracking moved on and never solves from an earlier set again: its past points go
            # (a sweep holds one set's, not some megabytes a point)
            for key in ("past_shapes", "factors"):
                self.reference.data.pop(key, None)
        self.reference = reference
        if self.tracked:
            d = reference.data
            p0, q0 = _extrapolated(reference, x)
            # many coordinates: chord steps on factors kept from speed to speed (a factorization
            # of N + 1 unknowns a root is then the cost to avoid); few: Newton, all roots batched
            chord = self.n >= CHORD_COORDINATES
            found = reduced().chord_roots(p0, q0, d.get("factors")) if chord else reduced().continue_roots(p0, q0)
            if found is not None:
                p, q = found[:2]
                data = {"factors": found[2]} if chord else {}
                return ModeSet(p, q, {**data, **_history(reference, x, p, q)})
        w, Xq = _roots(A(), self.n)
        return ModeSet(w, Xq, _history(None, x, w, Xq))


@checked
def statespace_method(system, speeds, *, mode=None, damping_threshold=1e-8, crossing_rtol=1e-6,
                      min_mac=0.5, margin=0.5, max_refinements=6, roots="tracked", speed_unit=None, length_unit=None):
    """Flutter and static divergence by the state-space eigenvalue sweep.

    The tracked roots are the continuations of the structural roots: at the
    first speed they are followed from the still-air roots of the structure
    (density 0, where the lag roots are the lag rates, apart from them) up to
    the system's density, then along the speeds (:func:`track_modes`).

    Parameters
    ----------
    system : CompiledSystem
        A compiled graph with aerodynamic components (its density is used);
        it is re-evaluated at each speed with :meth:`CompiledSystem.at`.
    speeds : array_like
        Increasing airspeeds > 0 (speed unit of the model), at least two.
    mode : dict, optional
        Mode of the switching components to linearize in (default: each
        element's reference mode, its linear counterpart).
    damping_threshold : float
        Sign changes of g with ``|g|`` below this on both sides are ignored (-).
    crossing_rtol : float
        Relative tolerance of the flutter and divergence speeds.
    min_mac, margin, max_refinements
        Mode tracking settings, see :func:`~aeroelastic.flutter.track_modes`.
    roots : {"tracked", "all"}
        "tracked" (default): only the tracked roots, continued by Newton's
        method from the last speed on the coordinates' eigenproblem
        (:class:`_Reduced`, the lag states eliminated; needs lag states with a
        diagonal block or in chains (Roger's clustered lags), else "all" is used), the whole eigenproblem solved
        only where a continuation fails. "all": every eigenvalue at every
        speed (LAPACK), the tracked modes picked among them. Both give the
        same roots to 1e-9 and the same crossings to ``crossing_rtol``
        (tests/test_statespace_scaling.py); "tracked" costs a few (N+1)-square
        solves per root and speed (from :data:`CHORD_COORDINATES` coordinates
        on, triangular solves on factors kept from speed to speed) against
        the (2 + M)^3 N^3 of the whole eigenproblem.
    speed_unit, length_unit : str, optional
        Labels; default from the system's unit system.

    Returns
    -------
    FlutterResult
        ``method="statespace"``, one row per speed, one column per
        aeroelastic mode (N of them, N coordinates), each root's mode shape
        in the coordinates. With no flutter crossing, ``undecided`` says why
        that is no answer when the evidence does not settle it: a tracking
        left ambiguous, a sign change of the damping not refined, or a mode
        already unstable at the first speed; ``settled`` why modes perhaps swapped
        cannot change "none" (:func:`~aeroelastic.flutter.tracking.swaps_cannot_hide_flutter`).
    """
    v = _checked_speeds(system, speeds, roots)
    _check_resolved(system, mode, v)
    n = system.n_coordinates
    weight = system.at(speed=0.0).matrices.M
    b = _semichord(system)
    matrices = _StateMatrix(system, mode, v[-1])
    reduction = _Reduction(matrices, n) if roots == "tracked" else None
    reduction = reduction if reduction is not None and reduction.applies else None
    tracking = dict(min_mac=min_mac, margin=margin, max_refinements=max_refinements)
    solve_at = _Continuation(n, tracked=reduction is not None)
    statics = {}  # -T(0) at the sweep's speeds, for the divergence search

    def reduced_at(speed):
        r = reduction(speed)
        statics[speed] = r.static()
        return r

    units = _units(system)
    speed_unit, length_unit = speed_unit or units[0], length_unit or units[1]

    def describe(speed):
        return f"{speed:.6g} {speed_unit}"

    with tracking_doubts() as reasons:
        start = _structural_roots(system, mode, v[0], n, solve_at, reduction, weight, tracking)

        def solve(speed, reference):
            if reference is None:
                return start
            return solve_at(speed, lambda: matrices(speed), lambda: reduced_at(speed), reference)

        solve = Ticker("flutter (state space): speeds solved", v.size).counting(solve)  # progress on stderr
        tracked_modes = track_modes(v, solve, weight=weight, **tracking, max_ratio=COARSE_RATIO, describe=describe)
        points, p = tracked_modes.parameters, tracked_modes.values
        g, _ = damping_from_eigenvalues(p, points[:, None], b)
        crossings = _flutter_crossings(tracked_modes, g, matrices, reduction, n, weight, b,
                                       damping_threshold, crossing_rtol, describe)
    evidence = swaps_cannot_hide_flutter(p, g, p.imag > 0, damping_threshold) if reasons.swaps else None
    fit = _fitted_range(system)
    artefacts = _unstable_at_first_speed(system, mode, points[0], p[0], g[0], b, fit, damping_threshold, reasons)
    artefacts += _beyond_the_fit(crossings, fit)
    crossings += _divergences(points, p, matrices, reduction, statics, crossing_rtol)
    kept = "; ".join(x for x in (settled(crossings, reasons, evidence, speed_unit=speed_unit), *artefacts)
                     if x) or None
    return _sweep_result(system, tracked_modes.only_requested(), b, fit, crossings, speed_unit, length_unit,
                         undecided=undecided(crossings, reasons, evidence), settled=kept)


def _checked_speeds(system, speeds, roots):
    """The sweep's airspeeds as an array, after the checks of the system and the settings."""
    if not all(hasattr(system, name) for name in ("at", "condition", "n_coordinates")):
        raise ParameterError(f"system must be a compiled system (SystemGraph.compile()), got {system!r}")
    v = finite_array(speeds, "speeds")
    if v.ndim != 1 or v.size < 2 or not np.all(np.isfinite(v)) or v[0] <= 0 or np.any(np.diff(v) <= 0):
        raise ParameterError("speeds must be at least two increasing, positive, finite airspeeds")
    if system.condition.density is None:
        raise ParameterError(f"system {system.name!r} has no air density: compile(density=...) first")
    if roots not in ("all", "tracked"):
        raise ParameterError(f"roots = {roots!r}: use 'all' or 'tracked'")
    return v


def _flutter_crossings(tracked_modes, g, matrices, reduction, n, weight, b, threshold, rtol, describe):
    """The sign changes of the tracked roots' damping g, each refined in speed to `rtol` on the root
    solved again between the sweep's speeds (Newton from the line between the roots on either side
    on the reduced problem, else the whole eigenproblem's root nearest the tracked one)."""
    points, sets, p = tracked_modes.parameters, tracked_modes.sets, tracked_modes.values

    def root_at(j, i, speed):
        ref = sets[i]
        if reduction is not None:  # Newton from the line between the sweep's roots on either side
            after = sets[min(i + 1, len(sets) - 1)]
            t = (speed - points[i]) / (points[i + 1] - points[i]) if i + 1 < len(sets) else 0.0
            p0 = (1.0 - t) * ref.values[j:j + 1] + t * after.values[j:j + 1]
            q0 = (1.0 - t) * ref.vectors[:, j:j + 1] + t * after.vectors[:, j:j + 1]
        found = reduction(speed).continue_roots(p0, q0) if reduction is not None else None
        if found is not None:
            return found[0][0]
        w, Xq = _roots(matrices(speed), n)
        cost = pairing_cost(ref.values[j:j + 1], ref.vectors[:, j:j + 1], w, Xq, weight=weight)[0]
        return w[int(np.argmin(cost))]

    def damping_at(j, i, speed):
        root = root_at(j, i, speed)
        # a real root has no frequency, so no flutter crossing (see the p-k method)
        return np.nan if root.imag == 0.0 else float(damping_from_eigenvalues(root, speed, b)[0])

    crossings = []
    for c in find_crossings(points, g, damping_at, threshold=threshold, eligible=p.imag > 0, rtol=rtol,
                            describe=describe):
        root = root_at(c.mode, c.index, c.parameter)
        crossings.append(Crossing("flutter", c.mode, c.parameter, abs(root.imag) / (2 * math.pi),
                                  abs(root.imag) * b / c.parameter, c.direction, complex(root)))
    return crossings


def _unstable_at_first_speed(system, mode, speed, p, g, b, fit, threshold, reasons):
    """The modes already unstable at the first speed (roots p, dampings g there) judged on the
    aerodynamics' own Q(k) by p-k: where p-k agrees (or cannot check) the flutter speed lies below
    the speeds, a reason put first in `reasons`; where p-k finds the mode stable it is the rational
    fit's error, an artefact (returned, a list of str) and no evidence of flutter."""
    reduced = np.abs(p.imag) * b / speed
    extrapolated = reduced > fit[1] * (1.0 + 1e-9) if fit is not None else np.zeros(p.shape, dtype=bool)
    artefacts = []
    unstable = np.flatnonzero((p.imag > 0) & (g > threshold))
    table = _on_the_table(system, mode, speed, p) if unstable.size else None
    for j in unstable[::-1]:
        where = (f"at k = {reduced[j]:.4g}, outside the fitted reduced frequencies {fit[0]:g}-{fit[1]:g}"
                 if extrapolated[j] else f"at k = {reduced[j]:.4g}" + (", inside the fitted reduced "
                                                                       "frequencies" if fit else ""))
        refit = (f"refit over k {fit[0]:g}-{1.2 * reduced[j]:.3g} to judge that mode" if extrapolated[j]
                 else "refit with more lag terms to judge that mode")
        if isinstance(table, str) or table[j][1] > threshold:
            # unstable on the table too (or not checkable there): the flutter speed lies below the speeds
            check = (f"p-k on the aerodynamics' own Q(k) could not check it: {table}" if isinstance(table, str)
                     else f"p-k on {table[j][2]} agrees")
            reasons.insert(0, f"mode {j + 1} is already unstable at the first speed {speed:g} (g = "
                              f"{g[j]:.3g}, {where}; {check}): its flutter speed lies below the speeds; "
                              "start lower")
        else:  # stable on the table: the rational fit's error, no evidence of flutter, and the sweep goes on
            artefacts.insert(0, f"mode {j + 1} is unstable at the first speed {speed:g} (g = {g[j]:.3g}) "
                                f"{where}, but p-k on {table[j][2]} finds it stable there: "
                                f"a fit artefact, not flutter ({refit})")
    return artefacts


def _beyond_the_fit(crossings, fit):
    """Artefacts: the crossings whose reduced frequency lies beyond the range the rational fits were
    fitted over (extrapolated), a list of str."""
    artefacts = []
    for c in crossings:
        if fit is not None and c.reduced_frequency > fit[1]:
            kind = c.kind if c.kind != "flutter" else "flutter onset" if c.direction > 0 else "recovery"
            artefacts.append(f"the {kind} of mode {c.mode + 1} at {c.speed:.6g} has k = "
                             f"{c.reduced_frequency:.4g}, outside the fitted {fit[0]:g}-{fit[1]:g} (extrapolated)")
    return artefacts


def _divergences(points, p, matrices, reduction, statics, rtol):
    """Static divergence crossings: where det A (the product of the roots) changes sign between the
    sweep's speeds, refined to `rtol`, each on the real root nearest 0 (the root nearest 0 if none
    is real). ``statics``: the reduced problem's -T(0) already made at the sweep's speeds."""

    def static(speed):  # det A = prod of roots
        if reduction is None:
            return matrices(speed)
        return statics[speed] if speed in statics else reduction(speed).static()

    crossings = []
    for speed, _ in find_divergence(points, static, rtol=rtol):
        i = min(int(np.searchsorted(points, speed)), points.size - 1)
        real = np.flatnonzero(p[i].imag == 0)
        j = int(real[np.argmin(np.abs(p[i, real]))]) if real.size else int(np.argmin(np.abs(p[i])))
        crossings.append(Crossing("divergence", j, speed, 0.0, 0.0, 1, 0j))
    return crossings


def _sweep_result(system, final, b, fit, crossings, speed_unit, length_unit, **verdict):
    """The FlutterResult of the requested speeds `final` (tracked modes), its modes labelled by their
    frequency at the first speed and the roots beyond the fitted reduced frequencies marked."""
    labels = [f"mode {j + 1} ({frequency_text(abs(w.imag) / (2 * math.pi), system.units, '.4g')} at "
              f"{final.parameters[0]:g})" for j, w in enumerate(final.values[0])]
    result = FlutterResult("statespace", final.parameters, final.values, semichord=b,
                           eigenvectors=final.vectors, crossings=crossings, speed_unit=speed_unit,
                           length_unit=length_unit, labels=labels, **verdict)
    # the roots whose reduced frequency lies beyond the fitted range, where the rational fit extrapolates
    result.extrapolated = np.abs(result.eigenvalues.imag) * b / result.speeds > fit[1] * (1.0 + 1e-9) \
        if fit is not None else np.zeros(result.eigenvalues.shape, dtype=bool)
    return result


def _check_resolved(system, mode, speeds):
    """Refuse speeds at which the air's stiffness hides the structure's in round-off (as p-k does,
    :meth:`~aeroelastic.flutter.model.FrequencyDomainModel.check_resolved`) on the system's reference Q(k),
    where its aerodynamic blocks make a p-k model (a state-space block alone has no Q(k) to compare; tables on
    different k grids, or a table with a matched Mach number, make none, and the state space sweeps them)."""
    from .graph_model import frequency_domain_model

    if not any(hasattr(c, "gaf") and hasattr(c, "semichord") for c in system.components):
        return
    try:
        model = frequency_domain_model(system, mode=mode)
    except ParameterError:
        return  # no p-k model of these blocks: nothing to compare with, the sweep goes on without the check
    model.check_resolved(speeds)


def _on_the_table(system, mode, speed, roots):
    """Per state-space root at ``speed``: (p-k root, its g, words) of the p-k root on the aerodynamics' own
    Q(k) (the table the rational functions were fitted to, or the exact law) paired with it (closest in the
    complex plane, one each), or why p-k could not be solved there."""
    from .graph_model import frequency_domain_model
    from .pk_method import pk_roots

    try:
        model = frequency_domain_model(system, mode=mode)
        p, k, g = pk_roots(model, speed)
    except AeroelasticError as exc:
        return str(exc)
    _, pair = linear_sum_assignment(np.abs(roots[:, None] - p[None, :]))
    top = model.k_max
    out = []
    for i in pair:
        beyond = (f", beyond the table's last k = {top:g}, where p-k continues it linearly"
                  if top is not None and k[i] > top * (1.0 + 1e-9) else "")
        words = (f"the {'tabulated' if top is not None else 'exact'} Q(k) (g = {g[i]:.3g} at "
                 f"{frequency_text(abs(p[i].imag) / (2 * math.pi), system.units, '.4g')}, k = {k[i]:.4g}{beyond})")
        out.append((complex(p[i]), float(g[i]), words))
    return out


def _fitted_range(system):
    """(lowest, highest) reduced frequency the aerodynamic blocks' rational fits were fitted over, or None."""
    grids = [np.asarray(c.model.k, dtype=float) for c in system.components
             if hasattr(c, "model") and getattr(c.model, "k", None) is not None]
    if not grids:
        return None
    return float(min(k.min() for k in grids)), float(max(k.max() for k in grids))


def _semichord(system):
    """Reference semichord of the aerodynamic components (for k = omega b / V)."""
    chords = {float(c.model.semichord) for c in system.components if hasattr(c, "model")
              and hasattr(c.model, "semichord")}
    if len(chords) != 1:
        raise ParameterError(f"system {system.name!r} has {len(chords)} aerodynamic reference semichords "
                             f"{sorted(chords)}: the state-space sweep needs exactly one")
    return chords.pop()


def _units(system):
    from ..units import SYSTEMS

    u = SYSTEMS.get(system.units or "", {})
    return u.get("speed", "speed unit"), u.get("length", "length unit"), u.get("density", "density unit")
