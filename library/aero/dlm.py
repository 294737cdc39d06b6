"""Generalized aerodynamic forces of a lifting surface by the doublet-lattice method.

The box aerodynamics are PanelAero's (``panelaero.DLM.calc_Qjjs``: vortex
lattice for the steady part plus Rodden's parabolic doublet-lattice kernel
for the oscillatory increment): ``dcp_j = Qjj w_j``, the pressure coefficient
jump of every box from the normalwash ``w_j`` (per unit airspeed) at the
three-quarter-chord points. PanelAero's reduced frequency is omega/V *per
unit length*; here k is Nastran's, ``k = omega b_ref / V`` on the table's
reference semichord, so PanelAero is called with ``k / b_ref``.

Splining: every mode's displacement ``w`` (normal to the surface, up) and
streamwise slope ``dw/dx`` are taken at the three-quarter-chord point of each
box (the normalwash of harmonic motion ``w exp(i omega t)`` is then
``-(dw/dx + i (omega/V) w)``, an upward motion or a nose-up slope being a
positive angle of attack), and the box force ``q dcp_j A_j``, along the box
normal, acts at its quarter-chord point, where the displacement of the
receiving mode weights it:

    Q_ij(k) = sum_boxes w_i(quarter chord) A dcp(mode j),   F = q Q(k) xi.

Symmetry: the planform is the right half. Its image in y = 0 is meshed
explicitly and moves with it (``"symmetric"``: w(x, -y) = w(x, y);
``"antisymmetric"``: opposite), and Q sums the right half only, so the table
belongs to the half-surface structure the modes describe. PanelAero's own
``xz_symmetry=True`` is not used: in PanelAero 2025.8 it gives matrices 10-16 %
off at k = 0.2-0.5 (the image boxes are built right to left).
"""

import importlib.metadata

import numpy as np

from ..budget import check_memory
from ..errors import ParameterError
from ..provenance import code_version
from .gaf import GafTable, _check_grid, _positive_length
from .gaf_cache import cache_key, cached_table
from .planform import BoxMesh, Panel, Planform
from .theodorsen import _nonnegative

__all__ = ["doublet_lattice_gaf", "box_forces", "beam_surface_gaf", "surface_mesh", "DEFAULT_K"]

_SYMMETRIES = ("symmetric", "antisymmetric", "none")
# The modules whose code makes a table (its boxes' areas, the kernel's call, the table's own
# storage): their source's digest is in the cache key, so an upgrade or an edit of any of them
# computes afresh instead of serving tables the new code would not make.
_TABLE_MODULES = ("aeroelastic.aero.dlm", "aeroelastic.aero.planform", "aeroelastic.aero.gaf",
                  "aeroelastic.aero.gaf_cache")
# PanelAero's working set per pair of boxes at one k (its kernel's intermediate arrays and the complex
# influence matrix): measured 518-529 bytes with 200 and 800 boxes
_BYTES_PER_PAIR = 530
#: reduced frequencies of a case's table when none are given (k = omega b_ref / V): dense at
#: low k, where the loads vary like k ln k, up to 2; fewer than strip theory's, as each k
#: costs a doublet-lattice solve
DEFAULT_K = np.array([0.0, 0.001, 0.005, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.4, 2.0])


def _calc_qjjs():
    """PanelAero's ``calc_Qjjs``, imported without its process-wide ``np.seterr(all="ignore")``.

    The import switches off numpy's floating-point warnings for the whole
    process (the kernel divides by zero on purpose); the caller's error state
    is restored so the rest of the library keeps its warnings.
    """
    state = np.geterr()
    try:
        from panelaero import DLM
    finally:
        np.seterr(**state)
    return DLM.calc_Qjjs


def _shapes_at(modes, points):
    """(w, dwdx), each (n_modes, n_points), of `modes` at surface points (n_points, 2)."""
    try:
        w, dwdx = modes.shapes(points[:, 0], points[:, 1])
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"modes.shapes(x, y) failed on the box points: {exc}") from None
    w, dwdx = np.asarray(w, dtype=float), np.asarray(dwdx, dtype=float)
    shape = (modes.n_modes, points.shape[0])
    for name, value in (("w", w), ("dwdx", dwdx)):
        if value.shape != shape:
            raise ParameterError(f"modes.shapes returned {name} of shape {value.shape}; expected "
                                 f"(n_modes, n_points) = {shape}")
        if not np.all(np.isfinite(value)):
            raise ParameterError(f"modes.shapes returned a NaN or inf {name} on the box points")
    return w, dwdx


def _check_modes(modes):
    for attr in ("n_modes", "names", "shapes"):
        if not hasattr(modes, attr):
            raise ParameterError(f"modes must have n_modes, names and shapes(x, y) (the mode-shape contract); "
                                 f"this {type(modes).__name__} has no {attr!r}")
    names = list(modes.names)
    if len(names) != modes.n_modes:
        raise ParameterError(f"modes.names has {len(names)} names for n_modes = {modes.n_modes}")
    return names


def _sampled(mesh, modes, symmetry):
    """Box data the result depends on: the full mesh and the shapes on it.

    Returns (full mesh, w at 3/4 chord, dwdx at 3/4 chord, w at 1/4 chord of
    the boxes whose forces are summed, index of those boxes).
    """
    w_j, dwdx_j = _shapes_at(modes, mesh.downwash_surface)
    w_l, _ = _shapes_at(modes, mesh.doublet_surface)
    if symmetry == "none":
        return mesh, w_j, dwdx_j, w_l, np.arange(mesh.n_boxes)
    image = mesh.mirrored()
    full = BoxMesh(np.concatenate([image.corners, mesh.corners]), np.concatenate([image.surface, mesh.surface]))
    sign = 1.0 if symmetry == "symmetric" else -1.0
    stack = lambda a: np.concatenate([sign * a, a], axis=1)  # noqa: E731
    return full, stack(w_j), stack(dwdx_j), w_l, np.arange(mesh.n_boxes, 2 * mesh.n_boxes)


def box_forces(mesh, w, dwdx, k_box, mach):
    """Pressure-coefficient jumps of every box for given motions.

    Parameters
    ----------
    mesh : BoxMesh
        All the boxes that move (the full span for a symmetric surface).
    w, dwdx : ndarray, shape (m, n_boxes)
        Displacement (length, up) and streamwise slope (-) of m motions at
        the three-quarter-chord points.
    k_box : sequence of float
        PanelAero reduced frequencies omega/V (1/length), >= 0.
    mach : float
        Mach number, 0 <= mach < 1.

    Returns
    -------
    dcp : ndarray of complex, shape (nk, m, n_boxes)
        Positive for an upward force ``q dcp A`` along the box normal.
    """
    calc_qjjs = _calc_qjjs()
    # PanelAero's kernel divides by zero on purpose at coincident points (and handles them)
    with np.errstate(all="ignore"):
        Qjj = calc_qjjs(mesh.aerogrid(), [mach], list(k_box))[0]
    wash = -(dwdx[None] + 1j * np.asarray(k_box)[:, None, None] * w[None])
    return np.einsum("kab,kmb->kma", Qjj, wash)


def _check_lattice(boxes, symmetry):
    """Refuse a lattice of ``boxes`` (on the half given) beyond the memory limit."""
    n_full = boxes * (1 if symmetry == "none" else 2)  # with the image half
    check_memory(_BYTES_PER_PAIR * float(n_full) ** 2, f"the doublet lattice of {n_full} boxes",
                 "lower chordwise or spanwise (chordwise_boxes, spanwise_boxes)")


def doublet_lattice_gaf(modes, planform, k, *, semichord, mach=0.0, chordwise=None, spanwise=None,
                        chordwise_spacing="uniform", spanwise_spacing="uniform", symmetry="symmetric",
                        cache=None, name="doublet lattice"):
    """Doublet-lattice GAF table of a lifting surface's modes.

    Parameters
    ----------
    modes : object
        The mode shapes: ``n_modes``, ``names`` and ``shapes(x, y) -> (w,
        dwdx)``, arrays (n_modes, n_points) of the displacement normal to the
        surface (up, length per unit modal coordinate) and its streamwise
        slope at surface points (x aft from the root leading edge, y along
        the span from the root), e.g. ``BeamRodStructure.planform_modes``.
    planform : Planform or BoxMesh
        The right half of the surface (a :class:`Planform` is meshed with
        `chordwise` x `spanwise` boxes), or boxes already meshed.
    k : sequence of float
        Reduced frequencies ``omega b / V`` (Nastran's, on `semichord`), >= 0,
        strictly increasing, at least 2.
    semichord : float
        Reference semichord b of k (length).
    mach : float, optional
        Mach number, 0 <= mach < 1.
    chordwise, spanwise, chordwise_spacing, spanwise_spacing
        Box counts and spacing (see :meth:`Planform.mesh`); required with a
        Planform.
    symmetry : {"symmetric", "antisymmetric", "none"}, optional
        Motion of the image half in y = 0; ``"none"`` takes the mesh alone
        (a fin, or a mesh that is already the whole surface).
    cache : None, True or path, optional
        Keep the table on disk keyed by a hash of every input it depends on
        (the boxes, the shapes sampled on them, k, mach, semichord, mode
        names, PanelAero's version, and the library's version with a digest of
        the source of the modules that make the table): ``True`` in :func:`~aeroelastic.aero.gaf_cache.default_cache_dir`,
        a path for a directory of the case's own. A hit skips the doublet
        lattice.
    name : str, optional
        Name of the table.

    Returns
    -------
    GafTable
        Coordinates ``modes.names``, ``F = q Q(k) xi`` with ``q = rho V**2/2``;
        Q in length**2 times the units of the shapes (length**3 per rad for a
        pitch mode with ``w = -(x - x_ea)``).
    """
    if symmetry not in _SYMMETRIES:
        raise ParameterError(f"symmetry must be one of {_SYMMETRIES}; got {symmetry!r}")
    if isinstance(planform, Planform):
        if chordwise is None or spanwise is None:
            raise ParameterError("a Planform needs chordwise= and spanwise= box counts")
        try:  # before the mesh, which takes long where the lattice would not fit; mesh checks the counts
            boxes = int(chordwise) * int(np.sum(spanwise))
        except (TypeError, ValueError, OverflowError):
            boxes = 0
        _check_lattice(boxes, symmetry)
        mesh = planform.mesh(chordwise, spanwise, chordwise_spacing=chordwise_spacing,
                             spanwise_spacing=spanwise_spacing)
    elif isinstance(planform, BoxMesh):
        mesh = planform
        _check_lattice(len(mesh.area), symmetry)
    else:
        raise ParameterError(f"planform must be a Planform or a BoxMesh; got {type(planform).__name__}")
    names = _check_modes(modes)
    b = _positive_length(semichord, "semichord")
    kk = _check_grid(k, "k", allow_single=False)
    mach = float(_nonnegative(mach, "mach")[0])
    if mach >= 1.0:
        raise ParameterError(f"mach = {mach!r}: the doublet-lattice method is subsonic (mach < 1)")
    full, w_j, dwdx_j, w_l, loaded = _sampled(mesh, modes, symmetry)

    strings = (("code", code_version(_TABLE_MODULES)), ("panelaero", importlib.metadata.version("PanelAero")),
               ("symmetry", symmetry), ("names", "\x1f".join(names)), ("name", name))
    arrays = (full.corners, w_j, dwdx_j, w_l, kk, [mach, b])

    def compute():
        dcp = box_forces(full, w_j, dwdx_j, kk / b, mach)[:, :, loaded]
        Q = np.einsum("ib,kjb->kij", w_l * mesh.area[None], dcp)
        return GafTable(kk, Q, coordinates=names, semichord=b, mach=mach, name=name)

    return cached_table(cache, "dlm", cache_key(strings, arrays), compute)


def beam_surface_gaf(modes, beam, k=None, *, mach=0.0, chordwise=8, spanwise=20, semichord=None, cache=True):
    """Doublet-lattice table of a beam-rod surface, as a case file's ``[aero] model = "dlm"`` builds it.

    Parameters
    ----------
    modes : object
        The shapes (``BeamRodStructure.planform_modes``, or a
        ``RigidPitchMode``'s with the pitch added).
    beam : object
        The surface's geometry: ``root_chord``, ``tip_chord``, ``semispan``
        (normal to the flow) and ``leading_edge_sweep_deg``, e.g.
        ``BeamRodStructure.beam``.
    k : sequence of float, optional
        Reduced frequencies on `semichord` (default :data:`DEFAULT_K`).
    mach : float, optional
    chordwise, spanwise : int, optional
        Boxes on the half span (default 8 x 20), uniform.
    semichord : float, optional
        Reference semichord (default half the root chord, as for strip theory).
    cache : None, True or path, optional
        As for :func:`doublet_lattice_gaf`; default the user cache directory,
        so a sweep or a rerun of the case does not recompute the lattice.

    Returns
    -------
    GafTable

    Notes
    -----
    Hinged control surfaces of the modes (``modes.control_surfaces``) get box
    edges on their hinge lines and at their span ends: the trapezoid is split
    into panels at those ends (the spanwise boxes shared out by span) and the
    chord at the hinges (the chordwise boxes shared out by chord, at least one
    each), so no box straddles the discontinuity of a surface's rotation.
    """
    b = 0.5 * beam.root_chord if semichord is None else semichord
    mesh = surface_mesh(beam, chordwise, spanwise, [surface for surface, _ in getattr(modes, "control_surfaces", ())])
    return doublet_lattice_gaf(modes, mesh, DEFAULT_K if k is None else k, semichord=b, mach=mach,
                               chordwise=chordwise, spanwise=spanwise, cache=cache)


def surface_mesh(beam, chordwise, spanwise, surfaces=()):
    """The planform of a beam-rod surface for the doublet lattice: its trapezoid, or with hinged `surfaces`
    (``TrailingEdgeFlap``) its boxes with edges on their hinge lines and at their span ends (a BoxMesh).

    The trapezoid is split into panels at the surfaces' span ends (the `spanwise` boxes shared out by
    span, at least one each) and the chord at their hinges (the `chordwise` boxes shared out by chord).
    """
    ends = np.unique([y for s in surfaces for y in s.span_limits if 0.0 < y < beam.semispan])
    stations = np.r_[0.0, ends, beam.semispan]
    chords = np.r_[beam.root_chord, np.asarray(beam.chord(ends), dtype=float), beam.tip_chord]
    planform = Planform([Panel(chords[i], chords[i + 1], stations[i + 1] - stations[i], beam.leading_edge_sweep_deg)
                         for i in range(stations.size - 1)])
    if not surfaces:
        return planform
    if isinstance(spanwise, (int, np.integer)) and len(planform.panels) > spanwise:
        raise ParameterError(f"spanwise = {spanwise} boxes cannot put box edges at the control surfaces' span ends "
                             f"{(ends / beam.semispan).round(6).tolist()} (fractions): give at least "
                             f"{len(planform.panels)}")
    return planform.mesh(chordwise, spanwise, hinges=[s.hinge_fraction for s in surfaces])
