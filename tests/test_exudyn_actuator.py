"""The spindle actuator as an Exudyn crank-and-rod mechanism, linearized into the pitch stiffness,
damping and inertia, against the closed form and against the same stiffness entered directly."""

from importlib.resources import files

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import ExudynActuator, LinearDamper, LinearSpring, Mass
from aeroelastic.components.exudyn_actuator import crank_rod_mechanism
from aeroelastic.errors import FileFormatError, ModelError, ParameterError
from aeroelastic.flutter.analysis import case_flutter
from conftest import EPS, form_atol

GEOMETRY = dict(crank_radius=0.1, actuator_length=0.5, rod_stiffness=2e8, rod_damping=1e5, crank_inertia=3.0,
                rod_mass=4.0, cylinder_mass=6.0)


def closed_form(crank_radius, actuator_length, rod_stiffness, transmission_angle_deg=90.0, rod_damping=0.0,
                crank_inertia=0.0, rod_mass=0.0, cylinder_mass=0.0):
    """Virtual work and kinetic energy of the mechanism for a small crank rotation theta: the pin moves
    r theta square to the arm, the actuator stretches r theta sin(gamma) and turns r theta cos(gamma) / l
    about its pivot A; cylinder and rod are uniform, each half the actuator long (from A, from the pin)."""
    r, length, gamma = crank_radius, actuator_length, np.radians(transmission_angle_deg)
    half = length / 2
    stretch, turn = r * np.sin(gamma), r * np.cos(gamma) / length
    cylinder_about_A = cylinder_mass * (half**2 / 12 + (half / 2) ** 2)
    rod_about_A = rod_mass * (half**2 / 12 + (length - half / 2) ** 2)
    inertia = crank_inertia + rod_mass * stretch**2 + (cylinder_about_A + rod_about_A) * turn**2
    return rod_stiffness * stretch**2, rod_damping * stretch**2, inertia


def projection_rtol(gamma):
    """Relative round-off bound of a linearized coefficient X / s^2 (X = N^T A N, s = N's entry on the crank
    rotation) of the mechanism's matrix A (K or M): the null space N of the 9 x 8 constraint Jacobian J from a
    backward-stable factorization is off by an angle theta <= n eps cond(J) (Golub and Van Loan, 4th ed.,
    2013, section 8.6.1; n = 9), which moves X / s^2 by 2 theta (||A||_2 / X + 1 / |s|) at most; the form
    N^T A N rounds by 2 n eps |N|^T |A| |N| (conftest.form_atol). Returns (for K, for M)."""
    from exudyn.solver import ComputeLinearizedSystem

    _, mbs, coordinate = crank_rod_mechanism(**GEOMETRY, transmission_angle_deg=gamma)
    M, K, _, J, N = ComputeLinearizedSystem(mbs, projectIntoConstraintNullspace=False, returnConstraintJacobian=True,
                                            returnConstraintNullspace=True)
    N, J = np.atleast_2d(np.asarray(N, dtype=float)), np.asarray(J, dtype=float)
    theta, s = N.shape[1] * EPS * np.linalg.cond(J), abs(N[0, coordinate])
    bounds = []
    for A in (np.asarray(K, dtype=float), np.asarray(M, dtype=float)):
        X = (N @ A @ N.T).item()
        bounds.append(2 * theta * (np.linalg.norm(A, 2) / X + 1 / s) + form_atol(N.T, A, N.T).item() / X)
    return bounds


@pytest.mark.parametrize("gamma", [90.0, 70.0, 125.0])
def test_linearized_mechanism_is_the_closed_form(gamma):
    actuator = ExudynActuator("actuator", **GEOMETRY, transmission_angle_deg=gamma)
    k, c, inertia = closed_form(**GEOMETRY, transmission_angle_deg=gamma)
    # Exudyn's null-space projection of the exact mechanism matrices: round-off only (measured 1e-14)
    assert actuator.stiffness == pytest.approx(k, rel=1e-10)
    assert actuator.damping == pytest.approx(c, rel=1e-10)
    assert actuator.inertia == pytest.approx(inertia, rel=1e-10)
    # the null-space projection to its round-off (projection_rtol: the null space's angle, cond(J) = 11, on
    # the rod's stiffness 100 times the projected one, 4e-12; measured up to 2.0e-14 at 125 deg and 4.6e-15
    # at 90 deg across the Haswell, Sandybridge, Prescott and SkylakeX kernels), and the closed forms' few
    # roundings (0.1^2, the product and sum: 4 eps); a wrong arm or inertia is off by percents
    if gamma == 90.0:  # the actuator square on the crank: k_rod r^2, and the rod moves with the pin
        k_rtol, m_rtol = projection_rtol(gamma)
        assert actuator.stiffness == pytest.approx(2e8 * 0.1**2, rel=k_rtol + 4 * EPS, abs=0)
        assert actuator.inertia == pytest.approx(3.0 + 4.0 * 0.1**2, rel=m_rtol + 4 * EPS, abs=0)


def test_a_users_own_mechanism_is_linearized_the_same_way():
    SC, mbs, coordinate = crank_rod_mechanism(**GEOMETRY, transmission_angle_deg=70.0)
    own = ExudynActuator.from_multibody("own", mbs, coordinate)
    built = ExudynActuator("built", **GEOMETRY, transmission_angle_deg=70.0)
    # the same mechanism built by the same function and linearized by the same call in one process: the same
    # operations on the same numbers, exact
    assert (own.stiffness, own.damping, own.inertia) == (built.stiffness, built.damping, built.inertia)
    with pytest.raises(ModelError, match="does not move in the mechanism's degree of freedom"):
        ExudynActuator.from_multibody("own", mbs, coordinate - 2)   # the crank's x: held by its joint
    with pytest.raises(ParameterError, match="transmission_angle_deg = 180.0 must lie strictly between"):
        ExudynActuator("a", **dict(GEOMETRY, transmission_angle_deg=180.0))


def test_on_a_section_the_actuator_equals_spring_damper_and_inertia_entered_directly():
    def system(with_actuator):
        g = ae.SystemGraph("pitch", units="SI")
        blade = g.add(Mass("blade", mass=10.0, quantity="rotation"))
        if with_actuator:
            a = g.add(ExudynActuator("actuator", **GEOMETRY, transmission_angle_deg=70.0))
            g.connect(a.flange_a, g.ground)
            g.connect(a.flange_b, blade.flange)
        else:
            k, c, inertia = closed_form(**GEOMETRY, transmission_angle_deg=70.0)
            for element in (LinearSpring("k", stiffness=k, quantity="rotation"),
                            LinearDamper("c", damping=c, quantity="rotation")):
                g.add(element)
                g.connect(element.flange_a, g.ground)
                g.connect(element.flange_b, blade.flange)
            extra = g.add(Mass("mechanism", mass=inertia, quantity="rotation"))
            g.connect(extra.flange, blade.flange)
        return g.compile()

    for exudyn, direct in zip(system(True).second_order(), system(False).second_order()):   # M, C, K
        np.testing.assert_allclose(exudyn, direct, rtol=1e-10)


def stabilator_text(pitch):
    text = files("aeroelastic.cases").joinpath("stabilator.toml").read_text()
    return text.replace("stiffness = 1.5e6       # N m/rad, actuator (assumed)", pitch)


def test_stabilator_flutter_is_the_same_with_the_exudyn_actuator_and_with_its_stiffness_entered(tmp_path):
    # crank 0.1 m, actuator square on it: k_theta = k_rod r^2 = 1.5e6 N m/rad, the case's actuator;
    # its inertia 2 + 5 (0.1)^2 = 2.05 kg m^2 is entered as [pitch] inertia in the direct case
    mechanism = ("actuator = { crank_radius = 0.1, actuator_length = 0.6, rod_stiffness = 1.5e8, "
                 "crank_inertia = 2.0, rod_mass = 5.0 }")
    paths = []
    for name, pitch in (("exudyn", mechanism), ("direct", "stiffness = 1.5e6\ninertia = 2.05")):
        paths.append(tmp_path / f"{name}.toml")
        paths[-1].write_text(stabilator_text(pitch))
    exudyn, direct = (load_case(str(p)) for p in paths)
    speeds = np.linspace(450.0, 650.0, 21)   # m/s, about the case's 556 m/s
    a, b = (case_flutter(case, "pk", speeds) for case in (exudyn, direct))
    assert a.flutter_speed is not None
    # the same matrices to round-off (the linearization is exact to 1e-14): the same p-k answer
    assert a.flutter_speed == pytest.approx(b.flutter_speed, rel=1e-8)
    assert a.flutter_frequency_hz == pytest.approx(b.flutter_frequency_hz, rel=1e-8)


def test_a_freeplay_on_pitch_takes_the_mechanisms_stiffness_and_keeps_its_inertia(tmp_path):
    freeplay = '\n[[nonlinear]]\ntype = "freeplay"\ncoordinate = "pitch"\nhalf_width_deg = 1.0\n'
    mechanism = ("actuator = { crank_radius = 0.1, actuator_length = 0.6, rod_stiffness = 1.5e8, "
                 "crank_inertia = 2.0, rod_mass = 5.0 }")
    systems = []
    for name, pitch in (("exudyn", mechanism), ("direct", "stiffness = 1.5e6\ninertia = 2.05")):
        path = tmp_path / f"{name}.toml"
        path.write_text(stabilator_text(pitch) + freeplay)
        systems.append(load_case(str(path)).compile())
    # in every mode of the freeplay (inside the gap, in contact either side) the same equations
    (freeplay_element,) = systems[1].switching.components
    for m in range(len(freeplay_element.modes)):
        for exudyn, direct in zip(systems[0].second_order((m,)), systems[1].second_order((m,))):
            np.testing.assert_allclose(exudyn, direct, rtol=1e-9, atol=1e-9 * np.abs(direct).max())


@pytest.mark.parametrize("pitch, message", [
    ("stiffness = 1.5e6\nactuator = { crank_radius = 0.1, actuator_length = 0.6, rod_stiffness = 1.5e8 }",
     r"\[pitch\] needs the actuator's stiffness .* or its crank and rod"),
    ("actuator = { crank_radius = 0.1, rod_stiffness = 1.5e8, stroke = 1 }",
     r"\[pitch\] actuator: unknown key 'stroke'; missing actuator_length"),
    ("actuator = { crank_radius = -0.1, actuator_length = 0.6, rod_stiffness = 1.5e8 }",
     r"\[pitch\] actuator: crank_radius"),
])
def test_bad_actuator_tables_are_refused_by_name(tmp_path, pitch, message):
    path = tmp_path / "bad.toml"
    path.write_text(stabilator_text(pitch))
    with pytest.raises(FileFormatError, match=message):
        load_case(str(path))
