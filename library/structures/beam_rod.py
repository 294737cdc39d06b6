"""Beam-rod (elastic-axis) finite elements of a lifting surface, and its mode shapes on the planform.

The surface is a cantilevered beam along a straight elastic axis (EA) that may
be swept: bending ``w`` (normal to the planform, positive up) with stiffness EI
and torsion ``phi`` (about the EA, positive nose up) with stiffness GJ. Every
chord perpendicular to the EA moves rigidly with the beam, so a point a
distance ``xi`` aft of the EA (measured perpendicular to it) moves by
``w - xi phi``. The section's mass ``m`` per unit EA length sits a distance
``d`` aft of the EA; ``I`` is its mass moment of inertia per unit length about
the EA, so the kinetic energy per unit length is
``m w'^2 / 2 - m d w' phi' + I phi'^2 / 2`` (dots on time derivatives).

Elements: cubic Hermite bending (nodal ``w`` and slope ``dw/ds``), linear
torsion, consistent mass including the bending-torsion coupling ``-m d``; EI,
GJ, m, I and d vary linearly between the stations given (integrated by 4-point
Gauss quadrature, exact for the cubic Hermite mass with linear m).

Planform coordinates (the contract of :class:`PlanformModes`): ``x``
streamwise aft from the root leading edge, ``y`` spanwise outboard from the
root, ``z`` up.
"""

import numpy as np
import scipy.linalg

from ..budget import check_memory
from ..errors import ParameterError
from ..validation import chord_fraction, finite_array, finite_scalar

__all__ = ["SpanDistribution", "BeamRodModel", "PlanformModes", "rigid_pitch_field", "coupled_pitch_modes"]

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)
_GAUSS_X = 0.5 * (_GAUSS_X + 1.0)  # on [0, 1]
_GAUSS_W = 0.5 * _GAUSS_W
DOF_PER_NODE = 3  # w, dw/ds, phi


class SpanDistribution:
    """A sectional property over the span fraction eta = y / semispan in [0, 1]:
    a constant, or values at stations, linear between them.

    Parameters
    ----------
    value : float, or mapping with ``eta`` and ``value`` sequences
        ``eta`` strictly increasing from 0 to 1.
    name : str
        For error messages (``"wing.EI"``).
    positive : bool
        Require every value > 0.
    """

    def __init__(self, value, name, *, positive=False):
        if isinstance(value, dict):
            unknown = set(value) - {"eta", "value"}
            if unknown or set(value) != {"eta", "value"}:
                raise ParameterError(f"{name}: a table over the span needs exactly the keys eta and value "
                                     f"(got {', '.join(sorted(value))})")
            eta = finite_array(value["eta"], f"{name}.eta", shape=(None,))
            vals = finite_array(value["value"], f"{name}.value", shape=(eta.size,))
            if eta.size < 2 or eta[0] != 0.0 or eta[-1] != 1.0 or np.any(np.diff(eta) <= 0):
                raise ParameterError(f"{name}.eta must increase strictly from 0 (root) to 1 (tip), got "
                                     f"{eta.tolist()}")
        else:
            vals = np.array([finite_scalar(value, name)] * 2)
            eta = np.array([0.0, 1.0])
        if positive and np.any(vals <= 0):
            raise ParameterError(f"{name} must be positive everywhere, got {vals.tolist()}")
        self.name, self.eta, self.values = name, eta, vals

    def __call__(self, eta):
        return np.interp(eta, self.eta, self.values)

    @property
    def uniform(self):
        return bool(np.all(self.values == self.values[0]))


def _chord_fraction(distribution):
    """An axis position (elastic or mass axis): a fraction of the chord, see :func:`chord_fraction`."""
    uniform = distribution.values.size == 2 and distribution.uniform
    chord_fraction(distribution.values, distribution.name, None if uniform else distribution.eta)
    return distribution


def _hermite(xi, length):
    """Cubic Hermite shape functions on [0, 1] and their first and second
    derivatives with respect to the span coordinate s; each (4, npts)."""
    xi = np.asarray(xi, dtype=float)
    N = np.array([1 - 3 * xi**2 + 2 * xi**3, length * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, length * (-xi**2 + xi**3)])
    dN = np.array([-6 * xi + 6 * xi**2, length * (1 - 4 * xi + 3 * xi**2),
                   6 * xi - 6 * xi**2, length * (-2 * xi + 3 * xi**2)]) / length
    d2N = np.array([-6 + 12 * xi, length * (-4 + 6 * xi), 6 - 12 * xi, length * (-2 + 6 * xi)]) / length**2
    return N, dN, d2N


class BeamRodModel:
    """Finite-element model of a cantilevered beam-rod lifting surface.

    Parameters
    ----------
    semispan : float
        Span of the surface normal to the flow (length), from the root (y = 0) to the tip.
    root_chord, tip_chord : float
        Streamwise chords (length); linear between.
    sweep_deg : float
        Sweep of the elastic axis (deg, positive aft); its length is
        ``semispan / cos(sweep)``.
    elastic_axis, mass_axis : float or table
        Fractions of the local streamwise chord from the leading edge. A table of
        ``elastic_axis`` must leave the leading edge straight (a trapezoid).
    mass : float or table
        Mass per unit length of the elastic axis (mass/length).
    inertia : float or table
        Mass moment of inertia per unit length about the elastic axis (mass*length).
    EI, GJ : float or table
        Bending and torsional stiffness (force*length^2).
    elements : int
        Number of beam elements (equal length).

    A table is a mapping ``{"eta": [...], "value": [...]}`` over the span fraction
    ``eta = y / semispan``.
    """

    def __init__(self, *, semispan, root_chord, tip_chord=None, sweep_deg=0.0, elastic_axis, mass_axis,
                 mass, inertia, EI, GJ, elements, name="beam"):
        self.name = name
        self.semispan = finite_scalar(semispan, f"{name}.semispan", positive=True)
        self.root_chord = finite_scalar(root_chord, f"{name}.root_chord", positive=True)
        self.tip_chord = self.root_chord if tip_chord is None else finite_scalar(
            tip_chord, f"{name}.tip_chord", positive=True)
        self.sweep_deg = finite_scalar(sweep_deg, f"{name}.sweep_deg")
        if not abs(self.sweep_deg) < 80.0:
            raise ParameterError(f"{name}.sweep_deg = {self.sweep_deg} must lie within +-80 deg")
        if isinstance(elements, bool) or not isinstance(elements, (int, np.integer)) or elements < 1:
            raise ParameterError(f"{name}.elements must be a positive integer, got {elements!r}")
        self.elements = int(elements)
        n_dof = DOF_PER_NODE * (self.elements + 1)  # 8 dense n_dof x n_dof: M, K's parts, the eigensolver's copies
        check_memory(8 * 8.0 * n_dof**2, f"{name}.elements = {self.elements} ({n_dof} degrees of freedom)",
                     "lower elements")
        self.elastic_axis = _chord_fraction(SpanDistribution(elastic_axis, f"{name}.elastic_axis"))
        self.mass_axis = _chord_fraction(SpanDistribution(mass_axis, f"{name}.mass_axis"))
        self.mass = SpanDistribution(mass, f"{name}.mass", positive=True)
        self.inertia = SpanDistribution(inertia, f"{name}.inertia", positive=True)
        self.EI = SpanDistribution(EI, f"{name}.EI", positive=True)
        self.GJ = SpanDistribution(GJ, f"{name}.GJ", positive=True)
        sweep = np.radians(self.sweep_deg)
        self.e = np.array([np.sin(sweep), np.cos(sweep)])  # along the EA, outboard
        self.n = np.array([np.cos(sweep), -np.sin(sweep)])  # in-plane normal to the EA, aft
        self.length = self.semispan / np.cos(sweep)
        self.origin = np.array([self.elastic_axis(0.0) * self.root_chord, 0.0])
        self._check_planform()
        self.nodes = np.linspace(0.0, self.length, self.elements + 1)
        self._check_inertia()
        self.n_dof = DOF_PER_NODE * (self.elements + 1)
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused next, by name
            self.M_full, self.K_full, self.K_bending, self.K_torsion = self._assemble()
        if not (np.isfinite(self.M_full).all() and np.isfinite(self.K_full).all()):
            raise ParameterError(f"{name}: the beam's mass or stiffness matrix overflows with semispan = "
                                 f"{self.semispan:g}, chord {self.root_chord:g} to {self.tip_chord:g} and "
                                 f"{self.elements} elements: give lengths, mass, inertia, EI and GJ in the case's units")

    # -- planform ------------------------------------------------------------
    def chord(self, y):
        """Streamwise chord at span positions y (length)."""
        return self.root_chord + (self.tip_chord - self.root_chord) * np.asarray(y, float) / self.semispan

    def leading_edge(self, y):
        """Streamwise position of the leading edge at span positions y (length)."""
        y = np.asarray(y, float)
        eta = y / self.semispan
        return self.origin[0] + y * self.e[0] / self.e[1] - self.elastic_axis(eta) * self.chord(y)

    @property
    def leading_edge_sweep_deg(self):
        """Sweep of the (straight) leading edge (deg)."""
        return float(np.degrees(np.arctan2(self.leading_edge(self.semispan) - self.leading_edge(0.0),
                                           self.semispan)))

    def _check_planform(self):
        eta = np.union1d(self.elastic_axis.eta, np.linspace(0, 1, 11))
        x = self.leading_edge(eta * self.semispan)
        straight = x[0] + (x[-1] - x[0]) * eta
        if np.abs(x - straight).max() > 1e-9 * self.root_chord:
            raise ParameterError(f"{self.name}.elastic_axis: with this taper the table puts the leading edge "
                                 "off a straight line; the planform must be a trapezoid (give a constant "
                                 "elastic_axis, or fractions that keep the elastic axis and leading edge straight)")

    def _check_inertia(self):
        """The inertia about the elastic axis is the one about the mass centre (> 0) plus m d^2:
        below m d^2 the section's mass matrix is not positive definite. Checked at every station
        given and every quadrature point of the elements, where the mass matrix samples it."""
        l = self.length / self.elements
        eta = np.concatenate([d.eta for d in (self.elastic_axis, self.mass_axis, self.mass, self.inertia)]
                             + [(self.nodes[:-1, None] + _GAUSS_X * l).ravel() / self.length])
        m, inertia, d, _, _ = self.section(eta)
        with np.errstate(over="ignore", invalid="ignore"):
            margin = inertia - m * d**2
        worst = int(np.argmin(margin))
        if margin[worst] <= 0.0:
            raise ParameterError(
                f"{self.name}.inertia = {inertia[worst]:.6g} at eta = {eta[worst]:.4g} (span fraction) is not above m d^2 = {m[worst]:.6g} x {d[worst]:.6g}^2 = "
                f"{inertia[worst] - margin[worst]:.6g}, d = (mass_axis - elastic_axis) x chord (normal to a swept axis): the "
                "inertia about the elastic axis is the one about the mass centre (positive) plus m d^2; raise "
                "inertia or bring mass_axis and elastic_axis closer")

    def beam_coordinates(self, x, y):
        """Span coordinate s along the EA and distance xi aft of it (length) of planform points."""
        d = np.stack([np.asarray(x, float) - self.origin[0], np.asarray(y, float) - self.origin[1]])
        return np.tensordot(self.e, d, 1), np.tensordot(self.n, d, 1)

    def section(self, eta):
        """(m, I, d, EI, GJ) at span fractions eta; d is the mass-axis offset aft of the EA
        perpendicular to it (length)."""
        offset = (self.mass_axis(eta) - self.elastic_axis(eta)) * self.chord(eta * self.semispan) * self.n[0]
        return self.mass(eta), self.inertia(eta), offset, self.EI(eta), self.GJ(eta)

    # -- finite elements -----------------------------------------------------
    def _assemble(self):
        ne, l = self.elements, self.length / self.elements
        N, _, d2N = _hermite(_GAUSS_X, l)
        T = np.array([1 - _GAUSS_X, _GAUSS_X])
        dT = np.array([-1.0, 1.0])[:, None] / l * np.ones_like(_GAUSS_X)
        M = np.zeros((self.n_dof, self.n_dof))
        Kb, Kt = np.zeros_like(M), np.zeros_like(M)
        bend, tors = [0, 1, 3, 4], [2, 5]
        for e in range(ne):
            eta = (self.nodes[e] + _GAUSS_X * l) / self.length
            m, inertia, d, EI, GJ = self.section(eta)
            w = _GAUSS_W * l
            idx = DOF_PER_NODE * e + np.arange(6)
            Me = np.zeros((6, 6))
            Me[np.ix_(bend, bend)] = (N * m * w) @ N.T
            Me[np.ix_(tors, tors)] = (T * inertia * w) @ T.T
            coupling = -(N * m * d * w) @ T.T
            Me[np.ix_(bend, tors)] = coupling
            Me[np.ix_(tors, bend)] = coupling.T
            M[np.ix_(idx, idx)] += Me
            Kb[np.ix_(idx[bend], idx[bend])] += (d2N * EI * w) @ d2N.T
            Kt[np.ix_(idx[tors], idx[tors])] += (dT * GJ * w) @ dT.T
        return M, Kb + Kt, Kb, Kt

    @property
    def free(self):
        """Indices of the unconstrained DOFs (the root node is clamped)."""
        return np.arange(DOF_PER_NODE, self.n_dof)

    def normal_modes(self, n_modes):
        """Cantilevered normal modes.

        Returns
        -------
        omega : (n_modes,) array
            Natural frequencies (rad/time).
        phi : (n_dof, n_modes) array
            Mass-normalized shapes on all DOFs (zero at the clamped root), signed
            so that the largest tip deflection or twist is positive.
        """
        free = self.free
        if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or not 1 <= n_modes <= free.size:
            raise ParameterError(f"{self.name}.modes must be an integer from 1 to {free.size} (the free DOFs of "
                                 f"{self.elements} elements), got {n_modes!r}")
        w2, vec = scipy.linalg.eigh(self.K_full[np.ix_(free, free)], self.M_full[np.ix_(free, free)],
                                    subset_by_index=[0, int(n_modes) - 1])
        if vec.shape[1] != n_modes or not np.isfinite(w2).all():
            raise ParameterError(f"{self.name}: the beam's eigenproblem gives {vec.shape[1]} of {n_modes} modes: its "
                                 "mass, inertia, EI or GJ are beyond floating point against each other; give them in "
                                 "the case's units")
        phi = np.zeros((self.n_dof, int(n_modes)))
        phi[free] = vec
        tip = np.stack([phi[-3], phi[-1] * self.tip_chord])  # deflection and twist times chord at the tip
        big = np.argmax(np.abs(tip), axis=0)
        sign = np.where(tip[big, np.arange(tip.shape[1])] < 0, -1.0, 1.0)
        return np.sqrt(np.clip(w2, 0.0, None)), phi * sign

    def energy_split(self, phi):
        """Bending and torsion shares of each shape's strain energy, two (n_modes,) arrays."""
        eb = np.einsum("im,ij,jm->m", phi, self.K_bending, phi)
        et = np.einsum("im,ij,jm->m", phi, self.K_torsion, phi)
        total = np.where(eb + et > 0, eb + et, 1.0)
        return eb / total, et / total

    def station(self, s, dofs):
        """Deflection, slope dw/ds, twist and twist rate at span coordinates s of DOF vectors.

        Parameters
        ----------
        s : (npts,) array
            Distance along the EA from the root (length). Inboard of the root (s < 0)
            the clamped beam does not move; outboard of the tip it continues rigidly.
        dofs : (n_dof, n_modes) array

        Returns
        -------
        w, dw, phi, dphi : (n_modes, npts) arrays (length, rad, rad, rad/length)
        """
        s = np.atleast_1d(np.asarray(s, dtype=float))
        l = self.length / self.elements
        inside = np.clip(s, 0.0, self.length)
        e = np.clip((inside // l).astype(int), 0, self.elements - 1)
        xi = (inside - self.nodes[e]) / l
        N, dN, _ = _hermite(xi, l)
        base = DOF_PER_NODE * e
        bend = np.stack([base, base + 1, base + 3, base + 4])  # (4, npts)
        D = np.asarray(dofs, dtype=float)
        w = np.einsum("kp,kpm->mp", N, D[bend])
        dw = np.einsum("kp,kpm->mp", dN, D[bend])
        phi1, phi2 = D[base + 2].T, D[base + 5].T
        phi = phi1 * (1 - xi) + phi2 * xi
        dphi = (phi2 - phi1) / l
        beyond = s > self.length
        w = np.where(beyond, w + dw * (s - self.length), w)
        dphi = np.where(beyond, 0.0, dphi)
        root = s < 0
        return tuple(np.where(root, 0.0, a) for a in (w, dw, phi, dphi))

    def planform_shapes(self, x, y, dofs):
        """Normal displacement w (up) and streamwise slope dw/dx at planform points, each
        (n_modes, npts), of the DOF vectors ``dofs`` (n_dof, n_modes)."""
        s, xi = self.beam_coordinates(np.ravel(x), np.ravel(y))
        w, dw, phi, dphi = self.station(s, dofs)
        disp = w - xi * phi
        slope = dw * self.e[0] - phi * self.n[0] - xi * dphi * self.e[0]
        return disp, slope

    def rigid_pitch_dofs(self, spindle_x, spindle_sweep_deg):
        """The beam DOFs of a unit rigid nose-up rotation about a spindle axis through
        (spindle_x, 0) swept by spindle_sweep_deg: (n_dof,) array, the root node included."""
        ns = _spindle_normal(spindle_sweep_deg)
        points = self.origin[:, None] + np.outer(self.e, self.nodes)
        r = np.zeros((self.elements + 1, DOF_PER_NODE))
        r[:, 0] = -(ns @ (points - np.array([[spindle_x], [0.0]])))
        r[:, 1] = -(self.e @ ns)
        r[:, 2] = self.n @ ns
        return r.ravel()


def _spindle_normal(sweep_deg):
    sweep = np.radians(sweep_deg)
    return np.array([np.cos(sweep), -np.sin(sweep)])


def rigid_pitch_field(x, y, spindle_x, spindle_sweep_deg):
    """Normal displacement and streamwise slope of a unit nose-up rotation (rad) about
    the spindle axis through (spindle_x, 0) swept by spindle_sweep_deg: two (npts,) arrays."""
    ns = _spindle_normal(spindle_sweep_deg)
    x, y = np.ravel(x).astype(float), np.ravel(y).astype(float)
    return -(ns[0] * (x - spindle_x) + ns[1] * y), np.full(x.shape, -ns[0])


class PlanformModes:
    """Mode shapes on a planform, the object the aerodynamic builders read.

    A mode is a beam DOF vector plus, where the surface also rotates rigidly about a
    spindle axis, that rotation (rad per unit modal coordinate).

    Parameters
    ----------
    beam : BeamRodModel
    dofs : (n_dof, n_modes) array
        The beam-deformation part of every mode (zero at the clamped root).
    names : sequence of str
    pitch : (n_modes,) array, optional
        The rigid rotation in every mode (rad); needs ``spindle``.
    spindle : (float, float), optional
        ``(x, sweep_deg)`` of the spindle axis at the root.
    control_surfaces : sequence of (surface, (n_modes,) array), optional
        Hinged surfaces (:class:`~aeroelastic.structures.trailing_edge_flap.TrailingEdgeFlap`)
        and their rotation (rad) in every mode.

    Attributes
    ----------
    n_modes : int
    names : list of str
    control_surfaces : list of (surface, (n_modes,) array)
    """

    def __init__(self, beam, dofs, names, *, pitch=None, spindle=None, control_surfaces=()):
        self.beam = beam
        self.dofs = np.asarray(dofs, dtype=float)
        self.names = list(names)
        self.n_modes = len(self.names)
        if self.dofs.shape != (beam.n_dof, self.n_modes):
            raise ParameterError(f"dofs has shape {self.dofs.shape}, expected ({beam.n_dof}, {self.n_modes})")
        self.pitch = np.zeros(self.n_modes) if pitch is None else np.asarray(pitch, dtype=float)
        if np.any(self.pitch) and spindle is None:
            raise ParameterError("a rigid pitch part needs the spindle axis (x, sweep_deg)")
        self.spindle = spindle
        self.control_surfaces = [(surface, np.asarray(amounts, dtype=float)) for surface, amounts in control_surfaces]
        if any(amounts.shape != (self.n_modes,) for _, amounts in self.control_surfaces):
            raise ParameterError(f"a control surface's rotations must be one per mode ({self.n_modes})")

    def shapes(self, x, y, *, control_surfaces=True):
        """w (positive up) and dw/dx at planform points x, y (length); each (n_modes, npts).

        With ``control_surfaces=False`` the hinged surfaces' rotations are left out:
        the motion of the surface as if every hinge were locked (strip theory's
        section motion, to which it adds the flap angle itself)."""
        w, slope = self.beam.planform_shapes(x, y, self.dofs)
        if self.spindle is not None:
            wr, sr = rigid_pitch_field(x, y, *self.spindle)
            w = w + np.outer(self.pitch, wr)
            slope = slope + np.outer(self.pitch, sr)
        for surface, amounts in self.control_surfaces if control_surfaces else ():
            wf, sf = surface.field(x, y)
            w = w + np.outer(amounts, wf)
            slope = slope + np.outer(amounts, sf)
        return w, slope

    def with_control_surfaces(self, surfaces):
        """These modes and one more per hinged surface, its unit rotation (named by the surface)."""
        n, extra = self.n_modes, len(surfaces)
        grow = lambda values: np.r_[values, np.zeros(extra)]  # noqa: E731
        hinged = [(s, grow(a)) for s, a in self.control_surfaces]
        hinged += [(s, np.eye(n + extra)[n + i]) for i, s in enumerate(surfaces)]
        return PlanformModes(self.beam, np.hstack([self.dofs, np.zeros((self.beam.n_dof, extra))]),
                             [*self.names, *(s.name for s in surfaces)], pitch=grow(self.pitch),
                             spindle=self.spindle, control_surfaces=hinged)

    def stations(self, eta):
        """Deflection, slope and twist of the beam part of every mode at span fractions eta,
        three (n_modes, npts) arrays (length, rad, rad); the rigid pitch not included."""
        w, dw, phi, _ = self.beam.station(np.asarray(eta, float) * self.beam.length, self.dofs)
        return w, dw, phi


def coupled_pitch_modes(beam, n_modes, *, spindle_x, spindle_sweep_deg=0.0, stiffness, inertia=0.0):
    """Normal modes of the surface on its spindle with the actuator spring included (the
    seed's "coupled normal modes"): DOFs ``(u_free, theta)`` with the physical motion
    ``u = u_free + r theta``, mass ``B^T M B`` and stiffness ``diag(K_free, stiffness)``.

    Parameters
    ----------
    beam : BeamRodModel
    n_modes : int
    spindle_x : float
        Where the spindle axis crosses the root (streamwise, length).
    spindle_sweep_deg : float
    stiffness : float
        Actuator stiffness on theta (moment/rad), > 0.
    inertia : float
        Added pitch inertia about the spindle (mass*length^2).

    Returns
    -------
    omega : (n_modes,) array
        Natural frequencies (rad/time).
    modes : PlanformModes
        Mass-normalized (on the coupled mass), named ``mode1, ...``, each with its pitch part.
    """
    stiffness = finite_scalar(stiffness, "stiffness", positive=True)
    free = beam.free
    r = beam.rigid_pitch_dofs(spindle_x, spindle_sweep_deg)
    B = np.zeros((beam.n_dof, free.size + 1))
    B[free, np.arange(free.size)] = 1.0
    B[:, -1] = r
    M = B.T @ beam.M_full @ B
    M[-1, -1] += finite_scalar(inertia, "inertia", nonnegative=True)
    K = np.zeros_like(M)
    K[:-1, :-1] = beam.K_full[np.ix_(free, free)]
    K[-1, -1] = stiffness
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)) or not 1 <= n_modes <= M.shape[0]:
        raise ParameterError(f"n_modes must be an integer from 1 to {M.shape[0]}, got {n_modes!r}")
    w2, vec = scipy.linalg.eigh(K, M, subset_by_index=[0, int(n_modes) - 1])
    dofs = np.zeros((beam.n_dof, int(n_modes)))
    dofs[free] = vec[:-1]
    names = [f"mode{i + 1}" for i in range(int(n_modes))]
    return np.sqrt(np.clip(w2, 0.0, None)), PlanformModes(beam, dofs, names, pitch=vec[-1],
                                                           spindle=(spindle_x, spindle_sweep_deg))
