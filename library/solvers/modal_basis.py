"""A mode's real modal basis: y = T z with A = T L T^-1 and L block-diagonal,
a 1 x 1 block per real eigenvalue and a 2 x 2 block ``[[s, w], [-w, s]]`` per
complex pair s +- i w, so that the state at a switch inside a step costs two
n x n products (into the basis and back) instead of a Taylor series of tens
(:func:`aeroelastic.solvers.propagate.state_at`, :func:`~aeroelastic.solvers.propagate.modal_state`).

In that basis Gamma(tau) = int_0^tau exp(L u) du is block-diagonal and exact
from the eigenvalues: a real block's (e^(l tau) - 1) / l, a pair's
(e^(lambda tau) - 1) / lambda, lambda = s + i w, as ``[[p, q], [-q, p]]``
(the 2 x 2 blocks ``a I + b J``, J = [[0, 1], [-1, 0]], multiply as the
complex numbers a + i b). The block-diagonal L is held as its three
diagonals (a band): ``L[0, i] = L_ii``, ``L[1, i] = L_i,i+1`` (w at a pair's
first column, 0 elsewhere), ``L[2, i] = L_i,i-1`` (-w at its second).
"""

import numpy as np

#: Largest condition number of a modal basis that is used (:func:`modal_basis`); a worse one (a defective matrix,
#: as a free rigid-body mode's Jordan block, or nearly so) is refused and the mode's switches' states are made from
#: its halving tables. The basis costs at most about n cond(T) eps of the state's size (the transforms to and from
#: it and the eigenvectors' backward error): past the limit the eigenvectors of a nearly defective matrix are not to
#: be trusted at all. The stabilator's bases: 7e4 to 1e5 at 48 states, 1.6e6 to 1.7e6 at 144; its switches' states
#: there are within 4.4e-13 of expm's propagation (relative, 48 states: the bound is far from tight), and the 64
#: starts' 12 000 switch times within 2.4e-14 s (48) and 1.3e-14 s (144) of the halving tables', whose own
#: agreement with CVODE at rtol 1e-11 is 2e-12 s.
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
