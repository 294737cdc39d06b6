"""The bounded-force theorem: what the outer linear system decides about a stepwise-linear model.

A switching element whose force differs from one linear law by a bounded
amount makes the model an *outer linear system driven by a bounded force*:

    y' = A y + sum_j b_j u_j(t),     |u_j(t)| <= G_j,

with A the state matrix of the model with every such element replaced by its
outer law, b_j the state-space direction of element j's force (its flange
spread through the inverse inertia) and u_j = k_j s_j - f_j(s_j) the
difference between the outer law and the element's. The elements covered:

* :class:`~aeroelastic.components.FreeplaySpring` (either law, any offset and
  preload): outer law k s, ``G = k (|c| + delta) + P``;
* :class:`~aeroelastic.components.PiecewiseLinearSpring` whose two outer
  slopes are equal: outer law k_0 s, G the largest |k_0 s - f(s)| (reached at
  a breakpoint, the difference being piecewise linear and constant outside).

Then, with ``sigma`` the largest real part of A's eigenvalues
(:func:`bounded_force_theorem`):

* **sigma < 0 (below the outer flutter speed): every motion is bounded.** By
  the variation-of-constants formula each coordinate q_i obeys

      |q_i(t)| <= |(e^(A t) y0)_i| + sum_j G_j integral_0^t |h_ij(tau)| d tau
               <= |(e^(A t) y0)_i| + sum_j G_j ||h_ij||_1,

  with h_ij(t) = e_i^T e^(A t) b_j the outer system's impulse response. The
  first term decays; the second, the *ultimate bound*, holds every attractor:
  no limit cycle, no motion, is larger. "Divergent" is impossible there.
* **sigma > 0 (above it): past an escape amplitude the growth is unbounded.**
  With lambda an eigenvalue of real part sigma > 0 and w its left eigenvector
  (w^H A = lambda w^H), the modal amplitude z = w^H y obeys
  z' = lambda z + w^H sum_j b_j u_j, so d|z|/dt >= sigma |z| - beta with
  beta = sum_j |w^H b_j| G_j. Once |z| > beta / sigma (the *escape
  amplitude*), |z(t)| >= (|z(t0)| - beta/sigma) e^(sigma (t - t0)) + beta/sigma
  grows without bound: divergence is proven, not waited for.

``sigma = 0`` (an undamped outer system, no air) decides neither. A model with
loads, prescribed motion or other nonlinear forces is outside the theorem, and
so is an element it does not cover; :func:`bounded_force_theorem` then says
why it does not apply.
"""

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import AnalysisError, ParameterError

__all__ = ["OuterSystem", "TheoremReading", "bounded_force_theorem", "outer_flutter_speed", "outer_system"]

# the real part of an eigenvalue counts as zero within this fraction of its modulus (the eigensolver's
# backward error on A is a few eps ||A||; 1e-9 leaves room for the condition of the eigenvalue)
_NEUTRAL = 1e-9
# the impulse response is integrated until its analytic tail bound falls below this fraction of the
# integral, with this many samples per shortest period or decay time of its modes
_TAIL, _SAMPLES = 1e-6, 64
_BLOCK = 256  # times of an L1 norm's grid evaluated together (_l1_norms_to)


@dataclass(frozen=True)
class OuterSystem:
    """The outer linear system of a compiled model and its bounded forces.

    Attributes
    ----------
    A : ndarray
        State matrix of the outer system (1/time unit).
    forces : list of (str, ndarray, float)
        Per element: its name, the state-space direction b_j of its force, and
        the force bound G_j (force or moment).
    mode : tuple
        The mode key whose state matrix is the outer system's.
    """

    A: np.ndarray
    forces: list
    mode: tuple


def _element_bound(comp):
    """(mode index of the outer law, force bound G) of a covered element, or a reason string.

    An element the theorem covers says so itself, by its ``outer_force_bound()``
    (:class:`~aeroelastic.components.FreeplaySpring`,
    :class:`~aeroelastic.components.PiecewiseLinearSpring`)."""
    bound = getattr(comp, "outer_force_bound", None)
    if bound is None:
        return f"{comp.name} ({type(comp).__name__}) is not an element the theorem covers"
    return bound()


def outer_system(system):
    """The outer linear system of a stepwise-linear model, or the reason it has none.

    Parameters
    ----------
    system : CompiledSystem

    Returns
    -------
    OuterSystem or str
        The outer system, or why the theorem does not apply (no switching
        element, one it does not cover, loads, prescribed motion or other
        nonlinear forces, massless coordinates).
    """
    comps = system.switching.components
    if not comps:
        return "the model has no switching element: it is linear"
    if system.has_forcing or system._drivers or system.is_dae:
        return ("the model has loads, prescribed motion, nonlinear forces or massless coordinates besides its "
                "switching elements")
    key, bounds = [], []
    for comp in comps:
        got = _element_bound(comp)
        if isinstance(got, str):
            return got
        key.append(got[0])
        bounds.append(got[1])
    key = tuple(key)
    A = system.state_matrix(key)[0]
    n = system.n_coordinates
    forces = []
    for comp, bound in zip(comps, bounds):
        flows = np.zeros(system.n_extended)
        np.add.at(flows, system.port_indices(comp.name), comp.spread_force(1.0))
        b = np.zeros(system.n_states)
        b[n:2 * n] = system.solve_inertia(flows[:n])
        forces.append((comp.name, b, float(bound)))
    return OuterSystem(A, forces, key)


@dataclass(frozen=True)
class TheoremReading:
    """What the bounded-force theorem says of a model at one flight condition.

    Attributes
    ----------
    applies : bool
        False when the model is outside the theorem (``reason`` says why) or
        its outer system is neutrally stable.
    reason : str
        The statement in words, with its numbers.
    growth_rate : float or None
        sigma, the largest real part of the outer system's eigenvalues (1/time unit).
    ultimate_bound : dict or None
        Below the outer flutter speed: ``coordinate -> sum_j G_j ||h_ij||_1``
        (coordinate unit, rad for rotations), the bound every attractor lies in.
    escape : float or None
        Above it: beta / sigma, the modal amplitude |w^H y| past which the
        growth is unbounded.
    left_vector : ndarray or None
        w, normalized so that w^H v = 1 for the right eigenvector v.
    right_vector : ndarray or None
        v: along the mode, a modal amplitude |z| is a coordinate amplitude
        ``2 |z v_i|`` (a complex pair) or ``|z v_i|`` (a real root).
    """

    applies: bool
    reason: str
    growth_rate: float | None = None
    ultimate_bound: dict | None = None
    escape: float | None = None
    left_vector: np.ndarray | None = None
    right_vector: np.ndarray | None = None
    _outer: OuterSystem | None = None
    _eig: tuple | None = None

    def modal_amplitude(self, y):
        """|w^H y| of states ``y`` (one state, or rows of states)."""
        return np.abs(np.asarray(y) @ self.left_vector.conj())

    def escape_amplitude(self, coordinate_index):
        """The escape amplitude as an amplitude of one coordinate along the unstable mode."""
        lam = self._eig[0][np.argmax(self._eig[0].real)]
        return (2.0 if lam.imag else 1.0) * self.escape * abs(self.right_vector[coordinate_index])

    def escaped(self, solution):
        """First time (time unit) at which the history's modal amplitude passes the escape amplitude, or None."""
        if self.escape is None:
            return None
        past = np.flatnonzero(self.modal_amplitude(solution.y) > self.escape)
        return float(solution.t[past[0]]) if past.size else None

    def peak_bound(self, y0, coordinate_index, t_from=0.0):
        """sup over t >= t_from of the bound on |q_i(t)| from the state y0 at t = 0: the largest
        |(e^(A t) y0)_i| plus the ultimate bound (coordinate unit); None above the outer flutter speed."""
        if self.ultimate_bound is None:
            return None
        lam, V, W = self._eig
        weights = (W.conj().T @ np.asarray(y0, dtype=float)) * V[coordinate_index]
        t = t_from + _grid(lam, _horizon(lam, np.abs(weights), 1e-9))
        free = np.abs((np.exp(np.outer(t, lam)) @ weights).real).max(initial=0.0)
        name = list(self.ultimate_bound)[coordinate_index]
        return float(free + self.ultimate_bound[name])


def _horizon(lam, weights, tail):
    """A time after which sum_k w_k e^(Re lam_k t) / |Re lam_k| < tail * sum_k w_k / |Re lam_k| (time unit)."""
    sigma = -lam.real
    live = weights > 0
    if not live.any():
        return 0.0
    slowest = sigma[live].min()
    return float(np.log(1.0 / tail) / slowest) if slowest > 0 else np.inf


def _grid(lam, horizon):
    """Sample times over [0, horizon]: _SAMPLES per shortest period or decay time of the modes that live that long."""
    scale = np.abs(lam)
    # the modes that decay within a sample of the horizon's thousandth do not need resolving
    slow = -lam.real * 1e-3 * horizon < 50.0
    fastest = scale[slow & (scale > 0)].max(initial=1.0)
    step = 2.0 * np.pi / fastest / _SAMPLES
    n = int(min(max(horizon / step, 256), 2_000_000))
    return np.linspace(0.0, horizon, n + 1)


def _l1_norms(lam, residues):
    """integral_0^inf |h_j(t)| dt of stable impulse responses h_j(t) = Re sum_k r_jk e^(lam_k t), one a row
    of ``residues`` (all of one system's coordinates: the same poles).

    h keeps its sign between its zeros, so the integral is the sum of |H(b) - H(a)| over the pieces
    between them, H(t) = Re sum_k r_k (e^(lam_k t) - 1) / lam_k its exact primitive: the zeros are
    bracketed on a grid fine against the slowest-decaying modes' frequencies and refined by Newton's
    method, up to the time T where the tail bound sum |r_k| e^(sigma_k T) / |sigma_k| is _TAIL of the
    crude bound sum |r_k| / |sigma_k|, and that tail is added. Modes too fast for the grid are
    bounded by their own |r_k| / |sigma_k| and added whole (the triangle inequality), so the result
    is an upper bound to round-off. The rows with the same T share the grid and its exponentials, made
    once for all of them (the most of the work: a grid of 10^4 to 10^5 times by the poles)."""
    residues = np.atleast_2d(residues)
    weights = np.abs(residues)
    crude = np.sum(weights / -lam.real, axis=1)
    horizons = [_horizon(lam, w / -lam.real, _TAIL) if c != 0.0 else None for w, c in zip(weights, crude)]
    out = np.zeros(len(residues))
    for T in sorted({T for T in horizons if T is not None}):
        rows = [j for j, h in enumerate(horizons) if h == T]
        out[rows] = _l1_norms_to(lam, residues[rows], T)
    return out


def _l1_norms_to(lam, residues, T):
    """:func:`_l1_norms` of rows whose horizon is T."""
    t = _grid(lam, T)
    step = t[1] - t[0]
    fast = np.abs(lam) * step > np.pi / 8
    lam_s, r_s = lam[~fast], residues[:, ~fast]

    def h(x, r, nu=0):
        return (np.exp(np.outer(x, lam_s)) @ (r * lam_s ** nu)).real

    def H(x, r):
        return ((np.exp(np.outer(x, lam_s)) - 1.0) @ (r / lam_s)).real

    # the exponentials a block of _BLOCK times at a time, each e^(lam t_i) as e^(lam t_b) e^(lam (t_i - t_b)) from
    # the block's start t_b: a complex product in place of a complex exponential, and the block's exponentials
    # still in cache for its two products (the whole grid's were 310 MB at 144 states)
    values, primitive = np.empty((len(t), len(residues))), np.empty((len(t), len(residues)))
    within = np.exp(np.outer(t[:_BLOCK] - t[0], lam_s))
    coefficients, integrals = r_s.T, (r_s / lam_s).T
    for lo in range(0, len(t), _BLOCK):
        hi = min(lo + _BLOCK, len(t))
        grid = within[:hi - lo] * np.exp(t[lo] * lam_s)
        values[lo:hi] = (grid @ coefficients).real
        grid -= 1.0
        primitive[lo:hi] = (grid @ integrals).real
    out = np.empty(len(residues))
    for j, r in enumerate(r_s):
        v, p = values[:, j], primitive[:, j]
        change = np.flatnonzero(np.sign(v[1:]) * np.sign(v[:-1]) < 0)
        total = float(np.abs(np.diff(p)).sum())
        if change.size:
            a, b = t[change], t[change + 1]
            ha, hb = v[change], v[change + 1]
            root = a - ha * (b - a) / (hb - ha)
            for _ in range(4):  # Newton from the secant's root; h is smooth between samples
                slope = h(root, r, 1)
                root = np.clip(root - np.where(slope != 0, h(root, r) / np.where(slope != 0, slope, 1.0), 0.0), a, b)
            Hr = H(root, r)
            total += float(np.sum(np.abs(Hr - p[change]) + np.abs(p[change + 1] - Hr)
                                  - np.abs(p[change + 1] - p[change])))
        w = np.abs(residues[j])
        tail = float(np.sum(w * np.exp(lam.real * T) / -lam.real))
        out[j] = total + tail + float(np.sum(w[fast] / -lam[fast].real))
    return out


def bounded_force_theorem(system):
    """The bounded-force theorem at the system's flight condition.

    Parameters
    ----------
    system : CompiledSystem
        At one speed (``system.at(speed=V)``).

    Returns
    -------
    TheoremReading
        Below the outer flutter speed the ultimate bound of every coordinate;
        above it the escape amplitude; otherwise ``applies=False`` and why.
    """
    outer = outer_system(system)
    if isinstance(outer, str):
        return TheoremReading(False, f"the bounded-force theorem does not apply: {outer}")
    lam, V = scipy.linalg.eig(outer.A)
    if not np.all(np.isfinite(lam)):
        raise AnalysisError("the outer system's eigenvalues are not finite")
    sigma = float(lam.real.max())
    if abs(sigma) <= _NEUTRAL * np.abs(lam).max(initial=1.0):
        return TheoremReading(False, f"the outer linear system is neutrally stable (largest real part {sigma:.3g}): "
                                     "the bounded-force theorem bounds nothing", growth_rate=sigma)
    W = np.linalg.inv(V).conj().T  # columns: left eigenvectors with W^H V = I
    if sigma < 0:
        totals = np.zeros(len(system.coordinates))
        for _, b, G in outer.forces:  # every coordinate's response to the force at once
            totals += G * _l1_norms(lam, V[:len(system.coordinates)] * (W.conj().T @ b))
        bound = dict(zip(system.coordinates, totals.tolist()))
        words = ", ".join(f"|{name}| <= {value:.6g}" for name, value in bound.items())
        return TheoremReading(True, f"the outer linear system is stable (largest real part {sigma:.6g} per time unit): "
                                    f"every motion is bounded, ultimately {words}", growth_rate=sigma,
                              ultimate_bound=bound, _outer=outer, _eig=(lam, V, W))
    k = int(np.argmax(lam.real))
    w, v = W[:, k], V[:, k]
    beta = sum(abs(np.vdot(w, b)) * G for _, b, G in outer.forces)
    escape = beta / sigma
    return TheoremReading(True, f"the outer linear system is unstable (growth rate {sigma:.6g} per time unit): "
                                f"past the escape amplitude |w^H y| = {escape:.6g} the growth is unbounded",
                          growth_rate=sigma, escape=escape, left_vector=w, right_vector=v, _outer=outer,
                          _eig=(lam, V, W))


def outer_flutter_speed(system, speeds):
    """The lowest speed in ``speeds`` at which the outer linear system becomes unstable, located to round-off.

    Parameters
    ----------
    system : CompiledSystem
    speeds : array_like
        Increasing scan (speed unit); the crossing is bracketed on it and
        refined by Brent's method on the largest real part.

    Returns
    -------
    float or None
        The outer flutter speed (speed unit), None when the outer system is
        stable over the whole scan.

    Raises
    ------
    ParameterError
        When the theorem does not apply, or the outer system is already
        unstable at the lowest speed.
    """
    speeds = np.asarray(speeds, dtype=float)
    if speeds.ndim != 1 or speeds.size < 2 or np.any(np.diff(speeds) <= 0):
        raise ParameterError(f"speeds must be at least two increasing speeds, got {speeds!r}")
    outer = outer_system(system)
    if isinstance(outer, str):
        raise ParameterError(f"no outer flutter speed: {outer}")

    def roots(v):
        return np.linalg.eigvals(system.at(speed=v).state_matrix(outer.mode)[0])

    def sigma(v):
        return float(roots(v).real.max())

    values = [sigma(v) for v in speeds]
    if values[0] > 0:
        raise ParameterError(_unstable_at_lowest(roots, speeds[0]))
    for a, b, sa, sb in zip(speeds[:-1], speeds[1:], values[:-1], values[1:]):
        if sa <= 0 < sb:
            return float(scipy.optimize.brentq(sigma, a, b, xtol=1e-12 * b, rtol=1e-14))
    return None


def _unstable_at_lowest(roots, speed):
    """Why the outer system is unstable at the lowest speed of a scan, and what to do about it."""
    words = f"the outer linear system is already unstable at the lowest speed {speed:g}"

    def real_rate(v):
        lam = roots(v)
        return float(lam[np.abs(lam.imag) <= _NEUTRAL * np.abs(lam).max()].real.max(initial=-np.inf))

    # a real root still unstable at a hundredth of the speed: a static instability whose rate falls like the
    # speed (a free rigid body's pitch about a centre of mass aft of its neutral point), unstable at any speed
    rate, low = real_rate(speed), real_rate(0.01 * speed)
    if rate > 0 and low > 0:
        return (f"{words}: a non-oscillatory root (growth rate {rate:.3g} per time unit), still unstable at "
                f"{0.01 * speed:g} ({low:.3g} per time unit), a static instability at every speed (a free rigid-body "
                "mode's, such as an unrestrained aircraft's pitch): no speed is free of divergence; restrain that "
                "motion (a constraint on the rigid-body freedoms) to obtain the divergence speed of the rest")
    top = roots(speed)
    top = top[np.argmax(top.real)]
    kind = "oscillatory" if abs(top.imag) > _NEUTRAL * abs(top) else "non-oscillatory"
    return f"{words} (a {kind} root, growth rate {top.real:.3g} per time unit): lower the scan"
