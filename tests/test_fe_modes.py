"""Finite-element normal modes of Nastran decks, against Nastran's own run and closed forms."""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from conftest import EPS, form_atol, solve_rtol

from aeroelastic.errors import FileFormatError, ModelError
from aeroelastic.nastran import read_real_eigenvalues
from aeroelastic.nastran.fe_model import read_fe_model
from aeroelastic.nastran.fe_modes import _constraint_transform, _spc_set, assemble, normal_modes, read_normal_modes

E, NU = 70.0e9, 0.3
G = E / (2 * (1 + NU))


def generalized_mass_atol(model, shapes, spc=None):
    """Round-off bound of each generalized mass phi^T M phi of normal_modes' mass-normalized shapes: their
    eigenvectors are those of the mass-scaled stiffness (orthonormal to n eps, xSYEV), mapped by the free mass
    matrix's own eigenvectors over the square roots of its eigenvalues, whose backward error n eps ||M|| comes
    in over the smallest retained mass eigenvalue, on both sides of the form (LAPACK Users' Guide, 3rd ed.,
    1999, section 4.7); and the form itself, gamma_2n |phi|^T |M| |phi| (conftest.form_atol)."""
    _, M, _ = assemble(model)
    T = _constraint_transform(model, _spc_set(model, spc))
    M_f = T.T @ M @ T
    lam = np.linalg.eigvalsh(0.5 * (M_f + M_f.T))
    massive = lam[lam > 1e-10 * lam.max()]
    return M_f.shape[0] * EPS * (2 * lam.max() / massive.min() + 1) + np.diag(form_atol(shapes, M, shapes))


def _deck(tmp_path, bulk, case="SPC = 1\n", name="deck.bdf"):
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"SOL 103\nCEND\n{case}BEGIN BULK\n{bulk}ENDDATA\n")
    return path


def test_bah_wing_frequencies_and_generalized_matrices_match_nastran(bah_data):
    modes = read_normal_modes(bah_data / "bah_plane_qhh.bdf")
    table = read_real_eigenvalues(bah_data / "bah_plane_qhh.f06")[0].data  # before residual vectors
    assert modes.eigenvalues.size == 8  # EIGR 401 asks for ND = 8
    ref = table["eigenvalue"]
    # the f06 prints 7 significant digits (5e-7 rounding); Lanczos converges well inside that
    np.testing.assert_allclose(modes.eigenvalues[2:], ref[2:], rtol=2e-6)
    np.testing.assert_allclose(modes.frequencies[2:], table["cycles"][2:], rtol=2e-6)
    # the two rigid modes (plunge and pitch, free at the symmetry plane): zero to the round-off of
    # a stiffness of E ~ 7e10 against unit generalized mass
    assert np.all(np.abs(modes.eigenvalues[:2]) < 1e-8 * ref[2])
    # the dense solver's mass normalization (Nastran prints 1.0, exact in its 7 digits): to the round-off of
    # the library's eigendecompositions and form (generalized_mass_atol: 2.5e-11 here, with the free mass
    # matrix's eigenvalues 1.8e3 apart; measured up to 8.9e-16 under five BLAS kernels); unnormalized or
    # wrongly scaled modes are off by O(1)
    model = read_fe_model(bah_data / "bah_plane_qhh.bdf")
    assert np.all(np.abs(modes.generalized_mass - table["generalized_mass"])
                  <= generalized_mass_atol(model, modes.shapes))
    np.testing.assert_allclose(modes.generalized_stiffness[2:], table["generalized_stiffness"][2:], rtol=2e-6)


def test_bah_rigid_modes_are_plunge_and_pitch(bah_data):
    modes = read_normal_modes(bah_data / "bah_plane_qhh.bdf")
    tail = modes.basic(20)[:, :2]  # a tail grid, rigidly tied to the root
    root = modes.basic(1)[:, :2]
    # rigid motion: the tail grid moves as the root's translation plus rotation x lever
    lever = modes.positions[modes.grid_ids.index(20)] - modes.positions[modes.grid_ids.index(1)]
    expected = root[:3] + np.cross(root[3:].T, lever).T
    # the tail's DOFs are the root's through the rigid elements' 6 x 6 transfers (products of levers up to
    # 13 m), not through the eigensolver: their rounding, measured up to 2.7e-14 of the largest component
    # under five BLAS kernels; rtol 0, as numpy's default 1e-7 would hide a wrong lever
    np.testing.assert_allclose(tail[:3], expected, rtol=0, atol=1e-12 * np.abs(tail).max())
    # only plunge (component 3) and pitch about y (5) are free at the root: the others are eliminated by the
    # constraint transform, so exactly 0 (measured)
    assert np.abs(root[[0, 1, 3, 5]]).max() < 1e-12 * np.abs(root).max()


def _cantilever(tmp_path, *, elements=1, tip_mass=10.0, direction=(1.0, 0.0, 0.0), extra="", offsets=None):
    length = 2.0
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    v = np.cross(d, [0.0, 0.0, 1.0]) if abs(d[2]) < 0.9 else np.cross(d, [1.0, 0.0, 0.0])
    lines = []
    for i in range(elements + 1):
        x = d * length * i / elements
        lines.append(f"GRID,{i + 1},,{x[0]:.17e},{x[1]:.17e},{x[2]:.17e}\n")
    for i in range(elements):
        lines.append(f"CBAR,{i + 1},7,{i + 1},{i + 2},{v[0]:.17e},{v[1]:.17e},{v[2]:.17e},BGG\n")  # v in basic
    lines.append("PBAR,7,3,1.0e-3,2.0e-6,5.0e-6,3.0e-6\n")
    lines.append(f"MAT1,3,{E},,{NU}\n")
    lines.append(f"CONM2,50,{elements + 1},,{tip_mass}\n")
    lines.append("SPC1,1,123456,1\n")
    return _deck(tmp_path, "".join(lines) + extra), length, d, v


def test_massless_cantilever_with_a_tip_mass_matches_the_closed_form(tmp_path):
    # cubic bending shape functions are exact for a tip load: one element gives 3 EI / L^3 exactly
    path, length, d, v = _cantilever(tmp_path, direction=(1.0, 2.0, -0.5))
    modes = read_normal_modes(path)
    i1, i2, area, m = 2.0e-6, 5.0e-6, 1.0e-3, 10.0
    expected = sorted([3 * E * i1 / length**3 / m, 3 * E * i2 / length**3 / m, E * area / length / m])
    # three translations of the tip mass; the massless rotations are condensed statically
    assert modes.eigenvalues.size == 3
    # round-off: the static condensation solves with cond ~ (EA L^2 / EI) ~ 2e3, so cond eps = 4.4e-13 of
    # the eigenvalues; 1e-11 is 20 times it (measured 1.4e-13 under five BLAS kernels)
    np.testing.assert_allclose(modes.eigenvalues, expected, rtol=1e-11)


def test_a_cylindrical_displacement_frame_leaves_the_frequencies_unchanged(tmp_path):
    base, _, _, _ = _cantilever(tmp_path / "a", elements=3, direction=(0.3, 1.0, 0.2))
    frames = "CORD2C,5,,1.,2.,3.,1.5,2.,3.7,+C\n+C,2.,1.,3.\n"
    text = base.read_text()
    # every grid's displacements measured in the cylindrical system 5 (r, theta, z at the grid)
    text = text.replace("BEGIN BULK\n", "BEGIN BULK\n" + frames)
    lines = [
        (line.rstrip("\n") + ",5\n") if line.startswith("GRID") else line
        for line in text.splitlines(keepends=True)
    ]
    rotated = tmp_path / "rotated.bdf"
    rotated.write_text("".join(lines))
    a, b = read_normal_modes(base), read_normal_modes(rotated)
    np.testing.assert_allclose(b.eigenvalues, a.eigenvalues, rtol=1e-10)
    # the same physical motion: basic translations of the tip agree up to each mode's sign
    tip = a.grid_ids[-1]
    ta, tb = a.basic(tip), b.basic(tip)
    np.testing.assert_allclose(np.abs(np.sum(ta * tb, axis=0)), np.sum(ta * ta, axis=0), rtol=1e-8)


def test_grid_positions_in_cylindrical_and_spherical_frames(tmp_path):
    # a rectangular frame turned 90 deg about z, then cylindrical and spherical frames on it
    bulk = (
        "CORD2R,1,,1.,0.,0.,1.,0.,1.,+A\n+A,1.,1.,0.\n"
        "CORD2C,2,1,0.,0.,0.,0.,0.,1.,+B\n+B,1.,0.,0.\n"
        "CORD2S,3,1,0.,0.,0.,0.,0.,1.,+C\n+C,1.,0.,0.\n"
        "GRID,1,1,2.,0.,0.\nGRID,2,2,2.,90.,1.\nGRID,3,3,2.,90.,90.\n"
    )
    model = read_fe_model(_deck(tmp_path, bulk, case=""))
    # each basic coordinate is origin + R local through at most two frames, R from normalized cross products
    # of the defining points and local from cos and sin: 16 eps of |origin| + |local| <= 3 m (measured 1.2e-16;
    # cos(90 deg) itself is 6e-17), and 8 eps on a unit direction
    atol = 16 * EPS * 3.0
    # frame 1: origin (1, 0, 0), x along basic y, z along basic z, so y along basic -x
    np.testing.assert_allclose(model.positions[1], [1.0, 2.0, 0.0], rtol=0, atol=atol)
    # cylindrical (r 2, theta 90, z 1) in frame 1 is local (0, 2, 1) -> basic (1 - 2, 0, 1)
    np.testing.assert_allclose(model.positions[2], [-1.0, 0.0, 1.0], rtol=0, atol=atol)
    # spherical (r 2, theta 90, phi 90): local (0, 2, 0) -> basic (-1, 0, 0)
    np.testing.assert_allclose(model.positions[3], [-1.0, 0.0, 0.0], rtol=0, atol=atol)
    # the cylindrical frame's radial direction at grid 2 is local y = basic -x
    np.testing.assert_allclose(model.frames[2].directions_at(model.positions[2])[0], [-1.0, 0.0, 0.0], rtol=0,
                               atol=8 * EPS)


def test_shear_flexibility_adds_pl_over_kga_to_the_tip_deflection(tmp_path):
    path, length, _, _ = _cantilever(tmp_path, extra="")
    text = path.read_text().replace("PBAR,7,3,1.0e-3,2.0e-6,5.0e-6,3.0e-6\n",
                                    "PBAR,7,3,1.0e-3,2.0e-6,5.0e-6,3.0e-6,,,+P\n+P,,,,,,,,,+Q\n+Q,0.8,0.8\n")
    path.write_text(text)
    model = read_fe_model(path)
    K, _, _ = assemble(model)
    free = np.arange(6, 12)  # the tip grid's six components
    flexibility = np.linalg.inv(K[np.ix_(free, free)])
    # the bar runs along x with v = x cross z = -y: plane 1 is element y = basic -y, I1 = 2e-6
    expected = length**3 / (3 * E * 2.0e-6) + length / (0.8 * G * 1.0e-3)
    # the inverse of the 6 x 6 tip block (cond 1.1e3) to n eps cond of its norm (conftest.solve_rtol), and
    # the few roundings of each stiffness entry perturb the block relatively, amplified by the same condition:
    # factor 4 for both and the closed form's roundings; a lost shear term is off by 1e-3 of the deflection
    block = K[np.ix_(free, free)]
    atol = solve_rtol(block, factor=4) * np.linalg.norm(flexibility, 2)
    np.testing.assert_allclose(flexibility[1, 1], expected, rtol=0, atol=atol)


def test_offsets_act_as_rigid_links(tmp_path):
    # a bar with its end B offset by w equals the bar to the offset point plus an RBAR to the grid
    common = "PBAR,7,3,1.0e-3,2.0e-6,5.0e-6,3.0e-6\n" f"MAT1,3,{E},,{NU}\n" "SPC1,1,123456,1\n"
    offset = _deck(tmp_path, "GRID,1,,0.,0.,0.\nGRID,2,,2.,0.3,0.\nCBAR,1,7,1,2,0.,0.,1.,,+W\n"
                   "+W,,,0.,0.,0.,0.,-0.3,0.\nCONM2,9,2,,5.,0.1,0.,0.,,+I\n+I,1.,,2.,,,3.\n" + common, name="off.bdf")
    linked = _deck(tmp_path, "GRID,1,,0.,0.,0.\nGRID,2,,2.,0.3,0.\nGRID,3,,2.,0.,0.\nCBAR,1,7,1,3,0.,0.,1.\n"
                   "RBAR,5,3,2,123456\nCONM2,9,2,,5.,0.1,0.,0.,,+I\n+I,1.,,2.,,,3.\n" + common, name="link.bdf")
    np.testing.assert_allclose(read_normal_modes(offset).eigenvalues, read_normal_modes(linked).eigenvalues, rtol=1e-10)


def test_conm2_inertia_about_the_grid_follows_the_parallel_axis_theorem(tmp_path):
    bulk = "GRID,1,,0.,0.,0.\nCONM2,1,1,,2.,0.5,-0.2,0.3,,+I\n+I,1.,0.1,2.,0.2,0.3,3.\n"
    model = read_fe_model(_deck(tmp_path, bulk, case=""))
    mass = model.masses[1]
    r = np.array([0.5, -0.2, 0.3])
    inertia = np.array([[1.0, -0.1, -0.2], [-0.1, 2.0, -0.3], [-0.2, -0.3, 3.0]])
    # the translations' block is m I: exact. The rotations': I + m (r . r I - r r^T) on either side, r . r (3
    # products, 2 sums), the outer product, the difference, the product by m = 2 (exact) and the sum with I:
    # at most 8 roundings each side of terms no larger than |I| + m (r . r + |r r^T|): 8 eps of those
    np.testing.assert_array_equal(mass[:3, :3], 2.0 * np.eye(3))
    magnitude = np.abs(inertia) + 2.0 * (r @ r * np.eye(3) + np.abs(np.outer(r, r)))
    assert np.all(np.abs(mass[3:, 3:] - (inertia + 2.0 * (r @ r * np.eye(3) - np.outer(r, r)))) <= 8 * EPS * magnitude)
    # the static moment: a translation a moves the offset mass, a force m a acting at r
    skew = np.array([[0, -r[2], r[1]], [r[2], 0, -r[0]], [-r[1], r[0], 0]])
    np.testing.assert_allclose(mass[3:, :3], 2.0 * skew, atol=1e-15)


def test_rbe3_reference_moves_as_the_weighted_average(tmp_path):
    bulk = ("GRID,1,,1.,0.,0.\nGRID,2,,-1.,0.,0.\nGRID,3,,0.,1.,0.\nGRID,4,,0.,-1.,0.\nGRID,9,,0.,0.,0.\n"
            "RBE3,7,,9,123,1.,123,1,2,+R\n+R,3,4\n")
    model = read_fe_model(_deck(tmp_path, bulk, case=""))
    from aeroelastic.nastran.fe_modes import _constraint_transform

    transform = _constraint_transform(model, [])
    rows = {c: transform[6 * 4 + c] for c in range(3)}  # grid 9 is the fifth grid
    free = np.flatnonzero(transform.any(axis=0))
    # a uniform translation of the four grids moves the reference grid by the same amount
    u_f = np.zeros(transform.shape[1])
    for g in range(4):
        u_f[np.flatnonzero(transform[6 * g + 2])] = 1.0  # component 3 of grids 1-4
    # four weights of 1/4 and their sum, exact in binary (measured 0)
    np.testing.assert_allclose([rows[c] @ u_f for c in range(3)], [0.0, 0.0, 1.0], atol=1e-15)
    assert free.size > 0


def test_unsupported_cards_and_bad_references_are_named(tmp_path):
    with pytest.raises(FileFormatError, match=r"line 6: CQUAD4.*not supported"):
        read_fe_model(_deck(tmp_path, "GRID,1,,0.,0.,0.\nCQUAD4,1,1,1,2,3,4\n"))
    with pytest.raises(FileFormatError, match=r"PID\) = 8: no PBAR"):
        read_fe_model(_deck(tmp_path, "GRID,1,,0.,0.,0.\nGRID,2,,1.,0.,0.\nCBAR,1,8,1,2,0.,1.,0.\n"))
    with pytest.raises(FileFormatError, match=r"GB\) = 3: no GRID 3"):
        read_fe_model(_deck(tmp_path, "GRID,1,,0.,0.,0.\nCBAR,1,8,1,3,0.,1.,0.\nPBAR,8,3,1.,1.,1.,1.\nMAT1,3,1.,,.3\n"))
    with pytest.raises(FileFormatError, match=r"CP\) = 4: no such coordinate system"):
        read_fe_model(_deck(tmp_path, "GRID,1,4,0.,0.,0.\n"))


def test_conflicting_constraints_are_refused(tmp_path):
    two = "GRID,1,,0.,0.,0.\nGRID,2,,1.,0.,0.\nGRID,3,,2.,0.,0.\nRBE2,1,1,123,2\nRBE2,2,3,1,2\nCONM2,1,2,,1.\n"
    with pytest.raises(ModelError, match="already dependent"):
        normal_modes(read_fe_model(_deck(tmp_path, two, case="")))
    spc = "GRID,1,,0.,0.,0.\nGRID,2,,1.,0.,0.\nRBE2,1,1,123456,2\nSPC1,1,3,2\nCONM2,1,2,,1.\n"
    with pytest.raises(ModelError, match="constrained .SPC. and dependent"):
        normal_modes(read_fe_model(_deck(tmp_path, spc)))


def test_wtmass_scales_every_mass(tmp_path):
    path, _, _, _ = _cantilever(tmp_path)
    heavy = tmp_path / "heavy.bdf"
    heavy.write_text(path.read_text().replace("BEGIN BULK\n", "BEGIN BULK\nPARAM,WTMASS,0.25\n"))
    # a factor 1/4 is exact in binary, and every operation of the mass matrix's eigendecomposition, the
    # scaling by its eigenvalues' square roots and the scaled stiffness' eigendecomposition is homogeneous
    # (its thresholds relative): the same operations on numbers scaled by powers of 2, eigenvalues 4 times as
    # large to the bit
    np.testing.assert_array_equal(read_normal_modes(heavy).eigenvalues, 4.0 * read_normal_modes(path).eigenvalues)


def test_bah_rigid_modes_are_pure_plunge_then_pitch(bah_data):
    modes = read_normal_modes(bah_data / "bah_plane_qhh.bdf")
    plunge, pitch = modes.basic(1)[:, 0], modes.basic(1)[:, 1]
    # the canonical rigid basis: basic z translation first (no rotation), then the pitch about y. The z field
    # is projected on the solver's rigid subspace, which leans on the elastic modes by the eigensolver's
    # round-off (eps ||K|| over the first elastic eigenvalue, in the scaled mass metric): measured 6e-15 to
    # 2e-13 in the root's rotation and 8e-13 to 1.8e-11 of the plunge in the grids' translations under five
    # BLAS kernels; an arbitrary basis of the pair gives O(1)
    assert abs(plunge[4]) < 1e-12 * abs(plunge[2])
    assert abs(pitch[4]) > 0
    for g in modes.grid_ids:  # plunge moves every grid alike
        np.testing.assert_allclose(modes.basic(g)[:3, 0], plunge[:3], rtol=0, atol=1e-9 * abs(plunge[2]))


BAH_WING = Path(__file__).resolve().parents[1] / "library" / "cases" / "bah" / "bah_wing.bdf"  # the package's copy


def test_a_root_restraint_gives_the_free_decks_modes_with_the_constraint_eliminated_by_hand():
    # the deck's SPC 101 leaves the root free in plunge (3) and pitch (5); clamping it (123456) adds those two.
    # Independently of the reader's constraint transform: the free deck's complete set of modes spans its
    # condensed freedoms, so the clamped structure is that modal model restricted to the modes' combinations
    # that keep the root's plunge and pitch at zero (a null space of two rows), solved as a pencil here
    free = read_normal_modes(BAH_WING, n_modes=10**6)
    clamped = read_normal_modes(BAH_WING, n_modes=10**6, spc=[(1, "123456")])
    root = 6 * free.grid_ids.index(1)
    basis = scipy.linalg.null_space(free.shapes[[root + 2, root + 4]])
    by_hand = scipy.linalg.eigh(basis.T @ (free.eigenvalues[:, None] * basis), basis.T @ basis, eigvals_only=True)
    assert free.eigenvalues.size == 27 and clamped.eigenvalues.size == by_hand.size == 25
    assert clamped.frequencies[0] > 1.0  # no rigid mode left (the free deck's first two are 0 Hz)
    # a symmetric pencil's eigenvalue is right to n eps ||K|| absolutely, ||K|| the largest eigenvalue in the
    # mass-normalized metric (1.0e8 rad^2/s^2, n = 27 modes): 6e-7 rad^2/s^2, 4e-9 of the lowest (156);
    # measured 1.0e-11 relative at the lowest, down to 1e-16 at the highest
    np.testing.assert_allclose(clamped.eigenvalues, by_hand, rtol=0, atol=27 * EPS * free.eigenvalues.max())
    # the root's six components are eliminated: exactly zero in every mode; unit generalized mass to the
    # round-off of its normalization (generalized_mass_atol, 3e-12 here), as before
    assert not clamped.shapes[root : root + 6].any()
    bound = generalized_mass_atol(read_fe_model(BAH_WING), clamped.shapes, spc=[(1, "123456")])
    assert np.all(np.abs(clamped.generalized_mass - 1.0) <= bound)


def test_a_case_side_constraint_set_equals_the_same_set_on_spc1_cards(tmp_path):
    # spc = [(grid, components), ...] stands in for the deck's set: the same constraints written as an SPC1
    # set of the deck and selected by number give the same modes (one code path after the set is read: to the bit)
    text = BAH_WING.read_text()
    deck = tmp_path / "clamped.bdf"
    deck.write_text(text.replace("SPC1,101,1246,1\n", "SPC1,101,1246,1\nSPC1,102,35,1\nSPC1,102,1246,1\n"))
    by_card = read_normal_modes(deck, spc=102)
    by_pairs = read_normal_modes(BAH_WING, spc=[(1, "123456")])
    np.testing.assert_array_equal(by_pairs.eigenvalues, by_card.eigenvalues)
    np.testing.assert_array_equal(by_pairs.shapes, by_card.shapes)
    # components as Nastran writes them, an integer, or in any order
    assert np.array_equal(read_normal_modes(BAH_WING, spc=[(1, 654321)]).eigenvalues, by_pairs.eigenvalues)


@pytest.mark.parametrize("spc, message", [
    ([(99, "123456")], "grid 99 is not a GRID of bah_wing.bdf"),
    ([(1, "1237")], "must be the digits 1 to 6"),
    ([(1, "113")], "each once"),
    ([(1, True)], "must be the digits"),
    ([1], "must be a pair"),
])
def test_a_bad_case_side_constraint_is_named(spc, message):
    with pytest.raises(ModelError, match=message):
        read_normal_modes(BAH_WING, spc=spc)
