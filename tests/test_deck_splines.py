"""SPLINE4, SET2, AELIST and AESURF of a Nastran deck: against SPLINE1, hand computations and exact fields.

Each test writes a variant of the BAH wing deck (its structure kept, its interface or panels changed)
into a temporary folder.
"""

import numpy as np
import pytest

from aeroelastic.aero.dlm import doublet_lattice_gaf
from aeroelastic.aero.planform import BoxMesh
from aeroelastic.errors import FileFormatError, ParameterError
from aeroelastic.nastran import read_bdf, read_normal_modes
from aeroelastic.nastran.deck_aero import _box_motion, deck_gaf, read_panels
from aeroelastic.nastran.fe_model import read_fe_model
from aeroelastic.nastran.fe_modes import NormalModes

EPS = np.finfo(float).eps
TAIL = "SPLINE2,802,901,901,928,1002,1.,1.,3,+SPL101\n+SPL101,0.,0.,,BOTH\n"
WING_GRIDS = "SET1,1003,1,THRU,16\n"  # the wing's axis, forward and aft grids: not on one line


def _small(name, *fields):
    """A card in Nastran's small-field layout: 8-column fields, eight data fields a line."""
    lines, fields = [], [str(f) for f in fields]
    for start in range(0, len(fields), 8):
        lines.append(f"{name if start == 0 else '+':<8}" + "".join(f"{f:>8}" for f in fields[start:start + 8]))
    return "\n".join(lines) + "\n"


def _free(name, *fields):
    """A card in free-field layout, eight data fields a line."""
    fields = [str(f) for f in fields]
    lines = [",".join([name if start == 0 else "+"] + fields[start:start + 8]) for start in range(0, len(fields), 8)]
    return "\n".join(lines) + "\n"


def _deck(tmp_path, bah_data, interface, *, structure="", aero=None, name="deck"):
    """The BAH deck with its interface file replaced (and grids or panels added) in tmp_path/name."""
    folder = tmp_path / name
    folder.mkdir()
    (folder / "structure_bah.inc").write_text((bah_data / "structure_bah.inc").read_text() + "\n" + structure)
    (folder / "aero_bah.inc").write_text(aero if aero is not None else (bah_data / "aero_bah.inc").read_text())
    (folder / "interface_bah.inc").write_text(interface)
    (folder / "deck.bdf").write_text((bah_data / "bah_plane_qhh.bdf").read_text())
    return folder / "deck.bdf"


# --- SPLINE4 against SPLINE1 -----------------------------------------------------------------------------


def test_spline4_ips_on_an_aelist_gives_the_gafs_of_spline1_on_the_same_boxes(tmp_path, bah_data):
    spline1 = _deck(tmp_path, bah_data, "SPLINE1,801,601,601,800,1003\n" + WING_GRIDS + TAIL, name="one")
    # the same 200 boxes as an AELIST in pieces (a list, and THRU ranges), in small-field layout
    aelist = _small("AELIST", 10, 601, 602, "THRU", 700, 701, 702, 703, 704, "THRU", 800)
    spline4 = _deck(tmp_path, bah_data, _small("SPLINE4", 801, 601, 10, "", 1003, "0.", "IPS") + aelist
                    + WING_GRIDS + TAIL, name="four")
    modes = read_normal_modes(spline1)
    one = deck_gaf(spline1, modes=modes, mach=0.2, k=[0.1, 0.5])
    four = deck_gaf(spline4, modes=modes, mach=0.2, k=[0.1, 0.5])
    [spline] = [s for s in read_panels(spline4).splines if s.card == "SPLINE4"]
    assert spline.boxes == tuple(range(601, 801)) and spline.method == "IPS" and spline.usage == "BOTH"
    error = np.linalg.norm(four.Q - one.Q, axis=(1, 2)) / np.linalg.norm(one.Q, axis=(1, 2))
    # the same plate solve on the same grids and boxes: equal to its round-off (the plate system of these 16
    # grids has the condition number 4.5e3: 1e-12 for cond x eps, 1e-10 with the lattice's sums); measured 0
    assert error.max() < 1e-10, error


def test_a_surface_spline_passes_through_its_grids_and_keeps_linear_fields(tmp_path, bah_data):
    """IPS with DZ = 0 interpolates: at the grids it returns their displacements; a plane it keeps exactly."""
    deck = _deck(tmp_path, bah_data, "SPLINE4,801,601,10,,1003\nAELIST,10,601,THRU,800\n" + WING_GRIDS + TAIL)
    model, panels = read_fe_model(deck), read_panels(deck)
    rng = np.random.default_rng(1)
    grids = list(range(1, 17))
    random = _modes(model, lambda p: rng.normal(size=len(p)))
    plane = _modes(model, lambda p: 0.3 + 0.02 * p[:, 0] - 0.05 * p[:, 1])  # aerodynamic x, y (z = 0 here)
    from aeroelastic.nastran.deck_aero import _plate_spline, _spline_plane

    [spline] = [s for s in panels.splines if s.eid == 801]
    at_grids = np.array([model.positions[g] for g in grids])
    frame = _spline_plane(panels, 601)
    value, _, _ = _plate_spline(spline, random, model, at_grids, frame)
    expected = np.array([frame.axes[2] @ random.basic(g)[:3] for g in grids])
    # round-off of the solve: condition number 4.5e3 times eps on values of order 1 (1e-12)
    np.testing.assert_allclose(value, expected, atol=1e-11)
    w, slope = _box_motion(panels, plane, model, "DISP", _downwash(panels), BoxMesh(panels.corners,
                                                                                       panels.corners[:, :, :2]).normal)
    wing = panels.panel == 601
    points = _downwash(panels)[wing]
    np.testing.assert_allclose(w[wing, 0], 0.3 + 0.02 * points[:, 0] - 0.05 * points[:, 1], atol=1e-11)
    np.testing.assert_allclose(slope[wing, 0], 0.02, atol=1e-11)


def _downwash(panels):
    return BoxMesh(panels.corners, panels.corners[:, :, :2]).downwash


def _modes(model, field):
    """One 'mode' whose grids translate along the aerodynamic z by field(aerodynamic positions)."""
    ids = model.grid_ids
    aero = model.frames[2]
    local = np.array([aero.axes @ (model.positions[g] - aero.origin) for g in ids])
    shapes = np.zeros((6 * len(ids), 1))
    for i, w in enumerate(field(local)):
        shapes[6 * i : 6 * i + 3, 0] = w * aero.axes[2]  # basic grids: g-set rows are basic components
    positions = np.array([model.positions[g] for g in ids])
    return NormalModes(np.ones(1), shapes, tuple(ids), np.ones(1), np.ones(1), positions,
                       np.array([np.eye(3)] * len(ids)), ())


# grids off the wing's plane (basic z; the aerodynamic z is -z basic), free of the structure: for SET2's heights
# and the thin plate spline's third dimension
OFF_PLANE = ("GRID,101,0,0.,5.,-.15\nGRID,102,0,.3,5.5,-.3\nGRID,103,0,-.3,4.5,.05\nGRID,104,0,.2,6.,.2\n"
             "GRID,105,0,-1.,8.,-.4\nGRID,106,0,.5,3.,.35\nGRID,107,0,0.,5.,.3\n")  # 107 right above 101


def test_thin_plate_spline_reproduces_a_linear_field_in_space(tmp_path, bah_data):
    grids = "SET1,1003,1,THRU,16,101,THRU,106\n"
    tps = _deck(tmp_path, bah_data, "SPLINE4,801,601,10,,1003,0.,TPS\nAELIST,10,601,THRU,800\n" + grids + TAIL,
                structure=OFF_PLANE, name="tps")
    ips = _deck(tmp_path, bah_data, "SPLINE4,801,601,10,,1003,0.,IPS\nAELIST,10,601,THRU,800\n" + grids + TAIL,
                structure=OFF_PLANE, name="ips")
    model = read_fe_model(tps)
    field = _modes(model, lambda p: 0.3 + 0.02 * p[:, 0] - 0.05 * p[:, 1] + 0.7 * p[:, 2])
    results = {}
    for deck in (tps, ips):
        panels = read_panels(deck)
        mesh = BoxMesh(panels.corners, panels.corners[:, :, :2])
        w, slope = _box_motion(panels, field, model, "DISP", mesh.downwash, mesh.normal)
        wing = panels.panel == 601
        points = mesh.downwash[wing]
        exact = 0.3 + 0.02 * points[:, 0] - 0.05 * points[:, 1] + 0.7 * points[:, 2]
        results[deck.parent.name] = (np.max(np.abs(w[wing, 0] - exact)), np.max(np.abs(slope[wing, 0] - 0.02)))
    # TPS: exact to the solve's round-off (condition number 1.3e4 with these 22 grids in space, times eps, on
    # values of order 1: 3e-12; measured 2e-16)
    assert max(results["tps"]) < 1e-10, results
    # the infinite plate sees the grids' heights not at all: it misses the 0.7 z part by the grids' 0.1-0.4
    assert results["ips"][0] > 1e-2, results


def test_a_surface_spline_refuses_grids_at_one_station(tmp_path, bah_data):
    """Grids 101 and 107 stand one above the other: the infinite plate cannot tell them apart."""
    from aeroelastic.errors import ModelError

    deck = _deck(tmp_path, bah_data, "SPLINE4,801,601,10,,1003\nAELIST,10,601,THRU,800\n"
                 "SET1,1003,1,THRU,16,101,107\n" + TAIL, structure=OFF_PLANE)
    model = read_fe_model(deck)
    with pytest.raises(ModelError, match="SPLINE4.*do not determine the spline"):
        deck_gaf(deck, modes=_modes(model, lambda p: p[:, 0]), mach=0.0, k=[0.1, 0.2])


# --- SET2 ---------------------------------------------------------------------------------------------------


def test_set2_selects_the_grids_inside_its_prism(tmp_path, bah_data):
    interface = ("SET2,1003,601,0.15,0.8,0.0,0.5,0.2,-0.1\nSPLINE4,801,601,10,,1003\nAELIST,10,601,THRU,800\n"
                 "SET2,1004,601,0.15,0.8,0.0,0.5\nSPLINE4,803,601,11,,1004,,,FORCE\nAELIST,11,601,THRU,800\n"
                 + TAIL.replace("BOTH", "DISP"))
    interface = interface.replace("SPLINE4,801,601,10,,1003", "SPLINE4,801,601,10,,1003,,,DISP")
    deck = _deck(tmp_path, bah_data, interface, structure=OFF_PLANE)
    panels, model = read_panels(deck), read_fe_model(deck)
    chosen = {s.eid: set(s.grids) for s in panels.splines}
    # by hand: the aerodynamic system (CORD2R 2) has x = -x basic, y = y basic, z = -z basic; CAERO1 601's
    # leading edge runs from (-2, 0) to (-1.11, 12.7), its chord from 5.7 to 2.5, its normal is +z
    expected = {1003: set(), 1004: set()}
    for g, (xb, yb, zb) in model.positions.items():
        x, y, z = -xb, yb, -zb
        eta = y / 12.7
        xi = (x - (-2.0 + 0.89 * eta)) / (5.7 - 3.2 * eta)
        if 0.15 <= eta <= 0.8 and 0.0 <= xi <= 0.5:
            expected[1004].add(g)  # ZMAX = ZMIN = 0: unbounded heights
            if -0.1 <= z <= 0.2:
                expected[1003].add(g)
    assert chosen[801] == expected[1003] and chosen[803] == expected[1004]
    # the hand count: axis grids 2-5 (xi 0.36), forward 7, 9, 10 (grid 8 lies ahead of the leading edge), no aft
    # grid (12 at xi = 0.51, the others further aft); of the off-plane grids at the heights of 101 (0.15) and
    # 103 (-0.05), without bounds also 102, 104, 106 and 107 (105 at xi = 0.66)
    assert expected[1003] == {2, 3, 4, 5, 7, 9, 10, 101, 103}
    assert expected[1004] == expected[1003] | {102, 104, 106, 107}


def test_set2_and_aelist_errors_name_the_card(tmp_path, bah_data):
    on_wing = "SPLINE4,801,601,10,,1003\nAELIST,10,601,THRU,800\n" + WING_GRIDS
    cases = [
        ("SET2,1003,999,0.,1.,0.,1.\nSPLINE4,801,601,10,,1003\nAELIST,10,601,THRU,800\n", "no CAERO1 999"),
        ("SET2,1003,601,0.5,0.2,0.,1.\n", "SP1 < SP2"),
        (on_wing + "SPLINE2,804,601,601,800,1001,0.,1.,0,+S\n+S,0.,0.,,BOTH\n", "also on"),
        (on_wing.replace("1003\n", "1003,0.,FPS\n", 1), "finite plate"),
        (on_wing.replace("800", "800,901"), "not on its CAERO"),
        (on_wing.replace("THRU", ""), "blank field"),
        (on_wing.replace("601,THRU,800", "700,THRU,601"), "does not rise"),
        (on_wing.replace(",10,,", ",12,,"), "AELIST 12 is not in the deck"),
        (on_wing.replace("1003\n", "1004\n", 1), "no SET1 or SET2 1004"),
    ]
    for index, (interface, message) in enumerate(cases):
        deck = _deck(tmp_path, bah_data, interface + TAIL, name=f"case{index}")
        with pytest.raises(FileFormatError, match=message):
            read_panels(deck)


# --- AESURF -------------------------------------------------------------------------------------------------

ETA0, HINGE = 0.65, 0.8  # the aileron: aft of 80 % chord, outboard of 65 % span (box edges of the 20 x 10 panel)


def _hinge_points():
    """Inboard and outboard ends of the hinge line (aerodynamic system), by the panel's geometry."""
    lead = lambda eta: np.array([-2.0 + 0.89 * eta, 12.7 * eta, 0.0])  # noqa: E731
    chord = lambda eta: 5.7 - 3.2 * eta  # noqa: E731
    return [lead(eta) + [HINGE * chord(eta), 0.0, 0.0] for eta in (ETA0, 1.0)]


def _aileron_deck(tmp_path, bah_data):
    inboard, outboard = _hinge_points()
    axis = (outboard - inboard) / np.linalg.norm(outboard - inboard)
    aft = np.cross(axis, [0.0, 0.0, 1.0])  # x = y cross z of the hinge frame
    numbers = lambda v: ",".join(f"{c:.17g}" for c in v)  # noqa: E731
    # the hinge frame on the aerodynamic system: origin, a point of its z axis, a point of its xz plane
    frame = (f"CORD2R,10,2,{numbers(inboard)},{numbers(inboard + [0, 0, 1])},\n"
             f"+,{numbers(inboard + aft)}\n")
    boxes = [f for j in range(13, 20) for f in (601 + 8 + 10 * j, "THRU", 601 + 9 + 10 * j)]
    aesurf = "AESURF,7,AIL,10,20,,,0.9,,\n+,0.5,1.2\n" + _free("AELIST", 20, *boxes)
    return _deck(tmp_path, bah_data, (bah_data / "interface_bah.inc").read_text() + "\n" + frame + aesurf,
                 name="aileron"), axis


def test_aesurf_boxes_and_hinge_as_read(tmp_path, bah_data):
    deck, axis = _aileron_deck(tmp_path, bah_data)
    card = read_bdf(deck).aesurf["AIL"]
    assert (card.id, card.components, card.eff, card.crefc, card.crefs, card.ldw) == (7, ((10, 20),), 0.9, 0.5, 1.2,
                                                                                       "LDW")
    assert card.pllim == -np.pi / 2 and card.pulim == np.pi / 2 and card.hmllim is None
    surface = read_panels(deck).aesurf["AIL"]
    [(boxes, origin, direction)] = surface.components
    panels = read_panels(deck)
    expected = [601 + i + 10 * j for j in range(13, 20) for i in (8, 9)]
    assert panels.box_ids[boxes].tolist() == expected
    # the deck's 17 printed digits and the frame's normalisation: a few ulp of these metres
    np.testing.assert_allclose(origin, _hinge_points()[0], atol=1e-13)
    np.testing.assert_allclose(direction, axis, atol=1e-14)
    # and the same boxes the [[control_surface]] route cuts from the panel
    route, hinge = panels.control_surface(601, 1.0 - HINGE, (ETA0, 1.0))
    assert sorted(route.tolist()) == sorted(boxes.tolist())
    np.testing.assert_allclose(hinge, _hinge_points(), atol=1e-13)


class _HandRotation:
    """The aileron's unit rotation built by hand on box points: w = -(distance aft of the hinge line)."""

    n_modes, names = 1, ["AIL"]

    def shapes(self, x, y):
        inboard, outboard = _hinge_points()
        axis = (outboard - inboard)[:2] / np.linalg.norm((outboard - inboard)[:2])
        aft = np.array([axis[1], -axis[0]])  # in the plane, normal to the hinge, pointing aft
        distance = (x - inboard[0]) * aft[0] + (y - inboard[1]) * aft[1]
        on = (distance > 0) & (y > inboard[1])
        return np.where(on, -distance, 0.0)[None], np.where(on, -aft[0], 0.0)[None]


def test_aesurf_rotation_gaf_matches_a_hand_built_deflection(tmp_path, bah_data):
    deck, axis = _aileron_deck(tmp_path, bah_data)
    modes = read_normal_modes(deck)
    panels = read_panels(deck)
    k = [0.1, 0.5]
    ours = deck_gaf(deck, modes=modes, mach=0.2, k=k, aesurf=["AIL"],
                    surfaces={"route": panels.control_surface(601, 1.0 - HINGE, (ETA0, 1.0))})
    assert list(ours.coordinates)[-2:] == ["route", "AIL"]
    mesh = BoxMesh(panels.corners, panels.corners[:, :, :2])
    hand = doublet_lattice_gaf(_HandRotation(), mesh, k, semichord=2.0, mach=0.2, symmetry="symmetric")
    a, c = 9, 8
    # EFF = 0.9 scales the forces of the rotation: its column, and so its own entry
    error = np.abs(ours.Q[:, a, a] - 0.9 * hand.Q[:, 0, 0]) / np.abs(hand.Q[:, 0, 0])
    # the same box forces from the same normalwash: the doublet lattice's round-off (~1e-13 measured)
    assert error.max() < 1e-10, error
    # the [[control_surface]] route rotates about the same hinge but per unit streamwise slope: its motion is
    # ours over cos(sweep) = the hinge's y component, exactly on this flat panel
    cos = axis[1]
    scale = np.linalg.norm(ours.Q[:, :, c])
    np.testing.assert_allclose(ours.Q[:, :8, a], 0.9 * cos * ours.Q[:, :8, c], rtol=0, atol=1e-11 * scale)
    np.testing.assert_allclose(ours.Q[:, a, :8], cos * ours.Q[:, c, :8], rtol=0, atol=1e-11 * scale)
    with pytest.raises(ParameterError, match="no AESURF 'ELEV'"):
        deck_gaf(deck, modes=modes, mach=0.2, k=k, aesurf=["ELEV"])


def test_aesurf_refusals_name_the_field(tmp_path, bah_data):
    base = (bah_data / "interface_bah.inc").read_text() + "\nAELIST,20,749,THRU,750\n"
    for index, (extra, message) in enumerate([("AESURF,7,AIL,3,20,,,,NOLDW\n", "NOLDW"),
                                              ("AESURF,7,AIL,99,20\n", "CID = 99"),
                                              ("AESURF,7,AIL,3,21\n", "AELIST 21"),
                                              ("AESURF,7,AIL,3,20,,,0.\n", "EFF != 0")]):
        deck = _deck(tmp_path, bah_data, base + extra, name=f"refuse{index}")
        with pytest.raises(FileFormatError, match=message):
            read_panels(deck)


def test_a_case_file_takes_an_aesurf_as_its_control_surface(tmp_path, monkeypatch):
    """The built-in aileron as an AESURF: the same motion, its coordinate per radian of rotation about the hinge."""
    from pathlib import Path

    import aeroelastic
    from aeroelastic.casefiles.loader import load_case
    from aeroelastic.flutter.analysis import case_flutter

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    text = (Path(aeroelastic.__file__).parent / "cases" / "bah" / "bah_wing.bdf").read_text()
    # the built-in deck divides the wing 21 x 8: its aileron is the boxes aft of 75 % chord, outboard of 2/3 span
    lead = lambda eta: np.array([-2.0 + 0.89 * eta, 12.7 * eta, 0.0])  # noqa: E731
    inboard, outboard = (lead(eta) + [0.75 * (5.7 - 3.2 * eta), 0.0, 0.0] for eta in (2 / 3, 1.0))
    axis = (outboard - inboard) / np.linalg.norm(outboard - inboard)
    numbers = lambda v: ",".join(f"{c:.17g}" for c in v)  # noqa: E731
    boxes = [f for j in range(14, 21) for f in (601 + 6 + 8 * j, "THRU", 601 + 7 + 8 * j)]
    cards = (f"CORD2R,10,2,{numbers(inboard)},{numbers(inboard + [0, 0, 1])},\n"
             f"+,{numbers(inboard + np.cross(axis, [0.0, 0.0, 1.0]))}\n"
             "AESURF,7,AIL,10,20\n" + _free("AELIST", 20, *boxes))
    deck = tmp_path / "bah_aesurf.bdf"
    deck.write_text(text.replace("ENDDATA", cards + "ENDDATA") if "ENDDATA" in text else text + "\n" + cards)
    cos = axis[1]

    def common(data):
        data["control_surface"][0].pop("freeplay")
        data["flutter"]["speeds"] = [250.0, 450.0, 21]
        data["aero"].update(reduced_frequencies=[0.001, 0.05, 0.1, 0.2, 0.4], n_lags=2)  # p-k reads the table

    def as_aesurf(data):
        common(data)
        data["nastran"]["bulk"] = deck.as_posix()
        surface = data["control_surface"][0]
        for key in ("panel", "chord_fraction", "span"):
            surface.pop(key)
        # the same hinge energy: the route's coordinate is cos(sweep) times the rotation
        surface.update(aesurf="AIL", hinge_stiffness=surface["hinge_stiffness"] * cos**2)

    route, ours = load_case("bah-aileron", edit=common), load_case("bah-aileron", edit=as_aesurf)
    a, c = ours.extras["control_surfaces"]["aileron"], route.extras["control_surfaces"]["aileron"]
    # the same masses on the same boxes, their arms normal to the hinge cos(sweep) times the streamwise ones.
    # Each route shares the surface's mass among its 14 boxes by area (2 roundings each) and sums them (14):
    # 16 half-ulps of the mass each, 16 eps between them. Each forms a box's arm from its centroid less a
    # hinge point and a projection on a unit vector: 6 half-ulps of the coordinates' size R (13 m, while the
    # arms are under 2 m), 12 u R between the routes; then the static moment m . d and inertia m . d^2 sum
    # 14 positive terms (15 half-ulps each side), and cos = axis[1] here carries 4 more (8 as cos^2): a wrong
    # arm or projection is off by percents
    R = np.linalg.norm(outboard) + 5.7
    assert a.mass == pytest.approx(c.mass, rel=16 * EPS, abs=0)
    S_atol = 6 * EPS * R * a.mass + (15 + 2) * EPS * a.static_moment
    assert a.static_moment == pytest.approx(cos * c.static_moment, rel=0, abs=S_atol)
    I_atol = 2 * 6 * EPS * R * a.static_moment + (15 + 4) * EPS * a.hinge_inertia
    assert a.hinge_inertia == pytest.approx(cos**2 * c.hinge_inertia, rel=0, abs=I_atol)
    quiet = dict(progress=lambda text: None)
    speeds = [case_flutter(case, "pk", **quiet).flutter_speed for case in (route, ours)]
    # one model in two scalings of the aileron's coordinate: p-k finds one speed, to its iteration's tolerance
    # (the matrices differ by round-off; measured 277.40 m/s on the clamped wing, equal to 5e-15)
    assert speeds[1] == pytest.approx(speeds[0], rel=1e-6), speeds
    with pytest.raises(FileFormatError, match="in place of panel"):
        load_case("bah-aileron", edit=lambda data: (as_aesurf(data), data["control_surface"][0].update(span=[0, 1])))
