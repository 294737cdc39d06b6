"""Lifting-surface planforms of trapezoidal panels, and their box meshes.

A :class:`Planform` is the right half of a lifting surface: trapezoidal
:class:`Panel` objects joined root to tip, the first one's root leading edge at
the origin. Coordinates: x streamwise aft, y outboard, z up (length unit of
the case). The *surface coordinates* ``(x, s)`` of a point are its x and its
distance ``s`` from the root measured spanwise along the surface (in the plane
of each panel's dihedral); with no dihedral ``s = y``. Mode shapes are given
in these coordinates (the beam <-> aerodynamics contract).

:meth:`Planform.mesh` divides every panel into boxes (chordwise x spanwise,
optionally cosine spaced) for the doublet lattice: a :class:`BoxMesh` holds the
corners of each box in 3-D and in surface coordinates, and the points the
doublet-lattice method uses (quarter-chord doublet line, three-quarter-chord
downwash point, normal, area, chord), in PanelAero's box layout::

        4 o---------o 3         corners ordered left to right
          |         |           (y of 1-2 below y of 4-3),
    u --> |  l   j  |           1-4 the leading edge, 2-3 the trailing edge
          |         |
        1 o---------o 2
"""

import math
from dataclasses import dataclass

import numpy as np

from ..budget import check_memory
from ..errors import ParameterError

__all__ = ["Panel", "Planform", "BoxMesh"]

_SPACINGS = ("uniform", "cosine")

# a box's corners, collocation points, normal, area and chord, with the mesh's temporaries (bytes)
_BYTES_PER_BOX = 1024


def _number(value, name, *, positive=False, lower=None, upper=None):
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a real number; got {value!r}") from None
    if not math.isfinite(number):
        raise ParameterError(f"{name} must be finite; got {number!r}")
    if positive and number <= 0:
        raise ParameterError(f"{name} must be > 0 (a length); got {number!r}")
    if lower is not None and not lower < number < upper:
        raise ParameterError(f"{name} must lie strictly between {lower} and {upper}; got {number!r}")
    return number


@dataclass(frozen=True)
class Panel:
    """One trapezoidal panel of a planform.

    Parameters
    ----------
    root_chord, tip_chord : float
        Streamwise chords at the panel's root and tip (length), > 0.
    span : float
        Spanwise length measured along the surface (length), > 0.
    sweep_deg : float, optional
        Leading-edge sweep (deg), positive aft, in (-90, 90).
    dihedral_deg : float, optional
        Dihedral (deg), positive tip up, in (-90, 90).
    """

    root_chord: float
    tip_chord: float
    span: float
    sweep_deg: float = 0.0
    dihedral_deg: float = 0.0

    def __post_init__(self):
        for name in ("root_chord", "tip_chord", "span"):
            object.__setattr__(self, name, _number(getattr(self, name), name, positive=True))
        for name in ("sweep_deg", "dihedral_deg"):
            object.__setattr__(self, name, _number(getattr(self, name), name, lower=-90.0, upper=90.0))

    @property
    def area(self):
        """Planform area of the panel (length**2, in its own plane)."""
        return 0.5 * (self.root_chord + self.tip_chord) * self.span


def _stations(n, spacing, kind):
    """n + 1 fractions in [0, 1]: uniform, or cosine (chordwise: dense at both
    edges; spanwise: dense at the tip, where the load falls to zero)."""
    i = np.arange(n + 1) / n
    if spacing == "uniform":
        return i
    if kind == "chordwise":
        return 0.5 * (1.0 - np.cos(np.pi * i))
    return np.sin(0.5 * np.pi * i)


def _shared(total, lengths):
    """`total` boxes shared out over pieces in proportion to their lengths, at least one each."""
    share = np.asarray(lengths, float) / float(np.sum(lengths)) * total
    counts = np.maximum(1, np.floor(share).astype(int))
    while counts.sum() < total:  # the largest remainders get the boxes left over
        counts[int(np.argmax(share - counts))] += 1
    while counts.sum() > total:
        counts[int(np.argmax(np.where(counts > 1, counts - share, -np.inf)))] -= 1
    return counts


def _chord_stations(n, spacing, hinges):
    """n + 1 chordwise fractions with a station at every hinge fraction."""
    try:
        inner = np.unique(np.asarray(hinges, dtype=float))
    except (TypeError, ValueError):
        raise ParameterError(f"hinges must be chord fractions; got {hinges!r}") from None
    if inner.ndim != 1 or not np.all((inner > 0.0) & (inner < 1.0)):
        raise ParameterError(f"hinges must be chord fractions strictly between 0 and 1; got {hinges!r}")
    if inner.size == 0:
        return _stations(n, spacing, "chordwise")
    edges = np.r_[0.0, inner, 1.0]
    if n < edges.size - 1:
        raise ParameterError(f"chordwise = {n} boxes cannot put box edges at the hinges {inner.tolist()} of the "
                             f"chord: give at least {edges.size - 1}")
    pieces = [lo + (hi - lo) * _stations(int(m), spacing, "chordwise")[:-1]
              for lo, hi, m in zip(edges[:-1], edges[1:], _shared(n, np.diff(edges)))]
    return np.r_[np.concatenate(pieces), 1.0]


def _count(value, name):
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ParameterError(f"{name} must be an integer >= 1; got {value!r}")
    return int(value)


def _spacing(value, name):
    if value not in _SPACINGS:
        raise ParameterError(f"{name} must be one of {_SPACINGS}; got {value!r}")
    return value


class Planform:
    """The right half of a lifting surface: panels joined root to tip.

    Parameters
    ----------
    panels : sequence of Panel
        Inboard to outboard; panel i + 1 starts at the tip of panel i (its
        root chord should equal that tip chord for a continuous surface, which
        is not enforced so a chord step can be modelled).

    Examples
    --------
    >>> wing = Planform([Panel(root_chord=1.8288, tip_chord=1.8288, span=6.096)])
    >>> mesh = wing.mesh(chordwise=4, spanwise=10)
    >>> mesh.n_boxes
    40
    """

    def __init__(self, panels):
        panels = list(panels) if not isinstance(panels, Panel) else [panels]
        if not panels:
            raise ParameterError("a planform needs at least one Panel")
        for i, panel in enumerate(panels):
            if not isinstance(panel, Panel):
                raise ParameterError(f"panels[{i}] must be a Panel; got {type(panel).__name__}")
        self.panels = tuple(panels)

    @classmethod
    def rectangular(cls, *, chord, semispan, sweep_deg=0.0):
        """A single panel of constant chord (length) and semispan (length)."""
        return cls([Panel(chord, chord, semispan, sweep_deg)])

    @classmethod
    def trapezoid(cls, *, root_chord, tip_chord, semispan, sweep_deg=0.0):
        """A single flat trapezoidal panel: chords and semispan (length), leading-edge sweep (deg)."""
        return cls([Panel(root_chord, tip_chord, semispan, sweep_deg)])

    def __repr__(self):
        return f"Planform({list(self.panels)!r})"

    @property
    def semispan(self):
        """Spanwise length along the surface (length)."""
        return sum(p.span for p in self.panels)

    @property
    def area(self):
        """Area of the half surface (length**2)."""
        return sum(p.area for p in self.panels)

    def mesh(self, chordwise, spanwise, *, chordwise_spacing="uniform", spanwise_spacing="uniform", hinges=()):
        """Divide the planform into boxes.

        Parameters
        ----------
        chordwise : int
            Boxes along the chord, >= 1 (the same on every panel so the box
            rows line up).
        spanwise : int or sequence of int
            Boxes along the span: one count per panel, or one total shared
            out in proportion to the panels' spans (at least one each).
        chordwise_spacing, spanwise_spacing : {"uniform", "cosine"}
            Cosine chordwise crowds boxes at the leading and trailing edges;
            cosine spanwise crowds them at the tip.
        hinges : sequence of float, optional
            Fractions of the chord (0 to 1, from the leading edge) that must be box
            edges on every panel (control surfaces' hinge lines): the chord is
            split there and each piece gets its share of `chordwise` by length
            (at least one box), spaced within it as `chordwise_spacing` says.

        Returns
        -------
        BoxMesh
        """
        nc = _count(chordwise, "chordwise")
        _spacing(chordwise_spacing, "chordwise_spacing")
        _spacing(spanwise_spacing, "spanwise_spacing")
        if np.ndim(spanwise) == 0:
            total = _count(spanwise, "spanwise")
            if total < len(self.panels):
                raise ParameterError(f"spanwise = {total} boxes cannot cover {len(self.panels)} panels "
                                     "(at least one each)")
            counts = _shared(total, [p.span for p in self.panels])
        else:
            counts = [_count(c, f"spanwise[{i}]") for i, c in enumerate(spanwise)]
            if len(counts) != len(self.panels):
                raise ParameterError(f"spanwise has {len(counts)} counts for {len(self.panels)} panels")
        boxes = nc * int(np.sum(counts))
        check_memory(_BYTES_PER_BOX * boxes, f"a mesh of {nc} x {int(np.sum(counts))} = {boxes} boxes",
                     "lower chordwise or spanwise")
        corners, surface = [], []
        chord_frac = _chord_stations(nc, chordwise_spacing, hinges)
        x_le, y, z, s = 0.0, 0.0, 0.0, 0.0
        for panel, ns in zip(self.panels, counts):
            span_frac = _stations(int(ns), spanwise_spacing, "spanwise")
            tan_sweep = math.tan(math.radians(panel.sweep_deg))
            cos_d, sin_d = math.cos(math.radians(panel.dihedral_deg)), math.sin(math.radians(panel.dihedral_deg))
            eta = span_frac * panel.span
            le = x_le + eta * tan_sweep
            chord = panel.root_chord + span_frac * (panel.tip_chord - panel.root_chord)
            # grid[i, j] = chordwise station i, spanwise station j
            gx = le[None, :] + chord_frac[:, None] * chord[None, :]
            gs = np.broadcast_to(s + eta, gx.shape)
            gy = np.broadcast_to(y + eta * cos_d, gx.shape)
            gz = np.broadcast_to(z + eta * sin_d, gx.shape)
            for j in range(int(ns)):
                for i in range(nc):
                    # corner order 1 (LE, inboard), 2 (TE, inboard), 3 (TE, outboard), 4 (LE, outboard)
                    idx = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)]
                    corners.append([(gx[a], gy[a], gz[a]) for a in idx])
                    surface.append([(gx[a], gs[a]) for a in idx])
            x_le, y, z, s = float(le[-1]), y + panel.span * cos_d, z + panel.span * sin_d, s + panel.span
        return BoxMesh(np.array(corners), np.array(surface))


class BoxMesh:
    """Boxes of a lifting surface for the doublet-lattice method.

    Parameters
    ----------
    corners : array_like, shape (n, 4, 3)
        3-D corners of every box (length), in PanelAero's order (module
        docstring): 1 and 4 on the leading edge, y of 1-2 below y of 4-3.
    surface : array_like, shape (n, 4, 2)
        The same corners in surface coordinates ``(x, s)`` where the mode
        shapes are evaluated.

    Attributes
    ----------
    doublet : ndarray, shape (n, 3)
        Midpoint of the quarter-chord line (the box's load point).
    downwash : ndarray, shape (n, 3)
        Three-quarter-chord point at mid span (the collocation point).
    doublet_surface, downwash_surface : ndarray, shape (n, 2)
        Those points in surface coordinates.
    normal : ndarray, shape (n, 3)
        Unit normal (up for a box ordered left to right).
    area : ndarray, shape (n,)
    chord : ndarray, shape (n,)
        Mid-span chord of each box.
    """

    def __init__(self, corners, surface):
        c = np.array(corners, dtype=float)
        sc = np.array(surface, dtype=float)
        if c.ndim != 3 or c.shape[1:] != (4, 3):
            raise ParameterError(f"corners must have shape (n, 4, 3); got {c.shape}")
        if sc.shape != c.shape[:2] + (2,):
            raise ParameterError(f"surface must have shape (n, 4, 2) = {c.shape[:2] + (2,)}; got {sc.shape}")
        if not (np.all(np.isfinite(c)) and np.all(np.isfinite(sc))):
            raise ParameterError("box corners must be finite")
        self.corners, self.surface = c, sc
        diag = np.cross(c[:, 2] - c[:, 0], c[:, 3] - c[:, 1])
        twice_area = np.linalg.norm(diag, axis=1)
        if np.any(twice_area <= 0):
            raise ParameterError(f"box {int(np.argmin(twice_area))} has zero area")
        self.normal = diag / twice_area[:, None]
        self.area = 0.5 * twice_area
        if np.any(self.normal[:, 2] < 0):
            raise ParameterError(f"box {int(np.argmin(self.normal[:, 2]))} is ordered right to left (its normal "
                                 "points down): order the corners 1, 2 inboard and 4, 3 outboard")
        self.doublet, self.downwash = self._chord_points(c)
        self.doublet_surface, self.downwash_surface = self._chord_points(sc)
        lead, trail = 0.5 * (c[:, 0] + c[:, 3]), 0.5 * (c[:, 1] + c[:, 2])
        self.chord = trail[:, 0] - lead[:, 0]
        if np.any(self.chord <= 0):
            raise ParameterError(f"box {int(np.argmin(self.chord))} has its trailing edge ahead of its leading edge")

    @staticmethod
    def _chord_points(c):
        """Quarter-chord line midpoint and three-quarter-chord point at mid span."""
        inner = c[:, 0] + 0.25 * (c[:, 1] - c[:, 0]), c[:, 0] + 0.75 * (c[:, 1] - c[:, 0])
        outer = c[:, 3] + 0.25 * (c[:, 2] - c[:, 3]), c[:, 3] + 0.75 * (c[:, 2] - c[:, 3])
        return 0.5 * (inner[0] + outer[0]), 0.5 * (inner[1] + outer[1])

    @property
    def n_boxes(self):
        """Number of boxes."""
        return self.corners.shape[0]

    def __repr__(self):
        return f"BoxMesh(n_boxes={self.n_boxes})"

    def mirrored(self):
        """The image of the mesh in the plane y = 0 (the left half), boxes ordered left to right.

        Box i of the image is the image of box i; its surface coordinates keep
        the source's (x, s), so a mode shape is evaluated where it is defined.
        """
        image = self.corners[:, [3, 2, 1, 0]] * np.array([1.0, -1.0, 1.0])
        return BoxMesh(image, self.surface[:, [3, 2, 1, 0]])

    def aerogrid(self):
        """The mesh as PanelAero's ``aerogrid`` dictionary (fresh arrays)."""
        c = self.corners
        quarter = lambda a, b: c[:, a] + 0.25 * (c[:, b] - c[:, a])  # noqa: E731
        return {
            "offset_j": self.downwash.copy(),
            "offset_k": self.doublet.copy(),
            "offset_l": self.doublet.copy(),
            "offset_P1": quarter(0, 1),
            "offset_P3": quarter(3, 2),
            "N": self.normal.copy(),
            "A": self.area.copy(),
            "l": self.chord.copy(),
            "n": self.n_boxes,
        }
