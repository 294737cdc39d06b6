"""The doublet lattice of a Nastran deck's own panels and splines, against Nastran's QHH and flutter."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from aeroelastic.errors import FileFormatError
from aeroelastic.flutter import pk_method
from aeroelastic.flutter.model import FrequencyDomainModel
from aeroelastic.nastran import gaf_table_from_nastran, read_normal_modes
from aeroelastic.nastran.deck_aero import deck_gaf, read_panels
from conftest import EPS

K_SUBSET = [0.001, 0.05, 0.1, 0.2, 0.5, 1.0]  # of the deck's MKAERO1 values, around the flutter k ~ 0.1


@pytest.fixture(scope="module")
def bah(bah_data):
    deck = bah_data / "bah_plane_qhh.bdf"
    modes = read_normal_modes(deck)
    ours = deck_gaf(deck, modes=modes, mach=0.2, k=K_SUBSET)
    nastran = gaf_table_from_nastran(deck, bah_data / "bah_plane_qhh.op4").at_mach(0.2)
    index = [list(nastran.k).index(k) for k in K_SUBSET]
    # Nastran's QHH holds 8 eigenmodes and 2 residual vectors: the eigenmodes' block compares
    return modes, ours, nastran.Q[index][:, :8, :8], nastran


def test_bah_panels_are_nastrans_boxes(bah_data):
    panels = read_panels(bah_data / "bah_plane_qhh.bdf")
    assert panels.box_ids.size == 200 + 28  # CAERO1 601: 20 x 10 boxes, 901: 7 x 4
    assert panels.box_ids[[0, 199, 200, 227]].tolist() == [601, 800, 901, 928]
    assert panels.symmetry == "symmetric" and panels.refc == 4.0
    # the wing runs from its root leading edge (x = -2 m) to its root trailing edge, 5.7 m aft: the root
    # corners are x1 and x1 + 1 x c1 of the deck's decimals, and their difference: two roundings of values
    # under 5.7 m, 1 eps; the tip's y is y1 + 1 x (y4 - y1): two roundings of 12.7 m, 1 eps
    wing = panels.corners[:200]
    np.testing.assert_allclose(wing[:, :, 0].max() - wing[:, :, 0].min(), 5.7, rtol=EPS, atol=0)
    np.testing.assert_allclose(wing[:, :, 1].max(), 12.7, rtol=EPS, atol=0)


def _matched(ours, theirs):
    """Our Q in Nastran's rigid-mode basis and mode signs (both are arbitrary in an eigensolution)."""

    def transformed(theta, reflect):
        T = np.eye(ours.shape[-1])
        T[:2, :2] = [[np.cos(theta), -reflect * np.sin(theta)], [np.sin(theta), reflect * np.cos(theta)]]
        Q = np.einsum("ai,kab,bj->kij", T, ours, T)
        signs = np.ones(Q.shape[-1])
        for j in range(2, Q.shape[-1]):
            signs[j] = np.sign(np.sum(np.real(np.conj(theirs[:, :, j]) * Q[:, :, j])))
        return np.einsum("i,kij,j->kij", signs, Q, signs)

    def misfit(theta, reflect):
        return np.sum(np.abs(transformed(theta, reflect) - theirs) ** 2)

    best = min(((t, r) for r in (1.0, -1.0) for t in np.linspace(0, 2 * np.pi, 361)), key=lambda p: misfit(*p))
    refined = minimize_scalar(lambda t: misfit(t, best[1]), bounds=(best[0] - 0.02, best[0] + 0.02),
                              method="bounded", options={"xatol": 1e-12})
    return transformed(refined.x, best[1])


def test_bah_qhh_matches_nastrans_per_frequency(bah):
    modes, ours, theirs, _ = bah
    matched = _matched(ours.Q, theirs)
    error = np.linalg.norm(matched - theirs, axis=(1, 2)) / np.linalg.norm(theirs, axis=(1, 2))
    # the issue asks 3 %; PanelAero's kernel and our SPLINE2 reproduce Nastran to 1e-5 here
    # (measured 3e-7 to 1.2e-5 over k = 0.001 ... 10): a looser bound would hide a spline error
    assert error.max() < 1e-4, error


def test_pk_flutter_on_the_decks_own_aerodynamics_is_nastrans(bah):
    modes, ours, theirs, nastran = bah
    K = np.diag(np.clip(modes.eigenvalues, 0.0, None))
    speeds = np.linspace(30.0, 450.0, 30)  # the deck's FLFACT 6
    result = pk_method(FrequencyDomainModel(np.eye(8), K, ours, semichord=ours.semichord, density=1.225), speeds)
    # Nastran's PK (f06, Mach 0.2): between 392.07 and 406.55 m/s, about 394.0 m/s: within 1 %
    assert result.flutter_speed == pytest.approx(394.0, rel=0.01)
    # and the same p-k on Nastran's own QHH of the same modes and reduced frequencies
    table = nastran.select(nastran.coordinates[:8])
    index = [list(table.k).index(k) for k in K_SUBSET]
    from aeroelastic.aero.gaf import GafTable

    same_k = GafTable(np.array(K_SUBSET), table.Q[index], coordinates=table.coordinates, semichord=2.0, mach=0.2)
    reference = pk_method(FrequencyDomainModel(np.eye(8), K, same_k, semichord=2.0, density=1.225), speeds)
    assert result.flutter_speed == pytest.approx(reference.flutter_speed, rel=1e-5)


def test_unsupported_aerodynamic_cards_are_named(tmp_path, bah_data):
    text = (bah_data / "aero_bah.inc").read_text() + "\nCAERO2,1000,701,,10,,,,1\n"
    for name in ("structure_bah.inc", "interface_bah.inc"):
        (tmp_path / name).write_text((bah_data / name).read_text())
    (tmp_path / "aero_bah.inc").write_text(text)
    (tmp_path / "deck.bdf").write_text((bah_data / "bah_plane_qhh.bdf").read_text())
    with pytest.raises(FileFormatError, match="CAERO2 is not supported"):
        read_panels(tmp_path / "deck.bdf")


def test_a_case_file_takes_the_structure_and_the_doublet_lattice_from_the_deck(tmp_path, monkeypatch):
    from pathlib import Path

    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.flutter.analysis import case_flutter

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # a fresh doublet-lattice cache
    spec = Path(__file__).resolve().parents[1] / "examples" / "bah-deck.toml"
    case = load_case(spec)
    result = case_flutter(case, "pk", progress=lambda text: None)
    # Nastran's PK on the same deck (f06, Mach 0.2): about 394.0 m/s
    assert result.flutter_speed == pytest.approx(394.0, rel=0.01)
    assert list(case.extras["modal"].coordinates) == [f"mode{i}" for i in range(1, 9)]
    cached = list((tmp_path / "aeroelastic" / "gaf").glob("deck-dlm-*"))
    assert len(cached) == 1  # a rerun of the case reads the table instead of the lattice


@pytest.mark.parametrize("extra, message", [
    ("[modal]\nmass = [[1.0]]\nstiffness = [[1.0]]\n", "one structure per case"),
    ("[nastran.aero]\n", "unknown key"),
])
def test_a_deck_case_refuses_a_second_structure_and_unknown_keys(bah_data, tmp_path, extra, message):
    from aeroelastic.casefiles.loader import load_case

    deck = (bah_data / "bah_plane_qhh.bdf").as_posix()
    path = tmp_path / "case.toml"
    path.write_text(f'units = "SI"\n[nastran]\nbulk = "{deck}"\n{extra}')
    with pytest.raises(FileFormatError, match=message):
        load_case(path)
