"""Case files: the built-in case, the format's errors, and degrees on input."""

import textwrap

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import builtin_cases, load_case

GOOD = """
name = "pitch-gap"
description = "rotational freeplay"
units = "SI"
connections = [["gap.flange_a", "ground"], ["gap.flange_b", "wing.alpha"], ["drive.flange", "wing.alpha"]]

[[component]]
type = "ModalStructure"
name = "wing"
coordinates = ["alpha"]
quantities = ["rotation"]
mass = [[0.5]]
stiffness = [[0.0]]

[[component]]
type = "FreeplaySpring"
name = "gap"
quantity = "rotation"
stiffness = 200.0
half_width = "0.5deg"

[[component]]
type = "ExternalForce"
name = "drive"
force = "0.0*t"

[initial]
alpha = "2deg"

[simulate]
t_end = 1.0
rtol = 1e-9
"""


def write(tmp_path, text):
    path = tmp_path / "case.toml"
    path.write_text(textwrap.dedent(text))
    return path


def test_builtin_cases_are_listed_and_load():
    cases = builtin_cases()
    assert "freeplay-oscillator" in cases and cases["freeplay-oscillator"]
    for name in cases:
        assert load_case(name).graph.components


def test_degrees_are_converted_for_rotations(tmp_path):
    case = load_case(write(tmp_path, GOOD))
    gap = case.graph.components[1]
    # "0.5deg" is 0.5 times the double pi/180, as np.radians computes it: the same one IEEE product, exact
    assert gap.half_width == np.radians(0.5)
    sol = case.simulate()
    assert sol["wing.alpha"][0] == pytest.approx(np.radians(2.0))
    # released outside the band it comes back through it: both edges are crossed
    assert {e.after for e in sol.events} >= {"inside", "below"}


@pytest.mark.parametrize("edit, message", [
    (("type = \"FreeplaySpring\"", "type = \"Freeplay\""), "unknown component type 'Freeplay'"),
    (("half_width = \"0.5deg\"", "half_width = \"0.5deg\"\nwidth = 1"), "unknown key 'width'; accepted: stiffness"),
    (("half_width = \"0.5deg\"", "half_width = \"-0.5deg\""), "gap.half_width must be positive"),
    (("units = \"SI\"\n", ""), "must state its unit system"),
    (("units = \"SI\"", "units = \"imperial\""), "unknown unit system 'imperial'"),
    (("[simulate]", "[simulate]\nsteps = 3"), "unknown key 'steps' in \\[simulate\\]"),
    (("\"gap.flange_b\", \"wing.alpha\"", "\"gap.flange_b\", \"wing.beta\""), "unknown port 'wing.beta'"),
    (("alpha = \"2deg\"", "theta = 1.0"), "unknown coordinate or state 'theta'"),
    (("name = \"pitch-gap\"", "name = \"pitch-gap\"\nsolver = \"cvode\""), "unknown key or table 'solver'"),
])
def test_errors_name_the_item(tmp_path, edit, message):
    old, new = edit
    assert old in GOOD
    case_text = GOOD.replace(old, new, 1)
    with pytest.raises(ae.AeroelasticError, match=message):
        load_case(write(tmp_path, case_text)).simulate()


def test_unknown_case_lists_the_builtins():
    with pytest.raises(ae.FileFormatError, match="built-in cases: .*freeplay-oscillator"):
        load_case("no-such-case")


def test_the_case_file_reference_names_every_component_type():
    # the reference lists the types [[component]] accepts: all of aeroelastic.components
    from pathlib import Path

    import aeroelastic.components as components

    text = (Path(__file__).resolve().parents[1] / "docs" / "case-files.md").read_text()
    missing = [name for name in components.__all__ if f"`{name}`" not in text]
    assert not missing, f"docs/case-files.md does not mention {missing}"
