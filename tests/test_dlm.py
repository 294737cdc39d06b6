"""Doublet-lattice GAF of a planform (PanelAero boxes, spline, symmetry, disk cache)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from conftest import EPS

from aeroelastic.aero import dlm
from aeroelastic.aero.dlm import _calc_qjjs, doublet_lattice_gaf
from aeroelastic.aero.gaf_cache import default_cache_dir
from aeroelastic.aero.planform import BoxMesh, Panel, Planform
from aeroelastic.aero.section import section_gaf
from aeroelastic.errors import ParameterError


class RigidSection:
    """Plunge h (positive DOWN, as a section's) and pitch alpha (nose up) about x_ea: the
    mode-shape contract with w = -1 and w = -(x - x_ea), dw/dx = 0 and -1."""

    names = ["h", "alpha"]
    n_modes = 2

    def __init__(self, x_ea):
        self.x_ea = x_ea

    def shapes(self, x, y):
        w = np.vstack([-np.ones_like(x), -(x - self.x_ea)])
        return w, np.vstack([np.zeros_like(x), -np.ones_like(x)])


class Roll:
    """Antisymmetric: roll w = y (the surface coordinate, signed) and a pitch growing with y,
    w = -y (x - 0.3)."""

    names = ["roll", "pitch_roll"]
    n_modes = 2

    def shapes(self, x, y):
        return np.vstack([y, -y * (x - 0.3)]), np.vstack([np.zeros_like(x), -y])


def tuck_lift_slope(aspect_ratio):
    """Tuck's accurate lifting-surface lift slope of a rectangular flat plate (per rad):
    2 pi - (pi/A)(ln A + 2.5620) + (1.404/A^2)(ln A + 3.645) (J. Austral. Math. Soc. B 35, 1993)."""
    A = aspect_ratio
    return 2 * np.pi - np.pi / A * (np.log(A) + 2.5620) + 1.404 / A**2 * (np.log(A) + 3.645)


@pytest.mark.parametrize("aspect_ratio, spanwise", [(4, 16), (6, 24)])
def test_steady_lift_slope_of_rectangular_wings_against_lifting_surface_theory(aspect_ratio, spanwise):
    chord = 1.0
    semispan = aspect_ratio * chord / 2
    table = doublet_lattice_gaf(RigidSection(0.25), Planform.rectangular(chord=chord, semispan=semispan),
                                [0.0, 0.5], semichord=0.5, chordwise=8, spanwise=spanwise)
    lift_slope = -table.Q[0, 0, 1].real / (chord * semispan)  # F_h = -L on the half wing
    # Tuck: 3.624 (A = 4), 4.216 (A = 6). Measured 3.691 (+1.8 %), 4.271 (+1.3 %) on 8 x (4 A) boxes,
    # 3.652 (+0.8 %) on 16 x 32 at A = 4: the lattice converges onto Tuck from above, so the
    # 2.5 % bound is the discretization error of this mesh, not a model difference.
    assert lift_slope == pytest.approx(tuck_lift_slope(aspect_ratio), rel=2.5e-2)


def test_two_dimensional_limit_is_theodorsen_in_pitch_and_plunge():
    chord, aspect_ratio = 1.0, 50
    semispan = aspect_ratio * chord / 2
    k = np.array([0.0, 0.1, 0.3, 0.6, 1.0])
    table = doublet_lattice_gaf(RigidSection(0.5), Planform.rectangular(chord=chord, semispan=semispan),
                                k, semichord=0.5, chordwise=4, spanwise=40)
    per_span = table.Q / semispan
    exact = section_gaf(k, b=0.5, a=0.0)
    error = np.abs(per_span - exact) / np.abs(exact).max(axis=(1, 2))[:, None, None]
    # A = 50 is still 3-D: Tuck's steady slope is 6.4 % below 2 pi there, and the finite span
    # lowers the circulatory loads most at k = 0 (its trailing vortices are then strongest
    # against the bound ones). Measured: 5.9 % at k = 0 (lift due to pitch), at most 3.9 %
    # for 0.1 <= k <= 1; the bound is Tuck's steady deficit.
    deficit = 1 - tuck_lift_slope(aspect_ratio) / (2 * np.pi)
    assert error.max() < deficit
    # the imaginary parts (aerodynamic damping, the flutter driver) with the right sign
    assert np.all(np.sign(per_span[1:, 1, 1].imag) == np.sign(exact[1:, 1, 1].imag))


@pytest.mark.parametrize("symmetry, shapes_at", [("symmetric", RigidSection(0.3)), ("antisymmetric", Roll())])
def test_mirrored_half_span_equals_the_whole_span_meshed(symmetry, shapes_at):
    chord, semispan = 1.0, 2.0
    k = [0.0, 0.25, 0.6]
    half = doublet_lattice_gaf(shapes_at, Planform.rectangular(chord=chord, semispan=semispan), k,
                               semichord=0.5, chordwise=3, spanwise=5, symmetry=symmetry)
    # the whole span meshed as one surface from 0 to 2 s and moved to -s..s: no image involved,
    # the shapes see the signed y (so Roll is antisymmetric, RigidSection symmetric)
    mesh = Planform.rectangular(chord=chord, semispan=2 * semispan).mesh(3, 10)
    whole = BoxMesh(mesh.corners - [0.0, semispan, 0.0], mesh.surface - [0.0, semispan])
    full = doublet_lattice_gaf(shapes_at, whole, k, semichord=0.5, symmetry="none")
    # the half-span table is the right half's share: half the whole span's, to round-off. Both invert an
    # influence matrix of the same 30 boxes (the half mirrored, the whole meshed and moved: other roundings of
    # the corners, another order), to n eps cond of it (4.7 here) of the largest entry, a factor 4 for the
    # sums over the boxes that make Q
    with np.errstate(all="ignore"):  # PanelAero divides by zero on its way to finite entries, as in the library
        aic = _calc_qjjs()(whole.aerogrid(), [0.0], [kk / 0.5 for kk in k])[0]  # k_box = k / semichord
    bound = 4 * whole.n_boxes * EPS * max(np.linalg.cond(q) for q in aic) * np.abs(full.Q).max()
    np.testing.assert_allclose(half.Q, full.Q / 2, rtol=0, atol=bound)


def test_numpy_error_state_survives_the_panelaero_import():
    # a fresh process: PanelAero's import-time np.seterr(all="ignore") runs only once per process
    script = (
        "import numpy as np\n"
        "np.seterr(all='raise')\n"
        "from aeroelastic.aero.planform import Planform\n"
        "from aeroelastic.aero.dlm import doublet_lattice_gaf\n"
        "class M:\n"
        "    names, n_modes = ['h'], 1\n"
        "    def shapes(self, x, y): return -np.ones((1, x.size)), np.zeros((1, x.size))\n"
        "doublet_lattice_gaf(M(), Planform.rectangular(chord=1.0, semispan=2.0), [0.0, 0.5],\n"
        "                    semichord=0.5, chordwise=2, spanwise=2)\n"
        "print(sorted(np.geterr().items()))\n"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True).stdout
    assert out.strip() == str(sorted({"divide": "raise", "over": "raise", "under": "raise",
                                      "invalid": "raise"}.items()))


def test_cache_hits_on_the_same_inputs_and_misses_on_any_change(tmp_path, monkeypatch):
    calls = []
    original = dlm.box_forces
    monkeypatch.setattr(dlm, "box_forces", lambda *a, **kw: calls.append(1) or original(*a, **kw))
    wing = Planform.rectangular(chord=1.0, semispan=2.0)
    args = dict(semichord=0.5, chordwise=2, spanwise=3, cache=tmp_path)
    first = doublet_lattice_gaf(RigidSection(0.25), wing, [0.0, 0.3], **args)
    again = doublet_lattice_gaf(RigidSection(0.25), wing, [0.0, 0.3], **args)
    assert len(calls) == 1  # the second one read the disk
    np.testing.assert_array_equal(first.Q, again.Q)
    assert first.coordinates == again.coordinates and again.semichord == 0.5
    changes = [
        dict(modes=RigidSection(0.26)),                      # a shape sampled on the boxes
        dict(k=[0.0, 0.31]),                                  # the k list
        dict(mach=0.3),
        dict(chordwise=3),                                    # the mesh
        dict(semichord=1.0),                                  # the k reference
        dict(planform=Planform.rectangular(chord=1.1, semispan=2.0)),
    ]
    for change in changes:
        call = dict(planform=wing, modes=RigidSection(0.25), k=[0.0, 0.3], **args) | change
        doublet_lattice_gaf(call.pop("modes"), call.pop("planform"), call.pop("k"), **call)
    assert len(calls) == 1 + len(changes)
    assert len(list(tmp_path.glob("dlm-*.npz"))) == 1 + len(changes)
    assert not list(tmp_path.glob("*.tmp"))


def test_cache_misses_after_an_upgrade_or_an_edit_of_the_code(tmp_path, monkeypatch):
    from aeroelastic import provenance

    calls = []
    original = dlm.box_forces
    monkeypatch.setattr(dlm, "box_forces", lambda *a, **kw: calls.append(1) or original(*a, **kw))
    wing = Planform.rectangular(chord=1.0, semispan=2.0)
    args = dict(semichord=0.5, chordwise=2, spanwise=3, cache=tmp_path / "cache")

    def table():
        return doublet_lattice_gaf(RigidSection(0.25), wing, [0.0, 0.3], **args)

    table(), table()
    assert len(calls) == 1
    monkeypatch.setattr(provenance, "VERSION", "99.0")  # an upgrade
    table()
    assert len(calls) == 2
    edited = tmp_path / "dlm.py"  # dlm.py with one more comment line, as the module's file
    edited.write_text(Path(dlm.__file__).read_text() + "# edited\n")
    monkeypatch.setattr(dlm, "__file__", str(edited))
    table(), table()
    assert len(calls) == 3


def test_default_cache_dir_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert default_cache_dir() == tmp_path / "aeroelastic" / "gaf"


def test_mesh_counts_spacing_and_area():
    wing = Planform([Panel(2.0, 1.5, 3.0, sweep_deg=10.0), Panel(1.5, 1.0, 1.0, sweep_deg=30.0, dihedral_deg=5.0)])
    mesh = wing.mesh(4, 8, chordwise_spacing="cosine", spanwise_spacing="cosine")
    assert mesh.n_boxes == 4 * 8
    # the boxes tile the panels: their areas add up to the planform's (flat panels: exact but for the round-off
    # of each box's few products and of the sum over the 32: (32 + 8) eps of the area; measured 0)
    assert mesh.area.sum() == pytest.approx(wing.area, rel=(mesh.n_boxes + 8) * EPS)
    # cosine chordwise: the leading-edge box is shorter than the mid-chord one
    assert mesh.chord[0] < mesh.chord[1]
    # dihedral: the outboard panel's normals lean inboard by 5 deg
    assert np.degrees(np.arccos(mesh.normal[-1, 2])) == pytest.approx(5.0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(chordwise=0, spanwise=2), "chordwise must be an integer"),
    (dict(chordwise=2, spanwise=2, chordwise_spacing="log"), "chordwise_spacing must be one of"),
    (dict(chordwise=2, spanwise=2, mach=1.2), "subsonic"),
    (dict(chordwise=2, spanwise=2, symmetry="left"), "symmetry must be one of"),
    (dict(), "needs chordwise= and spanwise="),
])
def test_bad_input_is_refused_by_name(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        doublet_lattice_gaf(RigidSection(0.25), Planform.rectangular(chord=1.0, semispan=2.0), [0.0, 0.5],
                            semichord=0.5, **kwargs)


def test_shapes_of_the_wrong_shape_are_refused():
    class Bad:
        names, n_modes = ["a"], 1

        def shapes(self, x, y):
            return np.ones(x.size), np.ones(x.size)

    with pytest.raises(ParameterError, match=r"w of shape .* expected \(n_modes, n_points\)"):
        doublet_lattice_gaf(Bad(), Planform.rectangular(chord=1.0, semispan=2.0), [0.0, 0.5], semichord=0.5,
                            chordwise=2, spanwise=2)


@pytest.mark.parametrize("panel, match", [
    (dict(root_chord=-1.0, tip_chord=1.0, span=1.0), "root_chord must be > 0"),
    (dict(root_chord=1.0, tip_chord=1.0, span=1.0, sweep_deg=95.0), "sweep_deg must lie strictly between"),
])
def test_bad_panels_are_refused(panel, match):
    with pytest.raises(ParameterError, match=match):
        Panel(**panel)


def test_dihedral_panels_span_their_length_times_its_cosine_in_y():
    # an inboard panel of span 3 along its surface at 5 deg dihedral reaches 3 cos(5 deg) outboard and
    # 3 sin(5 deg) up, where the flat outboard panel (span 1) starts; the surface coordinate s runs the full
    # lengths (sums and products of a few numbers: 1e-14)
    wing = Planform([Panel(2.0, 1.5, 3.0, sweep_deg=10.0, dihedral_deg=5.0), Panel(1.5, 1.0, 1.0, sweep_deg=30.0)])
    mesh = wing.mesh(2, [3, 2])
    corners, surface = np.asarray(mesh.corners), np.asarray(mesh.surface)
    inboard, outboard = corners[:6].reshape(-1, 3), corners[6:].reshape(-1, 3)  # 2 x 3 and 2 x 2 boxes
    c, s = np.cos(np.radians(5.0)), np.sin(np.radians(5.0))
    np.testing.assert_allclose([inboard[:, 1].min(), inboard[:, 1].max(), inboard[:, 2].max()], [0.0, 3 * c, 3 * s],
                               rtol=0, atol=1e-14)
    np.testing.assert_allclose([outboard[:, 1].min(), outboard[:, 1].max()], [3 * c, 3 * c + 1.0], rtol=0, atol=1e-14)
    np.testing.assert_allclose(outboard[:, 2], 3 * s, rtol=0, atol=1e-14)
    np.testing.assert_allclose([surface[:6, :, 1].max(), surface[6:, :, 1].max()], [3.0, 4.0], rtol=0, atol=1e-14)
