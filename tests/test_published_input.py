"""A published model types in as printed: units in [section], angles with their unit in
the API as in a case file, gaps between two bodies (issue 7 section 5)."""

import textwrap

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import FreeplaySpring, Mass, PiecewiseLinearSpring


HODGES_PIERCE = """
name = "hp-units-in-section"

[section]
units = "nondimensional"   # the only statement of units, as the section is printed
mu = 20.0
a = -0.2
x_alpha = 0.1
r_alpha2 = 0.24
omega_h = 0.4

[flutter]
speeds = [0.1, 3.0, 59]
"""


def test_units_stated_only_in_the_section_table(tmp_path):
    path = tmp_path / "hp.toml"
    path.write_text(textwrap.dedent(HODGES_PIERCE))
    case = load_case(path)
    builtin = load_case("hodges-pierce")  # the same section with units also at the top
    assert case.units == "nondimensional"
    from aeroelastic.flutter.analysis import case_flutter

    # the same model: the same flutter speed to the last bit
    assert case_flutter(case, "pk").flutter_speed == case_flutter(builtin, "pk").flutter_speed


def test_units_nowhere_is_still_refused(tmp_path):
    path = tmp_path / "hp.toml"
    path.write_text(textwrap.dedent(HODGES_PIERCE).replace('units = "nondimensional"', ""))
    with pytest.raises(ae.FileFormatError, match="must state its unit system.*in \\[section\\]"):
        load_case(path)


def test_angles_with_their_unit_in_the_api():
    # as in a case file: half_width = "0.2deg" on a rotation
    gap = FreeplaySpring("gap", stiffness=100.0, half_width="0.2deg", offset="-0.1deg", quantity="rotation")
    # "0.2deg" is 0.2 times the double pi/180, the one IEEE product np.radians makes: exact
    assert gap.half_width == np.radians(0.2)
    assert gap.offset == np.radians(-0.1)
    spring = PiecewiseLinearSpring("pl", breakpoints=["-0.5deg", 0.01], slopes=[1.0, 2.0, 3.0], quantity="rotation")
    np.testing.assert_array_equal(spring.breakpoints, [np.radians(-0.5), 0.01])
    # a degree on a displacement is refused by name, as in a case file
    with pytest.raises(ae.ParameterError, match="gap.half_width: unit 'deg' given for a displacement"):
        FreeplaySpring("gap", stiffness=100.0, half_width="0.2deg", quantity="displacement")
    with pytest.raises(ae.ParameterError, match="gap.half_width: cannot read 'wide'"):
        FreeplaySpring("gap", stiffness=100.0, half_width="wide", quantity="rotation")


def test_bands_of_a_gap_between_two_bodies():
    # two masses joined by a freeplay link, the second grounded through a spring: the
    # band is on the relative coordinate q_b - q_a, reported under "b - a"
    g = ae.SystemGraph("link")
    m1, m2 = g.add(Mass("m1", mass=1.0)), g.add(Mass("m2", mass=2.0))
    link = g.add(FreeplaySpring("link", stiffness=50.0, half_width=0.01, offset=0.002))
    stop = g.add(FreeplaySpring("stop", stiffness=80.0, half_width=0.03))
    g.connect(link.flange_a, m1.flange)
    g.connect(link.flange_b, m2.flange)
    g.connect(stop.flange_a, m2.flange)
    g.connect(stop.flange_b, g.ground)
    system = g.compile()
    bands = system.bands()
    assert bands["m2.flange - m1.flange"] == pytest.approx((-0.008, 0.012))
    assert bands["m2.flange"] == pytest.approx((-0.03, 0.03))
    # the relative band is where the link switches: start m2 - m1 just inside its upper
    # edge and moving apart; the first event is the link leaving its band there
    sol = system.simulate(1.0, {"m1.flange": 0.0, "m2.flange": 0.0119, "m2.flange_dot": 0.1}, rtol=1e-10)
    first = sol.events[0]
    k = int(np.flatnonzero(sol.t == first.t)[0])
    assert sol["m2.flange"][k] - sol["m1.flange"][k] == pytest.approx(0.012, abs=1e-9)
