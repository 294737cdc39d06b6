"""Strip theory: Theodorsen's flat-plate section loads on streamwise strips of a planform.

Each strip at span station y, of chord c(y) (semichord b = c/2), moves with the
modes as a rigid flat plate: its plunge (down) and pitch (nose up) at midchord
are ``h = -w`` and ``alpha = -dw/dx`` of the mode shapes there (``w`` up). Its
loads per unit span are Theodorsen's (:func:`aeroelastic.aero.section.section_gaf`)
at the strip's own reduced frequency ``k b / b_ref``; the generalized force of
the modes is ``T^T Q_strip T`` integrated over the span by Gauss-Legendre
quadrature. Strips are streamwise.

Hinged control surfaces (``modes.control_surfaces``, pairs of a surface and its
rotation in every mode): a strip within a surface's span range is Theodorsen's
flapped section, its hinge ``c = surface.hinge_semichords`` aft of mid-chord,
with the flap angle ``beta`` of the modes beside the plunge and pitch of the
surface with its hinges locked (``modes.shapes(x, y, control_surfaces=False)``).
The Gauss-Legendre rule is split at the surfaces' span ends (each piece its
share of the points, at least 2), so the loads that start there are integrated
as the smooth pieces they are.

Sweep (simple sweep theory, the "cosine" correction): a strip of a wing whose
quarter-chord line is swept by Lambda is taken as part of an infinite yawed
wing. Only the velocity normal to the sweep line, V cos(Lambda), acts on the
section normal to it, of semichord b cos(Lambda); the streamwise normalwash
w' + V dw/dx (bending slope included) is that section's, so its angle of attack
is alpha / cos(Lambda), and its reduced frequency omega b cos(Lambda) /
(V cos(Lambda)) is the streamwise k. Theodorsen's loads of that section, per
unit length of the sweep line, carried back to a streamwise strip of width dy
(dy / cos(Lambda) of sweep line) are cos(Lambda) times the unswept streamwise
loads at the same k: every term, circulatory and apparent mass alike, so the
steady lift slope is 2 pi cos(Lambda) per streamwise angle of attack. With
``sweep_correction=False`` the strips take the full free stream (Lambda = 0).
No three-dimensional (tip, root) relief: strip theory stays a high-aspect-ratio
approximation.
"""

import numpy as np

from ..budget import check_memory
from ..errors import ParameterError
from .gaf import GafTable
from .section import section_gaf

__all__ = ["strip_gaf"]

#: reduced frequencies of a table when none are given (k = omega b_ref / V): dense at
#: low k, where the loads vary like k ln k, up to 2
DEFAULT_K = np.concatenate([[0.0], np.geomspace(1e-3, 2.0, 29)])


def _quarter_chord_sweep(planform, y):
    """Sweep angle (rad) of the quarter-chord line x = leading_edge(y) + chord(y) / 4 at span stations y."""
    def quarter_chord(station):
        return np.asarray(planform.leading_edge(station), dtype=float) + 0.25 * np.asarray(planform.chord(station),
                                                                                             dtype=float)
    step = 1e-3 * planform.semispan   # the planforms are piecewise linear: a secant this short is exact
    lower, upper = np.clip(y - step, 0.0, planform.semispan), np.clip(y + step, 0.0, planform.semispan)
    return np.arctan((quarter_chord(upper) - quarter_chord(lower)) / (upper - lower))


def strip_gaf(modes, planform, k=None, *, semichord=None, mach=0.0, strips=40, circulation="theodorsen",
              sweep_correction=True, name="strip theory"):
    """Generalized aerodynamic forces of a surface's modes by strip theory.

    Parameters
    ----------
    modes : object
        Mode shapes with ``names``, ``n_modes`` and ``shapes(x, y) -> (w, dwdx)``
        (w up, each (n_modes, npts)), e.g. ``BeamRodStructure.planform_modes``.
    planform : object
        With ``semispan`` and the functions ``chord(y)`` and ``leading_edge(y)``
        (streamwise, length), e.g. ``BeamRodStructure.beam``.
    k : array_like of float, optional
        Reduced frequencies ``omega b_ref / V``, increasing, >= 0 (default 30 from 0 to 2).
    semichord : float, optional
        Reference semichord b_ref (length); default half the root chord.
    mach : float
        Strip theory is incompressible: only 0 is accepted (the table is labelled with it).
    strips : int
        Gauss-Legendre points over the span (>= 2).
    circulation : {"theodorsen", "rt_jones", "wp_jones"}
        Lift-deficiency function: Theodorsen's C(k) or R.T. Jones' / W.P. Jones'
        two-lag approximations of it.
    sweep_correction : bool
        Scale each strip's loads by the cosine of the local quarter-chord sweep
        (simple sweep theory, see the module); no effect on an unswept wing.
    name : str

    Returns
    -------
    GafTable
        On ``modes.names``; ``F = q Q(k) xi`` with the modes' generalized coordinates.
    """
    if float(mach) != 0.0:
        raise ParameterError(f"strip theory here is incompressible (Theodorsen); mach = {mach} was given: use "
                             "mach = 0 or the doublet lattice")
    if isinstance(strips, bool) or not isinstance(strips, (int, np.integer)) or strips < 2:
        raise ParameterError(f"strips must be an integer >= 2, got {strips!r}")
    k = DEFAULT_K if k is None else np.asarray(k, dtype=float)
    b_ref = 0.5 * float(planform.chord(0.0)) if semichord is None else float(semichord)
    if not b_ref > 0:
        raise ParameterError(f"semichord must be positive, got {semichord!r}")
    # the Gauss-Legendre nodes are eigenvalues of a dense strips x strips matrix (a few copies)
    check_memory(4 * 8.0 * int(strips) ** 2, f"strips = {strips}", "lower strips (spanwise_boxes)")
    surfaces = list(getattr(modes, "control_surfaces", ()))
    y, dy = _span_rule(planform.semispan, int(strips), [e for s, _ in surfaces for e in s.span_limits])
    b = 0.5 * np.asarray(planform.chord(y), dtype=float)
    x = np.asarray(planform.leading_edge(y), dtype=float) + b
    w, slope = modes.shapes(x, y, control_surfaces=False) if surfaces else modes.shapes(x, y)
    beta, hinge = np.zeros((modes.n_modes, y.size)), np.full(y.size, np.nan)
    for surface, amounts in surfaces:
        on = surface.on_span(y)
        beta[:, on] += np.asarray(amounts, float)[:, None]
        hinge[on] = surface.hinge_semichords
    T = np.stack([-w, -slope, beta])  # (3, n_modes, strips): plunge down, pitch nose up, flap trailing edge down
    if sweep_correction:
        dy = dy * np.cos(_quarter_chord_sweep(planform, y))
    Q = np.zeros((len(k), modes.n_modes, modes.n_modes), dtype=complex)
    for j in range(y.size):
        flapped = not np.isnan(hinge[j])
        Qs = section_gaf(k * b[j] / b_ref, b=b[j], a=0.0, c=hinge[j] if flapped else None,
                         coordinates=("h", "alpha", "beta") if flapped else ("h", "alpha"),
                         circulation=circulation)  # (nk, 3, 3) or (nk, 2, 2)
        Tj = T[:Qs.shape[1], :, j]
        Q += dy[j] * np.einsum("am,kab,bn->kmn", Tj, Qs, Tj)
    return GafTable(k, Q, coordinates=modes.names, semichord=b_ref, mach=0.0, name=name)


def _span_rule(semispan, strips, ends):
    """Gauss-Legendre points and weights over [0, semispan], one rule split at `ends` (span positions):
    each piece its share of `strips` by length, at least 2 (the single rule of `strips` points without ends)."""
    edges = np.unique(np.clip(np.r_[0.0, np.asarray(ends, float), semispan], 0.0, semispan))
    y, dy = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        eta, weight = np.polynomial.legendre.leggauss(max(2, int(round(strips * (hi - lo) / semispan))))
        y.append(lo + 0.5 * (hi - lo) * (eta + 1.0))
        dy.append(0.5 * (hi - lo) * weight)
    return np.concatenate(y), np.concatenate(dy)
