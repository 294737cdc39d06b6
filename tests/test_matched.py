"""Flutter over altitude and the matched point (V_f = M a), and the flight lines of `flutter`."""

import json
import re
from pathlib import Path

import numpy as np
import pytest

from aeroelastic.conditions import atmosphere as isa
from aeroelastic.casefiles.loader import load_case
from aeroelastic.cli import main
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.flutter.matched import altitude_sweep, matched_point

SPEEDS = np.linspace(100.0, 200.0, 21)   # m/s at sea level: Goland's 137 m/s crossing inside


def test_matched_point_is_where_the_flutter_speed_equals_mach_times_a():
    case = load_case("goland")
    # Mach 0.45 is imposed on the incompressible strip tables: the search, not the physics, is tested.
    # At sea level V_f = 137 < 0.45 x 340 = 153 m/s, at 8 km 193 > 139: one crossing between
    found = matched_point(case, mach=0.45, speeds=SPEEDS, altitudes=np.linspace(0.0, 8000.0, 5))
    assert found.altitude is not None and 0.0 < found.altitude < 8000.0
    # a second, independent flutter solution at the ISA density of that altitude: its speed is 0.45 a
    # there to the altitude tolerance of 1 m (dV_f/dh - M da/dh = 7e-3 1/s: 5e-5 of 150 m/s)
    rho, a = isa.density(found.altitude), isa.speed_of_sound(found.altitude)
    again = case_flutter(load_case("goland", edit=lambda d: d["aero"].update(density=rho)), "pk",
                         SPEEDS * np.sqrt(1.225 / rho))
    assert again.flutter_speed == pytest.approx(0.45 * a, rel=1e-4)
    # the matched speed is M times the ISA's speed of sound at the altitude found, and the EAS
    # V sqrt(rho / rho_0) (rho_0 = 1.225 is the ISA's): the library evaluates the same atmosphere function at
    # the same altitude and then these operations in this order, so the same IEEE results: exact
    assert found.speed == 0.45 * a
    assert found.equivalent_speed == found.speed * np.sqrt(rho / 1.225)


def test_the_equivalent_flutter_speed_moves_little_with_altitude():
    points = altitude_sweep(load_case("goland"), [0.0, 6000.0], speeds=SPEEDS)
    # sea level is the case itself
    assert points[0].flutter_speed == pytest.approx(case_flutter(load_case("goland"), "pk", SPEEDS).flutter_speed,
                                                    rel=1e-6)
    # the true flutter speed rises as 1/sqrt(rho) at a fixed mass ratio effect; the EAS stays within
    # 10 % (the wing's mass ratio grows as the air thins: 137.3 -> 128.7 m/s EAS)
    assert points[1].flutter_speed > 1.2 * points[0].flutter_speed
    assert points[1].equivalent_speed == pytest.approx(points[0].equivalent_speed, rel=0.1)


def test_no_matched_point_says_why():
    found = matched_point(load_case("goland"), mach=0.1, speeds=SPEEDS, altitudes=[0.0, 3000.0])
    # 0.1 a = 34 m/s, far below the 137 m/s flutter speed: none, with the flutter Mach numbers
    assert found.altitude is None and "exceeds M a = 0.1 a at every altitude" in found.reason


def test_strip_theory_has_no_mach_for_a_matched_point():
    with pytest.raises(Exception, match="needs the Mach number"):
        matched_point(load_case("goland"), speeds=SPEEDS)


def test_flutter_command_at_an_altitude_and_matched(capsys):
    assert main(["flutter", "goland", "--altitude", "3000m", "--speeds", "100:200:21", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["altitude"] == 3000.0 and out["density"] == pytest.approx(0.909254, rel=1e-6)
    # V / a with the ISA's a at the same altitude, the one quotient the command makes, and JSON's 17 digits
    # round-trip both: exact
    assert out["flutter_mach"] == out["flutter_speed"] / isa.speed_of_sound(3000.0)
    assert main(["flutter", "goland", "--matched", "--mach", "0.45", "--speeds", "100:200:21",
                 "--altitudes", "0:8000m:5"]) == 0
    text = capsys.readouterr().out
    assert "matched point at Mach 0.45: altitude" in text and "m/s TAS" in text


def test_bah_plane_at_its_deck_mach_has_no_matched_point_in_the_atmosphere(tmp_path, bah_data):
    deck = bah_data
    text = (Path(__file__).resolve().parents[1] / "examples" / "bah-plane.toml").read_text()
    path = tmp_path / "bah.toml"
    path.write_text(text.replace('"data/bah_plane_qhh', f'"{deck}'))  # the reference files beside the checkout
    found = matched_point(load_case(path), altitudes=[0.0, 2000.0])
    # Nastran's sea-level p-k flutter at 394 m/s is Mach 1.16 against the tables' 0.2: the flutter
    # speed is above 0.2 a at every altitude, so the search reports the altitudes and speeds and no match
    assert found.mach == 0.2 and found.altitude is None
    assert found.points[0].altitude == 0.0
    assert found.points[0].flutter_speed == pytest.approx(394.0, rel=5e-3)
    assert found.points[1].flutter_speed > found.points[0].flutter_speed
    # independently of our solution: Nastran's own flutter onset in its f06 (density ratio 1, 1.225
    # kg/m^3) has the dynamic pressure 1/2 rho V_f^2 = 95,100 N/m^2, and Mach 0.2 in the ISA at most
    # gamma p M^2 / 2 = 2837 N/m^2 (sea level: p and so it fall with altitude), 33.5 times less. The
    # equivalent flutter speed rises with altitude (394 -> 399 m/s EAS by 2 km), so 1/2 rho_0 EAS^2 never
    # comes down to it: no altitude matches, and the deck's other Mach number, 0, has no speed at all
    from aeroelastic.reporting.compare import nastran_points, onset_speed

    onsets = [onset_speed(t.velocity, t.damping) for t in nastran_points(deck / "bah_plane_qhh.f06", 0.2)]
    onset = min(v for v in onsets if v is not None)
    q_flutter = 0.5 * 1.225 * onset ** 2
    q_mach = 0.5 * 1.4 * isa.pressure(0.0) * 0.2 ** 2
    assert onset == pytest.approx(394.03, rel=1e-4) and q_flutter / q_mach == pytest.approx(33.5, rel=2e-3)
    assert found.points[1].equivalent_speed > found.points[0].equivalent_speed
    # the report says so with the same figures (ours: 394.15 m/s, 0.03 % above Nastran's onset)
    assert re.search(r"dynamic pressure 1/2 rho V_f\^2 is at least 951\d\d N/m\^2 \(at 0 m\), Mach 0.2 gives at "
                     r"most 1/2 rho \(M a\)\^2 = 2837.1 N/m\^2 \(at 0 m\), the flutter's 33.5 times it", found.reason)
