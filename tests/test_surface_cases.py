"""Lifting-surface case files ([beam], [pitch], [aero]) and `aeroelastic modes`, on the Goland wing."""

import json
import textwrap

import numpy as np
import pytest

from aeroelastic.casefiles.loader import load_case
from aeroelastic.cli import main
from aeroelastic.errors import FileFormatError
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.structures.modes import case_modes

GOLAND = load_case("goland").tables


def case_text(extra="", *, beam_edit=None, aero=None):
    beam = "\n".join(f"{k} = {json.dumps(v)}" for k, v in GOLAND["beam"].items())
    if beam_edit:
        beam = beam.replace(*beam_edit)
    aero = aero or 'model = "strip"\ndensity = 1.225\nrational = "roger"\nn_lags = 2'
    return f'units = "SI"\n[beam]\n{beam}\n[aero]\n{aero}\n{textwrap.dedent(extra)}'


def write(tmp_path, text):
    path = tmp_path / "wing.toml"
    path.write_text(text)
    return path


def test_goland_modes_against_the_literature():
    modes = case_modes(load_case("goland"))
    # cases.md section 5: about 7.66, 15.24, 38.8 Hz (0.5 %: the spread of the quoted values)
    np.testing.assert_allclose(modes.frequencies_hz[:3], [7.66, 15.24, 38.8], rtol=5e-3)
    assert modes.kinds[:2] == ["bending", "torsion"]


def test_goland_flutter_by_pk_and_state_space():
    case = load_case("goland")
    speeds = np.linspace(120.0, 150.0, 16)
    pk = case_flutter(case, "pk", speeds)
    ss = case_flutter(case, "statespace", speeds)
    # Goland (1945): 137.2 m/s at sea level; the table's p-k within 0.5 % (see test_strip)
    assert pk.flutter_speed == pytest.approx(137.2, rel=5e-3)
    # the state-space model differs from p-k by its Roger fit only (4 optimized lags): 137.21 against
    # 137.29 m/s, 0.06 %; 0.3 % is the fit error of the torsion-bending elements near k = 0.47
    assert ss.flutter_speed == pytest.approx(pk.flutter_speed, rel=3e-3)
    assert ss.flutter_frequency_hz == pytest.approx(pk.flutter_frequency_hz, rel=3e-3)


def test_goland_burkhart_state_space_agrees_with_pk(tmp_path):
    path = write(tmp_path, case_text(aero='model = "strip"\ndensity = 1.225\nrational = "burkhart"'))
    ss = case_flutter(load_case(path), "statespace", np.linspace(120.0, 150.0, 16))
    # Burkhart's per-element two-lag fit: 137.52 m/s, 0.16 % above p-k (137.29); 0.5 % is its fit error
    assert ss.flutter_speed == pytest.approx(137.29, rel=5e-3)


def test_torsional_divergence_of_the_strip_theory_wing():
    """The k method's divergence speed against the closed form of a uniform unswept wing with a
    2-D lift slope: q_D = GJ (pi / 2L)^2 / (e c 2 pi), e the elastic axis aft of the quarter chord."""
    beam = GOLAND["beam"]
    result = case_flutter(load_case("goland"), "k", np.linspace(60.0, 200.0, 8))
    c, L = beam["chord"], beam["semispan"]
    q_div = beam["GJ"] * (np.pi / (2 * L)) ** 2 / ((beam["elastic_axis"] - 0.25) * c * 2 * np.pi * c)
    # 4 modes hold the first torsion shape to the FE error (20 linear elements, 1e-4) and the
    # 40-point strip quadrature of its steady lift is exact to round-off: 0.1 %
    assert result.divergence_speed == pytest.approx(np.sqrt(2 * q_div / 1.225), rel=1e-3)


def test_goland_minimum_state_agrees_with_pk(tmp_path):
    path = write(tmp_path, case_text(aero='model = "strip"\ndensity = 1.225\nrational = "minimum_state"\nn_lags = 6'))
    case = load_case(path)
    speeds = np.linspace(120.0, 150.0, 16)
    ss = case_flutter(case, "statespace", speeds)
    assert len(case.compile().state_names) == 2 * 4 + 6  # Karpel: one state per lag
    # the fit's error alone separates it from p-k on the same table (137.29 m/s); 1 % bounds it
    assert ss.flutter_speed == pytest.approx(137.29, rel=1e-2)


def test_dlm_case_takes_the_doublet_lattice_table(tmp_path, monkeypatch):
    from aeroelastic.aero.dlm import beam_surface_gaf

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    aero = ('model = "dlm"\ndensity = 1.225\nchordwise_boxes = 2\nspanwise_boxes = 4\n'
            'reduced_frequencies = [0.0, 0.1, 0.3, 0.6]\nn_lags = 1')
    case = load_case(write(tmp_path, case_text(aero=aero)))
    wing = case.extras["beam"]
    direct = beam_surface_gaf(wing.planform_modes, wing.beam, [0.0, 0.1, 0.3, 0.6], chordwise=2, spanwise=4, cache=None)
    # the case asks for this mesh: the same lattice solve of the same inputs in one process (its cached table
    # an npz, which keeps every bit), the same operations on the same numbers: exact
    np.testing.assert_array_equal(case.extras["gaf"].Q, direct.Q)
    assert case.flight["density"] == 1.225


PITCH = """
[pitch]
spindle = 0.25
stiffness = 2.0e4
inertia = 1.0

[[nonlinear]]
type = "freeplay"
coordinate = "pitch"
half_width_deg = 0.5
"""


def test_pitch_with_freeplay_builds_and_runs(tmp_path):
    case = load_case(write(tmp_path, case_text(PITCH)))
    system = case.compile(speed=60.0)
    assert system.state_names[system.state_index("pitch")] == "spindle.pitch"
    gap = case.graph.components[[c.name for c in case.graph.components].index("pitch_freeplay")]
    assert gap.stiffness == 2.0e4 and gap.half_width == pytest.approx(np.radians(0.5))  # the actuator's k
    sol = case.simulate(initial={"pitch": "1deg"}, t_end=0.2, speed=60.0)
    assert sol["spindle.pitch"][0] == pytest.approx(np.radians(1.0))
    assert sol.n_events >= 1  # released outside the band, it enters it within a quarter period (0.1 s)
    modes = case_modes(case)
    assert modes.kinds[0] == "pitch"  # a soft actuator: 2.6 Hz, below the first bending mode


def test_modes_command_prints_json_and_plots(tmp_path, capsys):
    plot = tmp_path / "modes.png"
    assert main(["modes", "goland", "--json", "--plot", str(plot)]) == 0
    report = json.loads(capsys.readouterr().out)
    assert len(report["frequencies_hz"]) == len(report["modes"]) == 4
    assert report["modes"][1]["kind"] == "torsion" and report["frequency_unit"] == "Hz"
    assert plot.stat().st_size > 0
    assert main(["modes", "goland"]) == 0
    assert "7.6646 Hz  bending" in capsys.readouterr().out


@pytest.mark.parametrize("edit, message", [
    (dict(beam_edit=("modes = 4", "modes = 4\nspan = 3")), r"unknown key 'span' in \[beam\]"),
    (dict(beam_edit=("chord = 1.8288", "chord = 1.8288\nroot_chord = 2.0")), "give chord .uniform. or root_chord"),
    (dict(beam_edit=("EI = 9770000.0\n", "")), r"\[beam\] is missing EI"),
    (dict(beam_edit=("mass = 35.71", 'mass = {eta = [0, 1], values = [1, 2]}')), "mass must be a number or a table"),
    (dict(aero='model = "dlm"\ndensity = 1.225\ncirculation = "rt_jones"'), "strip theory takes theodorsen"),
    (dict(aero='model = "strip"\ndensity = 1.225\nmach = 0.5'), "strip theory here is incompressible"),
    (dict(aero='model = "strip"\ndensity = 1.225\nrational = "pade"'), "rational = 'pade': use roger"),
    (dict(aero='model = "strip"'), "needs the air density"),
    (dict(aero='model = "strip"\ndensity = 1.225\nchordwise_boxes = 4'), "chordwise_boxes = 4 is a doublet-lattice key"),
    (dict(aero='model = "theodorsen"\ndensity = 1.0'), "use \"strip\", \"dlm\" or \"piston\""),
    (dict(extra='[[nonlinear]]\ntype = "freeplay"\ncoordinate = "pitch"\nhalf_width = 0.01'),
     r"add a \[pitch\] table"),
])
def test_bad_surface_cases_are_refused_by_name(tmp_path, edit, message):
    extra = edit.pop("extra", "")
    with pytest.raises(FileFormatError, match=message):
        load_case(write(tmp_path, case_text(extra, **edit)))


def test_pitch_needs_a_beam(tmp_path):
    path = write(tmp_path, 'units = "SI"\n[pitch]\nspindle = 0.2\nstiffness = 1.0\n')
    with pytest.raises(FileFormatError, match=r"\[pitch\] is the rigid pitch of a \[beam\]"):
        load_case(path)
