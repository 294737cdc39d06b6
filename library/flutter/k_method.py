"""The k-method (V-g method) of flutter analysis.

For a chosen reduced frequency k the motion is assumed harmonic, and the complex
stiffness is multiplied by ``(1 + i g)``, an artificial structural damping that
makes harmonic motion possible at every speed::

    (1 + i g) (K + i G) x + i omega C x = omega^2 [M + rho b^2 / (2 k^2) Q(k)] x,

using ``q / omega^2 = rho b^2 / (2 k^2)``. With ``A(k) = M + rho b^2 Q(k) / (2 k^2)``
this is the generalized eigenproblem ``(K + i G) x = Lambda A(k) x`` with
``Lambda = omega^2 / (1 + i g)``, so that::

    g = -Im Lambda / Re Lambda,   omega^2 = |Lambda|^2 / Re Lambda,   V = omega b / k.

g is the damping the structure would need beyond its own ``G`` for the motion to
be neutrally stable: g > 0 means the actual system is unstable, and to first
order g equals the p-k damping ``2 Re p / Im p``. Flutter is where g crosses 0,
and there (only there) the solution is an exact solution of the flutter equation.
A viscous ``C`` makes the problem nonlinear in omega; each root is then found by
fixed-point iteration on omega. So do aerodynamics that change with the airspeed
as well (piston theory at a matched Mach number, M = V / a): at a given k each
root's speed ``V = omega b / k`` is where Q is taken, ``A(k; omega b / k)``, and
each root is found at its own speed, where it solves the flutter equation of
that flight condition, by secant steps on V from the previous k's root. A root
whose speed comes out below ``lowest_speed`` (subsonic, where piston theory has
no load) has no solution at that k and is reported NaN; roots are followed up
from there as k falls, and one still below it at the lowest k is an error (with
Van Dyke's factor, infinite at M = 1, no root leaves that speed: use p-k).
"""

import math

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

from ..errors import AnalysisError, ParameterError
from ..progress import Ticker
from ..units import frequency_text, system_of_speed_unit
from ..validation import checked, finite_array
from .model import check_model
from .result import Crossing, FlutterResult
from .tracking import (ModeSet, find_crossings, mac, pairing_cost, settled, swaps_cannot_hide_flutter, track_modes,
                       tracking_doubts, undecided)

__all__ = ["k_method"]


def _check_k(model, k):
    check_model(model)
    if k is None:
        if model.k_max is None:
            raise ParameterError("k is required: the aerodynamic data are not a table, so give "
                                 "the reduced frequencies to sweep, e.g. k=np.geomspace(2, 0.02, 80)")
        k = np.geomspace(model.k_max, max(model.k_min, 1e-3 * model.k_max), 100)
    k = np.unique(finite_array(k, "k").ravel())[::-1]
    if k.size < 2:
        raise ParameterError("k must hold at least two distinct reduced frequencies")
    if not np.all(np.isfinite(k)) or k[-1] <= 0.0:
        raise ParameterError(f"k must be positive and finite (k = omega b / V), got minimum {k[-1]!r}")
    return k


@checked
def k_method(model, *, k=None, damping_threshold=1e-8, crossing_rtol=1e-6, coupling_threshold=1e-9,
             min_mac=0.5, margin=0.5, max_refinements=6, max_iter=100):
    """Flutter by the k-method: artificial damping g needed at each reduced frequency.

    Parameters
    ----------
    model : FrequencyDomainModel
        The aeroelastic model.
    k : array_like, optional
        Reduced frequencies to sweep (-); they are visited from high to low
        (low to high speed). Defaults to 100 log-spaced values over the range of
        a tabulated ``model.aero``; required otherwise.
    damping_threshold : float
        Sign changes of g with ``|g|`` below this on both sides are ignored (-).
    crossing_rtol : float
        Relative tolerance of the flutter speed; the crossing is refined in k.
    coupling_threshold : float
        Modes whose relative aerodynamic coupling
        (:meth:`FrequencyDomainModel.aerodynamic_coupling`) is below this are
        not searched for flutter (-).
    min_mac, margin, max_refinements
        Mode tracking settings, see :func:`~aeroelastic.flutter.track_modes`.
    max_iter : int
        Iterations of the frequency fixed point when the model has viscous damping.

    Returns
    -------
    FlutterResult
        ``method="k"``; one row per reduced frequency (high to low), each mode
        with its own speed ``V = omega b / k``. ``damping`` is the artificial g;
        the stored eigenvalues are ``omega (g/2 + i)``. Roots with no real
        frequency (``Re Lambda <= 0``) are NaN. Rigid-body modes (no
        stiffness) have ``Lambda = 0`` and are not searched. Static divergence
        (k = 0, where no oscillatory root goes) is solved directly by
        :meth:`FrequencyDomainModel.divergence`. With no flutter crossing after
        a tracking left ambiguous or a sign change not refined, ``undecided``
        says so (modes swapped there may hide a crossing).
    """
    ks = _check_k(model, k)
    model.check_resolved_k(ks)
    if int(max_iter) != max_iter or max_iter < 1:
        raise ParameterError(f"max_iter must be a positive integer, got {max_iter!r}")
    problem = _Eigenproblem(model, max_iter)
    solve = Ticker("flutter (k): reduced frequencies solved", ks.size).counting(problem)  # progress on stderr
    with tracking_doubts() as doubts:
        tracked = track_modes(ks, solve, weight=model.M, min_mac=min_mac, margin=margin,
                              max_refinements=max_refinements, describe=_k_text).only_requested()
    g = tracked.data("g")
    omega = tracked.data("omega")
    speeds = omega * model.semichord / ks[:, None]
    finite = np.unique(speeds[np.isfinite(speeds)])   # the speeds the roots span (speed-dependent Q)
    if model.speed_dependent:
        _check_above_lowest_speed(model, tracked, problem, finite, ks)
    looked_at = finite[[0, -1]] if model.speed_dependent else None
    active = (model.aerodynamic_coupling(tracked.sets[0].vectors, speeds=looked_at) > coupling_threshold) \
        & ~problem.rigid
    crossings, refinements = _flutter_crossings(model, ks, g, tracked, solve, active, damping_threshold,
                                                crossing_rtol)
    # k -> 0 is V -> infinity for every oscillatory root, so divergence comes
    # from the static problem, which needs no speed at all (a speed-dependent Q:
    # searched over the speeds the roots span)
    for speed, shape in model.divergence(finite):
        mode = int(np.argmax(mac(shape[:, None], problem.vectors0, model.M)[0]))
        crossings.append(Crossing("divergence", mode, speed, 0.0, 0.0, 1, 0j))
    reasons = (doubts + refinements).prefixed("in reduced frequency k: ")
    reasons[:0] = _unstable_where_first_seen(model, ks, g, speeds, active, damping_threshold)
    # the elastic roots only: the rigid columns have no k-method root at all
    elastic = problem.elastic
    evidence = swaps_cannot_hide_flutter(tracked.values[:, elastic], g[:, elastic],
                                         np.ones_like(g[:, elastic], bool), damping_threshold) if reasons.swaps else None
    system = system_of_speed_unit(model.speed_unit)
    labels = [f"mode {j + 1} ({frequency_text(w / (2 * math.pi), system, '.4g')} in vacuo)"
              for j, w in enumerate(problem.omega0)]
    return FlutterResult("k", speeds, omega * (0.5 * g + 1j), semichord=model.semichord, damping=g,
                         reduced_frequencies=np.repeat(ks[:, None], g.shape[1], axis=1),
                         eigenvectors=tracked.vectors, crossings=crossings,
                         speed_unit=model.speed_unit, length_unit=model.length_unit, labels=labels,
                         undecided=undecided(crossings, reasons, evidence), settled=settled(crossings, reasons, evidence))


def _k_text(k):
    return f"k = {k:.6g}"


class _Eigenproblem:
    """The k-method's roots at one reduced frequency, ``(K + i G) x = Lambda A(k) x``, called as
    ``solve(k, reference)`` by :func:`track_modes`: a :class:`ModeSet` of sqrt(Lambda) over all N
    columns (the rigid ones NaN with their in-vacuo shapes), data "g", "omega" (and "speed", where
    each root was solved, with a speed-dependent Q)."""

    def __init__(self, model, max_iter):
        self.model, self.max_iter = model, max_iter
        self.stiffness = model.K + 1j * model.G
        self.omega0, self.vectors0 = model.natural_modes()
        self.viscous = bool(np.any(model.C))
        self.rho_b2 = model.density * model.semichord ** 2
        # lowest speed of speed-dependent aerodynamics, a hair above it (at it the Mach number is exactly 1)
        self.floor = model.lowest_speed * (1.0 + 1e-9)
        # A mode without stiffness has Lambda = 0 at every k (K x = 0 for x in the
        # rigid subspace), so the k-method says nothing about rigid-body modes; they
        # are reported as NaN with their in-vacuo shapes, not tracked.
        self.rigid = self.omega0 <= 1e-6 * self.omega0.max()
        self.elastic = np.flatnonzero(~self.rigid)
        if self.elastic.size == 0:
            raise ParameterError("K has no stiffness: the k-method needs elastic modes; use pk_method")

    def inertia(self, kk, speed=None):
        """``A = M + rho b^2 Q / (2 k^2)`` at reduced frequency kk; with a speed-dependent Q, Q at `speed`
        (speed unit), less ``i C / omega`` (``omega = speed k / b``) with viscous damping."""
        model = self.model
        a = model.M + self.rho_b2 / (2.0 * kk ** 2) * model.Q(kk, speed)
        return a - 1j * model.C * model.semichord / (speed * kk) if self.viscous and speed is not None else a

    def roots(self, kk, inertia):
        """(omega, g, vectors, Lambda) of every root with inertia matrix `inertia`; NaN without a real frequency."""
        lam, vec = scipy.linalg.eig(self.stiffness, inertia)
        with np.errstate(divide="ignore", invalid="ignore"):
            g = -lam.imag / lam.real
            omega = np.sqrt(np.abs(lam) ** 2 / lam.real)
        bad = ~(lam.real > 0.0) | ~np.isfinite(omega)
        g[bad], omega[bad] = np.nan, np.nan
        return omega, g, vec, lam

    def own_speeds(self, kk, reference, lam):
        """The elastic roots at kk, each at its own speed: continued from the reference's roots and speeds,
        at the first k from the roots of A at the lowest elastic mode's speed."""
        if reference is None:
            speed0 = np.full(lam.size, self._first_speed(kk))
        else:
            columns = np.flatnonzero(np.isfinite(reference.data["speed"]))
            lam, speed0 = reference.values[columns] ** 2, reference.data["speed"][columns]
        found = [_own_speed(kk, l0, v0, lambda v: self.inertia(kk, v), self.roots, self.model, self.max_iter,
                            self.floor) for l0, v0 in zip(lam, speed0)]
        omega, g, vec, lam, speed = zip(*found)
        return np.array(omega), np.array(g), np.array(vec).T, np.array(lam), np.array(speed)

    def _first_speed(self, kk):
        """The lowest elastic mode's speed at kk, not below the aerodynamics' lowest speed."""
        return max(self.omega0[self.elastic].min() * self.model.semichord / kk, self.floor)

    def __call__(self, kk, reference):
        model, elastic = self.model, self.elastic
        # without C the roots of the undamped A (a speed-dependent Q at the lowest elastic mode's speed, from
        # which each root moves to its own)
        first = self._first_speed(kk) if model.speed_dependent else None
        base = model.M + self.rho_b2 / (2.0 * kk ** 2) * model.Q(kk, first)
        omega, g, vec, lam = self.roots(kk, base)
        keep = np.argsort(np.abs(lam))[self.rigid.sum():]
        omega, g, vec, lam = omega[keep], g[keep], vec[:, keep], lam[keep]
        if model.speed_dependent:
            omega, g, vec, lam, speed = self.own_speeds(kk, reference, lam)
        elif self.viscous:
            omega, g, vec, lam = _viscous_fixed_point(kk, base, omega, g, vec, lam, self.roots, model, self.max_iter)
        all_omega = np.full(model.n, np.nan)
        all_g = np.full(model.n, np.nan)
        all_lam = np.zeros(model.n, complex)
        all_vec = self.vectors0.astype(complex)
        # Elastic roots fill the elastic columns, first in in-vacuo order;
        # the tracking pairs them from then on.
        _, order = linear_sum_assignment(-mac(self.vectors0[:, elastic], vec, model.M))
        all_omega[elastic], all_g[elastic] = omega[order], g[order]
        all_lam[elastic], all_vec[:, elastic] = lam[order], vec[:, order]
        data = {"g": all_g, "omega": all_omega}
        if model.speed_dependent:   # where each root was solved: the next k continues from there
            data["speed"] = np.full(model.n, np.nan)
            data["speed"][elastic] = speed[order]
        # sqrt(Lambda) (rad/s), not omega, is tracked: it is continuous in k,
        # whereas omega runs off to infinity as Re Lambda -> 0.
        return ModeSet(np.sqrt(all_lam), all_vec, data)


def _check_above_lowest_speed(model, tracked, problem, finite, ks):
    """With a speed-dependent Q: refuse roots still at the lowest speed at the lowest k (never followed
    up from it), or roots spanning fewer than two speeds."""
    last = tracked.sets[-1].data
    stuck = [j + 1 for j in problem.elastic if not np.isfinite(last["omega"][j]) and last["speed"][j] <= problem.floor]
    if stuck or finite.size < 2:
        raise AnalysisError(f"k-method: the roots of mode(s) {', '.join(map(str, stuck or problem.elastic + 1))} "
                            f"never rise above the lowest speed {model.lowest_speed:.6g} of the speed-dependent "
                            f"aerodynamics down to k = {ks[-1]:.4g}: each root is followed up from there as k "
                            "falls, and these have no real frequency there or never settle above it (with Van "
                            "Dyke's factor, infinite at M = 1, none does); sweep lower k, or use the p-k or "
                            "state-space method")


def _flutter_crossings(model, ks, g, tracked, solve, active, threshold, rtol):
    """The flutter crossings (sign changes of g of the active modes, refined in k to a tenth of `rtol`,
    the roots solved again by `solve`) and the doubts met refining them (a jump or a NaN instead of a
    crossing)."""

    def damping_at(j, i, kk):
        ref = tracked.sets[i]
        s = solve(kk, ref)
        best = np.argmin(pairing_cost(ref.values[[j]], ref.vectors[:, [j]], s.values, s.vectors,
                                      weight=model.M, scale=np.nanmax(np.abs(ref.values)))[0])
        return s.data["g"][best], s.data["omega"][best]

    with tracking_doubts() as refinements:  # a jump or a NaN instead of a crossing
        found = find_crossings(ks, g, lambda j, i, kk: damping_at(j, i, kk)[0],
                               threshold=threshold, active=active, rtol=0.1 * rtol, describe=_k_text)
    crossings = []
    for c in found:
        _, w = damping_at(c.mode, c.index, c.parameter)
        crossings.append(Crossing("flutter", c.mode, float(w * model.semichord / c.parameter),
                                  float(w / (2.0 * math.pi)), float(c.parameter), c.direction,
                                  complex(1j * w)))
    return crossings, refinements


def _unstable_where_first_seen(model, ks, g, speeds, active, threshold):
    """A reason for each active mode already unstable where its root first appears: its onset lies below
    the speeds swept."""
    reasons = []
    for j in np.flatnonzero(active):
        seen = np.flatnonzero(np.isfinite(g[:, j]))
        if seen.size and g[seen[0], j] > threshold:
            reasons.append(f"mode {j + 1} is already unstable at its lowest speed {speeds[seen[0], j]:.6g} "
                           f"(g = {g[seen[0], j]:.3g} at k = {ks[seen[0]]:.4g}): its flutter speed lies below "
                           "the speeds swept" + (f", where the aerodynamics (defined above {model.lowest_speed:g})"
                                                 " have no root" if model.speed_dependent else ""))
    return reasons


def _viscous_fixed_point(kk, inertia, omega, g, vec, lam, roots, model, max_iter):
    """Each root of ``(1 + i g) (K + iG) x = omega^2 (A - i C / omega) x`` from the C = 0 root."""
    out_w, out_g, out_v, out_l = omega.copy(), g.copy(), vec.copy(), lam.copy()
    for j in range(omega.size):
        w = omega[j]
        for _ in range(max_iter):
            if not (np.isfinite(w) and w > 0.0):
                out_w[j] = out_g[j] = np.nan
                break
            w_new, g_new, v_new, l_new = roots(kk, inertia - 1j * model.C / w)
            best = np.argmax(mac(out_v[:, [j]], v_new, model.M)[0])
            out_g[j], out_v[:, j], out_l[j] = g_new[best], v_new[:, best], l_new[best]
            converged = abs(w_new[best] - w) <= 1e-12 * abs(w)
            w = w_new[best]
            if converged:
                break
        else:
            raise AnalysisError(f"k-method with viscous damping: the frequency of root {j} at "
                                f"k = {kk:.6g} did not converge in {max_iter} iterations; "
                                "raise max_iter or model the damping as structural g")
        out_w[j] = w
    return out_w, out_g, out_v, out_l


def _own_speed(kk, lam0, speed0, inertia, roots, model, max_iter, floor):
    """One root of the k-method at the speed of its own frequency, where Q depends on the speed.

    At reduced frequency kk the root continued from ``lam0`` (its Lambda at the start) has the frequency
    ``omega(V)`` with Q taken at V; it solves the flutter equation where ``h(V) = omega(V) b / kk - V``
    vanishes. Secant steps on h from ``speed0`` (the plain fixed point ``V <- omega b / kk`` crawls where
    the slope of ``omega b / kk`` in V is near 1), each step's root the one nearest the last (in
    sqrt(Lambda), as the tracking compares them). ``inertia(V)`` is ``A`` with Q at V; a root whose speed
    falls below `floor` (speed unit) has no solution at this k.

    Returns
    -------
    (omega, g, vector, Lambda, speed) : the root and the speed it was last solved at; omega and g are NaN
    where it has no solution (below the floor, or no real frequency).
    """
    b = model.semichord
    speed, last = max(float(speed0), floor), complex(lam0)
    previous = None
    for _ in range(max_iter):
        w, g, vec, lam = roots(kk, inertia(speed))
        j = int(np.argmin(np.abs(np.sqrt(lam.astype(complex)) - np.sqrt(complex(last)))))
        last, root = lam[j], (w[j], g[j], vec[:, j], lam[j])
        if not np.isfinite(w[j]):
            return np.nan, np.nan, vec[:, j], lam[j], speed
        h = w[j] * b / kk - speed
        if abs(h) <= 1e-12 * speed:
            return (*root, speed)
        if speed <= floor and h < 0.0:   # settles below the lowest speed: no root of this branch at kk
            return np.nan, np.nan, vec[:, j], lam[j], speed
        slope = None if previous is None else (h - previous[1]) / (speed - previous[0])
        previous = (speed, h)
        step = h if slope is None or slope == 0.0 else -h / slope   # the first step the plain fixed point
        speed = max(speed + step, floor)
    raise AnalysisError(f"k-method with a speed-dependent Q (a matched Mach number): a root at k = {kk:.6g} "
                        f"did not settle at its own speed in {max_iter} iterations (last V = {speed:.6g}); "
                        "raise max_iter, or use the p-k or state-space method")
