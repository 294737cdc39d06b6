"""The compiled inner loop of exact propagation: modes y' = A y + c stepped by
matrix-vector products, switches located on the exact trajectory.

Between switches the solution is y(t0 + tau) = Phi(tau) y0 + Gamma(tau) c with
Phi = exp(A tau). Each mode's ``Phi(h)`` and ``Gamma(h) c`` for its sampling
step ``h`` are made once (:class:`ModeTable`), so a step costs one n x n
matrix-vector product plus the guards, which are affine in the state for
stepwise-linear elements (``g = G y + g0``, one small product). Where a guard
changes sign within a step, the trajectory over the step is its Taylor series
about the step's start, ``y(t0 + s h) = sum_k W_k s^k`` with ``W_0 = y0``,
``W_1 = h (A y0 + c)`` and ``W_k = (h / k) A W_(k-1)``, summed until the terms
are below round-off (a few tens of matrix-vector products, no matrix
exponential). A guard is then the scalar polynomial ``sum_k (G W_k) s^k``
whose root a Newton iteration, kept inside a bracket and falling back to
bisection, finds to round-off; its derivative is exact. The state at the switch
is the same series, summed from the nearest eighth of the step, which the
mode's tables of Phi at h / 2, h / 4 and h / 8 reach, or in a mode with a
well-conditioned real modal basis y = T z two products with T^-1 and T, its
exponential exact from the eigenvalues (:func:`state_at`, :func:`modal_state`).

Crossings cannot be missed between samples, whatever the step: over a step
the guard is an exact exponential-polynomial, whose values and rates at both
samples give its cubic Hermite interpolant, within M h^4 / 384 of it for M a
bound of its fourth derivative over the step (from the rates at the step's
start and a norm bound of the higher ones, :meth:`ModeTable._guard_series`;
a few products of a guard's row with the state). Only a step where the
interpolant so widened reaches zero, or where a guard changes sign, is looked
at on the trajectory's series: :func:`first_root` subdivides it until each
piece is cleared by the same bound or holds one root, and returns the first.
A guard the loop has just switched onto starts at zero and rises; its return
to zero (a short bounce, as the ever shorter bounces of a contact) is the same
test on the series divided by s. A dip that stays within round-off of the
surface (by 1e-12 (1 + |g0|), g0 the guard's offset) is a graze and does not
switch, at any step: a tangency is decided the same way at every sampling.

The switch itself is resolved here as :func:`aeroelastic.transient.simulation._resolve`
does (transitions, the velocity projection of a constrained mode, the new
mode's guards read by their time derivatives), from a transition table the
caller fills mode by mode; a transition the table does not hold yet is handed
back to the caller.

A batch of runs on one table (:meth:`Propagator.run_batch`) steps the members
that are in one mode together: their states advance as one matrix-matrix
product ``Y Phi(h)'``, their guards' values, rates and the rows their screening
reads as one more (:func:`run_gemm`); a member whose guards may fall within the
step is handed to :func:`run` from the step's start, which locates its
switches on its own series as in its own run, and rejoins after its next
step that crosses nothing.

A summary's peaks (``peak`` of :meth:`Propagator.run_batch`) are the samples'
magnitudes and, for each coordinate with a rate state, its turning points
between samples: where the rate changes sign over a step, the coordinate's
extremum on its own Taylor series over the step (rows made as the guards',
:meth:`ModeTable.turning_rows`), found as a guard's root is
(:func:`turning_peaks`); in a batch, only where the cubic through the samples, widened by a bound of its error
from the sizes of the state's rate in the mode's modal basis (carried through the member's steps), could
change a peak. The same turning points give such a coordinate's
least and largest values from ``keep_from`` on (a Run's ``span``), exact,
which its amplitude in a summary's verdict is read from.

The same source runs compiled by numba or as plain Python over numpy arrays
(``AEROELASTIC_NUMBA=0``, or numba missing): both do the same arithmetic up to
the order of summation in the matrix-vector products.
"""

import math
import threading
import weakref

import numpy as np

from ..budget import check_steps
from ..errors import ParameterError, SolverError
from .content_cache import ContentCache, content_key
from .instants import Instants
from .kernels import use_numba
from .modal_basis import modal_basis

#: Return codes of :func:`run`.
DONE, SWITCH, EXCEEDED, OUT_FULL, EVENTS_FULL, NO_SERIES, REJOIN = range(7)
MAX_TERMS = 60
#: Default sampling (:meth:`ModeTable._sampling_step`): samples per cycle of the fastest oscillation, and the
#: growth of the Taylor series' terms over a step allowed before it is halved (digits lost to their cancelling).
#: The crossings do not need 40 (they are found at any step); the record does: without requested output times the
#: samples are the Solution's record, and the readings of it (classify's frequency, amplitude, growth) are a
#: spline through them. At 10 a cycle the decay test's frequency read 1.6e-4 off and a marched cycle's amplitude
#: 3.3e-4 low (2e-6 at 20) with every switch time unchanged to 1e-13 s, and the same readings of a dense record
#: agreed to 1e-13.
POINTS_PER_CYCLE = 40.0
#: The same with ``sampling="motion"`` (a summary's, its verdict read from its second half): the amplitudes are
#: then exact (the coordinates' turning points on the trajectory, :func:`turning_peaks`), the rest of the
#: reading (crossing times, the returns' states, the envelope) a Hermite cubic through the samples, within
#: (2 pi / 20)^4 / 384 = 2.5e-5 of the least-damped oscillation's amplitude at 20: forty times below the reading's
#: tolerance (1e-3), where 10 would leave 2.5. On the 64 stabilator starts, the verdicts and periods at 10, 20 and
#: 80 agreed, the frequencies to 6e-9 and the amplitudes to 1.3e-12.
MOTION_POINTS_PER_CYCLE = 20.0
SERIES_GROWTH = 100.0
#: Taylor terms of a guard over a step evaluated exactly in the bound of its fourth derivative (the rest bounded in
#: norm): a fifth to a half of a stiff step's series
LEADING = 20
#: Blocks of rows (one row per guard slot) of what :func:`screen` reads at a batch member's state from the batch's
#: matrix product (:meth:`ModeTable.screen_rows`): values, rates, three derivative rows and the Taylor terms 4 to
#: LEADING - 1. At 144 states the screening reaches those terms at nearly every step (its norm bounds are far too
#: wide for the lag states' decays), and summed one member at a time they cost more than the step's own product
SCREEN_BLOCKS = 5 + LEADING - 4
#: Smallest system whose batch products carry those Taylor terms: below, the screening needs them at few steps and
#: the product's extra columns cost more than they save. Measured on the stabilator's 64-history summary batch: 48
#: states 8.1 -> 9.3 ms a history with them, 144 states 34.6 -> 27.0 ms (one process, alternating, at load 1)
SCREEN_TERMS_STATES = 100
#: A turn of a coordinate is refined on the trajectory when its Hermite cubic's extremum comes within the smaller
#: of its fourth-derivative bound (M w^4 / 384, :func:`turning_peaks`) and this fraction of the window's range so far
#: of that range's side: the norm bound alone passed nearly every turn (1 900 a 48-state history against 1 050);
#: the cubic is off by a quarter of a swing only where the swing is sampled about three times a cycle. The
#: stabilator's amplitudes at 10 and 80 samples a cycle agree to 1.3e-12 with it
QUARTER = 0.25
#: A turn's root (its coordinate's rate falling through zero, :func:`turning_peaks`) is taken at the first Newton
#: step inside its bracket shorter than this fraction of the step: Newton converges there in about 3 iterations, and
#: ran on to 16 on average until the root was bracketed to the last bit. Only the coordinate's value at the root is
#: kept, off the extremum by f''(s) ds^2 / 2 for a root ds away, below 1e-18 of its swing for ds <= 1e-9 (a step
#: past quadratic convergence leaves far less): the 64 stabilator starts' peaks and amplitudes moved by at most
#: 2.1e-16 relative (one rounding)
SETTLED = 1e-9
_EPS = np.finfo(float).eps
#: Largest system whose modes' neighbours are made with them (:meth:`ModeTable._build_neighbours`): a switch into
#: a mode not made yet is handed back to Python, measured 1.7 ms at load 8 on Fig. 2 (its fresh run 11.2 -> 7.7 ms
#: without its two), against 0.7 ms for a mode's build at 6 states, 0.9 at 12 and 2.3 at 48
NEIGHBOURS_STATES = 16
#: Halving tables of a mode (:func:`state_at`): Phi and Gamma c at h / 2, ..., h / 2^HALVINGS, made for systems of
#: at least HALVING_STATES states. A switch's state from them costs 1 to 3 products and 11 to 16 series terms at
#: the stabilator's 48 and 144 states against 19 to 34 terms over the whole step (its batch's step loop 10.1 -> 8.8
#: ms a history at 48 states, 38.5 -> 28.5 ms at 144, measured in one process; 4 or 5 halvings gain no more);
#: below, the whole step's series costs less than the tables' expm and squarings
HALVINGS = 3
HALVING_STATES = 16


def affine(M, x, b, out):
    """out = M x + b."""
    np.dot(M, x, out=out)
    out += b


def affine_t(MT, x, b, out):
    """out = MT' x + b: a matrix stored transposed, as the mode tables hold the
    n x n ones, so that the compiled loop runs along contiguous columns."""
    np.dot(MT.T, x, out=out)
    out += b


def product_t(MT, x, out):
    """out = MT' x."""
    np.dot(MT.T, x, out=out)


def assign(out, x):
    """out[:] = x; in numba a loop, as numba's slice assignment checks shapes and overlap at every call (with
    the products' own, 0.7 ms of Fig. 2's 3.2 ms step loop)."""
    out[:] = x


def take_row(M, r, out):
    """out[:] = M[r] (a view of the row is not made: see :func:`run_gemm`)."""
    out[:] = M[r]


def _take_row_loops(M, r, out):
    for i in range(out.shape[0]):
        out[i] = M[r, i]


def put_row(M, r, x):
    """M[r] = x."""
    M[r] = x


def _put_row_loops(M, r, x):
    for i in range(x.shape[0]):
        M[r, i] = x[i]


def copy_row(M, r, out, q):
    """out[q] = M[r]."""
    out[q] = M[r]


def _copy_row_loops(M, r, out, q):
    for i in range(out.shape[1]):
        out[q, i] = M[r, i]


def _assign_loops(out, x):
    for i in range(out.shape[0]):
        out[i] = x[i]


def _affine_t_loops(MT, x, b, out):
    assign(out, b)
    for j in range(MT.shape[0]):
        xj = x[j]
        for i in range(MT.shape[1]):
            out[i] += MT[j, i] * xj


def _product_t_loops(MT, x, out):
    out[:] = 0.0
    for j in range(MT.shape[0]):
        xj = x[j]
        for i in range(MT.shape[1]):
            out[i] += MT[j, i] * xj


def _affine_loops(M, x, b, out):
    for i in range(M.shape[0]):
        acc = b[i]
        for j in range(M.shape[1]):
            acc += M[i, j] * x[j]
        out[i] = acc


def series(AT, c, y, h, W, scratch):
    """Taylor coefficients W[k] of y(t0 + s h) about y = y(t0); their number,
    or 0 when MAX_TERMS do not reach round-off."""
    n = y.shape[0]
    W[0, :] = y
    affine_t(AT, y, c, scratch)
    big = 0.0
    for i in range(n):
        W[1, i] = h * scratch[i]
        big = max(big, abs(y[i]), abs(W[1, i]))
    small = 0
    for k in range(2, MAX_TERMS):
        product_t(AT, W[k - 1], scratch)
        size = 0.0
        for i in range(n):
            W[k, i] = scratch[i] * (h / k)
            size = max(size, abs(W[k, i]))
        big = max(big, size)
        small = small + 1 if size <= _EPS * 1e-3 * big else 0
        if small == 2 or size == 0.0:
            return k + 1
    return 0

def coefficients(G, g0, j, W, K, a):
    for k in range(K):
        acc = g0[j] if k == 0 else 0.0
        for i in range(W.shape[1]):
            acc += G[j, i] * W[k, i]
        a[k] = acc

def poly(a, K, first, s):
    """(p, p') of p(s) = sum_{k >= first} a[k] s^(k - first)."""
    p, dp = 0.0, 0.0
    for k in range(K - 1, first - 1, -1):
        dp = dp * s + p
        p = p * s + a[k]
    return p, dp

def falling_root(a, K, first, lo, hi, settled=0.0):
    """Root of p (see poly) in [lo, hi] with p(lo) > 0 >= p(hi): Newton kept
    in the bracket, bisection when it leaves it or stalls. With ``settled`` > 0 the first Newton step inside the
    bracket no longer than it ends the iteration (:func:`turning_peaks`, where the root is an extremum's place
    and only its value is kept)."""
    s = hi
    p_lo = poly(a, K, first, lo)[0]
    p_hi = poly(a, K, first, hi)[0]
    if p_lo > p_hi:
        s = lo + (hi - lo) * p_lo / (p_lo - p_hi)  # regula falsi start
    for _ in range(200):
        p, dp = poly(a, K, first, s)
        if p > 0.0:
            lo = s
        else:
            hi = s
        step = p / dp if dp != 0.0 else np.inf
        nxt = s - step
        if not (lo < nxt < hi):
            nxt = 0.5 * (lo + hi)
        elif abs(step) <= settled:
            return nxt
        if abs(nxt - s) <= 2.0 * _EPS * max(abs(s), 1e-300) or hi - lo <= 2.0 * _EPS * hi:
            return nxt
        s = nxt
    return s

def hermite(p0, p1, m0, m1):
    """(minimum, largest slope) over u in [0, 1] of the cubic with values p0, p1
    and slopes m0, m1 at u = 0, 1 (Hermite's interpolant)."""
    c2 = 3.0 * (p1 - p0) - 2.0 * m0 - m1
    c3 = 2.0 * (p0 - p1) + m0 + m1
    low = min(p0, p1)
    # H' = m0 + 2 c2 u + 3 c3 u^2: its roots in (0, 1) are H's extrema
    if c3 != 0.0:
        disc = c2 * c2 - 3.0 * c3 * m0
        if disc >= 0.0:
            root = np.sqrt(disc)
            for u in ((-c2 + root) / (3.0 * c3), (-c2 - root) / (3.0 * c3)):
                if 0.0 < u < 1.0:
                    low = min(low, p0 + u * (m0 + u * (c2 + u * c3)))
    elif c2 != 0.0:
        u = -m0 / (2.0 * c2)
        if 0.0 < u < 1.0:
            low = min(low, p0 + u * (m0 + u * c2))
    steep = max(m0, m1)
    if c3 < 0.0:  # H' is concave: its largest value may be inside
        u = -c2 / (3.0 * c3)
        if 0.0 < u < 1.0:
            steep = max(steep, m0 + u * (2.0 * c2 + 3.0 * c3 * u))
    return low, steep

def first_root(a, K, first, end, tol, at_end, stack):
    """First root in (0, end] of p (see poly), p(0) > -tol, where p falls below
    -tol (or, when ``at_end``, to p(end) <= 0); 2.0 when it stays above.

    Rigorous up to round-off: over a piece of width w, the cubic Hermite
    interpolant of p and p' at the piece's ends is within M w^4 / 384 of p, and
    its slope within sqrt(3) M w^4 / 216 of w p' (Birkhoff and Priver's
    constants), M a bound of the fourth derivative of p on [0, end] from the
    coefficients. A piece is cleared when the interpolant stays above -tol by
    that margin; a piece that holds a sign change and whose interpolant falls
    throughout by the slope's margin has one root, which falling_root finds; any
    other piece is halved and the left half looked at first, so the root found
    is the first. A dip that stays within round-off of -tol down to pieces of
    1e-12 is a graze and does not switch."""
    big = 0.0
    scale = 1.0
    for k in range(first + 4, K):
        i = k - first
        big += i * (i - 1) * (i - 2) * (i - 3) * abs(a[k]) * scale
        scale *= end
    p_lo, d_lo = poly(a, K, first, 0.0)
    p_hi, d_hi = poly(a, K, first, end)
    top = 0
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3], stack[0, 4], stack[0, 5] = 0.0, end, p_lo, d_lo, p_hi, d_hi
    for _ in range(400):
        if top < 0:
            return 2.0
        lo, hi = stack[top, 0], stack[top, 1]
        p_lo, d_lo, p_hi, d_hi = stack[top, 2], stack[top, 3], stack[top, 4], stack[top, 5]
        top -= 1
        w = hi - lo
        margin = big * w ** 4
        low, steep = hermite(p_lo, p_hi, w * d_lo, w * d_hi)
        full = w <= 1e-12 * end or top + 3 > stack.shape[0]
        if p_hi <= 0.0 if (at_end and hi == end) else p_hi < -tol:
            if steep + margin * (np.sqrt(3.0) / 216.0) < 0.0 or full:
                return falling_root(a, K, first, lo, hi)
        elif low - margin / 384.0 > -tol or full:
            continue  # cleared, or a graze within round-off of the surface
        mid = 0.5 * (lo + hi)
        p_mid, d_mid = poly(a, K, first, mid)
        top += 1
        stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3], stack[top, 4], stack[top, 5] = \
            mid, hi, p_mid, d_mid, p_hi, d_hi
        top += 1
        stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3], stack[top, 4], stack[top, 5] = \
            lo, mid, p_lo, d_lo, p_mid, d_mid
    return 2.0  # 400 pieces without a decision: the guard hugs its surface (a graze within round-off)

def guard_series(Tg, m, j, K, y, a):
    """a[k] = the k-th Taylor coefficient in s of guard j over a step of mode m from y (ModeTable._guard_series),
    for k < K. The rows are held term-fastest, Tg[m, j, i, k]: each coefficient is summed over the states in
    their order as a dot product would, but the K sums advance together, one state at a time, where K dot
    products one after another wait on each addition (latency-bound: 2.7 -> 1.0 us at 144 states, K = 37)."""
    _series_terms(Tg, m, j, 0, K, y, a)


def _series_terms(Tg, m, j, first, last, y, a):
    """a[k] = Tg[m, j, n, k] + sum_i Tg[m, j, i, k] y[i] for first <= k < last (see :func:`guard_series`)."""
    n = y.shape[0]
    for k in range(first, last):
        a[k] = Tg[m, j, n, k]
    for i in range(n):
        yi = y[i]
        for k in range(first, last):
            a[k] += Tg[m, j, i, k] * yi

def derivative(Gd, m, j, k, y):
    """Row k of guard j's derivative rows in mode m (ModeTable._guard_series) at y."""
    n = y.shape[0]
    acc = Gd[m, j, k, n]
    for i in range(n):
        acc += Gd[m, j, k, i] * y[i]
    return acc

def evaluate(W, K, s, out):
    """out = sum_k W[k] s^k (k < K) by Horner's rule for every state at once: each state's sum in the order of
    its own Horner loop, the states advancing together (independent, so the loop vectorizes where one state's
    recurrence at a time waits on each multiply-add)."""
    n = W.shape[1]
    for i in range(n):
        out[i] = 0.0
    for k in range(K - 1, -1, -1):
        for i in range(n):
            out[i] = out[i] * s + W[k, i]

def _pair_gamma(a, w, tau):
    """(p, q) of a 2 x 2 block's Gamma(tau) = (e^(lambda tau) - 1) / lambda = p + i q, lambda = a + i w (w != 0):
    e^z - 1 = expm1(x) - 2 e^x sin(y / 2)^2 + 2 i e^x sin(y / 2) cos(y / 2) for z = x + i y has no cancelling
    beyond its parts' rounding, where e^z - 1 itself would lose log10(1 / |z|) digits (a slow lag's pole)."""
    grow = math.expm1(a * tau)
    sin, cos = math.sin(0.5 * w * tau), math.cos(0.5 * w * tau)
    re, im = grow - 2.0 * (1.0 + grow) * sin * sin, 2.0 * (1.0 + grow) * sin * cos
    size = a * a + w * w
    return (re * a + im * w) / size, (im * a - re * w) / size


def modal_state(TT, TiT, band, zc, y, tau, z, out):
    """out = y(t0 + tau) of y' = A y + c from y = y(t0), A = T L T^-1 (a mode's modal basis, TT = T' and TiT =
    T^-T stored transposed, L's band, zc = T^-1 c: :meth:`ModeTable._modal`), as its increment:
    y + T Gamma(tau) (L z + zc), z = T^-1 y (in ``z``), which is T (exp(L tau) z + Gamma(tau) zc) (Gamma L =
    exp(L tau) - I), two n x n products and a transcendental or three a block. The basis' rounding (about
    cond(T) eps of |y|, :data:`~aeroelastic.solvers.modal_basis.MODAL_CONDITION`) enters through the increment
    alone, which vanishes with tau: the state at a switch near the step's start keeps y's own digits."""
    product_t(TiT, y, z)
    n, i = y.shape[0], 0
    while i < n:
        a, w = band[0, i], band[1, i]
        if w == 0.0:  # a real eigenvalue a: Gamma = (e^(a tau) - 1) / a
            v = a * z[i] + zc[i]
            z[i] = v * (math.expm1(a * tau) / a if a != 0.0 else tau)
            i += 1
        else:  # a pair a +- i w, the block [[a, w], [-w, a]]
            v0 = a * z[i] + w * z[i + 1] + zc[i]
            v1 = a * z[i + 1] - w * z[i] + zc[i + 1]
            p, q = _pair_gamma(a, w, tau)
            z[i], z[i + 1] = p * v0 + q * v1, p * v1 - q * v0
            i += 2
    affine_t(TT, z, y, out)


def state_at(m, y, s, h, PhiT, gam, AT, c, halves, W, scratch, out):
    """y(t0 + s h) over a step of mode m from y into ``out``, for 0 <= s <= 1; False when its series does not
    reach round-off within MAX_TERMS terms. ``halves`` holds the arrays of :meth:`ModeTable.switch_arrays`.
    A mode with a modal basis (KM[m], :meth:`ModeTable._modal`) makes it there, by two products
    (:func:`modal_state`). Else with the mode's halving tables (HalfT, half_gam, KH: Phi and Gamma c at h / 2,
    h / 4, ..., h / 2^HALVINGS) the state is carried to the nearest
    multiple j / 2^HALVINGS of the step by the tables of j's binary digits (a product each) and from there by
    the series over the rest, r h with |r| <= 2^-(HALVINGS + 1) (backwards when r < 0): 11 to 16 terms at the
    stabilator's 48 and 144 states instead of 19 to 34 over the whole step. Without them (KH[m] == 0, a small
    system, where the series costs less than the tables' making) the state's series over the step evaluated
    at s."""
    HalfT, half_gam, KH, TT, TiT, band, zc, KM = halves[:8]
    if KM[m]:
        modal_state(TT[m], TiT[m], band[m], zc[m], y, s * h, scratch, out)
        return True
    if KH[m] == 0:
        K = series(AT[m], c[m], y, h, W, scratch)
        if K:
            evaluate(W, K, s, out)
        return K > 0
    N = 2 ** HalfT.shape[1]
    j = int(np.floor(s * N + 0.5))
    r = s - j / N  # exact: j / N is within a factor of 2 of s when j > 0 (Sterbenz)
    if j == N:
        affine_t(PhiT[m], y, gam[m], out)
    else:
        out[:] = y
        for q in range(HalfT.shape[1]):
            if j & (N >> (q + 1)):
                affine_t(HalfT[m, q], out, half_gam[m, q], scratch)
                out[:] = scratch
    if r == 0.0:
        return True
    K = series(AT[m], c[m], out, r * h, W, scratch)
    if K:
        evaluate(W, K, 1.0, out)
    return K > 0


def violated(m, y, AT, c, G, g0, GA, Gc, look, ng, r, g, d1, d2, out):
    """Guards of mode m that fail at once at y (as simulation._violated):
    below zero beyond round-off, on the surface and leaving it, or falling
    within two Euler steps of ``look``; the number of them."""
    affine_t(AT[m], y, c[m], r)
    big = 0.0
    for i in range(y.shape[0]):
        big = max(big, abs(y[i]))
    for j in range(ng):
        acc, acc1, acc2 = g0[m, j], Gc[m, j], 0.0
        for i in range(y.shape[0]):
            acc += G[m, j, i] * y[i]
            acc1 += GA[m, j, i] * y[i]
            acc2 += GA[m, j, i] * r[i]
        g[j], d1[j], d2[j] = acc, acc1, acc2
        big = max(big, abs(acc))
    tol = 1e-12 * (1.0 + big)
    h = look[m]
    count = 0
    for j in range(ng):
        # nor longer than the guard takes to move by 1e-7 (1 + |g|) at its rate (as guards.violated)
        hj = h
        if abs(d1[j]) * h > 1e-7 * (1.0 + abs(g[j])):
            hj = 1e-7 * (1.0 + abs(g[j])) / abs(d1[j])
        near = g[j] + 2.0 * hj * d1[j] + hj * hj * d2[j]
        on = g[j] <= tol
        leaving = near < g[j]
        if on and near == g[j]:
            leaving = d1[j] < 0.0 or (d1[j] == 0.0 and d2[j] < 0.0)
        # on the surface only the rates decide (as guards.violated): the sign of g there is round-off
        if g[j] < -tol or (on and leaving) or (not on and near < 0.0):
            out[count] = j
            count += 1
    return count

def emit(out_t, out_y, row, n_out, t, y, peak, keep_from, pidx):
    """Output row n_out of member ``row``'s buffers = (t, y) (out_t[row, n_out], out_y[row, n_out]: a batch's
    buffers indexed, not viewed, see :func:`run_gemm`) unless t < keep_from, the magnitudes of y into
    ``peak[:n]`` when it has entries (else it is empty); the number of rows. Buffers narrower than y (a
    summary's window, :meth:`Propagator.run_batch`'s ``narrow``) take the P turning coordinates pidx[:, 0]
    and then their rates pidx[:, 1]."""
    if peak.shape[0]:
        for i in range(y.shape[0]):
            peak[i] = max(peak[i], abs(y[i]))
    if t < keep_from:
        return n_out
    out_t[row, n_out] = t
    if out_y.shape[2] == y.shape[0]:
        for i in range(y.shape[0]):
            out_y[row, n_out, i] = y[i]
    else:
        P = pidx.shape[0]
        for q in range(P):
            out_y[row, n_out, q] = y[pidx[q, 0]]
            out_y[row, n_out, P + q] = y[pidx[q, 1]]
    return n_out + 1

def turning_peaks(Tp, KP, TB, inv_d, pidx, m, y0, y1, frac, h, peak, a, b, t, keep_from, Um, Ms, row):
    """The turning points of the coordinates pidx[:, 0] over a step of mode m from y0 at t to y1 (a fraction
    frac of its step h) into ``peak`` (when it has its three entries a state, :func:`emit`'s): where a
    coordinate's rate, the state pidx[:, 1], changes sign, its extremum on the exact trajectory, a root of the
    rate's Taylor series in s (the coordinate's own, rows Tp[m], KP[m] terms: :meth:`ModeTable.turning_rows`)
    found as the guards' are (:func:`falling_root`), into its magnitude's peak and, from keep_from on, its
    window's least or largest value, as its value at the step's end (the sample there) is; on the step over
    keep_from, its value there too (the window's first).
    A mode without that series (KP[m] == 0) makes the window's values of those coordinates NaN: they are
    then the samples', not exact. A turn is looked at only where it can pass what it would change: the
    extremum of the cubic through the two samples' values and rates (Hermite's) is within M w^4 / 384 of
    the trajectory's over the step (w = frac, M the bound TB[m] of the coordinate's fourth derivative in s
    over the step, from the state's size as the guards' screening bounds theirs), that margin at most half
    the peak and QUARTER of the window's range. A batch member's turn that passes is tested again with M
    from the sizes of the state's rate's blocks in its mode's modal basis, carried through its steps
    (``Um[row]``, ``Ms[row]``: :func:`_modal_entry`, :func:`_modal_advance`; ``row`` < 0 in a single run, which
    has none), within a few times the cubic's actual error where the norm bound is hundreds to millions of
    times it: a turn passed over cannot change a peak or the window's values."""
    n = y0.shape[0]
    # one way out, and KP read whatever the branch: numba then drops the reference counts of the ten arrays
    # passed where this is inlined (returns of their own, or an array last read in one branch, kept them all)
    window = t + frac * h >= keep_from
    K = int(KP[m])
    if peak.shape[0] == 0:  # no peaks kept: nothing to do
        K = 0
    elif K < 3 and window:
        for q in range(pidx.shape[0]):
            peak[n + pidx[q, 0]] = np.nan
    s0 = max((keep_from - t) / h, 0.0)  # where the window starts, as a fraction of the step
    size, reach = -1.0, -1.0
    for q in range(pidx.shape[0] if K >= 3 else 0):
        i, r = pidx[q, 0], pidx[q, 1]
        made = window and 0.0 < s0
        if made:
            guard_series(Tp, m, q, K, y0, a)  # the coordinate's Taylor coefficients, as a guard's from its rows
            _extend(peak, i, poly(a, K, 0, s0)[0])
        if window:
            _extend(peak, i, y1[i])
        if not ((y0[r] > 0.0 and y1[r] <= 0.0) or (y0[r] < 0.0 and y1[r] >= 0.0)):
            continue
        w = frac * h
        top = y0[r] > 0.0  # a maximum: the cubic's largest value
        if top:
            guess = -hermite(-y0[i], -y1[i], -w * y0[r], -w * y1[r])[0]
        else:
            guess = hermite(y0[i], y1[i], w * y0[r], w * y1[r])[0]
        if size < 0.0:
            size = 0.0
            for k in range(n):
                size = max(size, abs(y0[k]) * inv_d[m, k])
        off = (TB[m, q, 0] * size + TB[m, q, 1] * inv_d[m, n]) * frac ** 4 / 384.0
        passes = _turn_passes(guess, off, top, window, peak, n, i)
        if passes and row >= 0 and Ms[row, 6] > 0.0:
            if reach < 0.0:  # the largest size of the states since the member's entry: its samples' peaks'
                reach = 0.0
                for k in range(n):
                    reach = max(reach, peak[k] * inv_d[m, k])
            bound = _modal_turn_bound(TB, m, q, Um, Ms, row, t, h, reach)
            passes = _turn_passes(guess, min(off, bound * frac ** 4 / 384.0), top, window, peak, n, i)
        if not passes:
            continue
        if not made:
            guard_series(Tp, m, q, K, y0, a)
        sign = 1.0 if top else -1.0
        for k in range(K - 1):  # the rate's series, d/ds of the coordinate's, falling through zero
            b[k] = sign * (k + 1) * a[k + 1]
        s = falling_root(b, K - 1, 0, 0.0, frac, SETTLED * frac)
        value = poly(a, K, 0, s)[0]
        peak[i] = max(peak[i], abs(value))
        if window and s >= s0:
            _extend(peak, i, value)


def _turn_passes(guess, off, top, window, peak, n, i):
    """Whether a turn of coordinate i whose cubic's extremum is ``guess`` (a maximum when ``top``), within
    ``off`` of the trajectory's, is looked at (:func:`turning_peaks`)."""
    lo, hi = peak[n + i], peak[2 * n + i]
    passes = abs(guess) + min(off, 0.5 * peak[i]) >= peak[i]
    if window:
        near = min(off, QUARTER * (hi - lo))
        passes = passes or lo > hi or (guess + near >= hi if top else guess - near <= lo)
    return passes


def _modal_turn_bound(TB, m, q, Um, Ms, row, t, h, reach):
    """The bound of turning coordinate q's fourth derivative in s over batch member ``row``'s step of mode m
    from t (:meth:`ModeTable._modal_turn_bounds`): its weights against the sizes of the carried rate's blocks
    (``Um[row]``, :func:`_modal_advance`), widened by their scalings' rounding (8 eps a step), plus the
    allowances of the entry, the steps' products (each step's size at most ``reach``) and the basis' drift
    from Ms[row] (:func:`_modal_entry`)."""
    bound = 0.0
    for k in range(Um.shape[1]):
        bound += TB[m, q, 7 + k] * Um[row, k]
    return bound * (1.0 + 8.0 * _EPS * Ms[row, 5]) + TB[m, q, 2] * Ms[row, 1] + TB[m, q, 3] * Ms[row, 2] \
        + (TB[m, q, 4] * reach + TB[m, q, 5]) * Ms[row, 0] \
        + TB[m, q, 6] * (t - Ms[row, 3] + h) * Ms[row, 2] * Ms[row, 4]


def _modal_entry(b, m, Y, t, inv_d, TiT, band, zc, KM, Um, Ms):
    """A batch member b joining the matrix-matrix steps at (t, Y[b]) in mode m: the sizes of its rate's blocks in
    the mode's modal basis, u = T^-1 (A y + c) = L z + zc (z = T^-1 y), into Um[b] (a real eigenvalue's |u_i|, a
    pair's |(u_i, u_i+1)| at its first column and 0 at its second), and its allowances' accumulators Ms[b]
    restarted (:func:`turning_peaks`, :meth:`ModeTable._modal_turn_bounds`): the steps' count grown by the
    mode's G a step, the entry's size times G^k and G^k, the entry's time, its largest block of u, the steps
    k, and 1 (0 when the mode has no basis)."""
    Ms[b, 6] = 0.0
    if not KM[m]:
        return
    n = Y.shape[1]
    product_t(TiT[m], Y[b], Um[b])  # z = T^-1 y (views: a member's entry, not its steps)
    size, top, i = 0.0, 0.0, 0
    for k in range(n):
        size = max(size, abs(Y[b, k]) * inv_d[m, k])
    while i < n:
        a, w = band[m, 0, i], band[m, 1, i]
        if w == 0.0:
            Um[b, i] = abs(a * Um[b, i] + zc[m, i])
            top = max(top, Um[b, i])
            i += 1
        else:
            u0 = a * Um[b, i] + w * Um[b, i + 1] + zc[m, i]
            u1 = a * Um[b, i + 1] - w * Um[b, i] + zc[m, i + 1]
            Um[b, i], Um[b, i + 1] = math.sqrt(u0 * u0 + u1 * u1), 0.0
            top = max(top, Um[b, i])
            i += 2
    Ms[b, 0], Ms[b, 1], Ms[b, 2], Ms[b, 3], Ms[b, 4], Ms[b, 5], Ms[b, 6] = 0.0, size, 1.0, t, top, 0.0, 1.0


def _modal_advance(b, m, MD, MG, Um, Ms):
    """Member b's carried sizes of its rate's blocks Um[b] over a step of mode m: each scaled by its
    e^(Re lambda h) (MD[m]; exp(L h) on a block is that times a rotation), and its allowances' accumulators
    Ms[b] (:func:`_modal_entry`) grown by MG[m]."""
    if Ms[b, 6] == 0.0:
        return
    for i in range(Um.shape[1]):
        Um[b, i] *= MD[m, i]
    G = MG[m]
    Ms[b, 0] = G * Ms[b, 0] + 1.0
    Ms[b, 1] *= G
    Ms[b, 2] *= G
    Ms[b, 5] += 1.0


def _extend(peak, i, value):
    """The window's least and largest values of coordinate i (peak[n + i], peak[2 n + i], n a third of
    peak's length) made to include a value of its on the trajectory; a NaN (not exact) stays NaN."""
    n = peak.shape[0] // 3
    if value < peak[n + i]:
        peak[n + i] = value
    if value > peak[2 * n + i]:
        peak[2 * n + i] = value


def screen(m, y, g, gn, dg, dgn, on, last, frac, h, g0m, Gd, Fb, inv_d, Tg, KT, watch, v, given, terms):
    """The guards of mode m that can fall within the step from y (values g, rates dg) to the step's end (gn,
    dgn) into ``watch``; their number. ``on`` marks the guards that start on their surface, rising. With
    ``given``, the guards' values, rates and derivative rows at y are read from ``v`` (one row of
    :func:`run_gemm`'s ``Y ST + S0``, :meth:`ModeTable.screen_rows`), else made from y; the Taylor terms 4 to
    LEADING - 1 too when ``v`` carries them (systems of SCREEN_TERMS_STATES and more), else made from y into
    ``terms`` (scratch of MAX_TERMS): below that size few steps need them, and a product for every step costs
    more than making them on those."""
    n, nslot = y.shape[0], g.shape[0]
    n_watch = 0
    size = -1.0
    for j in range(nslot):
        fell = (g[j] > 0.0 and gn[j] <= 0.0) or (g[j] == 0.0 and gn[j] < 0.0)
        suspect = fell or (on[j] and (last or gn[j] <= 0.0))
        if not suspect and (on[j] or (g[j] > 0.0 and gn[j] > 0.0)):
            if size < 0.0:
                size = 0.0
                for i in range(n):
                    size = max(size, abs(y[i]) * inv_d[m, i])
            tol = 1e-12 * (1.0 + abs(g0m[j]))
            if on[j]:
                # q = (g - g(0)) / s: q(0) = h g'(0), q'(0) = h^2 g''(0) / 2, q(1) = g(1) - g(0),
                # q'(1) = h g'(1) - q(1); its fourth derivative is at most a fifth of g's fifth
                rise = gn[j] - g[j]
                d0 = v[2 * nslot + j] if given else derivative(Gd, m, j, 0, y)
                d2 = v[4 * nslot + j] if given else derivative(Gd, m, j, 2, y)
                low = hermite(h * dg[j], rise, 0.5 * d0, h * dgn[j] - rise)[0]
                top = (abs(d2) + Fb[m, j, 2] * size + Fb[m, j, 3] * inv_d[m, n]) / 5.0
                suspect = low - top / 384.0 <= -tol
            else:
                low = hermite(g[j], gn[j], frac * h * dg[j], frac * h * dgn[j])[0]
                suspect = low - (Fb[m, j, 0] * size + Fb[m, j, 1] * inv_d[m, n]) * frac ** 4 / 384.0 <= -tol
                if suspect:
                    d1 = v[3 * nslot + j] if given else derivative(Gd, m, j, 1, y)
                    d2 = v[4 * nslot + j] if given else derivative(Gd, m, j, 2, y)
                    top = abs(d1) + abs(d2) + 0.5 * (Fb[m, j, 2] * size + Fb[m, j, 3] * inv_d[m, n])
                    suspect = low - top * frac ** 4 / 384.0 <= -tol
                if suspect and KT[m] > 0:
                    # the fourth derivative from the guard's own first LEADING Taylor terms, and a norm bound
                    # of the rest (a stiff mode at a long step, where the bounds above are far too wide)
                    top = Fb[m, j, 4] * size + Fb[m, j, 5] * inv_d[m, n]
                    leading = min(int(KT[m]), LEADING)
                    if given and v.shape[0] > 5 * nslot:  # read from v, as the derivatives are
                        for k in range(4, leading):
                            terms[k] = v[(k + 1) * nslot + j]
                    else:
                        _series_terms(Tg, m, j, 4, leading, y, terms)
                    for k in range(4, leading):
                        top += k * (k - 1) * (k - 2) * (k - 3) * abs(terms[k])
                    suspect = low - top * frac ** 4 / 384.0 <= -tol
        if suspect:
            watch[n_watch] = j
            n_watch += 1
    return n_watch


def _guards_at_start(Gm, g0m, GAm, Gcm, y, g, dg, on, fresh):
    """The guards' values g and rates dg at a run's or a switch's start y in a mode (its guard rows Gm, g0m and
    rate rows GAm, Gcm); ``on`` marks those on their surface and rising there, watched for their return, when
    ``fresh`` (none at the end of a step that crossed nothing)."""
    affine(Gm, y, g0m, g)
    affine(GAm, y, Gcm, dg)
    big = 0.0
    for i in range(y.shape[0]):
        big = max(big, abs(y[i]))
    for j in range(g.shape[0]):
        big = max(big, abs(g[j]))
    for j in range(g.shape[0]):
        on[j] = fresh and abs(g[j]) <= 1e-12 * (1.0 + big) and dg[j] > 0.0


def _first_crossing(m, y, g, gn, on, watch, n_watch, frac, KT, Tg, Gm, g0m, W, K, a, stack, root):
    """The first root, as a fraction of the step, of the watched guards watch[:n_watch] over the step of mode m
    from y (2.0 when none falls within it), each guard's own in ``root``: on the guards' own Taylor series
    from their rows when the mode has them (KT[m] > 0: no product with the n x n matrix), else on the state's
    series W of K terms. A guard that started on its surface, rising, returns at a root of p(s) / s."""
    KG = int(KT[m])
    own = KG > 0
    if not own:
        KG = K
    s_first = 2.0
    for w in range(n_watch):
        j = watch[w]
        if own:
            guard_series(Tg, m, j, KG, y, a)
        else:
            coefficients(Gm, g0m, j, W, K, a)
        tol = 1e-12 * (1.0 + abs(g0m[j]))
        # started on the surface, rising: its return is a root of p(s) / s, which is not zero at the start
        first = 1 if on[j] else 0
        fell = gn[j] <= 0.0 and not (g[j] == 0.0 and gn[j] == 0.0)
        root[j] = first_root(a, KG, first, frac, tol, fell, stack)
        if fell and root[j] > 1.0:
            root[j] = frac  # at zero to the rounding of the product and the series
        s_first = min(s_first, root[j])
    return s_first


def _requested_outputs(t, t_next, h, t_out, i_out, ATm, cm, y, W, K, scratch, out_t, out_y, n_out, peak, keep_from,
                       pidx):
    """The requested output times t_out[i_out:] before t_next (the step's end or its switch) output from the
    step's series from (t, y) (made here if K is 0). Returns (code, i_out, n_out, K): code OUT_FULL or
    NO_SERIES for :func:`run` to hand back, else -1."""
    while i_out < t_out.shape[0] and t_out[i_out] < t_next:
        if t_out[i_out] > t:
            if n_out >= out_t.shape[1]:
                return OUT_FULL, i_out, n_out, K
            if K == 0:
                K = series(ATm, cm, y, h, W, scratch)
                if K == 0:
                    return NO_SERIES, i_out, n_out, K
            evaluate(W, K, (t_out[i_out] - t) / h, scratch)
            n_out = emit(out_t, out_y, 0, n_out, t_out[i_out], scratch, peak, keep_from, pidx)
        i_out += 1
    return -1, i_out, n_out, K


def _fallen_at(s_first, watch, n_watch, root, fallen):
    """The watched guards whose root is the first one (to 1e-12 of it) into ``fallen``; their number."""
    n_fallen = 0
    for w in range(n_watch):
        j = watch[w]
        if root[j] <= s_first * (1.0 + 1e-12):
            fallen[n_fallen] = j
            n_fallen += 1
    return n_fallen


def _resolve(t, m, y, fallen, n_fallen, crossed, trans, settleT, has_settle, AT, c, G, g0, GA, Gc, look, ng, chatter,
             work, ev_t, ev_slot, ev_from, ev_to, ev_group, n_ev, group):
    """The switch at (t, y) from mode m where the guards fallen[:n_fallen] fell, resolved as
    :func:`aeroelastic.transient.simulation._resolve` does: the table's transitions (each an event record from
    n_ev on, of resolution number ``group``), the projection of a constrained mode onto y, and again while the
    new mode's guards fail at once (:func:`violated`). Returns (code, mode, n_ev): code -1 and the new mode,
    or the code :func:`run` hands back: EXCEEDED where a bound (slot >= ng) fell; SWITCH (``fallen`` as it
    came, its events not counted) where the caller must resolve it: a transition the table does not hold, no
    consistent mode, or a bounce that may slide."""
    for w in range(n_fallen):
        if fallen[w] >= ng:
            return EXCEEDED, m, n_ev
    n, nslot = y.shape[0], G.shape[1]
    scratch, r = work[2, :n], work[3, :n]
    d1, d2, second = work[8, :nslot], work[9, :nslot], work[11, :nslot]  # the new mode's guards, rates, second rates
    mode, count, ok = m, n_fallen, False
    crossed[:n_fallen] = fallen[:n_fallen]
    for _ in range(2 * ng + 2):
        if count == 0:
            ok = True
            break
        known = True
        for w in range(count):
            nxt = trans[mode, fallen[w]]
            if nxt < 0 or n_ev >= ev_t.shape[0]:
                known = False
                break
            ev_t[n_ev], ev_slot[n_ev], ev_from[n_ev], ev_to[n_ev] = t, fallen[w], mode, nxt
            ev_group[n_ev] = group
            n_ev += 1
            mode = nxt
        if not known:
            break
        if has_settle[mode]:
            product_t(settleT[mode], y, scratch)
            y[:] = scratch
        count = violated(mode, y, AT, c, G, g0, GA, Gc, look, ng, r, d1, d2, second, fallen)
    if ok and _bounces_below_tolerance(y, d1, d2, second, chatter, ng):
        ok = False  # the caller's loop decides whether it slides
    if not ok:
        fallen[:n_fallen] = crossed[:n_fallen]
        return SWITCH, m, n_ev
    return -1, mode, n_ev


def _bounces_below_tolerance(y, g, rate, second, chatter, ng):
    """Whether a guard with a chatter tolerance (chatter[j] > 0) leaves its surface at y by a bounce that rises
    no higher than its tolerance: on the surface (value g), rising (rate) and turning back (second rate), its
    rise rate^2 / (-2 second) at most chatter[j]."""
    big = 0.0
    for i in range(y.shape[0]):
        big = max(big, abs(y[i]))
    for j in range(ng):
        big = max(big, abs(g[j]))
    for j in range(ng):
        if chatter[j] > 0.0 and abs(g[j]) <= 1e-12 * (1.0 + big) and rate[j] > 0.0 and second[j] < 0.0 \
                and rate[j] * rate[j] <= -2.0 * second[j] * chatter[j]:
            return True
    return False


def run(t, t_end, y, m, t_out, i_out, every, H, PhiT, gam, AT, c, G, g0, GA, Gc, Gd, Fb, inv_d, Tg, KT, settleT, has_settle,
        trans, look, ng, chatter, out_t, out_y, ev_t, ev_slot, ev_from, ev_to, ev_group, counters, fallen, W, work, fresh, rejoin,
        Tp, KP, TB, pidx, peak, keep_from, halves):
    """Step from (t, y) in mode m to t_end, y in place; (code, t, m, i_out, n_out, n_ev, n_fallen).

    Outputs: every step's end when ``every``, else the times t_out[i_out:], plus every switching point (the
    state before the switch) and the end, into out_t[0] and out_y[0] (a batch's buffers of a member, [b:b + 1]).
    Events: (time, guard slot, mode before, after, resolution number from
    counters[0], which counts the switching instants).
    On SWITCH the caller resolves ``fallen[:n_fallen]`` at (t, y) in mode m;
    on EXCEEDED a bound (slot >= ng) fell there; OUT_FULL and EVENTS_FULL
    resume by calling again with the returned state; NO_SERIES: the Taylor
    series did not reach round-off within MAX_TERMS terms (step too long).
    A switch after which a guard with a chatter tolerance (``chatter[slot]``
    > 0) leaves its surface by a bounce below it is handed back as SWITCH too:
    the loop decides whether the motion slides there
    (:func:`aeroelastic.transient.simulation._slide_on_bounce`, which this test mirrors).
    ``fresh``: (t, y) is a run's start or a switch's, where a guard on its
    surface and rising is watched for its return (False: the end of a step
    that crossed nothing, where none is); ``rejoin``: return REJOIN at the end
    of the first step that crosses nothing (:func:`run_gemm`'s members).
    Samples before ``keep_from`` are not output (a summary's first half) but
    for the run's end; every sample's magnitudes go into ``peak`` when it has
    n entries (:func:`emit`), and the coordinates' turning points between
    samples (:func:`turning_peaks`). ``halves``: the modes' halving tables, by
    which a switch's state is made (:func:`state_at`).
    """
    n = y.shape[0]
    nslot = G.shape[1]
    n_out, n_ev = 0, 0
    cap_out, cap_ev = out_t.shape[1], ev_t.shape[0]
    y_new, y_sw, scratch = work[0, :n], work[1, :n], work[2, :n]
    g, gn, dg, dgn = work[4, :nslot], work[5, :nslot], work[6, :nslot], work[7, :nslot]
    root = work[10, :nslot]
    a = np.empty(MAX_TERMS)
    a2 = np.empty(MAX_TERMS)
    stack = np.empty((64, 6))
    on = np.zeros(nslot, dtype=np.bool_)
    watch = np.zeros(nslot, dtype=np.int64)
    crossed = np.zeros(nslot, dtype=np.int64)
    # the mode's rows, taken again only when it switches: taking a row of a table makes an array view, which
    # costs two atomic reference counts, as much as a plain step's own product at 6 states
    Gm, g0m, GAm, Gcm, PhiTm, gamm = G[m], g0[m], GA[m], Gc[m], PhiT[m], gam[m]
    _guards_at_start(Gm, g0m, GAm, Gcm, y, g, dg, on, fresh)
    while True:
        if t >= t_end:
            return DONE, t, m, i_out, n_out, n_ev, 0
        h = H[m]
        last = t + h >= t_end
        frac = (t_end - t) / h if last else 1.0
        K = 0
        if last:
            K = series(AT[m], c[m], y, h, W, scratch)
            if K == 0:
                return NO_SERIES, t, m, i_out, n_out, n_ev, 0
            evaluate(W, K, frac, y_new)
        else:
            affine_t(PhiTm, y, gamm, y_new)
        affine(Gm, y_new, g0m, gn)
        affine(GAm, y_new, Gcm, dgn)
        # which guards can fall within the step: a sign change; or samples both positive (or a guard that
        # started on its surface, as p(s) / s), whose Hermite cubic over the step, widened by a bound of its
        # fourth derivative over the step (ModeTable._guard_series), reaches -tol. The bound is first the
        # coarse one (from the state's size), then the one from the derivatives at the step's start.
        n_watch = screen(m, y, g, gn, dg, dgn, on, last, frac, h, g0m, Gd, Fb, inv_d, Tg, KT, watch, root, False, a)
        s_first = 2.0
        if n_watch:
            if int(KT[m]) <= 0 and K == 0:  # no series of the guards' own: the state's
                K = series(AT[m], c[m], y, h, W, scratch)
                if K == 0:
                    return NO_SERIES, t, m, i_out, n_out, n_ev, 0
            s_first = _first_crossing(m, y, g, gn, on, watch, n_watch, frac, KT, Tg, Gm, g0m, W, K, a, stack, root)
        t_next = t + frac * h if s_first > 1.0 else t + s_first * h
        if not every and i_out < t_out.shape[0] and t_out[i_out] < t_next:
            code, i_out, n_out, K = _requested_outputs(t, t_next, h, t_out, i_out, AT[m], c[m], y, W, K, scratch,
                                                       out_t, out_y, n_out, peak, keep_from, pidx)
            if code >= 0:
                return code, t, m, i_out, n_out, n_ev, 0
        if n_out + 1 >= cap_out:
            return OUT_FULL, t, m, i_out, n_out, n_ev, 0
        if s_first > 1.0:
            if peak.shape[0]:  # a call passes 11 arrays: 70 ns, a fifth of a plain step at 6 states
                turning_peaks(Tp, KP, TB, inv_d, pidx, m, y, y_new, frac, h, peak, a, a2, t, keep_from, work, work, -1)
            t = t_next
            assign(y, y_new)
            assign(g, gn)
            assign(dg, dgn)
            for j in range(nslot):
                on[j] = False
            if every or last or (i_out < t_out.shape[0] and t_out[i_out] == t):
                n_out = emit(out_t, out_y, 0, n_out, t, y, peak, -np.inf if last else keep_from, pidx)
                if not every and i_out < t_out.shape[0] and t_out[i_out] == t:
                    i_out += 1
            if last:
                return DONE, t, m, i_out, n_out, n_ev, 0
            if rejoin:
                return REJOIN, t, m, i_out, n_out, n_ev, 0
            continue
        # a switch at t_next: its state from the step's series when made already, else from the halving tables
        if K:
            evaluate(W, K, s_first, y_sw)
        elif not state_at(m, y, s_first, h, PhiT, gam, AT, c, halves, W, scratch, y_sw):
            return NO_SERIES, t, m, i_out, n_out, n_ev, 0
        turning_peaks(Tp, KP, TB, inv_d, pidx, m, y, y_sw, s_first, h, peak, a, a2, t, keep_from, work, work, -1)
        n_fallen = _fallen_at(s_first, watch, n_watch, root, fallen)
        t = t_next
        y[:] = y_sw
        n_out = emit(out_t, out_y, 0, n_out, t, y, peak, keep_from, pidx)
        code, mode, n_next = _resolve(t, m, y_sw, fallen, n_fallen, crossed, trans, settleT, has_settle, AT, c, G, g0,
                                      GA, Gc, look, ng, chatter, work, ev_t, ev_slot, ev_from, ev_to, ev_group, n_ev,
                                      counters[0])
        if code >= 0:  # a bound fell, or the caller resolves the switch
            return code, t, m, i_out, n_out, n_ev, n_fallen
        counters[0] += 1
        m, n_ev = mode, n_next
        y[:] = y_sw
        if n_ev + 2 * ng + 2 > cap_ev:
            return EVENTS_FULL, t, m, i_out, n_out, n_ev, 0
        Gm, g0m, GAm, Gcm, PhiTm, gamm = G[m], g0[m], GA[m], Gc[m], PhiT[m], gam[m]
        _guards_at_start(Gm, g0m, GAm, Gcm, y, g, dg, on, True)



def run_batch(members, t, t_end, Y, M, t_out, n_t_out, i_out, every, H, PhiT, gam, AT, c, G, g0, GA, Gc, Gd, Fb, inv_d, Tg, KT,
              settleT, has_settle, trans, look, ng, chatter, out_t, out_y, ev_t, ev_slot, ev_from, ev_to, ev_group, counters,
              fallen, W, work, code, n_out, n_ev, n_fallen, ST, S0, Tp, KP, TB, pidx, peak, keep_from, halves):
    """:func:`run` for the members ``members`` of a batch sharing one mode
    table: member b steps from (t[b], Y[b]) in mode M[b] to t_end[b] with its
    own outputs (t_out[b, :n_t_out[b]], from i_out[b]; every step when
    every[b]), output buffers out_t[b], out_y[b], event records ev_*[b], count
    of instants counters[b] and fallen guards fallen[b]. t, Y, M and i_out are
    updated in place; code, n_out, n_ev and n_fallen receive what :func:`run`
    returns. One call steps the whole batch, so the caller crosses into the
    compiled loop once per round instead of once per member; each member runs
    alone through its switches, so its arithmetic is that of its own run.
    Member b's samples before keep_from[b] are not output, its magnitudes go
    into peak[b] (:func:`emit`). (ST, S0: :func:`run_gemm`'s, not read here.)"""
    for b in members:
        res = run(t[b], t_end[b], Y[b], M[b], t_out[b, :n_t_out[b]], i_out[b], every[b], H, PhiT, gam, AT, c, G,
                  g0, GA, Gc, Gd, Fb, inv_d, Tg, KT, settleT, has_settle, trans, look, ng, chatter, out_t[b:b + 1],
                  out_y[b:b + 1], ev_t[b], ev_slot[b], ev_from[b], ev_to[b], ev_group[b], counters[b:b + 1], fallen[b],
                  W, work, True, False, Tp, KP, TB, pidx, peak[b], keep_from[b], halves)
        code[b], t[b], M[b], i_out[b], n_out[b], n_ev[b], n_fallen[b] = res



def alone(b, fresh, t, t_end, Y, M, t_out, n_t_out, i_out, every, H, PhiT, gam, AT, c, G, g0, GA, Gc, Gd, Fb, inv_d,
          Tg, KT, settleT, has_settle, trans, look, ng, chatter, out_t, out_y, ev_t, ev_slot, ev_from, ev_to, ev_group,
          counters, fallen, W, work, code, n_out, n_ev, n_fallen, Tp, KP, TB, pidx, peak, keep_from, halves):
    """Member b of :func:`run_gemm` stepped by :func:`run` to the end of its next step that crosses nothing
    (True: it rejoins the matrix-matrix steps) or to whatever else ends it (its code set); its outputs and
    events appended to those of this call."""
    o, e = n_out[b], n_ev[b]
    res = run(t[b], t_end[b], Y[b], M[b], t_out[b, :n_t_out[b]], i_out[b], every[b], H, PhiT, gam, AT, c, G, g0, GA,
              Gc, Gd, Fb, inv_d, Tg, KT, settleT, has_settle, trans, look, ng, chatter, out_t[b:b + 1, o:],
              out_y[b:b + 1, o:], ev_t[b, e:], ev_slot[b, e:], ev_from[b, e:], ev_to[b, e:], ev_group[b, e:],
              counters[b:b + 1], fallen[b], W, work, fresh, True, Tp, KP, TB, pidx, peak[b], keep_from[b], halves)
    state, t[b], M[b], i_out[b] = res[0], res[1], res[2], res[3]
    n_out[b], n_ev[b], n_fallen[b] = o + res[4], e + res[5], res[6]
    if state == REJOIN:
        return True
    code[b] = state
    return False


def run_gemm(members, t, t_end, Y, M, t_out, n_t_out, i_out, every, H, PhiT, gam, AT, c, G, g0, GA, Gc, Gd, Fb, inv_d,
             Tg, KT, settleT, has_settle, trans, look, ng, chatter, out_t, out_y, ev_t, ev_slot, ev_from, ev_to, ev_group,
             counters, fallen, W, work, code, n_out, n_ev, n_fallen, ST, S0, Tp, KP, TB, pidx, peak, keep_from, halves):
    """:func:`run_batch` with the members in one mode stepped together: the
    step of every member of mode m whose step crosses nothing is one
    matrix-matrix product ``Y[group] Phi(h)' + gamma`` (BLAS's), and the
    guards' values, rates and derivative rows at the new states one more,
    ``Z ST + S0`` (:meth:`ModeTable.screen_rows`); each
    member's guards are then screened as :func:`run` screens them
    (:func:`screen`) from those numbers.
    A member whose guards may fall within the step, whose run ends within
    it or which has a requested output time in it is handed to :func:`run`
    from the step's start, which locates and makes its switches as in its
    own run, and rejoins at the end of its first step that crosses nothing
    again. A member's arithmetic is its own run's but for the order of the
    sums in the products: the same answers to the propagator's round-off."""
    n, nslot, ns = Y.shape[1], G.shape[1], S0.shape[1]
    V = np.zeros((Y.shape[0], ns))  # each member's Y ST + S0 at its state
    # a member's rows are copied into these (and their parts viewed once here): a view of a row per use, as Y[b],
    # costs two atomic reference counts, which came to a third of the 48-state batch's step loop
    y_b, y_n, v_b, u_n = np.empty(n), np.empty(n), np.empty(ns), np.empty(ns)
    g_b, dg_b, g_n, dg_n = v_b[:nslot], v_b[nslot:2 * nslot], u_n[:nslot], u_n[nslot:2 * nslot]
    off = np.zeros(nslot, dtype=np.bool_)
    watch = np.zeros(nslot, dtype=np.int64)
    pool = np.zeros(len(members), dtype=np.int64)
    a, a2 = np.empty(MAX_TERMS), np.empty(MAX_TERMS)
    n_pool = 0
    for b in members:
        n_out[b], n_ev[b], n_fallen[b] = 0, 0, 0
        if alone(b, True, t, t_end, Y, M, t_out, n_t_out, i_out, every, H, PhiT, gam, AT, c, G, g0, GA, Gc, Gd, Fb,
                 inv_d, Tg, KT, settleT, has_settle, trans, look, ng, chatter, out_t, out_y, ev_t, ev_slot, ev_from, ev_to,
                 ev_group, counters, fallen, W, work, code, n_out, n_ev, n_fallen, Tp, KP, TB, pidx, peak, keep_from,
                 halves):
            pool[n_pool] = b
            n_pool += 1
    TiT, band, zc, KM, MD, MG = halves[4], halves[5], halves[6], halves[7], halves[8], halves[9]
    Um, Ms = np.zeros((Y.shape[0], n)), np.zeros((Y.shape[0], 7))
    for k in range(n_pool):
        b = pool[k]
        affine_t(ST[M[b]], Y[b], S0[M[b]], V[b])
        if peak.shape[1] and every[b]:  # its steps' sizes then bounded by its samples' peaks
            _modal_entry(b, M[b], Y, t[b], inv_d, TiT, band, zc, KM, Um, Ms)
    order, after = np.zeros(len(members), dtype=np.int64), np.zeros(len(members), dtype=np.int64)
    start = np.zeros(H.shape[0] + 1, dtype=np.int64)
    while n_pool:
        # the pool sorted by mode (members switched on the way step again in the next round)
        start[:] = 0
        for q in range(n_pool):
            start[M[pool[q]] + 1] += 1
        for m in range(H.shape[0]):
            start[m + 1] += start[m]
        for q in range(n_pool):
            b = pool[q]
            order[start[M[b]]] = b
            start[M[b]] += 1
        for m in range(H.shape[0] - 1, 0, -1):
            start[m] = start[m - 1]
        start[0] = 0
        kept = 0
        for m in range(H.shape[0]):
            k = start[m + 1] - start[m]
            if k == 0:
                continue
            h, g0m = H[m], g0[m]
            X = np.empty((k, n))
            for r in range(k):
                copy_row(Y, order[start[m] + r], X, r)
            Z = np.dot(X, PhiT[m])
            Z += gam[m]
            U = np.dot(Z, ST[m])
            U += S0[m]
            for r in range(k):
                b = order[start[m] + r]
                ok = t[b] + h < t_end[b] and n_out[b] + 1 < out_t.shape[1]
                if ok and not every[b]:
                    ok = i_out[b] >= n_t_out[b] or t_out[b, i_out[b]] > t[b] + h
                if ok:
                    take_row(Y, b, y_b)
                    take_row(V, b, v_b)
                    take_row(U, r, u_n)
                    ok = screen(m, y_b, g_b, g_n, dg_b, dg_n, off, False, 1.0, h, g0m, Gd, Fb, inv_d, Tg, KT, watch,
                                v_b, True, a) == 0
                if ok:
                    take_row(Z, r, y_n)
                    peak_b = peak[b]
                    turning_peaks(Tp, KP, TB, inv_d, pidx, m, y_b, y_n, 1.0, h, peak_b, a, a2, t[b], keep_from[b], Um,
                                  Ms, b)
                    if peak.shape[1]:
                        _modal_advance(b, m, MD, MG, Um, Ms)
                    t[b] = t[b] + h
                    put_row(Y, b, y_n)
                    put_row(V, b, u_n)
                    if every[b]:
                        n_out[b] = emit(out_t, out_y, b, n_out[b], t[b], y_n, peak_b, keep_from[b], pidx)
                elif alone(b, False, t, t_end, Y, M, t_out, n_t_out, i_out, every, H, PhiT, gam, AT, c, G, g0,
                           GA, Gc, Gd, Fb, inv_d, Tg, KT, settleT, has_settle, trans, look, ng, chatter, out_t, out_y,
                           ev_t, ev_slot, ev_from, ev_to, ev_group, counters, fallen, W, work, code, n_out,
                           n_ev, n_fallen, Tp, KP, TB, pidx, peak, keep_from, halves):
                    affine_t(ST[M[b]], Y[b], S0[M[b]], V[b])
                    if peak.shape[1] and every[b]:
                        _modal_entry(b, M[b], Y, t[b], inv_d, TiT, band, zc, KM, Um, Ms)
                else:
                    continue  # its run ended, or it waits for its caller (a switch, a buffer full)
                after[kept] = b
                kept += 1
        pool, after = after, pool
        n_pool = kept


_KERNELS = {}
#: The functions every step calls, inlined with the matrix-vector products: a plain step of Fig. 2 (6 states, two
#: guards) 0.39 -> 0.24 us, its kernel 4.2 -> 3.0 ms (435 switches in 600 s), identical to the bit; and those a
#: batch member's step and a turn's refinement call (the guards' and coordinates' Taylor sums, their roots and
#: values, the window's extension), whose arrays' reference counts numba drops only where they are inlined; and the
#: single run's helpers of a switch that have one way out (the guards at a start, the first crossing, the guards
#: failing at once, the modal state, the guards fallen first): the 64-start summary batch 6.88-7.24 -> 6.36-6.86 ms
#: a history at 48 states, 25.5-26.8 -> 24.4-26.4 ms at 144 (alternate processes, best of 6), identical to the bit
_INLINED = (hermite, emit, screen, _series_terms, poly, falling_root, guard_series, _extend, _turn_passes,
            _modal_turn_bound, _modal_advance, turning_peaks, _guards_at_start, _first_crossing, violated,
            modal_state, _fallen_at)
_REGISTERED = []  # the module's functions made numba's overloads (once a process)


def _compile(loop):
    """numba's version of ``loop``, :func:`run_batch` or :func:`run_gemm` (and :func:`run` in it): the
    module's functions registered as their own nopython implementations (the matrix-vector products as loops,
    which beat a BLAS call at these sizes), so one source serves both paths
    and numba can cache the machine code on disk."""
    import numba

    if not _REGISTERED:
        _register()
        _REGISTERED.append(True)
    return numba.njit(cache=True, nogil=True, error_model="numpy")(loop)


def _register():
    import functools

    from numba.extending import overload

    def implement(func, by, inline=False):
        @functools.wraps(func)  # the typing function must show func's signature
        def typing(*args):
            return by

        # inline: made part of its caller by LLVM (the same arithmetic), where numba then drops the reference
        # counting of the arrays passed (each counted in and out, atomically, at every call). That pruning needs
        # the caller's code after the call to be the one way out of it: numpy's error model, where a division by
        # zero gives inf or NaN instead of raising (a path out of every loop that divides), lets it drop the 15
        # arrays' counts of each screening of a batch member's step, 30 atomic operations
        overload(func, jit_options={"cache": True, "forceinline": inline, "error_model": "numpy"})(typing)

    implement(affine, _affine_loops, True)
    implement(affine_t, _affine_t_loops, True)
    implement(product_t, _product_t_loops, True)
    implement(assign, _assign_loops, True)
    implement(take_row, _take_row_loops, True)
    implement(put_row, _put_row_loops, True)
    implement(copy_row, _copy_row_loops, True)
    for func in (series, coefficients, poly, falling_root, hermite, first_root, guard_series, _series_terms,
                 derivative, evaluate, _pair_gamma, modal_state, state_at, violated, emit, turning_peaks, _extend,
                 _turn_passes, _modal_turn_bound, _modal_entry, _modal_advance,
                 screen, _guards_at_start, _first_crossing, _requested_outputs, _fallen_at, _resolve,
                 _bounces_below_tolerance, run, alone):
        implement(func, func, func in _INLINED)


def kernel(compiled=None, gemm=False):
    """The batch step loop, :func:`run_gemm` (``gemm``) or :func:`run_batch`
    (over :func:`run`), compiled by numba unless ``compiled`` is False
    (default: numba when importable and ``AEROELASTIC_NUMBA`` is not 0)."""
    compiled = use_numba() if compiled is None else bool(compiled)
    loop = run_gemm if gemm else run_batch
    if (compiled, loop) not in _KERNELS:
        _KERNELS[compiled, loop] = _compile(loop) if compiled else loop
    return _KERNELS[compiled, loop]


_MADE = ContentCache()  # the arrays of a mode made from its matrices (ModeTable._exponential)


def turning_pairs(system):
    """(P, 2) indices of the coordinates of ``system`` whose rate is a state, and of that state, in the order of
    ``system.coordinates``: the turning coordinates of a summary (:meth:`ModeTable.turning_rows`), and the
    states its window keeps (:meth:`Propagator.run_batch`'s ``narrow``: the P coordinates, then their rates)."""
    names = list(system.state_names)
    pairs = [(names.index(q), names.index(q + "_dot")) for q in system.coordinates if q + "_dot" in names]
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


class ModeTable:
    """Per-mode arrays of one system for :func:`run`, built as the run enters
    each mode: step, propagator, guard matrices, projection and transitions.

    Parameters
    ----------
    system : CompiledSystem
        Stepwise linear (no loads, nonlinear forces or prescribed motions).
    bounds : (rows, bound) arrays
        Limits |rows @ y| <= bound (a row per bound: a state's picks it, a physical
        output's combines the modes), guards after the modes' own.
    step : float or None
        Sampling step (time unit); default :meth:`_sampling_step`'s.
    span : float
        Length of the run (time unit).
    sampling : {"record", "motion"}
        What the default step samples: every oscillation of the mode (the
        record a reader reads) or only the one the motion settles into (a
        summary's, :meth:`_sampling_step`, whose table also holds the Taylor
        series of the coordinates that have a rate state, ``turning``, for their
        peaks between samples: :meth:`turning_rows`, :func:`turning_peaks`).
    """

    def __init__(self, system, bounds, *, step, span, capacity=4, sampling="record"):
        # held weakly: the tables kept with a system (exact.mode_tables, a dictionary weak in the system) would
        # otherwise hold their system alive, and every system a process ever ran would stay (a sweep's speeds)
        self._system, self.sampling = weakref.ref(system), sampling
        self.n, self.ng = system.n_states, system.switching.n_guards
        self.rows, self.bound = (np.asarray(b, dtype=float) for b in bounds)
        self.rows = self.rows.reshape(len(self.bound), self.n)
        self.nslot = self.ng + 2 * len(self.bound)
        self.step, self.span = step, span
        self.keys, self.ids = [], {}
        components = system.switching.components
        self._state_free = [getattr(c, "transition_reads_state", True) is False for c in components]
        self._owner = [system.guard_owner(s)[0] for s in range(self.ng)]
        # a summary's peaks are refined at its coordinates' turns
        self.turning = turning_pairs(system) if sampling == "motion" else np.zeros((0, 2), dtype=np.int64)
        self._lock = threading.Lock()
        self.screen_blocks = SCREEN_BLOCKS if self.n >= SCREEN_TERMS_STATES else 5
        self._allocate(capacity)

    @property
    def system(self):
        """The system of these tables (alive while its caller holds it, as a run and its Propagator do)."""
        return self._system()

    def _allocate(self, capacity):
        n, ns = self.n, self.nslot
        shapes = {"H": (), "look": (), "PhiT": (n, n), "gam": (n,), "AT": (n, n), "c": (n,), "G": (ns, n),
                  "g0": (ns,), "GA": (ns, n), "Gc": (ns,), "Gd": (ns, 3, n + 1), "Fb": (ns, 6), "inv_d": (n + 1,),
                  "Tg": (ns, n + 1, MAX_TERMS), "KT": (), "settleT": (n, n), "ST": (n, self.screen_blocks * ns),
                  "S0": (self.screen_blocks * ns,),
                  "Tp": (len(self.turning), n + 1, MAX_TERMS), "KP": (), "TB": (len(self.turning), 7 + n),
                  "MD": (n,), "MG": (),
                  "HalfT": (HALVINGS, n, n), "half_gam": (HALVINGS, n), "KH": (),
                  "TT": (n, n), "TiT": (n, n), "band": (3, n), "zc": (n,), "KM": ()}
        old = getattr(self, "H", None)
        for name, shape in shapes.items():
            new = np.zeros((capacity, *shape))
            if old is not None:
                new[:len(old)] = getattr(self, name)
            setattr(self, name, new)
        for name, fill, dtype in (("has_settle", False, np.bool_), ("built", False, np.bool_),
                                  ("trans", -1, np.int64)):
            new = np.full((capacity, self.ng) if name == "trans" else capacity, fill, dtype=dtype)
            if old is not None:
                new[:len(old)] = getattr(self, name)
            setattr(self, name, new)

    def id(self, key):
        """Index of a mode, allocated (not built) on first sight."""
        hit = self.ids.get(key)
        if hit is None:
            hit = self.ids[key] = len(self.keys)
            self.keys.append(key)
            if hit >= len(self.H):
                self._allocate(2 * len(self.H))
        return hit

    def build(self, key):
        """Index of a mode with its arrays made (once; one thread at a time, as
        the threads of a process share a cached table); in a system of at most
        :data:`NEIGHBOURS_STATES` states the modes its transitions lead to are
        made with it (:meth:`_build_neighbours`)."""
        with self._lock:
            m = self.id(key)
            if not self.built[m]:
                self._build(m, key)
                self.turning_rows(m)
                if self.n <= NEIGHBOURS_STATES:
                    self._build_neighbours(m)
            return m

    def _build_neighbours(self, m):
        """The modes that mode m's transitions lead to, made now: a switch into a mode not made yet is handed
        back to Python to be made and resolved there, which costs more than making a small system's mode
        (:data:`NEIGHBOURS_STATES`). One that cannot be made (past the step budget, constraints held twice,
        or no mode at all: a transition read at the zero state through a guard that never falls there, as a
        piecewise-linear spring's last segment's) is left for a run that enters it, which raises then, as
        before: making a neighbour early never fails a run."""
        for target in sorted(set(self.trans[m][self.trans[m] >= 0].tolist())):
            if not self.built[target]:
                try:
                    self._build(target, self.keys[target])
                    self.turning_rows(target)
                except Exception:  # noqa: BLE001  whatever the mode's making raises is the entering run's
                    pass

    def _build(self, m, key):
        system, n = self.system, self.n
        A, c = system.state_matrix(key)
        G, g0 = self._guards(key)
        # made from these arrays and the step's parameters alone: a new system object with the same matrices
        # (system.at at the same condition again) reuses them (content_cache)
        h, E, halves, basis, inv_d, KT, Gd, Fb, Tg = _MADE.made(
            content_key("mode", self.step, self.span, self.sampling, A, c, G, g0),
            lambda: self._exponential(A, c, G, g0, key))
        check_steps(self.span / h, f"the exact solver's step of {h:.3g} in mode {system.mode_names(key)} (its "
                    f"fastest motion) over {self.span:.6g}", "shorten t_end")
        self.inv_d[m], self.KT[m], self.Gd[m], self.Fb[m], self.Tg[m] = inv_d, KT, Gd, Fb, Tg
        self.H[m], self.look[m] = h, 1e-7 * system._time_scale(key)
        self.PhiT[m], self.gam[m], self.AT[m], self.c[m] = E[:n, :n].T, E[:n, n], A.T, c
        self.KH[m] = len(halves)
        if len(halves):
            self.HalfT[m], self.half_gam[m] = halves[:, :n, :n].transpose(0, 2, 1), halves[:, :n, n]
        self.KM[m] = basis is not None
        if basis is not None:
            T, T_inv, L, cond = basis
            self.TT[m], self.TiT[m], self.band[m], self.zc[m] = T.T, T_inv.T, L, T_inv @ c
            if len(self.turning):
                self.TB[m, :, 2:], self.MD[m], self.MG[m] = self._modal_turn_bounds(A, c, T, T_inv, L, cond, h,
                                                                                    E[:n], 1.0 / inv_d[:n])
        self.G[m], self.g0[m], self.GA[m], self.Gc[m] = G, g0, G @ A, G @ c
        rows = self.screen_rows(m)
        self.ST[m], self.S0[m] = rows[:, :n].T, rows[:, n]
        held = system._mode_matrices(key).constraint
        self.settleT[m] = np.eye(n)
        if held is not None:
            k = system.n_coordinates
            self.settleT[m, k:2 * k, k:2 * k] -= held.velocity_correction.T
            self.has_settle[m] = True
        zero = np.zeros(n)
        for slot in range(self.ng):
            if self._state_free[self._owner[slot]]:
                self.trans[m, slot] = self.id(system.transition(key, slot, 0.0, zero)[0])
        self.built[m] = True
        return m

    def _exponential(self, A, c, G, g0, key):
        """What a mode's arrays are made of from its matrices, the guards (G, g0) and the step's parameters
        alone: (h, exp([[A, c], [0, 0]] h), its halvings (:meth:`_halvings`), its modal basis (:meth:`_modal`),
        the balancing's 1 / d, and :meth:`_guard_series`' K, rows, bounds and Taylor rows)."""
        import scipy.linalg

        system, n = self.system, self.n
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n] = A, c
        # an absurd input (a speed of 1e150 ft/s: rates of 1e300) overflows in the eigenvalues and the balancing:
        # refused here by name, its floating-point warnings held, instead of a step halved 200 times to 1e-62 s
        with np.errstate(all="ignore"):
            h = self.step if self.step is not None else self._sampling_step(aug)
        if not np.isfinite(aug).all() or not (np.isfinite(h) and h > 0.0):
            raise ParameterError(f"the equations of {system.name!r} in mode {system.mode_names(key)} are beyond "
                                 f"floating point (rates up to {np.abs(aug).max():.3g}): check the speed, density "
                                 "and the structure's data")
        # balanced first (a diagonal similarity by powers of 2, exact): a badly scaled realization loses digits
        # in expm otherwise (Roger's stabilator fit, rows of 4e15 before its lag states were put in their
        # coordinates' units: switch times 7e-4 s off CVODE's over 2 s, balanced 2e-7 s); what is left there is
        # the structure's own spread (unit rows against omega^2 of 1e7)
        with np.errstate(all="ignore"):  # scale factors past floating point (rates of 1e-298): taken unbalanced
            B, (d, _) = scipy.linalg.matrix_balance(aug * h, permute=False, separate=True)
        if not (np.isfinite(d).all() and (d > 0).all() and np.isfinite(B).all()):
            B, d = aug * h, np.ones(n + 1)
        E = scipy.linalg.expm(B) * d[:, None] / d[None, :]
        Tg = np.zeros((len(G), MAX_TERMS, n + 1))
        KT, Gd, Fb = self._guard_series(np.hstack([G, g0[:, None]]) * d, B, 1.0 / d, Tg)
        halves = self._halvings(B, d) if n >= HALVING_STATES else np.zeros((0, n + 1, n + 1))
        # the rows term-fastest (guard_series)
        return float(h), E, halves, self._modal(A), 1.0 / d, KT, Gd, Fb, Tg.transpose(0, 2, 1)

    def _modal(self, A):
        """A mode's real modal basis (T, T^-1, L's band, cond(T):
        :func:`~aeroelastic.solvers.modal_basis.modal_basis`) for its switches' states (:func:`modal_state`) and its
        turns' bounds (:meth:`_modal_turn_bounds`), in a system of at least HALVING_STATES states, or None: a
        smaller system's whole step's series costs less than the eigensolve, and a defective or ill-conditioned
        mode (cond(T) > MODAL_CONDITION) keeps the halving tables. Only a switch's state is made there: the
        steps stay in the physical basis, whose loop a basis would slow for every system (each step's call
        passing its arrays)."""
        if self.n < HALVING_STATES:
            return None
        return modal_basis(A)

    def _modal_turn_bounds(self, A, c, T, T_inv, L, cond, h, E, d):
        """What a batch member's turns are tested by in a mode with the modal basis (T, T^-1, L's band, cond(T))
        at step h (E = [Phi(h), Gamma(h) c], d the mode's balancing): for each turning coordinate i (rows of
        TB[m, q, 2:], :func:`turning_peaks`) the weights w_b = h^4 |T_i,b| |lambda_b|^3 max(1, e^(Re lambda_b h))
        of its fourth derivative in s over a step, at most sum_b w_b |u_b| with u = T^-1 (A y + c) the state's
        rate in the basis (a block's L^3 exp(L tau) is |lambda|^3 e^(Re lambda tau) times a rotation), and the
        coefficients of the allowances of u carried through the steps (:func:`_modal_entry`,
        :func:`_modal_advance`): z = T^-1 y and zc rounded by (n + 2) eps |T^-1| (|y|, |c|) at the entry (|y_k|
        <= size d_k); each step's product by (n + 2) eps (|Phi| |y| + |Gamma c|), which moves u by T^-1 A times
        it; and the basis' residual R = T^-1 A T - L (and its own rounding), which drifts u by at most t |R| max
        |u| from the entry; all grown by G = max(1, e^(Re lambda h)) a step. Then MD (each column's e^(Re lambda
        h), by which its block's size of u changes over a step) and MG = G. Everything is inflated by
        1 + 1e3 cond(T) eps, as :meth:`_modal_bounds` allows for the decomposition's rounding."""
        n, eps = self.n, _EPS
        gamma = (n + 2) * eps
        rate = np.hypot(L[0], L[1] + L[2])  # |lambda| of each column (a pair's w at one of its two)
        first = L[2] == 0.0  # a real eigenvalue's column, or a pair's first
        pair = np.flatnonzero(L[1] != 0.0)

        def by_blocks(x):  # |x_b| at a block's first column, 0 at a pair's second (x of (..., n))
            out = np.abs(x)
            out[..., pair] = np.hypot(x[..., pair], x[..., pair + 1])
            return np.where(first, out, 0.0)

        grow = np.maximum(1.0, np.exp(L[0] * h))
        weights = by_blocks(T[self.turning[:, 0]]) * h ** 4 * rate ** 3 * grow  # (turning, n)
        band = np.diag(L[0]) + np.diag(L[1, :-1], 1) + np.diag(L[2, 1:], -1)
        absT, absTi = np.abs(T), np.abs(T_inv)
        TiA = np.abs(T_inv @ A)
        residual = np.abs(T_inv @ A @ T - band) + 3 * gamma * (absTi @ np.abs(A) @ absT)
        columns = [rate * gamma * by_blocks(absTi @ d),  # the entry's z, by its size
                   gamma * by_blocks(absTi @ np.abs(c)),  # the entry's zc
                   gamma * by_blocks(TiA @ (np.abs(E[:, :n]) @ d)),  # a step's product, by its size
                   gamma * by_blocks(TiA @ np.abs(E[:, n])),  # a step's Gamma c
                   2.0 * by_blocks(residual.sum(axis=1))]  # the drift, by t G^k max |u|: sqrt(2) and more
        out = np.zeros((len(self.turning), 5 + n))
        for k, col in enumerate(columns):
            out[:, k] = weights @ col
        out[:, 5:] = weights
        out *= 1.0 + 1e3 * cond * eps
        return out, np.exp(L[0] * h), grow.max() * (1.0 + 4.0 * eps)

    def switch_arrays(self):
        """The arrays :func:`state_at` reads (``halves`` of :func:`run`): the halving tables (HalfT, half_gam, KH)
        and the modal bases (TT = T', TiT = T^-T, band, zc = T^-1 c, KM, and MD, MG of
        :meth:`_modal_turn_bounds`), by mode."""
        return self.HalfT, self.half_gam, self.KH, self.TT, self.TiT, self.band, self.zc, self.KM, self.MD, self.MG

    @staticmethod
    def _halvings(B, d):
        """exp(B / 2^q) for q = 1 ... HALVINGS (B a mode's balanced [[A, c], [0, 0]] h, d its balancing),
        unbalanced: the last made by expm, each other the square of the next, the squaring phase of expm's
        own scaling and squaring, so each is within its rounding of exp(B / 2^q)."""
        import scipy.linalg

        out = np.empty((HALVINGS, len(d), len(d)))
        F = scipy.linalg.expm(B / 2.0 ** HALVINGS)
        for q in range(HALVINGS - 1, -1, -1):
            out[q] = F * d[:, None] / d[None, :]
            F = F @ F
        return out

    def turning_rows(self, m):
        """The Taylor series in s over mode m's step of each coordinate in ``turning`` (KP[m] terms, rows
        Tp[m] applied to (y, 1)), made as the guards' are (:meth:`_guard_series`, in the mode's balanced
        coordinates, its scaling by powers of 2 exact); KP[m] = 0 when they do not reach round-off within
        MAX_TERMS terms (the peaks are then the samples')."""
        if not len(self.turning):
            return
        n, d = self.n, 1.0 / self.inv_d[m]
        aug = np.zeros((n + 1, n + 1))
        aug[:n, :n], aug[:n, n] = self.AT[m].T, self.c[m]
        B = aug * self.H[m] * d[None, :] / d[:, None]
        rows = np.zeros((len(self.turning), MAX_TERMS, n + 1))
        K, _, bounds = self._guard_series(np.eye(n + 1)[self.turning[:, 0]] * d, B, self.inv_d[m], rows)
        self.Tp[m], self.KP[m], self.TB[m, :, :2] = rows.transpose(0, 2, 1), K, bounds[:, :2]  # term-fastest

    def screen_rows(self, m):
        """The rows (each applied to (y, 1)) of what :func:`screen` reads of a state in mode m at every step,
        by blocks of one row per guard slot: values, rates, the three derivative rows (``Gd``) and the Taylor
        terms 4 to LEADING - 1 (``Tg``); (SCREEN_BLOCKS nslot, n + 1)."""
        blocks = [np.hstack([self.G[m], self.g0[m][:, None]]), np.hstack([self.GA[m], self.Gc[m][:, None]])]
        blocks += [self.Gd[m][:, k] for k in range(3)]
        if self.screen_blocks > 5:
            blocks += [self.Tg[m][:, :, k] for k in range(4, LEADING)]
        return np.concatenate(blocks)

    def _sampling_step(self, aug):
        """The default step of a mode: POINTS_PER_CYCLE samples of its fastest
        oscillation (MOTION_POINTS_PER_CYCLE with ``sampling="motion"``), at
        most ``span / 200``, halved while the Taylor series over
        a step would lose more than SERIES_GROWTH in its terms' growth.

        The crossings are found at any step (see the module docstring); the
        samples are the record when no output times are requested, which sets
        40 a cycle (POINTS_PER_CYCLE). Decays (the aerodynamic lags) are exact in
        the exponential whatever the step, so they do not set it. The series
        does: its terms (A h)^k y / k! grow before they fall, and a non-normal
        realization (Roger's lags on the stabilator) loses their growth's digits
        at the switches.

        With ``sampling="motion"`` (a run that keeps a summary, not its
        record) only the least-damped oscillation sets it, the one the motion
        settles into and the verdict reads (a flutter mode, at and past its
        speed); faster and more damped ones (a lag pole coupled into a
        structural mode, the stabilator's 697 Hz at a damping ratio of 0.5,
        against its 25 Hz flutter) pass between samples, which the crossing
        test bounds."""
        import scipy.linalg

        B = scipy.linalg.matrix_balance(aug, permute=False)[0]
        w = np.linalg.eigvals(B[:-1, :-1])
        if self.sampling == "motion":
            w = w[w.imag > 0.0]
            w = w[np.argmax(w.real)] if w.size else np.zeros(1)
        fastest = np.abs(w.imag).max(initial=0.0)
        points = MOTION_POINTS_PER_CYCLE if self.sampling == "motion" else POINTS_PER_CYCLE
        h = min(self.span / 200.0, 2 * np.pi / (points * fastest) if fastest > 0 else np.inf)
        probe = np.random.default_rng(0).normal(size=len(B))
        # the terms at h / 2^j are those at h times 2^-jk to the bit (a power of 2 scales every rounding alike,
        # short of underflow, far below the growth tested): the series is summed once and each halving read
        # off its terms' sizes. It stops at a term no larger than the probe past which each term is at most
        # half the one before (|B x|max <= ||B||inf |x|max): no later one reaches the growth tested, at any
        # halving. A series past floating point is summed again at each halving, as it overflows differently.
        size, norm = np.abs(probe).max(), np.abs(B).sum(axis=1).max() * h
        sizes, term = [], probe
        for k in range(1, MAX_TERMS):
            term = (B @ term) * (h / k)
            sizes.append(np.abs(term).max() / size)
            if sizes[-1] <= 1.0 and norm / (k + 1) <= 0.5:
                break
        sizes = np.array(sizes)
        if not (np.isfinite(sizes).all() and np.isfinite(norm)):
            return self._halved(B, probe, h)
        orders = np.arange(1, len(sizes) + 1)
        for j in range(200):
            if (np.ldexp(sizes, -j * orders) <= SERIES_GROWTH).all():
                break
            h /= 2.0
        return h

    @staticmethod
    def _halved(B, probe, h):
        """:meth:`_sampling_step`'s halving of h, each step's series summed
        anew (200 halvings at most)."""
        for _ in range(200):
            term, peak = probe, 1.0
            for k in range(1, MAX_TERMS):
                term = (B @ term) * (h / k)
                peak = max(peak, np.abs(term).max() / np.abs(probe).max())
            if peak <= SERIES_GROWTH:
                break
            h /= 2.0
        return h

    @staticmethod
    def _guard_series(R, B, inv_d, out):
        """Rows of each guard's Taylor series over a step and the bounds of its
        derivatives, from the terms T_k = R B^k / k! (rows R = [G, g0] D in the
        balanced coordinates z = (y, 1) / d, B = D^-1 [[A, c], [0, 0]] D h).

        ``out[j, k] . (y, 1)`` is guard j's k-th Taylor coefficient in s = (t -
        t0) / h, summed as :func:`series` sums the state's: until two terms are
        below round-off of the largest, so a step's guard polynomial costs a few
        products of length n per guard instead of the state's series, tens of
        n x n products. Returns (K, rows, bounds): K the number of terms, 0 when
        MAX_TERMS do not reach round-off (the kernel then takes the state's
        series); rows (nslot, 3, n + 1) giving the second, fourth and fifth
        derivatives at the step's start from (y, 1); bounds per guard (F4, C4,
        F6, C6, R4, Q4): the k-th derivative over the step is at most F_k max |z_i|
        (i < n) + C_k |z_n|, each the smaller of the series of exp(B s) term by
        term in norms, sum_(i >= k) |T_i| i! / (i - k)! (s <= 1), and the
        bound from B's eigenvectors (:meth:`_modal_bounds`), which is tighter
        where fast decays make B's norm far larger than its eigenvalues; then
        the same split of sum_(i >= LEADING) |T_i| i! / (i - 4)!, the fourth
        derivative's terms past those the kernel evaluates."""
        grow = np.abs(B).sum(axis=1).max()  # ||x B||_1 <= ||x||_1 grow
        terms = np.zeros((len(R), MAX_TERMS, R.shape[1]))
        terms[:, 0] = term = R
        big, small, K = np.abs(R).max(initial=0.0), 0, 0
        for k in range(1, MAX_TERMS):
            terms[:, k] = term = (term @ B) / k
            size = np.abs(term).max(initial=0.0)
            big = max(big, size)
            small = small + 1 if size <= _EPS * 1e-3 * big else 0
            if small == 2 or size == 0.0:
                K = k + 1
                break
        out[:] = terms * inv_d
        factorial = np.cumprod(np.r_[1.0, np.arange(1.0, MAX_TERMS)])
        rows = np.stack([out[:, 2] * 2.0, out[:, 4] * 24.0, out[:, 5] * 120.0], axis=1)
        norms = np.stack([np.abs(terms[:, :, :-1]).sum(axis=2), np.abs(terms[:, :, -1])], axis=2)  # (nslot, k, 2)
        bounds = np.full((len(R), 4), np.inf)
        last = (K or MAX_TERMS) - 1
        # past i - k >= 2 grow the terms of sum_i |T_i| i! / (i - k)! at least halve: the tail is at most the last
        if last - 6 >= 2.0 * grow:
            for col, k in ((0, 4), (2, 6)):
                f = factorial[k:last + 1] / factorial[:last + 1 - k]
                bounds[:, col:col + 2] = (np.einsum("jic,i->jc", norms[:, k:last + 1], f)
                                          + norms[:, last] * f[-1]) * (1.0 + 1e-9)  # the rounding of the products
        if grow > 2.0:  # below, the norm series is within e^grow of the modal bound, which costs an eigensolve
            bounds = np.minimum(bounds, ModeTable._modal_bounds(R, B))
        # the fourth derivative's terms from LEADING on (the first are evaluated in the kernel), to round-off
        weight = factorial[LEADING:K] / factorial[LEADING - 4:K - 4] if K > LEADING else np.zeros(0)
        rest = np.einsum("jic,i->jc", norms[:, LEADING:max(K, LEADING)], weight) * (1.0 + 1e-9)
        return K, rows, np.hstack([bounds, rest])

    @staticmethod
    def _modal_bounds(R, B):
        """The bounds of :meth:`_guard_series` from B = V L V^-1: R B^k
        exp(B s) = (R V) L^k exp(L s) V^-1, whose entries are at most
        sum_i |(R V)_i| |l_i|^k max(1, exp(Re l_i)) |(V^-1)_i.|; inf where V is
        too ill-conditioned (a defective B, as a free rigid-body mode's) for
        the decomposition to be trusted."""
        lam, V = np.linalg.eig(B)
        cond = np.linalg.cond(V)
        if not np.isfinite(cond) or cond * np.finfo(float).eps > 1e-6:
            return np.full((len(R), 4), np.inf)
        inv = np.abs(np.linalg.inv(V)) * np.maximum(1.0, np.exp(lam.real))[:, None]
        weight = np.stack([inv[:, :-1].sum(axis=1), inv[:, -1]], axis=1)  # (n + 1, 2): states, constant
        RV = np.abs(R @ V)
        size = np.abs(lam)[:, None]
        bounds = np.hstack([RV @ (size ** 4 * weight), RV @ (size ** 6 * weight)])
        return bounds * (1.0 + 1e3 * cond * np.finfo(float).eps)  # the decomposition's rounding

    def trans_built(self):
        """The transition table with targets not built yet as -1 (the kernel
        hands those switches back)."""
        out = self.trans.copy()
        known = out >= 0
        out[known & ~self.built[np.maximum(out, 0)]] = -1
        return out

    def _guards(self, key):
        """(G, g0) with every event function = G y + g0 in mode ``key``: the
        modes' guards read off at the origin and the unit states (they are
        affine for stepwise-linear elements, which is checked), then the bounds."""
        system, n, ng = self.system, self.n, self.ng
        G, g0 = np.zeros((self.nslot, n)), np.zeros(self.nslot)
        if ng:
            affine = system.guard_matrix(key)  # kept with the system (shared across its flight conditions)
            if affine is not None:
                G[:ng], g0[:ng] = affine
            else:  # a component not declared affine: read off the same way, then checked
                g0[:ng] = system.guard_values(0.0, np.zeros(n), key)
                unit = np.eye(n)
                for i in range(n):
                    G[:ng, i] = system.guard_values(0.0, unit[i], key) - g0[:ng]
            probe = np.random.default_rng(0).normal(size=n)
            g = system.guard_values(0.0, probe, key)
            wrong = np.flatnonzero(np.abs(G[:ng] @ probe + g0[:ng] - g) > 1e-9 * (1.0 + np.abs(g)))
            if wrong.size:
                name = system.switching.components[self._owner[wrong[0]]].name
                raise ParameterError(f"the guards of {name!r} are not affine in the state, which the exact "
                                     "solver needs: use solver='cvode'")
        k = len(self.bound)
        G[ng:ng + k], g0[ng:ng + k] = -self.rows, self.bound
        G[ng + k:], g0[ng + k:] = self.rows, self.bound
        return G, g0


class Run:
    """What :meth:`Propagator.run` returns.

    Attributes
    ----------
    t, y : arrays
        Output times (time unit) from the start (first row the start state),
        states at them; a switching point carries the state before the switch.
    instants : Instants
        Switching instants resolved on the way, each a list of
        ``(t, slot, key_before, key_after)`` in the order applied (held as
        arrays, :class:`~aeroelastic.solvers.instants.Instants`).
    key : tuple
        The mode at the end.
    outcome : {"done", "switch", "exceeded"}
        Reached ``t_stop``; a switch for the caller to resolve at (t[-1],
        y[-1]) in mode ``key`` (slots ``slots``); a bound fell (slots >= ng).
    slots : int array or None
    peak : (n,) array or None
        The largest magnitude of each state over the samples, those not kept
        included, and the coordinates' turning points (with ``keep_from`` of
        :meth:`Propagator.run_batch`).
    span : (2, n) array or None
        Each state's least and largest value from ``keep_from`` on, NaN where
        not exact (see :meth:`Propagator.run_batch`).
    end : (n,) array or None
        The state at t[-1] where ``y`` holds only some states (``narrow`` of
        :meth:`Propagator.run_batch`), else None (it is y[-1]).
    """

    def __init__(self, t, y, instants, key, outcome, slots, peak=None, span=None, end=None):
        self.t, self.y, self.instants, self.key, self.outcome, self.slots = t, y, instants, key, outcome, slots
        self.peak, self.span, self.end = peak, span, end


_OUTCOMES = {DONE: "done", SWITCH: "switch", EXCEEDED: "exceeded"}


class Propagator:
    """Exact propagation of one stepwise-linear system (see the module docstring).

    Parameters
    ----------
    system : CompiledSystem
    bounds : (rows, bound) arrays
        Limits |rows @ y| <= bound.
    step : float, optional
        Sampling step (time unit), see :class:`ModeTable`.
    span : float
        Length of the run (time unit).
    compiled : bool, optional
        numba (True) or plain numpy (False); default :func:`kernel`'s.
    table : ModeTable, optional
        The mode tables to step by (of this system, bounds, step and span), as
        :func:`aeroelastic.solvers.exact.mode_tables` keeps them between runs;
        default a new one.
    chatter : (n_guards,) array, optional
        The guards' chatter tolerances
        (:func:`~aeroelastic.solvers.guards.chatter_tolerances`): a switch
        followed by a bounce below one is handed back to the caller, who decides
        whether the motion slides there. Default none.
    gemm : bool, optional
        Step the members of a batch that are in one mode together, as one
        matrix-matrix product (:func:`run_gemm`); default True. False: each
        member by its own matrix-vector products (:func:`run_batch`). A
        single run is the same either way.
    """

    def __init__(self, system, bounds, *, span, step=None, compiled=None, table=None, chatter=None, gemm=True):
        self.system = system  # its table holds it weakly
        self.table = ModeTable(system, bounds, step=step, span=span) if table is None else table
        self.chatter = np.zeros(self.table.nslot)
        if chatter is not None:
            self.chatter[:len(chatter)] = chatter
        self._run = kernel(compiled)
        self._gemm = kernel(compiled, gemm=True) if gemm else self._run
        n, ns = self.table.n, self.table.nslot
        self._work = np.zeros((12, max(n, ns)))
        self._W = np.zeros((MAX_TERMS, n))

    def run(self, t0, y0, key, t_stop, t_out=(), switches=None):
        """Propagate from y0 at t0 in mode ``key`` to t_stop or a switch the
        table cannot resolve; outputs at ``t_out`` (every step when it is
        empty), the switching points and the end; stopped early, where it is,
        once it has made more than ``switches`` switches (default no limit).
        Returns a :class:`Run`."""
        out = self.run_batch([(t0, y0, key, t_stop, t_out, switches)])[0]
        if isinstance(out, SolverError):
            raise out
        return out

    def run_batch(self, starts, capacity=256, keep_from=None, narrow=False):
        """:meth:`run` for many starts at once, ``(t0, y0, key, t_stop, t_out)``
        or ``(t0, y0, key, t_stop, t_out, switches)`` each (as in :meth:`run`), stepped together as one (B, n)
        state array by :func:`run_batch`: a list of :class:`Run` in their
        order, or for a member whose series failed its :class:`SolverError`.
        ``capacity`` is the initial number of output rows per member.
        ``keep_from`` (a time per member, or None): the samples before it are
        not kept (a summary's first half) but for the switching point a run
        hands back and its end; each Run's ``peak`` is then the largest
        magnitude of each state over all its samples and its coordinates'
        turning points, and its ``span`` each state's least and largest value
        from keep_from on, exact for the coordinates with a rate state (their
        turning points on the exact trajectory), NaN for the others (else
        both None). With ``narrow`` (and ``keep_from``) the samples hold only
        the table's turning coordinates and then their rates (its ``turning``
        pairs, :func:`turning_pairs`), what a summary's reading reads: a
        fraction of the state's memory (16 of the 144 states of Burkhart's
        stabilator), and each Run's ``end`` is its whole state at its end."""
        tab, B, n = self.table, len(starts), self.table.n
        narrow = narrow and keep_from is not None
        if narrow and not 0 < 2 * len(tab.turning) < n:
            raise ValueError(f"a narrow window keeps the {2 * len(tab.turning)} states of the turning coordinates "
                             f"and their rates, which a table of {n} states cannot narrow to")
        kept = tab.turning.T.ravel() if narrow else np.arange(n)
        if not B:
            return []
        keep = np.full(B, -np.inf) if keep_from is None else np.array(keep_from, dtype=float)
        peak = np.zeros((B, 0 if keep_from is None else 3 * n))  # magnitudes, the window's least and largest
        peak[:, n:2 * n], peak[:, 2 * n:] = np.inf, -np.inf
        t_outs = [np.ascontiguousarray(s[4], dtype=float) for s in starts]
        every = np.array([not len(x) for x in t_outs], dtype=np.bool_)
        n_t_out = np.array([len(x) for x in t_outs], dtype=np.int64)
        t_out = np.zeros((B, max(1, n_t_out.max())))
        for b, x in enumerate(t_outs):
            t_out[b, :len(x)] = x
        Y = np.array([s[1] for s in starts], dtype=float).reshape(B, n)
        M = np.array([tab.build(s[2]) for s in starts], dtype=np.int64)
        t = np.array([s[0] for s in starts], dtype=float)
        t_end = np.array([s[3] for s in starts], dtype=float)
        i_out = np.array([np.searchsorted(x, t0, side="right") for x, t0 in zip(t_outs, t)], dtype=np.int64)
        ts = [[np.array([s[0]])] for s in starts]
        ys = [[Y[b][None, kept]] for b in range(B)]
        chunks = [[] for _ in range(B)]  # each member's events, a call's arrays each
        budget = [np.inf if len(s) < 6 or s[5] is None else s[5] for s in starts]
        made = [0] * B  # switches so far, each member's
        cap_ev = 256
        ev = [np.zeros((B, cap_ev)), *(np.zeros((B, cap_ev), dtype=np.int64) for _ in range(4))]
        counters = np.zeros(B, dtype=np.int64)
        fallen = np.zeros((B, max(tab.nslot, 1)), dtype=np.int64)
        code, n_out, n_ev, n_fallen = (np.zeros(B, dtype=np.int64) for _ in range(4))
        out_t, out_y = np.zeros((B, capacity)), np.zeros((B, capacity, len(kept)))
        results = [None] * B
        active = np.arange(B, dtype=np.int64)
        loop = self._gemm if B > 1 else self._run
        trans = tab.trans_built()  # the table does not change in this loop (another thread's builds: not yet used)
        while active.size:
            loop(active, t, t_end, Y, M, t_out, n_t_out, i_out, every, tab.H, tab.PhiT, tab.gam, tab.AT, tab.c, tab.G,
                 tab.g0, tab.GA, tab.Gc, tab.Gd, tab.Fb, tab.inv_d, tab.Tg, tab.KT, tab.settleT, tab.has_settle, trans,
                 tab.look, tab.ng, self.chatter, out_t, out_y, *ev, counters, fallen, self._W, self._work, code, n_out,
                 n_ev, n_fallen, tab.ST, tab.S0, tab.Tp, tab.KP, tab.TB, tab.turning, peak, keep,
                 tab.switch_arrays())
            again, grow = [], False
            # each member's return read as Python numbers, once: a numpy scalar an access made it 11 us, now 7.5
            for b, c, rows, events in zip(active.tolist(), code[active].tolist(), n_out[active].tolist(),
                                          n_ev[active].tolist()):
                made[b] += events
                if c in (OUT_FULL, EVENTS_FULL) and made[b] > budget[b]:
                    # past the caller's limit on switches (at most cap_ev more than it): stopped where it is, for
                    # the caller to count the instants and raise at the one that passed it
                    c = code[b] = DONE
                # the buffers' rows are read where they are by the member's Run's concatenation, their one copy
                ts[b].append(out_t[b, :rows])
                ys[b].append(out_y[b, :rows])
                if events:  # as arrays: a tuple a switch kept the garbage collector busy (Instants)
                    chunks[b].append([e[b, :events] for e in ev])
                if c in (OUT_FULL, EVENTS_FULL):
                    grow |= c == OUT_FULL and rows < capacity // 2  # many requested times in a step
                    again.append(b)
                elif c == NO_SERIES:
                    results[b] = SolverError(
                        f"the exact solver's series did not converge at t = {t[b]:.9g} in mode "
                        f"{tab.system.mode_names(tab.keys[M[b]])}: the sampling step is too long for this mode's "
                        "matrix; give a smaller max_step", t=float(t[b]))
                else:
                    slots = fallen[b, :n_fallen[b]].copy() if c in (SWITCH, EXCEEDED) else None
                    if keep_from is not None and ts[b][-1][-1:].tolist() != [t[b]]:  # a switch before keep_from
                        ts[b].append(t[b:b + 1].copy())
                        ys[b].append(Y[b][None, kept])
                    results[b] = Run(np.concatenate(ts[b]), np.vstack(ys[b]), Instants.join(chunks[b], tab.keys),
                                     tab.keys[M[b]], _OUTCOMES[c], slots, *self._peaks(peak[b], keep_from),
                                     end=Y[b].copy() if narrow else None)
            if 2 * len(again) >= B:
                # most members go on: the next call writes into new buffers (the loop writes a member's rows
                # from the first on and reads none back) and these stay where they are, not copied out first
                # and then again by the concatenation (a 48-state summary's 2 000 samples, 0.8 MB a history)
                capacity *= 2 if grow else 1
                out_t, out_y = np.empty((B, capacity)), np.empty((B, capacity, len(kept)))
                ev = [np.empty((B, cap_ev)), *(np.empty((B, cap_ev), dtype=np.int64) for _ in range(4))]
            else:
                # a few go on: their rows copied out and the buffers reused, which a view would keep whole
                for b in again:
                    ts[b][-1], ys[b][-1] = ts[b][-1].copy(), ys[b][-1].copy()
                    if n_ev[b]:
                        chunks[b][-1] = [e.copy() for e in chunks[b][-1]]
                if grow:
                    capacity *= 2
                    out_t, out_y = np.zeros((B, capacity)), np.zeros((B, capacity, len(kept)))
            active = np.array(again, dtype=np.int64)
        return results

    def _peaks(self, peak, keep_from):
        """A member's (peak, span) for its Run from its row of :meth:`run_batch`'s ``peak`` (None, None
        without ``keep_from``); the states without exact turns made NaN in the span."""
        if keep_from is None:
            return None, None
        n = self.table.n
        span = peak[n:].reshape(2, n).copy()
        exact = np.zeros(n, dtype=bool)
        exact[self.table.turning[:, 0]] = True
        span[:, ~exact] = np.nan
        return peak[:n].copy(), span
