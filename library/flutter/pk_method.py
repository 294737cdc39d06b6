"""The p-k method of flutter analysis, in Nastran's form.

With ``Q(k) = Q_R + i Q_I``, harmonic motion gives ``i Q_I x = Q_I (i omega x) / omega``,
and with ``omega = k V / b``, ``q / omega = rho b V / (2 k)``. The p-k method
evaluates the aerodynamics (and the hysteretic damping ``i G``) at the current
frequency but lets the root ``p`` be complex::

    [M p^2 + (C + G / omega - rho b V Q_I(k) / (2 k)) p + (K - q Q_R(k))] x = 0,
    omega = k V / b,   q = rho V^2 / 2,

and for each mode solves ``k = Im(p) b / V`` for the root paired with that mode
(by shape and closeness to the previous speed's root). This is
Nastran's PK equation ``[M p^2 + (B - rho REFC V Q_I / (4 k)) p + (K - q Q_R)] u = 0``
with ``REFC = 2 b``, plus the structural damping as an equivalent viscous term
at the root's own frequency. A root that settles on the real axis is a
non-oscillatory (real) root; it is solved with the aerodynamics at ``k_static``
and without ``G``, which has no meaning for non-oscillatory motion. Aerodynamics
that change with the airspeed as well (piston theory at a matched Mach number,
M = V / a) are taken at each speed of the sweep, Q(k; V), so every speed is its
own flight condition, as in the state space.

The damping reported is Nastran's: ``g = 2 Re p / Im p`` for oscillatory roots,
``g = 2 b Re p / (V ln 2)`` for real roots (see :mod:`aeroelastic.flutter.result`).
"""

import math

import numpy as np
from scipy.optimize import brentq, linear_sum_assignment

from ..errors import AnalysisError, ParameterError
from ..progress import Ticker
from ..units import frequency_text, system_of_speed_unit
from ..validation import checked, finite_array
from .model import K_STATIC, check_model
from .result import Crossing, FlutterResult, damping_from_eigenvalues
from .tracking import (COARSE_RATIO, ModeSet, find_crossings, find_divergence, mac, pairing_cost, settled,
                       swaps_cannot_hide_flutter, track_modes, tracking_doubts, undecided)

__all__ = ["pk_method", "pk_roots"]


class _PK:
    """The p-k eigenproblem of one model, solved mode by mode at one speed."""

    def __init__(self, model, k_static, rtol, max_iter):
        self.model = model
        self.k_static = k_static
        # Q_R(0) once, unless it changes with the speed (a matched Mach number)
        self.q_static = None if model.speed_dependent else model.Q(0.0).real
        self.rtol = rtol
        self.max_iter = max_iter
        n = model.n
        self.n = n
        self.minv = np.linalg.inv(model.M)
        self.zeros, self.eye = np.zeros((n, n)), np.eye(n)
        omega, vectors = model.natural_modes()
        self.omega0, self.vectors0 = omega, vectors
        # Root magnitude that counts as "far" when roots are paired with modes.
        self.scale = max(float(np.max(omega)), 1e-12)

    def roots(self, speed, k, oscillatory):
        """All 2n roots p (rad/s) and displacement shapes of the p-k matrix at (V, k)."""
        m = self.model
        q = m.dynamic_pressure(speed)
        gaf = m.Q(k, speed)
        damping = m.C - m.density * m.semichord * speed * gaf.imag / (2.0 * k)
        if oscillatory:
            damping = damping + m.G * m.semichord / (k * speed)
        stiffness = m.K - q * gaf.real
        a = np.block([[self.zeros, self.eye], [-self.minv @ stiffness, -self.minv @ damping]])
        p, vec = np.linalg.eig(a)
        keep = p.imag >= 0.0
        return p[keep], vec[: self.n, keep]

    def select(self, j, p, vec, reference, real_only=False):
        """Index of the root that the pairing with the reference modes gives to mode j.

        All reference modes compete for the roots, so that two modes do not take
        the same one. For a real root only mode j and the modes that were real
        already compete: an oscillatory mode must not claim a real root.
        """
        if real_only:
            cand = np.flatnonzero(p.imag == 0.0)
            rows = np.flatnonzero(reference.values.imag == 0.0)
            rows = np.union1d(rows, [j])
        else:
            cand, rows = np.arange(p.size), np.arange(reference.values.size)
        if cand.size == 0:
            return None
        cost = pairing_cost(reference.values[rows], reference.vectors[:, rows], p[cand],
                            vec[:, cand], weight=self.model.M, scale=self.scale)
        if real_only:
            # The two real roots born from one oscillatory pair look alike; take
            # the least stable, as Nastran's summaries do.
            cost -= 1e-3 * np.arctan(p[cand].real / self.scale)[None, :]
        r, c = linear_sum_assignment(cost)
        own = int(np.flatnonzero(rows == j)[0])
        hit = c[r == own]
        return cand[hit[0]] if hit.size else cand[np.argmin(cost[own])]

    def solve_mode(self, speed, j, k0, reference):
        """Converged root of mode j at `speed`: (p, shape, k, is_real).

        Solves ``h(k) = Im(p(k)) b / V - k = 0`` for the root paired with mode j,
        starting at k0 and moving in the direction of ``h`` (towards the nearest
        fixed point, which continues the previous speed's root). Secant steps
        replace the plain fixed-point update ``k <- Im(p) b / V``, which crawls
        where ``dh/dk`` is near 0 (near the speed at which an oscillatory root
        ceases to exist), and a sign change of h is closed by Brent's method.
        """
        ks = self.k_static

        def residual(k):
            p, vec = self.roots(speed, k, oscillatory=True)
            i = self.select(j, p, vec, reference)
            return p[i].imag * self.model.semichord / speed - k, (p[i], vec[:, i])

        k = max(k0, ks)
        h, root = residual(k)
        k_prev = h_prev = None
        for _ in range(self.max_iter):
            if abs(h) <= self.rtol * k:
                return root[0], root[1], k + h, False
            if k <= ks and h < 0.0:
                return self._floor(speed, j, reference, root)
            if h_prev is not None and h * h_prev < 0.0:
                return self._bracketed(residual, k_prev, k, speed, j)
            slope = -1.0 if h_prev is None else (h - h_prev) / (k - k_prev)
            step = -h / slope if slope < 0.0 else 2.0 * abs(k - k_prev) * np.sign(h)
            step = np.clip(step, -10.0 * abs(h), 10.0 * abs(h))
            k_prev, h_prev = k, h
            k = max(k + step, ks)
            h, root = residual(k)
        raise AnalysisError(f"p-k: reduced frequency of mode {j + 1} at V = {speed:.6g} did not "
                            f"converge in {self.max_iter} iterations (last k = {k:.6g}); raise "
                            "max_iter or rtol, or refine the speed steps")

    def _bracketed(self, residual, k_a, k_b, speed, j):
        lo, hi = sorted((k_a, k_b))
        k = brentq(lambda kk: residual(kk)[0], lo, hi, xtol=0.25 * self.rtol * lo,
                   rtol=max(0.25 * self.rtol, 4 * np.finfo(float).eps))
        h, root = residual(k)
        if abs(h) > 1e3 * self.rtol * k:
            raise AnalysisError(f"p-k: mode {j + 1} at V = {speed:.6g} has no continuous "
                                f"reduced-frequency solution near k = {k:.6g} (the root paired with "
                                "it jumps); refine the speed steps")
        return root[0], root[1], k + h, False

    def _floor(self, speed, j, reference, root):
        """Mode j with h < 0 down to k_static: a real root, or a very slow oscillation."""
        if root[0].imag != 0.0:
            return root[0], root[1], root[0].imag * self.model.semichord / speed, False
        p, vec = self.roots(speed, self.k_static, oscillatory=False)
        i = self.select(j, p, vec, reference, real_only=True)
        if i is None:
            raise AnalysisError(f"p-k: mode {j + 1} at V = {speed:.6g} settled on the real axis "
                                "but the matrix has no real root there")
        return p[i], vec[:, i], 0.0, True

    def vacuum(self, speed):
        """Reference set of the first speed: the in-vacuo modes."""
        return ModeSet(1j * self.omega0.astype(complex), self.vectors0.astype(complex),
                       {"k": self.omega0 * self.model.semichord / speed,
                        "real": np.zeros(self.n, bool)})

    def solve(self, speed, reference):
        """All modes at `speed`, each continued from its reference root."""
        if reference is None:
            reference = self.vacuum(speed)
        out = [self.solve_mode(speed, j, reference.data["k"][j], reference) for j in range(self.n)]
        p, vec, k, real = (np.array(x) for x in zip(*out))
        return ModeSet(p, vec.T, {"k": k, "real": real})

    def static_stiffness(self, speed):
        """``K - q Q_R(0)``: singular where a real root passes through p = 0."""
        m = self.model
        static = m.Q(0.0, speed).real if self.q_static is None else self.q_static
        return m.K - m.dynamic_pressure(speed) * static

    def positive_real_roots(self, speed):
        p, _ = self.roots(speed, self.k_static, oscillatory=False)
        return int(np.count_nonzero((p.imag == 0.0) & (p.real > 0.0)))


def _solver(model, k_static, rtol, max_iter):
    """The :class:`_PK` of a model, its settings validated (k_static default: the table's smallest k, else 1e-4)."""
    if k_static is None:
        k_static = model.k_min if model.k_min is not None and model.k_min > 0 else K_STATIC
    if not (math.isfinite(k_static) and k_static > 0.0):
        raise ParameterError(f"k_static must be a small positive reduced frequency, got {k_static!r}")
    if not 0.0 < rtol < 1e-2:
        raise ParameterError(f"rtol must lie in (0, 1e-2), got {rtol!r}")
    if int(max_iter) != max_iter or max_iter < 1:
        raise ParameterError(f"max_iter must be a positive integer, got {max_iter!r}")
    return _PK(model, float(k_static), rtol, int(max_iter))


def _check_speeds(speeds):
    v = finite_array(speeds, "speeds")
    if v.ndim != 1 or v.size < 2:
        raise ParameterError("speeds must be a 1-D array of at least two airspeeds")
    if not np.all(np.isfinite(v)) or v[0] <= 0.0 or np.any(np.diff(v) <= 0.0):
        raise ParameterError("speeds must be positive, finite and strictly increasing, e.g. "
                             "np.linspace(10, 300, 30)")
    return v


def pk_roots(model, speed, *, k_static=None, rtol=1e-9, max_iter=200):
    """The p-k roots of every mode at one speed, each continued from its in-vacuo mode.

    The check of a single flight condition on the model's own Q(k) (a table,
    continued linearly beyond its last reduced frequency, or an analytic law),
    without a sweep: e.g. whether a root another method finds unstable is
    unstable on the table.

    Parameters
    ----------
    model : FrequencyDomainModel
    speed : float
        Airspeed (speed unit), > 0.
    k_static, rtol, max_iter
        As :func:`pk_method`.

    Returns
    -------
    (p, k, g) : ndarrays
        Per in-vacuo mode (in order of natural frequency): the root (rad per
        time unit), its reduced frequency (-) and its damping g (-).
    """
    check_model(model)
    speed = _check_speeds([speed, 2.0 * speed])[0]
    solved = _solver(model, k_static, rtol, max_iter).solve(speed, None)
    g = damping_from_eigenvalues(solved.values, speed, model.semichord)[0]
    return solved.values, solved.data["k"], g


@checked
def pk_method(model, speeds, *, k_static=None, rtol=1e-9, max_iter=200, damping_threshold=1e-8,
              crossing_rtol=1e-6, coupling_threshold=1e-9, min_mac=0.5, margin=0.5,
              max_refinements=6):
    """Flutter and static divergence by the p-k method (Nastran's PK form).

    Parameters
    ----------
    model : FrequencyDomainModel
        The aeroelastic model.
    speeds : array_like
        Increasing airspeeds (speed unit), at least two.
    k_static : float, optional
        Reduced frequency standing in for k = 0 in the real roots (-), whose
        damping term ``Q_I / k`` has no value at 0; no oscillatory root is
        solved below it. Defaults to the smallest tabulated k of a table, else
        1e-4. The divergence stiffness ``K - q Q_R(0)`` uses k = 0 itself.
    rtol : float
        Convergence tolerance of each root's reduced frequency (relative).
    max_iter : int
        Iterations allowed per root and speed.
    damping_threshold : float
        Sign changes of g with ``|g|`` below this on both sides are ignored (-).
    crossing_rtol : float
        Relative tolerance of the flutter and divergence speeds.
    coupling_threshold : float
        In-vacuo modes whose aerodynamic coupling
        (:meth:`FrequencyDomainModel.aerodynamic_coupling`) is below this are
        not searched for flutter (their g is round-off) (-).
    min_mac, margin, max_refinements
        Mode tracking settings, see :func:`~aeroelastic.flutter.track_modes`;
        speeds inserted by the tracking are not reported.

    Returns
    -------
    FlutterResult
        ``method="pk"``, one row per speed, one column per in-vacuo mode (in
        order of natural frequency), with flutter crossings (oscillatory roots
        only) and divergence crossings (real roots through 0). With no flutter
        crossing after a tracking left ambiguous or a sign change not refined,
        ``undecided`` says so (modes swapped there may hide a crossing), unless no
        labelling of the roots has an onset: ``settled`` then says why "none" stands.
    """
    check_model(model)
    v = _check_speeds(speeds)
    pk = _solver(model, k_static, rtol, max_iter)
    model.check_resolved(v, pk.k_static)  # before the sweep: past it the tracking halves steps on round-off

    # the roots at one speed, with progress on stderr for long sweeps
    solve = Ticker("flutter (p-k): speeds solved", v.size).counting(pk.solve)

    with tracking_doubts() as reasons:
        tracked, crossings = _pk_sweep(pk, v, solve, model, damping_threshold, crossing_rtol, coupling_threshold,
                                       dict(min_mac=min_mac, margin=margin, max_refinements=max_refinements))
    sets, points = tracked.sets, tracked.parameters
    real = tracked.data("real")
    g = damping_from_eigenvalues(tracked.values, points[:, None], model.semichord)[0]
    evidence = swaps_cannot_hide_flutter(tracked.values, g, ~real, damping_threshold) if reasons.swaps else None
    # an oscillatory root unstable from the start: its onset lies below the speeds, so "none" would be wrong
    for j in np.flatnonzero(~real[0] & (g[0] > damping_threshold))[::-1]:
        reasons.insert(0, f"mode {j + 1} is already unstable at the first speed {points[0]:g} {model.speed_unit} "
                          f"(g = {g[0, j]:.3g}): "
                          "its flutter speed lies below the speeds; start lower")
    for speed, shape in find_divergence(points, pk.static_stiffness, rtol=crossing_rtol):
        step = 10 * crossing_rtol * speed
        # A root that only touches zero leaves the count unchanged; call it an onset.
        direction = int(np.sign(pk.positive_real_roots(speed + step) -
                                pk.positive_real_roots(speed - step))) or 1
        i = min(int(np.searchsorted(points, speed)), points.size - 1)
        candidates = np.flatnonzero(real[i]) if np.any(real[i]) else np.arange(model.n)
        corr = mac(shape[:, None], sets[i].vectors[:, candidates], model.M)[0]
        crossings.append(Crossing("divergence", int(candidates[np.argmax(corr)]), speed, 0.0, 0.0,
                                  direction, 0j))

    final = tracked.only_requested()
    system = system_of_speed_unit(model.speed_unit)
    labels = [f"mode {j + 1} ({frequency_text(w / (2 * math.pi), system, '.4g')} in vacuo)"
              for j, w in enumerate(pk.omega0)]
    k_final = final.data("k")
    return FlutterResult("pk", final.parameters, final.values, semichord=model.semichord,
                         reduced_frequencies=k_final, eigenvectors=final.vectors,
                         crossings=crossings, speed_unit=model.speed_unit,
                         length_unit=model.length_unit, labels=labels,
                         undecided=undecided(crossings, reasons, evidence),
                         settled=settled(crossings, reasons, evidence, speed_unit=model.speed_unit))


def _pk_sweep(pk, v, solve, model, damping_threshold, crossing_rtol, coupling_threshold, tracking):
    """The tracked p-k roots over speeds v and their flutter crossings."""
    def describe(speed):
        return f"{speed:.6g} {model.speed_unit}"

    tracked = track_modes(v, solve, weight=model.M, **tracking, max_ratio=COARSE_RATIO, describe=describe)
    sets, points = tracked.sets, tracked.parameters
    p = tracked.values
    real = tracked.data("real")
    g, _ = damping_from_eigenvalues(p, points[:, None], model.semichord)

    def damping_at(j, i, speed):
        root, _, _, is_real = pk.solve_mode(speed, j, sets[i].data["k"][j], sets[i])
        # a real root has no frequency: its g (Nastran's 2 sigma b / (V ln 2)) changes sign at divergence,
        # which is not a flutter crossing
        return np.nan if is_real else damping_from_eigenvalues(root, speed, model.semichord)[0]

    active = model.aerodynamic_coupling(pk.vectors0, speeds=v[[0, -1]]) > coupling_threshold
    crossings = []
    for c in find_crossings(points, g, damping_at, threshold=damping_threshold, active=active,
                            eligible=~real, rtol=crossing_rtol, describe=describe):
        root, _, kk, _ = pk.solve_mode(c.parameter, c.mode, sets[c.index].data["k"][c.mode],
                                       sets[c.index])
        crossings.append(Crossing("flutter", c.mode, c.parameter, float(root.imag / (2 * math.pi)),
                                  float(kk), c.direction, complex(root)))
    return tracked, crossings

