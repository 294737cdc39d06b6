"""Strip theory against the section it is built from and the Goland wing's flutter (Goland 1945)."""

import numpy as np
import pytest

from aeroelastic.aero.section import section_gaf
from aeroelastic.aero.strip import strip_gaf
from aeroelastic.structures.beam_rod import BeamRodModel
from aeroelastic.components import BeamRodStructure
from aeroelastic.errors import ParameterError
from aeroelastic.flutter import FrequencyDomainModel, pk_method
from conftest import EPS

GOLAND = dict(semispan=6.096, root_chord=1.8288, elastic_axis=0.33, mass_axis=0.43, mass=35.71, inertia=8.64,
              EI=9.77e6, GJ=0.99e6)


class RigidSection:
    """Plunge (down) and pitch (nose up) about x_ea of the whole surface, as a shapes object."""

    names, n_modes = ["h", "alpha"], 2

    def __init__(self, x_ea):
        self.x_ea = x_ea

    def shapes(self, x, y):
        x = np.ravel(x)
        return np.stack([-np.ones_like(x), -(x - self.x_ea)]), np.stack([np.zeros_like(x), -np.ones_like(x)])



def strip_magnitude(shapes, beam, k, strips, b_ref=0.5 * 1.8288):
    """The sum of the magnitudes dy_j |T_j|^T |Q_j| |T_j| of the terms of each entry of strip_gaf's sum
    sum_j dy_j T_j^T Q_j T_j (the rigid section's T_j = [[1, x_j - x_ea], [0, 1]] about the midchord x_j): the
    scale of its round-off. Summed by the library or by a test in another order, the n terms (n half-ulps)
    and each term's 3-factor products, 4-term sums, dy_j and section evaluation (at most 16) give on both
    sides 2 (n + 16) half-ulps of it: (n + 16) eps (Higham, 2002, section 3.1)."""
    eta, weight = np.polynomial.legendre.leggauss(strips)
    y = 0.5 * beam.semispan * (eta + 1.0)
    b = 0.5 * np.asarray(beam.chord(y), dtype=float)
    arm = np.abs(np.asarray(beam.leading_edge(y), dtype=float) + b - shapes.x_ea)
    magnitude = 0.0
    for j in range(strips):
        T = np.array([[1.0, arm[j]], [0.0, 1.0]])
        Qs = np.abs(section_gaf(np.asarray(k) * b[j] / b_ref, b=b[j], a=0.0))
        magnitude = magnitude + 0.5 * beam.semispan * weight[j] * np.einsum("am,kab,bn->kmn", T, Qs, T)
    return magnitude


def secant_cos_rtol(beam, sweep):
    """Relative round-off of cos(Lambda_c/4) as strip_gaf finds it, arctan of a secant of the quarter-chord
    line over 2 step = 2e-3 of the span: each end's x (at most 3 roundings of the planform's largest |x|, X)
    over dx = 2 step tan(Lambda), each end's y (2 roundings of values up to the semispan) over 2 step, and
    arctan's and cos' own 4 ulp; cos(arctan t) moves by sin^2(Lambda) times t's relative error."""
    step = 1e-3 * beam.semispan
    X = max(abs(float(beam.leading_edge(s))) + float(beam.chord(s)) for s in (0.0, beam.semispan))
    t_rtol = (6 * X / (2 * step * np.tan(sweep)) + 4 * beam.semispan / (2 * step)) * EPS / 2
    return np.sin(sweep) ** 2 * t_rtol + 4 * EPS

def test_rigid_motion_of_a_rectangular_wing_is_span_times_the_section():
    beam = BeamRodModel(**GOLAND, elements=2)
    k = np.array([0.0, 0.05, 0.3, 1.0])
    table = strip_gaf(RigidSection(0.33 * 1.8288), beam, k, strips=4)
    b = 0.5 * 1.8288
    expected = GOLAND["semispan"] * section_gaf(k, b=b, a=(0.33 * 1.8288 - b) / b)
    # the quadrature integrates a constant exactly: only round-off remains, that of the strips' sum
    # (strip_magnitude) and of the Gauss weights' sum, within n eps of the span (leggauss normalizes them)
    magnitude = strip_magnitude(RigidSection(0.33 * 1.8288), beam, k, 4)
    assert np.all(np.abs(table.Q - expected) <= (4 + 16 + 4) * EPS * magnitude)
    assert table.semichord == b and table.coordinates == ("h", "alpha")


def test_tapered_strips_take_their_own_reduced_frequency():
    """On a tapered wing the steady lift of a unit pitch is 2 pi q times the area (k = 0), and at
    k > 0 each strip's load is the section's at k b(y) / b_ref: compare with a fine midpoint sum."""
    beam = BeamRodModel(**dict(GOLAND, tip_chord=0.9), elements=2)
    shapes = RigidSection(0.0)
    # the taper sweeps the quarter-chord line a little: without the sweep correction here, which
    # test_sweep_correction_is_simple_sweep_theory_on_a_yawed_strip checks on its own
    table = strip_gaf(shapes, beam, [0.0, 0.4], strips=12, sweep_correction=False)
    area = 0.5 * (1.8288 + 0.9) * GOLAND["semispan"]
    # lift = -F_h, Q_h,alpha: 12 Gauss strips integrate the linear chord exactly, so round-off only: the
    # strips' sum (strip_magnitude, no cancellation here) and leggauss' nodes and weights (eigenvalues of the
    # Jacobi matrix, within n eps: n eps of the integral); a wrong chord or lift slope is off by percents
    atol = (12 + 16 + 12) * EPS * strip_magnitude(shapes, beam, [0.0], 12)[0, 0, 1]
    assert -table.Q[0, 0, 1].real == pytest.approx(2 * np.pi * area, rel=0, abs=atol)
    y = (np.arange(4000) + 0.5) / 4000 * GOLAND["semispan"]
    b = 0.5 * beam.chord(y)
    a = -(beam.leading_edge(y) + b) / b  # the pitch axis x = 0 aft of each strip's midchord
    lift = sum(section_gaf(0.4 * bj / 0.9144, b=bj, a=aj)[0, 1] for bj, aj in zip(b, a)) * (y[1] - y[0])
    assert table.Q[1, 0, 1] == pytest.approx(lift, rel=1e-6)  # midpoint rule error (1/4000)^2


def test_goland_flutter_by_strip_theory():
    """Goland (1945): 137.2 m/s at 70.7 rad/s at sea level (rho = 1.225 kg/m^3), strip theory with
    Theodorsen's loads on the exact cantilever; here 20 beam elements and 4 modes."""
    wing = BeamRodStructure("wing", **GOLAND, elements=20, modes=4)
    table = strip_gaf(wing.planform_modes, wing.beam)
    model = FrequencyDomainModel(np.eye(4), np.diag(wing.omega**2), table, semichord=table.semichord, density=1.225)
    result = pk_method(model, np.linspace(100.0, 170.0, 36))
    # speed: 137.29 m/s here, 137.25 m/s converged (40 elements, 80 strips): 0.5 % allows the 4-figure
    # published value and the discretisation
    assert result.flutter_speed == pytest.approx(137.2, rel=5e-3)
    # frequency: 70.09 rad/s here and converged (70.08). Goland's 70.7 rad/s is 0.9 % above the exact
    # solution of his own equations (70.07 rad/s, test_goland_strip_flutter_is_the_exact_beam_solution),
    # so the reference is the modern one: [pub] Patil, Hodges & Cesnik (J. Aircraft 37(5), 2000),
    # 70.2 rad/s, from 2-D finite-state (Peters) inflow that puts their speed (135.6 m/s) 1.2 % below
    # exact Theodorsen: 1 %
    assert 2 * np.pi * result.flutter_frequency_hz == pytest.approx(70.2, rel=1e-2)


def exact_goland_flutter(rho=1.225):
    """Flutter of the uniform Goland wing solved exactly: the bending-torsion differential equations
    of the cantilever with Theodorsen's strip loads, no modes and no elements.

    k method: at a reduced frequency k the loads per unit span are omega^2 A(k) x with
    A = rho b^2 Q(k) / (2 k^2) (Q = section_gaf, x = (h down, alpha nose up)), so
    EI h'''' = lam [(M + A) x]_h and GJ alpha'' = -lam [(M + A) x]_alpha, lam = omega^2 / (1 + i g).
    The transfer matrix expm(C L) of the state (h, h', h'', h''', alpha, alpha') takes the root
    conditions h = h' = alpha = 0 to the free tip's h'' = h''' = alpha' = 0; the 3 x 3 determinant
    vanishes at the eigenvalue lam, and flutter is the k where g = 0. Returns (V in m/s, omega in rad/s).
    """
    from scipy.linalg import expm
    from scipy.optimize import brentq, newton

    L, c = GOLAND["semispan"], GOLAND["root_chord"]
    b, m, EI, GJ = c / 2, GOLAND["mass"], GOLAND["EI"], GOLAND["GJ"]
    S = m * (GOLAND["mass_axis"] - GOLAND["elastic_axis"]) * c   # mass centre aft of the elastic axis
    M = np.array([[m, S], [S, GOLAND["inertia"]]])
    tip = [2, 3, 5]

    def determinant(lam, k):
        B = M + 0.5 * rho * b**2 / k**2 * section_gaf(k, b=b, a=(GOLAND["elastic_axis"] - 0.5) / 0.5)
        C = np.zeros((6, 6), complex)
        C[0, 1] = C[1, 2] = C[2, 3] = C[4, 5] = 1.0
        C[3, [0, 4]] = lam / EI * B[0]
        C[5, [0, 4]] = -lam / GJ * B[1]
        return np.linalg.det(expm(C * L)[np.ix_(tip, tip)])

    def damping_and_omega(k):
        lam = newton(lambda value: determinant(value, k), 70.0**2, tol=1e-10, maxiter=100)  # torsion branch
        omega2 = 1.0 / (1.0 / lam).real
        return omega2 * (1.0 / lam).imag, np.sqrt(omega2)

    k_flutter = brentq(lambda k: damping_and_omega(k)[0], 0.44, 0.50, xtol=1e-12)
    omega = damping_and_omega(k_flutter)[1]
    return omega * b / k_flutter, omega


def test_goland_strip_flutter_is_the_exact_beam_solution():
    """The exact solution of Goland's equations (uniform cantilever, Theodorsen strips) is 137.26 m/s
    at 70.07 rad/s: Goland's speed, 137.2 m/s, to 0.04 %, but not his 70.7 rad/s (0.9 % above). The
    library's beam elements, modes and Gauss strips converge to the exact solution."""
    speed, omega = exact_goland_flutter()
    assert speed == pytest.approx(137.2, rel=1e-3)    # [pub] Goland 1945, four figures
    assert omega == pytest.approx(70.07, rel=1e-3)    # not 70.7: the same equations solved exactly
    wing = BeamRodStructure("wing", **GOLAND, elements=40, modes=4)
    table = strip_gaf(wing.planform_modes, wing.beam, np.linspace(0.0, 1.0, 41), strips=60)
    model = FrequencyDomainModel(np.eye(4), np.diag(wing.omega**2), table, semichord=table.semichord,
                                 density=1.225)
    result = pk_method(model, np.linspace(130.0, 145.0, 16))
    # 4 modes: 0.02 % from 8 modes (docs/lifting-surfaces.md); 40 elements and 60 strips converged
    # to 1e-4; the table's interpolation in k: 1e-4. Measured 137.25 m/s at 70.08 rad/s.
    assert result.flutter_speed == pytest.approx(speed, rel=5e-4)
    assert 2 * np.pi * result.flutter_frequency_hz == pytest.approx(omega, rel=5e-4)


def test_strip_theory_refuses_compressible_flow():
    beam = BeamRodModel(**GOLAND, elements=2)
    with pytest.raises(ParameterError, match="strip theory here is incompressible"):
        strip_gaf(RigidSection(0.0), beam, [0.0, 1.0], mach=0.5)


def test_rt_jones_lift_deficiency_moves_goland_flutter_by_its_approximation_error():
    """R.T. Jones' two-lag C(k) (2.3 % from Theodorsen's at the flutter k = 0.47, measured) gives
    137.67 m/s against Theodorsen's 137.29: 0.3 %, inside a 1 % bound."""
    wing = BeamRodStructure("wing", **GOLAND, elements=20, modes=4)
    speeds = np.linspace(100.0, 170.0, 36)
    out = []
    for circulation in ("theodorsen", "rt_jones"):
        table = strip_gaf(wing.planform_modes, wing.beam, circulation=circulation)
        model = FrequencyDomainModel(np.eye(4), np.diag(wing.omega**2), table, semichord=table.semichord,
                                     density=1.225)
        out.append(pk_method(model, speeds).flutter_speed)
    assert out[1] == pytest.approx(out[0], rel=1e-2)
    assert out[1] != pytest.approx(out[0], rel=1e-4)  # the approximation is really used


def test_sweep_correction_is_simple_sweep_theory_on_a_yawed_strip():
    """A swept wing of constant chord in rigid plunge and pitch: each streamwise strip is part of a
    yawed infinite wing, whose loads per unit span are cos(Lambda) times the unswept section's at the
    same streamwise k (simple sweep theory: V cos(Lambda) on the normal section of semichord
    b cos(Lambda)); the lift slope is 2 pi cos(Lambda) per streamwise angle of attack."""
    sweep = 30.0
    beam = BeamRodModel(**dict(GOLAND, sweep_deg=sweep), elements=2)
    k = np.array([0.0, 0.1, 0.5])
    x_axis = 0.33 * 1.8288
    shapes = RigidSection(x_axis)   # pitch about the y axis through the root's elastic axis
    table = strip_gaf(shapes, beam, k, strips=8)
    b = 0.5 * 1.8288
    y, weight = np.polynomial.legendre.leggauss(8)
    y, weight = 0.5 * GOLAND["semispan"] * (y + 1), 0.5 * GOLAND["semispan"] * weight
    expected = np.zeros_like(table.Q)
    for yj, wj in zip(y, weight):
        a = (x_axis - beam.leading_edge(yj) - b) / b   # the pitch axis aft of this strip's midchord
        expected += wj * np.cos(np.radians(sweep)) * section_gaf(k, b=b, a=a)
    # the library's sum over the same 8 Gauss strips in its own order (strip_magnitude), and its cosine of
    # the sweep from the quarter-chord secant on every strip (secant_cos_rtol of each term) against the exact
    # angle's here; a wrong sweep factor is off by percents
    magnitude = strip_magnitude(shapes, beam, k, 8)
    atol = ((8 + 16) * EPS + secant_cos_rtol(beam, np.radians(sweep))) * magnitude
    assert np.all(np.abs(table.Q - expected) <= atol)
    unswept = strip_gaf(shapes, beam, k, strips=8, sweep_correction=False)
    assert np.all(np.abs(table.Q - np.cos(np.radians(sweep)) * unswept.Q) <= atol)


def test_swept_strip_theory_against_the_doublet_lattice():
    """A Goland section on a 15 m semispan (aspect ratio 16) swept 30 deg: strip theory with the sweep
    correction against the doublet lattice (4 x 30 boxes, user GAF cache), p-k at sea level."""
    from aeroelastic.aero.dlm import beam_surface_gaf

    k = np.array([0.0, 0.01, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5])
    speeds = np.linspace(40.0, 120.0, 41)
    gap = {}
    for sweep in (0.0, 30.0):
        wing = BeamRodStructure("wing", **dict(GOLAND, semispan=15.0, sweep_deg=sweep), elements=20, modes=4)

        def flutter(table):
            model = FrequencyDomainModel(np.eye(4), np.diag(wing.omega**2), table, semichord=table.semichord,
                                         density=1.225)
            return pk_method(model, speeds).flutter_speed

        lattice = flutter(beam_surface_gaf(wing.planform_modes, wing.beam, k, chordwise=4, spanwise=30))
        gap[sweep] = [flutter(strip_gaf(wing.planform_modes, wing.beam, k, sweep_correction=corrected)) / lattice - 1
                      for corrected in (True, False)]
    # Strip theory has no tip relief: unswept it is 4.6 % under the lattice (5.8 % on 6 x 45 boxes).
    # Swept 30 deg, with the correction it is 5.8 % under (6.9 % on 6 x 45): the unswept wing's own
    # 3-D gap plus what simple sweep theory leaves out (root and tip of a swept wing), bounded by 2 %;
    # without it, 11.3 % under (12.4 %), more than twice the unswept gap.
    assert gap[0.0][0] == gap[0.0][1] and -0.07 < gap[0.0][0] < 0.0
    assert abs(gap[30.0][0]) < abs(gap[0.0][0]) + 0.02
    assert abs(gap[30.0][1]) > 2 * abs(gap[0.0][0])


def test_a_tapered_swept_wing_takes_the_cosine_of_its_quarter_chord_sweep():
    # with taper the quarter-chord line is not parallel to the leading edge or the elastic axis: by hand,
    # x_c/4(y) = x_ea c_r + y tan(Lambda_ea) + (1/4 - x_ea) c(y), so tan(Lambda_c/4) = tan(Lambda_ea) +
    # (1/4 - x_ea) (c_t - c_r) / semispan (Lambda_c/4 = 30.5 deg here, the leading edge's 31.9 deg). The
    # correction's angle is a secant over 1e-3 of the span of a straight line: its round-off secant_cos_rtol,
    # the test's tan, arctan and cos 4 ulp each, on every strip's term (strip_magnitude), and the two sums
    sweep, tip = 30.0, 1.0
    beam = BeamRodModel(**dict(GOLAND, sweep_deg=sweep, tip_chord=tip), elements=2)
    tan_qc = np.tan(np.radians(sweep)) + (0.25 - GOLAND["elastic_axis"]) * (tip - GOLAND["root_chord"]) \
        / GOLAND["semispan"]
    assert abs(np.degrees(np.arctan(tan_qc)) - beam.leading_edge_sweep_deg) > 1.0
    k = np.array([0.0, 0.1, 0.5])
    shapes = RigidSection(0.33 * 1.8288)
    corrected = strip_gaf(shapes, beam, k, strips=8)
    plain = strip_gaf(shapes, beam, k, strips=8, sweep_correction=False)
    magnitude = strip_magnitude(shapes, beam, k, 8)
    atol = ((8 + 16 + 12) * EPS + secant_cos_rtol(beam, np.arctan(tan_qc))) * magnitude
    assert np.all(np.abs(corrected.Q - np.cos(np.arctan(tan_qc)) * plain.Q) <= atol)
