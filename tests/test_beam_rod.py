"""Beam-rod lifting surface: frequencies against analytic cantilevers and the Goland wing,
convergence rates, the shapes on the planform, the rigid pitch mode and its inertial coupling."""

import numpy as np
import pytest
import scipy.linalg
import scipy.optimize

import aeroelastic as ae
from aeroelastic.structures.beam_rod import BeamRodModel, coupled_pitch_modes, rigid_pitch_field
from aeroelastic.components import BeamRodStructure, LinearSpring, RigidPitchMode
from conftest import EPS, eigh_orthonormality_atol, eigh_rtol, form_atol

# Goland wing, cases.md section 5 (Patil, Hodges & Cesnik 2000, Table 1), SI
GOLAND = dict(semispan=6.096, root_chord=1.8288, elastic_axis=0.33, mass_axis=0.43, mass=35.71, inertia=8.64,
              EI=9.77e6, GJ=0.99e6)
UNIFORM = dict(GOLAND, mass_axis=0.33)  # mass on the elastic axis: bending and torsion uncouple


def cantilever_roots(n):
    """beta_n L of cos(x) cosh(x) = -1, solved here (the issue quotes 1.8751, 4.6941, 7.8548)."""
    return np.array([scipy.optimize.brentq(lambda x: np.cos(x) * np.cosh(x) + 1.0, (i - 0.5) * np.pi - 1.0,
                                           (i - 0.5) * np.pi + 1.0) for i in range(1, n + 1)])


def analytic(props):
    L, m, EI, GJ, I = props["semispan"], props["mass"], props["EI"], props["GJ"], props["inertia"]
    bending = (cantilever_roots(3) / L) ** 2 * np.sqrt(EI / m)
    torsion = (2 * np.arange(1, 4) - 1) * np.pi / 2 * np.sqrt(GJ / (I * L**2))
    return bending, torsion


def split(beam, n_modes=8):
    omega, phi = beam.normal_modes(n_modes)
    bending, torsion = beam.energy_split(phi)
    return omega[bending > 0.999], omega[torsion > 0.999]


def test_cantilever_roots_are_the_quoted_ones():
    np.testing.assert_allclose(cantilever_roots(3), [1.8751, 4.6941, 7.8548], atol=5e-5)  # quoted to 4 decimals


def test_uniform_cantilever_matches_analytic_bending_and_torsion():
    bending, torsion = analytic(UNIFORM)
    fe_b, fe_t = split(BeamRodModel(**UNIFORM, elements=40))
    # cubic Hermite bending converges as h^4 (40 elements: < 1e-5 on the third mode)
    np.testing.assert_allclose(fe_b[:3], bending, rtol=1e-5)
    # linear consistent-mass torsion: omega_h / omega - 1 = (kappa h)^2 / 24 to leading order, kappa the
    # mode's wave number (2n - 1) pi / (2 L): 1.6e-3 on the third mode; the next term is (kappa h)^4 / 1000
    kappa_h = (2 * np.arange(1, 4) - 1) * np.pi / 2 / 40
    np.testing.assert_allclose(fe_t[:3] / torsion - 1, kappa_h**2 / 24, rtol=0.02)


def test_convergence_rates_with_the_number_of_elements():
    bending, torsion = analytic(UNIFORM)
    errors = []
    for ne in (4, 8, 16):
        fe_b, fe_t = split(BeamRodModel(**UNIFORM, elements=ne))
        errors.append([fe_b[1] / bending[1] - 1, fe_t[1] / torsion[1] - 1])
    rates = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    # theory: eigenvalue error h^(2(p+1-m)): 4 for cubic bending (p=3, m=2), 2 for linear torsion
    np.testing.assert_allclose(rates[:, 0], 4.0, atol=0.25)
    np.testing.assert_allclose(rates[:, 1], 2.0, atol=0.05)


def test_goland_natural_frequencies_against_the_literature():
    wing = BeamRodStructure("wing", **GOLAND, elements=20, modes=3)
    # literature (cases.md section 5): about 7.66, 15.24, 38.8 Hz, quoted to 3-4 figures; the
    # FE error at 20 elements is below 0.1 %, so 0.5 % is the spread of the quoted values
    np.testing.assert_allclose(wing.frequencies_hz, [7.66, 15.24, 38.8], rtol=5e-3)
    assert wing.kinds[:2] == ["bending", "torsion"]


def test_modes_are_mass_normalized_and_the_component_contributes_them():
    wing = BeamRodStructure("wing", **GOLAND, elements=10, modes=4)
    # M-orthonormal to the dense solver's round-off (conftest.eigh_orthonormality_atol: 2 n eps cond(M), M
    # diagonally scaled; 4.4e-13 here) plus the rounding of the product itself (conftest.form_atol)
    free = wing.beam.free
    bound = eigh_orthonormality_atol(wing.beam.M_full[np.ix_(free, free)]) + form_atol(wing.phi, wing.beam.M_full,
                                                                                       wing.phi)
    assert np.all(np.abs(wing.phi.T @ wing.beam.M_full @ wing.phi - np.eye(4)) <= bound)
    np.testing.assert_allclose(wing.phi.T @ wing.beam.K_full @ wing.phi, np.diag(wing.omega**2), rtol=1e-10,
                               atol=1e-8 * wing.omega.max() ** 2)
    g = ae.SystemGraph("wing", units="SI")
    g.add(wing)
    ev = g.compile().eigenvalues()
    np.testing.assert_allclose(np.sort(ev.imag[ev.imag > 0]), wing.omega, rtol=1e-10)


def test_property_tables_interpolate_and_scale():
    base = BeamRodModel(**GOLAND, elements=12)
    as_table = BeamRodModel(**dict(GOLAND, EI={"eta": [0.0, 0.4, 1.0], "value": [9.77e6] * 3}), elements=12)
    # a constant table interpolates to its value exactly (a zero slope), so the same matrices meet the
    # same dense solver: each run's omega^2 within the symmetric pencil's bound (conftest.eigh_rtol),
    # halved by the square root, which rounds once more; a table read wrongly moves them by percents
    free = base.free
    K, M = base.K_full[np.ix_(free, free)], base.M_full[np.ix_(free, free)]
    omega = base.normal_modes(4)[0]
    assert np.all(np.abs(as_table.normal_modes(4)[0] - omega) <= (eigh_rtol(K, M, omega**2) + EPS) * omega)
    # mass and inertia doubled along a table: every frequency falls by sqrt(2) (the mode shapes stay)
    heavy = dict(GOLAND, mass={"eta": [0.0, 1.0], "value": [2 * 35.71] * 2},
                 inertia={"eta": [0.0, 0.5, 1.0], "value": [2 * 8.64] * 3})
    np.testing.assert_allclose(BeamRodModel(**heavy, elements=12).normal_modes(4)[0],
                               base.normal_modes(4)[0] / np.sqrt(2), rtol=1e-8)  # eigensolver round-off
    # a linearly tapering EI sits between the uniform root and tip values
    tapered = BeamRodModel(**dict(UNIFORM, EI={"eta": [0.0, 1.0], "value": [9.77e6, 0.5 * 9.77e6]}), elements=12)
    w_root, w_tip = split(BeamRodModel(**UNIFORM, elements=12)), split(BeamRodModel(**dict(UNIFORM, EI=0.5 * 9.77e6),
                                                                                   elements=12))
    assert w_tip[0][0] < split(tapered)[0][0] < w_root[0][0]


def test_a_swept_beam_vibrates_as_the_straight_one_of_its_length():
    sweep = 30.0
    # the sectional data are per unit length of the elastic axis and the offsets perpendicular to it,
    # the chords streamwise: a chord longer by 1/cos(sweep) keeps the perpendicular mass offset
    swept = BeamRodModel(**dict(GOLAND, root_chord=GOLAND["root_chord"] / np.cos(np.radians(sweep))),
                         sweep_deg=sweep, elements=10)
    straight = BeamRodModel(**dict(GOLAND, semispan=swept.length), elements=10)
    # the beam's length is semispan / np.cos(np.radians(sweep_deg)), this expression: exact
    assert swept.length == GOLAND["semispan"] / np.cos(np.radians(sweep))
    omega = straight.normal_modes(5)[0]
    # two assemblies of one pencil, each solved to the dense solver's round-off bound (conftest.eigh_rtol,
    # on the eigenvalue omega^2; half of it on omega): the first bending mode's bound is 7.5e-10, and
    # OpenBLAS's Haswell, Sandybridge and Prescott kernels measured 2.6e-12, 1.0e-10 and 1.4e-10
    free = straight.free
    bound = eigh_rtol(straight.K_full[np.ix_(free, free)], straight.M_full[np.ix_(free, free)], omega**2)
    assert np.all(np.abs(swept.normal_modes(5)[0] - omega) <= 2 * 0.5 * bound * omega)


@pytest.mark.parametrize("sweep", [0.0, 25.0])
def test_planform_slope_is_the_derivative_of_the_displacement(sweep):
    wing = BeamRodStructure("wing", **GOLAND, sweep_deg=sweep, tip_chord=1.2, elements=8, modes=4)
    rng = np.random.default_rng(3)
    y = rng.uniform(0.5, 5.5, 20)
    x = wing.beam.leading_edge(y) + rng.uniform(0.1, 0.9, 20) * wing.beam.chord(y)
    h = 1e-6
    w_plus, _ = wing.shapes(x + h, y)
    w_minus, _ = wing.shapes(x - h, y)
    _, slope = wing.shapes(x, y)
    np.testing.assert_allclose(slope, (w_plus - w_minus) / (2 * h), rtol=1e-6, atol=1e-8)  # central difference


def test_stations_and_planform_agree_on_the_elastic_axis():
    wing = BeamRodStructure("wing", **GOLAND, elements=8, modes=4)
    eta = np.linspace(0, 1, 17)
    w, slope, twist = wing.stations(eta)
    y = eta * wing.beam.semispan
    w_ea, dwdx = wing.shapes(wing.beam.leading_edge(y) + 0.33 * wing.beam.chord(y), y)
    # the same cubic (deflection) and linear (twist) interpolation of the nodal DOFs, evaluated along two paths:
    # a few roundings of sums of four terms, each at most |phi| <= 0.2: 16 eps of it (measured 0)
    atol = 16 * EPS * np.abs(wing.phi).max()
    np.testing.assert_allclose(w_ea, w, rtol=0, atol=atol)
    np.testing.assert_allclose(dwdx, -twist, rtol=0, atol=atol)  # unswept: nose-up twist lowers the trailing edge
    # at the nodes the interpolation returns the nodal DOFs
    nodes = wing.beam.nodes / wing.beam.length
    w_n, slope_n, twist_n = wing.stations(nodes)
    np.testing.assert_allclose(w_n, wing.phi[0::3].T, rtol=0, atol=atol)  # measured 6e-17
    np.testing.assert_allclose(slope_n, wing.phi[1::3].T, rtol=0, atol=atol)
    np.testing.assert_allclose(twist_n, wing.phi[2::3].T, rtol=0, atol=atol)


@pytest.mark.parametrize("sweep, spindle_sweep", [(0.0, 0.0), (20.0, -10.0)])
def test_rigid_pitch_dofs_reproduce_the_rigid_rotation(sweep, spindle_sweep):
    beam = BeamRodModel(**GOLAND, sweep_deg=sweep, tip_chord=1.2, elements=6)
    r = beam.rigid_pitch_dofs(0.4, spindle_sweep)
    # a rigid rotation strains nothing (r^T K r = 0 to the rounding of the form, conftest.form_atol: measured
    # 0 to 1.5e-7 against 1e-4 across BLAS kernels, |K| 2e8), and the cubic beam represents it exactly on the
    # planform: the Hermite sums of four nodal terms, each at most |w| <= 3.9 m, to 16 eps of it
    assert abs(r @ beam.K_full @ r) <= form_atol(r, beam.K_full, r)
    y = np.linspace(0.0, beam.semispan, 9)
    x = beam.leading_edge(y) + 0.7 * beam.chord(y)
    w, slope = beam.planform_shapes(x, y, np.where(np.arange(beam.n_dof) < 3, 0.0, r)[:, None])
    w_exact, slope_exact = rigid_pitch_field(x, y, 0.4, spindle_sweep)
    inside = beam.beam_coordinates(x, y)[0] > beam.length / beam.elements  # clear of the clamped root element
    np.testing.assert_allclose(w[0, inside], w_exact[inside], rtol=0, atol=16 * EPS * np.abs(w_exact).max())
    np.testing.assert_allclose(slope[0, inside], slope_exact[inside], rtol=0, atol=16 * EPS * np.abs(slope_exact).max())


def test_pitch_inertia_is_the_parallel_axis_sum():
    wing = BeamRodStructure("wing", **GOLAND, elements=8, modes=3)
    spindle = 0.2
    pitch = RigidPitchMode("spindle", structure=wing, spindle=spindle, inertia=5.0)
    c, L = GOLAND["root_chord"], GOLAND["semispan"]
    delta, d = (GOLAND["elastic_axis"] - spindle) * c, (GOLAND["mass_axis"] - GOLAND["elastic_axis"]) * c
    m, I = GOLAND["mass"], GOLAND["inertia"]
    # J = integral of I_cg + m (distance of the mass centre from the spindle)^2, plus the added inertia
    expected = L * (I - m * d**2 + m * (delta + d) ** 2) + 5.0
    # the FE mass integrates the constant sections exactly: left are the rounding of J = r^T M r + 5
    # (conftest.form_atol, 1.1e-14 of J here) and a few of the closed form's (measured 3e-16)
    bound = form_atol(pitch.r, wing.beam.M_full, pitch.r) + 8 * EPS * expected
    assert pitch.pitch_inertia == pytest.approx(expected, rel=0, abs=bound)


def test_inertially_coupled_model_with_all_modes_is_the_coupled_fe_model():
    """With every cantilevered mode kept, the compiled (modes + pitch) system is the full FE model
    on the spindle: same frequencies. This checks the off-diagonal mass through the compiler."""
    beam_kw = dict(GOLAND, elements=4)
    n = 3 * 4
    wing = BeamRodStructure("wing", **beam_kw, modes=n)
    pitch = RigidPitchMode("spindle", structure=wing, spindle=0.25, spindle_sweep_deg=0.0, inertia=2.0)
    g = ae.SystemGraph("stabilator", units="SI")
    g.add(wing)
    g.add(pitch)
    spring = g.add(LinearSpring("actuator", stiffness=4.0e5, quantity="rotation"))
    g.connect(pitch.port, wing.port)
    g.connect(spring.flange_a, g.ground)
    g.connect(spring.flange_b, pitch.pitch)
    ev = g.compile().eigenvalues()
    compiled = np.sort(ev.imag[ev.imag > 0])
    omega, _ = coupled_pitch_modes(wing.beam, n + 1, spindle_x=0.25 * GOLAND["root_chord"], stiffness=4.0e5,
                                   inertia=2.0)
    np.testing.assert_allclose(compiled, omega, rtol=1e-9)


def test_bad_input_is_named():
    with pytest.raises(ae.ParameterError, match="wing.EI must be positive"):
        BeamRodStructure("wing", **dict(GOLAND, EI=-1.0), elements=4, modes=2)
    with pytest.raises(ae.ParameterError, match="wing.mass.eta must increase strictly from 0"):
        BeamRodStructure("wing", **dict(GOLAND, mass={"eta": [0.0, 0.5], "value": [1.0, 2.0]}), elements=4, modes=2)
    with pytest.raises(ae.ParameterError, match="wing.modes must be an integer from 1 to 12"):
        BeamRodStructure("wing", **GOLAND, elements=4, modes=13)
    with pytest.raises(ae.ParameterError, match="wing.elastic_axis: .*trapezoid"):
        BeamRodModel(**dict(GOLAND, elastic_axis={"eta": [0, 1], "value": [0.3, 0.4]}), tip_chord=1.0, elements=4,
                     name="wing")


def pitch_flutter_speeds(n, *, elements=10, stiffness=2.0e5, spindle=0.25):
    """p-k flutter speed of the Goland wing on a spindle (strip theory, sea level) as the inertially
    coupled model (n cantilevered modes + pitch) and as n + 1 coupled normal modes (spring included)."""
    from aeroelastic.aero.strip import strip_gaf
    from aeroelastic.flutter import FrequencyDomainModel, pk_method

    wing = BeamRodStructure("wing", **GOLAND, elements=elements, modes=n)
    pitch = RigidPitchMode("spindle", structure=wing, spindle=spindle)
    M = np.eye(n + 1)
    M[:n, n] = M[n, :n] = pitch.coupling
    M[n, n] = pitch.pitch_inertia
    speeds = np.linspace(60.0, 100.0, 9)
    out = []
    for mass, stiff, modes in ((M, np.diag(np.r_[wing.omega**2, stiffness]), pitch.planform_modes),
                               (np.eye(n + 1), None, None)):
        if modes is None:
            omega, modes = coupled_pitch_modes(wing.beam, n + 1, spindle_x=spindle * GOLAND["root_chord"],
                                               stiffness=stiffness)
            stiff = np.diag(omega**2)
        table = strip_gaf(modes, wing.beam, strips=24)
        model = FrequencyDomainModel(mass, stiff, table, semichord=table.semichord, density=1.225)
        out.append(pk_method(model, speeds).flutter_speed)
    return out


def test_inertially_coupled_and_coupled_normal_modes_agree_within_the_truncation():
    """The seed's comparison: with few modes the two models differ (each truncates differently), and
    the difference falls as modes are added. Measured (10 elements): 0.79 % with 2 cantilevered modes,
    0.032 % with 4, 0.002 % with 8 (docs/lifting-surfaces.md)."""
    differences = []
    for n in (2, 4, 8):
        inertial, normal = pitch_flutter_speeds(n)
        differences.append(abs(inertial / normal - 1))
    assert differences[0] > differences[1] > differences[2]
    assert differences[2] < 1e-4  # both converge to the same flutter speed (77.06 m/s)


def test_the_mass_offset_is_projected_onto_the_normal_of_the_swept_axis():
    # d = (x_m - x_ea) c cos(sweep): the streamwise chord fractions' distance, measured perpendicular to the
    # swept elastic axis. The same difference and cosine on both sides; the chord c_r + (c_t - c_r) y / s at
    # y = eta s rounds 4 times there (eta s / s included) and 2 here, and two products each: 8 half-ulps, 4 eps
    sweep, eta = 30.0, np.array([0.0, 0.5, 1.0])
    beam = BeamRodModel(**GOLAND, sweep_deg=sweep, tip_chord=1.2, elements=4)
    chord = GOLAND["root_chord"] + (1.2 - GOLAND["root_chord"]) * eta
    expected = (GOLAND["mass_axis"] - GOLAND["elastic_axis"]) * chord * np.cos(np.radians(sweep))
    np.testing.assert_allclose(beam.section(eta)[2], expected, rtol=4 * EPS, atol=0)


@pytest.mark.parametrize("spindle_sweep", [25.0, -40.0])
def test_rigid_pitch_field_is_the_hand_written_rotation(spindle_sweep):
    # a unit nose-up rotation about the axis through (x_s, 0) swept by L_s: w = -((x - x_s) cos L_s - y sin L_s),
    # slope -cos L_s, and w = 0 on the axis itself, (x_s + u sin L_s, u cos L_s); one product each: 1e-15 of
    # the coordinates (a few metres)
    x_s, sweep = 0.4, np.radians(spindle_sweep)
    x, y = np.array([0.0, 1.3, 2.0, -0.5]), np.array([0.0, 0.7, 3.1, 5.0])
    w, slope = rigid_pitch_field(x, y, x_s, spindle_sweep)
    np.testing.assert_allclose(w, -((x - x_s) * np.cos(sweep) - y * np.sin(sweep)), rtol=0, atol=1e-14)
    np.testing.assert_allclose(slope, -np.cos(sweep), rtol=0, atol=1e-15)
    u = np.linspace(0.0, 6.0, 5)
    on_axis = rigid_pitch_field(x_s + u * np.sin(sweep), u * np.cos(sweep), x_s, spindle_sweep)[0]
    np.testing.assert_allclose(on_axis, 0.0, rtol=0, atol=1e-14)
