"""A hinged trailing-edge control surface on a trapezoidal planform: its hinge line, rotation and mass.

The surface is the trailing ``chord_fraction`` of the local streamwise chord
between two span fractions. Its hinge line ``x_h(y) = leading_edge(y) + (1 -
chord_fraction) chord(y)`` is straight on a trapezoid. A rotation ``delta``
(rad, trailing edge down) lowers every point aft of the hinge by ``(x -
x_h(y)) delta``: a rigid rotation about the hinge line, ``delta`` measured in
the streamwise section (on a swept hinge line the angle about the line itself
is ``delta / cos(hinge sweep)``), as Theodorsen's flap angle beta of the
strip's section. Planform coordinates as for :class:`~aeroelastic.structures.beam_rod.PlanformModes`.
"""

import numpy as np

from ..errors import ParameterError
from ..validation import finite_scalar

__all__ = ["TrailingEdgeFlap"]

# Gauss-Legendre points of the mass quadrature: 4 across each beam element's share of the span (exact for
# the cubic Hermite bending squared times a linear chord, degree 7) and 2 along the chord (exact for the
# displacement, linear in x, squared)
_SPAN_POINTS, _CHORD_POINTS = 4, 2


class TrailingEdgeFlap:
    """The trailing part of a trapezoidal surface's chord over a span range, hinged at its leading edge.

    Parameters
    ----------
    planform : object
        With ``semispan`` and the functions ``chord(y)`` and ``leading_edge(y)``
        (streamwise, length), e.g. ``BeamRodModel``.
    chord_fraction : float
        The surface's share of the local chord, 0 < chord_fraction < 1 (the hinge
        at ``1 - chord_fraction`` of the chord from the leading edge).
    span : (float, float)
        Inboard and outboard ends, fractions of the semispan, 0 <= inboard < outboard <= 1.
    name : str, optional
        For error messages and the coordinate's name.

    Attributes
    ----------
    hinge_fraction : float
        ``1 - chord_fraction``.
    span_limits : (float, float)
        The ends' span positions y (length).
    hinge_semichords : float
        Theodorsen's c of every strip of the surface: the hinge aft of mid-chord in
        semichords, ``1 - 2 chord_fraction``.
    """

    def __init__(self, planform, *, chord_fraction, span, name="flap"):
        self.name = name
        self.planform = planform
        fraction = finite_scalar(chord_fraction, f"{name}.chord_fraction")
        if not 0.0 < fraction < 1.0:
            raise ParameterError(f"{name}.chord_fraction = {fraction:g} must lie strictly between 0 and 1 (the "
                                 "trailing share of the chord: 0.25 for a quarter-chord aileron)")
        self.chord_fraction = fraction
        self.hinge_fraction = 1.0 - fraction
        self.hinge_semichords = 1.0 - 2.0 * fraction
        try:
            inboard, outboard = (finite_scalar(value, f"{name}.span") for value in span)
        except (TypeError, ValueError):
            raise ParameterError(f"{name}.span must be [inboard, outboard] fractions of the semispan; got "
                                 f"{span!r}") from None
        if not 0.0 <= inboard < outboard <= 1.0:
            raise ParameterError(f"{name}.span = [{inboard:g}, {outboard:g}] must satisfy 0 <= inboard < outboard "
                                 "<= 1 (fractions of the semispan, root to tip)")
        self.span = (inboard, outboard)
        self.span_limits = (inboard * planform.semispan, outboard * planform.semispan)

    def hinge_x(self, y):
        """Streamwise position of the hinge line at span positions y (length)."""
        y = np.asarray(y, float)
        return np.asarray(self.planform.leading_edge(y), float) + self.hinge_fraction * np.asarray(
            self.planform.chord(y), float)

    def on_span(self, y):
        """Whether span positions y lie within the surface's span range (ends included)."""
        y = np.asarray(y, float)
        return (y >= self.span_limits[0]) & (y <= self.span_limits[1])

    def field(self, x, y):
        """Normal displacement (up) and streamwise slope of a unit rotation (rad, trailing edge down)
        at planform points: two (npts,) arrays, zero off the surface."""
        x, y = np.ravel(x).astype(float), np.ravel(y).astype(float)
        arm = x - self.hinge_x(y)
        inside = self.on_span(y) & (arm >= 0.0)
        return np.where(inside, -arm, 0.0), np.where(inside, -1.0, 0.0)

    @property
    def area(self):
        """Planform area of the surface (length**2): its chord is linear in y, so the trapezoid rule is exact."""
        y0, y1 = self.span_limits
        return self.chord_fraction * 0.5 * float(self.planform.chord(y0) + self.planform.chord(y1)) * (y1 - y0)

    def mass_points(self, mass, breaks=(), *, balance_mass=0.0, balance_arm=None):
        """A quadrature of the surface's area carrying its mass spread evenly over it, and of its mass balance.

        Parameters
        ----------
        mass : float
            The surface's mass (mass unit), >= 0.
        breaks : sequence of float, optional
            Span positions (length) where the integrand is not smooth (a beam's
            element ends): the span quadrature is split there.
        balance_mass : float, optional
            A mass balance (mass unit), >= 0, spread evenly along the span on a line
            `balance_arm` ahead of the hinge line; it turns with the surface.
        balance_arm : float, optional
            Its distance ahead of the hinge line (length), > 0, within the chord ahead
            of the hinge; required with a `balance_mass`.

        Returns
        -------
        x, y : (p,) arrays
            The points (length).
        masses : (p,) array
            Their masses; they sum to `mass` plus `balance_mass`.
        hinge_arms : (p,) array
            ``x - x_h(y)``, each point's distance aft of the hinge line (length;
            negative for the balance).
        """
        mass = finite_scalar(mass, f"{self.name}.mass", nonnegative=True)
        balance_mass = finite_scalar(balance_mass, f"{self.name}.balance_mass", nonnegative=True)
        points = self._plate_points(mass, breaks)
        if balance_mass == 0.0 and balance_arm is None:
            return points
        return tuple(np.r_[a, b] for a, b in zip(points, self._balance_points(balance_mass, balance_arm, breaks)))

    def _span_rule(self, breaks):
        """Gauss points and weights over the span range, split at `breaks`: two (q,) arrays (length)."""
        y0, y1 = self.span_limits
        edges = np.unique(np.r_[y0, np.asarray(breaks, float)[(np.asarray(breaks) > y0)
                                                               & (np.asarray(breaks) < y1)], y1])
        gs, ws = np.polynomial.legendre.leggauss(_SPAN_POINTS)
        lo, hi = edges[:-1, None], edges[1:, None]
        return (0.5 * (lo + hi) + 0.5 * (hi - lo) * gs).ravel(), (0.5 * (hi - lo) * ws).ravel()

    def _plate_points(self, mass, breaks):
        """(x, y, masses, hinge_arms) of `mass` spread evenly over the surface's area."""
        y, dy = self._span_rule(breaks)
        gc, wc = np.polynomial.legendre.leggauss(_CHORD_POINTS)
        flap_chord = self.chord_fraction * np.asarray(self.planform.chord(y), float)
        arms = 0.5 * flap_chord[:, None] * (1.0 + gc)  # (span, chord) points
        areas = dy[:, None] * 0.5 * flap_chord[:, None] * wc
        x = self.hinge_x(y)[:, None] + arms
        density = mass / self.area
        return (x.ravel(), np.broadcast_to(y[:, None], x.shape).ravel(), (density * areas).ravel(), arms.ravel())

    def _balance_points(self, mass, arm, breaks):
        """(x, y, masses, hinge_arms) of a mass balance spread evenly along the span, `arm` ahead of the hinge."""
        if arm is None:
            raise ParameterError(f"{self.name}.balance_mass needs balance_arm, its distance ahead of the hinge line "
                                 "(length)")
        arm = finite_scalar(arm, f"{self.name}.balance_arm", positive=True)
        room = self.hinge_fraction * min(float(self.planform.chord(y)) for y in self.span_limits)
        if arm > room:
            raise ParameterError(f"{self.name}.balance_arm = {arm:g} puts the balance ahead of the leading edge: the "
                                 f"chord ahead of the hinge is {room:g} (length) at its narrowest")
        y, dy = self._span_rule(breaks)
        span = self.span_limits[1] - self.span_limits[0]
        return self.hinge_x(y) - arm, y, mass * dy / span, np.full(y.size, -arm)
