"""A mode's real modal basis: y = T z with A = T L T^-1 and L block-diagonal,
a 1 x 1 block per real eigenvalue and a 2 x 2 block ``[[s, w], [-w, s]]`` per
complex pair s +- i w, so that a step of z' = L z + T^-1 c costs O(n) instead
of the n x n product of the physical basis (:mod:`aeroelastic.solvers.propagate`).

In that basis exp(L tau) and Gamma(tau) = int_0^tau exp(L u) du are
block-diagonal and exact from the eigenvalues: a real block's exp(l tau) and
tau phi1(l tau), a pair's e^(s tau) times the rotation by w tau and tau
phi1((s + i w) tau) as ``[[p, q], [-q, p]]`` (the 2 x 2 blocks ``a I + b J``,
J = [[0, 1], [-1, 0]], multiply as the complex numbers a + i b), phi1(x) =
(e^x - 1) / x summed without cancelling. A block-diagonal matrix is held as
its three diagonals (a band, :func:`band_dot`): ``B[0, i] = M[i, i]``,
``B[1, i] = M[i, i + 1]``, ``B[2, i] = M[i, i - 1]``.
"""

import numpy as np

#: Largest condition number of a modal basis that is used (:func:`modal_basis`); a worse one (a defective matrix,
#: as a free rigid-body mode's Jordan block, or nearly so) is refused and the mode stepped in the physical basis.
#: The basis costs at most about cond(T) eps in the state relative to its size (the transforms to and from it and
#: the eigenvectors' backward error): 2.2e-8 at the limit. A switch time moves by that times the state's size over
#: the guard's rate: on the stabilator (10 deg of pitch, a freeplay edge crossed at 25 Hz) 1.4e-10 s, three orders
#: below the integrators' agreement with the exact solver there (CVODE at rtol 1e-10: 2e-7 s), and a summary's
#: amplitudes, read to 1e-3, five below. Past it the eigenvectors of a nearly defective matrix are not to be
#: trusted at all. The stabilator's bases: 7e4 to 1e5 at 48 states, 1.6e6 to 1.7e6 at 144 (whose measured
#: exponential is within 2.5e-14 of expm's: the bound is far from tight).
MODAL_CONDITION = 1e8


def modal_basis(A, limit=MODAL_CONDITION):
    """The real modal basis of A, or None when it is refused (``cond(T) > limit``, or not finite).

    Returns
    -------
    T, T_inv : (n, n) arrays
        A = T L T^-1; T's columns scaled to unit size (a pair's two jointly, rotated to be orthogonal),
        computed from the eigenvectors of A balanced by powers of 2 (exact), which keeps cond(T) low for a
        realization whose states are of very different sizes.
    L : (3, n) array
        The band of L (see the module docstring).
    cond : float
        cond(T) in the 2-norm.
    """
    import scipy.linalg

    A = np.asarray(A, dtype=float)
    n = len(A)
    with np.errstate(all="ignore"):
        Ab, (d, _) = scipy.linalg.matrix_balance(A, permute=False, separate=True)
    if not (np.isfinite(Ab).all() and np.isfinite(d).all()):
        return None
    lam, V = np.linalg.eig(Ab)
    T, L = np.zeros((n, n)), np.zeros((3, n))
    i = 0
    for k in np.argsort(-lam.imag, kind="stable"):  # pairs' upper halves first, reals, then lower halves (dropped)
        if lam[k].imag < 0.0:
            continue
        v = V[:, k] * d
        if lam[k].imag == 0.0:
            T[:, i] = v.real / np.linalg.norm(v.real)
            L[0, i] = lam[k].real
            i += 1
            continue
        a, b = v.real, v.imag
        theta = 0.5 * np.arctan2(-2.0 * (a @ b), a @ a - b @ b)  # v e^(i theta): real and imaginary parts orthogonal
        a, b = a * np.cos(theta) - b * np.sin(theta), a * np.sin(theta) + b * np.cos(theta)
        size = np.sqrt(0.5 * (a @ a + b @ b))
        T[:, i], T[:, i + 1] = a / size, b / size  # A [a, b] = [a, b] [[s, w], [-w, s]]
        L[0, i] = L[0, i + 1] = lam[k].real
        L[1, i], L[2, i + 1] = lam[k].imag, -lam[k].imag
        i += 2
    if i != n:  # a pair without its conjugate: not a real matrix's spectrum to round-off
        return None
    with np.errstate(all="ignore"):
        cond = np.linalg.cond(T)
    if not (np.isfinite(cond) and cond <= limit):
        return None
    return T, np.linalg.inv(T), L, float(cond)


def band_dot(B, x):
    """M x for the block-diagonal M of band B (see the module docstring); x of shape (n,) or (n, k)."""
    out = B[0] * x.T
    out[..., :-1] += B[1, :-1] * x[1:].T
    out[..., 1:] += B[2, 1:] * x[:-1].T
    return out.T


def band_matrix(B):
    """The dense matrix of band B."""
    n = B.shape[1]
    return np.diag(B[0]) + np.diag(B[1, :-1], 1) + np.diag(B[2, 1:], -1)


def _phi1(z):
    """(e^z - 1) / z for complex z, 1 at 0: e^z - 1 = expm1(x) cos y - 2 sin(y / 2)^2 + i e^x sin y has no
    cancelling beyond its parts' rounding, where e^z - 1 itself would lose log10(1 / |z|) digits."""
    x, y = z.real, z.imag
    num = np.expm1(x) * np.cos(y) - 2.0 * np.sin(0.5 * y) ** 2 + 1j * np.exp(x) * np.sin(y)
    safe = np.where(z == 0.0, 1.0, z)
    return np.where(z == 0.0, 1.0 + 0j, num / safe)


def band_exponential(L, tau):
    """(band of exp(L tau), band of Gamma(tau) = int_0^tau exp(L u) du), exact from the eigenvalues."""
    s, w = L[0], np.r_[L[1, :-1], 0.0]
    first = w != 0.0  # the first column of each pair
    second = np.r_[False, first[:-1]]
    lam = s + 1j * np.where(second, -L[2], w)  # each column's s + i w (a real block's w is 0)
    E, G = np.zeros((3, len(s))), np.zeros((3, len(s)))
    grow = np.exp(s * tau)
    E[0] = grow * np.cos(lam.imag * tau)
    E[1, first] = (grow * np.sin(w * tau))[first]
    E[2, second] = -E[1, np.flatnonzero(second) - 1]
    phi = tau * _phi1(lam * tau)
    G[0] = phi.real
    G[1, first] = phi.imag[first]
    G[2, second] = -G[1, np.flatnonzero(second) - 1]
    return E, G
