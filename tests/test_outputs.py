"""Physical outputs of a lifting surface's time history, and the tables of simulate and flutter."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from aeroelastic.casefiles.loader import load_case
from aeroelastic.cli import main
from aeroelastic.errors import FileFormatError
from aeroelastic.transient.outputs import case_outputs
from conftest import EPS



@pytest.fixture(scope="module")
def stabilator():
    case = load_case("stabilator-freeplay")
    return case, case.compile()


def _pitch_only(system, theta):
    q = np.zeros(system.n_coordinates)
    q[system.state_index("spindle.pitch")] = theta
    return q


def test_a_rigid_pitch_moves_every_point_about_the_spindle(stabilator):
    case, system = stabilator
    outputs = {o.name: o for o in case_outputs(case, system)}
    beam = case.extras["beam"].beam
    theta = math.radians(2.0)
    q = _pitch_only(system, theta)
    # the spindle normal to the plane of symmetry at x_s = 1.2 m: a nose-up rotation theta moves a point
    # at x down by (x - x_s) theta, exactly (the rigid field is linear in x): the output row times q, whose
    # one nonzero entry is the pitch (the other products are exact zeros); each side forms the tip's x from
    # the planform (at most 8 roundings of terms of |x_tip|, the library's interpolation included), the arm
    # (amplified by |x_tip| / |x_tip - x_s|) and the product by theta
    x_tip = float(beam.leading_edge(beam.semispan)) + float(beam.elastic_axis(1.0)) * float(beam.chord(beam.semispan))
    arm_rtol = (8 * abs(x_tip) / abs(x_tip - 1.2) + 1) * EPS
    assert outputs["tip_deflection"].values(system, q)[0] == pytest.approx(-(x_tip - 1.2) * theta, rel=arm_rtol,
                                                                           abs=0)
    # about the swept elastic axis the same rotation is a twist theta cos(sweep_EA) (31.6468 deg): each side
    # one cosine (within 4 ulp), the degrees' product and the products by theta, and the library's dot product
    # n . n_s of unit vectors (3 terms): 24 half-ulps, 12 eps; a wrong axis is off by the cosine's percents
    assert outputs["tip_twist"].values(system, q)[0] == pytest.approx(theta * math.cos(math.radians(31.6468)),
                                                                       rel=12 * EPS, abs=0)
    # the hinge angle is the spindle's state itself, read through a unit output row: 1 x theta plus exact
    # zeros, in any order of summation: exact
    assert outputs["hinge_angle"].values(system, q)[0] == theta


def test_hinge_moment_is_the_freeplay_law(stabilator):
    case, system = stabilator
    moment = next(o for o in case_outputs(case, system) if o.name == "hinge_moment")
    assert moment.quantity == "moment"
    # +-1 deg dead band, then the actuator's 1.5e6 N m/rad: at 10 deg 1.5e6 x 9 deg, inside it none
    # (k (theta - delta) against k times 9 deg: theta's and delta's conversions weigh (10 + 1) / 9 in the
    # difference, which rounds too, then the product; here a conversion and a product: 5.2 half-ulps, 3 eps)
    assert moment.values(system, _pitch_only(system, math.radians(10.0)))[0] == pytest.approx(
        1.5e6 * math.radians(9.0), rel=3 * EPS, abs=0)
    assert moment.values(system, _pitch_only(system, math.radians(0.5)))[0] == 0.0


def test_a_bending_mode_deflects_the_tip_as_the_beam_does(stabilator):
    case, system = stabilator
    wing = case.extras["beam"]
    q = np.zeros(system.n_coordinates)
    q[system.state_index("wing.mode1")] = 1.0
    tip = next(o for o in case_outputs(case, system) if o.name == "tip_deflection").values(system, q)[0]
    # the planform's mode shape at the tip's elastic axis is the beam's own tip deflection (the two
    # routes, planform interpolation and the beam station, agree to round-off: the tip is a node of both,
    # where the shape functions are 1 and 0 up to the rounding of the station's coordinate: a two-node
    # interpolation's two products and a sum, and that coordinate, on each side: 8 half-ulps, 4 eps)
    w, _, _ = wing.planform_modes.stations(np.array([1.0]))
    assert tip == pytest.approx(w[0, 0], rel=4 * EPS, abs=0)


def test_output_entries_of_a_case_file():
    def edit(data):
        data["output"] = [{"type": "displacement", "at": {"span": 1.0, "chord": 0.25}, "name": "tip_qc"},
                          {"type": "twist", "span": 0.5}, {"type": "rotation", "coordinate": "pitch"},
                          {"type": "force", "element": "pitch_freeplay"}]
    case = load_case("stabilator-freeplay", edit=edit)
    names = [o.name for o in case_outputs(case, case.compile())]
    assert names == ["tip_qc", "twist_0.5", "spindle_pitch", "pitch_freeplay_force"]


@pytest.mark.parametrize("entry, match", [
    ({"type": "strain"}, "type = 'strain': use one of displacement"),
    ({"type": "twist", "span": 1.5}, "span = 1.5 must be a fraction"),
    ({"type": "displacement", "at": {"span": 1.0}}, "must be {span = ..., chord = ...}"),
    ({"type": "force", "element": "wing"}, "is not a spring element"),
    ({"type": "twist", "span": 0.5, "chord": 0.2}, "unknown key 'chord'"),
])
def test_bad_output_entries(entry, match):
    case = load_case("stabilator-freeplay", edit=lambda d: d.update(output=[entry]))
    with pytest.raises(FileFormatError, match=match):
        case_outputs(case, case.compile())


def test_simulate_reports_outputs_in_metres_and_degrees_and_writes_them(tmp_path, capsys):
    table = tmp_path / "run.csv"
    args = ["simulate", "stabilator-freeplay", "--t-end", "0.02"]
    main(args + ["--json"])  # the status says decided or not; the outputs are reported either way
    out = json.loads(capsys.readouterr().out)
    assert out["outputs"]["tip_deflection"]["unit"] == "m" and out["outputs"]["hinge_angle"]["unit"] == "deg"
    # from pitch(0) = 10 deg, the largest hinge angle of the run is at least the initial one
    assert out["outputs"]["hinge_angle"]["max_abs"] >= 10.0 - 1e-9
    main(args + ["--csv", str(table)])
    text = capsys.readouterr().out
    assert "aero.lag" not in text and "output   tip_deflection" in text
    rows = list(csv.reader(table.open()))
    assert rows[0][:5] == ["t [s]", "tip_deflection [m]", "tip_twist [deg]", "hinge_angle [deg]",
                           "hinge_moment [N m]"]
    # the initial pitch, in deg: 10 deg to rad and back is within 2 eps of 10, which the table's 10
    # significant digits print as 10 exactly
    assert float(rows[1][3]) == 10.0
    main(args + ["--all-states"])
    assert "aero.lag1.mode1" in capsys.readouterr().out


def test_flutter_table_per_speed_and_mode(tmp_path, capsys):
    table = tmp_path / "vg.csv"
    assert main(["flutter", "goland", "--speeds", "120:160:5", "--csv", str(table), "--summary"]) == 0
    text = capsys.readouterr().out
    assert "POINT =   1" in text and "KFREQ" in text
    rows = list(csv.reader(table.open()))
    assert rows[0][:5] == ["speed [m/s]", "EAS [m/s]", "Mach [-]", "altitude [m]", "mode"]
    assert len(rows) == 1 + 5 * 4 and {r[4] for r in rows[1:]} == {"1", "2", "3", "4"}


def test_bah_plane_beside_nastran(tmp_path, capsys, bah_data):
    deck = bah_data
    text = (Path(__file__).resolve().parents[1] / "examples" / "bah-plane.toml").read_text()
    path = tmp_path / "bah.toml"
    path.write_text(text.replace('"data/bah_plane_qhh', f'"{deck}'))  # the reference files beside the checkout
    assert main(["flutter", str(path), "--compare", str(deck / "bah_plane_qhh.f06"), "--json"]) == 0
    rows = {r["point"]: r for r in json.loads(capsys.readouterr().out)["nastran"]}
    assert len(rows) == 10
    # Nastran's flutter mode (POINT 4) crosses at 394.03 m/s between its velocities; ours is the same
    # p-k on the same QHH with a refined crossing: 0.1 % covers Nastran's linear reading between 30 m/s steps
    assert rows[4]["onset"] == pytest.approx(rows[4]["onset_nastran"], rel=1e-3)
    # the elastic modes' damping at every velocity within 2e-3 of Nastran's (its k-interpolation of the
    # tabulated QHH differs from ours between the MKAERO reduced frequencies)
    for point in (3, 4, 6):
        assert np.max(np.abs(rows[point]["damping_difference"])) < 2e-3


def test_continue_and_boundary_tables(tmp_path, capsys):
    branches = tmp_path / "branches.csv"
    assert main(["continue", "fung-bridge-freeplay", "--points", "6", "--marched", "0", "--csv", str(branches),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    rows = list(csv.reader(branches.open()))
    assert rows[0][:3] == ["branch", "parameter [ft/s]", "section.structure.alpha amplitude [deg]"]
    # one row per cycle of the branches, the amplitudes those of the JSON (rad there, deg here)
    points = [p for b in out["branches"] for p in b]
    assert len(rows) - 1 == len(points)
    first = points[0]["amplitude"]["section.structure.alpha"]
    assert float(rows[1][2]) == pytest.approx(math.degrees(first), rel=1e-9)


def test_limits_on_outputs(capsys):
    args = ["simulate", "stabilator-freeplay", "--t-end", "0.02", "--max-t-end", "0.02"]
    main(args + ["--limit", "hinge_angle=20deg", "--json"])
    out = json.loads(capsys.readouterr().out)
    # the hinge angle is the spindle's rotation: its bound is that state's, in rad there
    # "20deg" is 20 times the double pi/180, the one IEEE product math.radians makes, and JSON's 17 digits
    # round-trip it: exact
    assert out["limits"] == {"spindle.pitch": math.radians(20.0)}
    assert out["limits_text"].startswith("|hinge_angle| (spindle.pitch) <= 20 deg")
    main(args + ["--json"])
    assert json.loads(capsys.readouterr().out)["limits_text"].startswith("|hinge_angle| (spindle.pitch) <= 1000 deg")
    # a deflection combines the modes: bounded as that combination, in the case's length unit
    main(args + ["--limit", "tip_deflection=1m", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert out["limits"] == {"tip_deflection": 1.0} and out["limits_text"].startswith("|tip_deflection| <= 1 m")
    assert main(args + ["--limit", "tip_deflection=1ft"]) == 2
    assert "a displacement of this SI case is bounded in m" in capsys.readouterr().err


def test_boundary_allowable_on_an_output(capsys):
    # an element's force is not linear in the state: refused before any run, naming what can be bounded
    assert main(["boundary", "stabilator-freeplay", "--initial", "pitch=10deg:10deg:1", "--speeds", "536:552",
                 "--allowable", "hinge_moment=1e5", "--engine", "serial"]) == 2
    err = capsys.readouterr().err
    assert "--allowable hinge_moment: the output hinge_moment (moment of pitch_freeplay on the spindle) is an " \
           "element's force" in err and "bound one of tip_deflection, tip_twist, hinge_angle" in err
