import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import exp1

from aeroelastic.aero.section import section_gaf, section_matrices
from aeroelastic.aero.theodorsen import rt_jones, theodorsen
from aeroelastic.errors import ParameterError
from conftest import EPS

ALL = ("h", "alpha", "beta")


def theodorsen_lift_moment(k, *, rho, V, b, a, h0, alpha0):
    """Hand-written Theodorsen plunge/pitch loads (h down, alpha nose up).

    L (up) = pi rho b^2 (hdd + V alphad - b a alphadd)
             + 2 pi rho V b C (hd + V alpha + b (1/2 - a) alphad)
    M (nose up, about the elastic axis)
           = pi rho b^2 (b a hdd - V b (1/2 - a) alphad - b^2 (1/8 + a^2) alphadd)
             + 2 pi rho V b^2 (a + 1/2) C (hd + V alpha + b (1/2 - a) alphad)
    """
    omega = k * V / b
    C = theodorsen(k)
    hd, hdd = 1j * omega * h0, -(omega**2) * h0
    ad, add = 1j * omega * alpha0, -(omega**2) * alpha0
    wake = hd + V * alpha0 + b * (0.5 - a) * ad
    L = np.pi * rho * b**2 * (hdd + V * ad - b * a * add) + 2 * np.pi * rho * V * b * C * wake
    M = (
        np.pi * rho * b**2 * (b * a * hdd - V * b * (0.5 - a) * ad - b**2 * (1 / 8 + a**2) * add)
        + 2 * np.pi * rho * V * b**2 * (a + 0.5) * C * wake
    )
    return L, M


def theodorsen_load_magnitudes(k, *, rho, V, b, a, h0, alpha0):
    """The sums of the magnitudes of the terms theodorsen_lift_moment adds: the scale of its round-off."""
    omega, C = k * V / b, abs(theodorsen(k))
    hd, hdd, ad, add = omega * abs(h0), omega**2 * abs(h0), omega * abs(alpha0), omega**2 * abs(alpha0)
    wake = hd + V * abs(alpha0) + b * abs(0.5 - a) * ad
    L = np.pi * rho * b**2 * (hdd + V * ad + b * abs(a) * add) + 2 * np.pi * rho * V * b * C * wake
    M = (np.pi * rho * b**2 * (b * abs(a) * hdd + V * b * abs(0.5 - a) * ad + b**2 * (1 / 8 + a**2) * add)
         + 2 * np.pi * rho * V * b**2 * abs(a + 0.5) * C * wake)
    return np.array([L, M])


@pytest.mark.parametrize("a", [-0.5, 0.0, 0.3])
@pytest.mark.parametrize("k", [0.0, 0.05, 0.3, 1.0, 4.0])
def test_plunge_pitch_against_hand_formulas(a, k):
    rho, V, b = 1.225, 40.0, 0.7
    q = 0.5 * rho * V**2
    Q = section_gaf(k, b=b, a=a)
    for x in ([1.0, 0.0], [0.0, 1.0], [0.02, -0.03]):
        L, M = theodorsen_lift_moment(k, rho=rho, V=V, b=b, a=a, h0=x[0], alpha0=x[1])
        F = q * Q @ np.array(x)
        # the same terms with the same C(k) grouped otherwise: at most 15 roundings each side (products of up
        # to 7 factors, complex products, 5 sums, the GAF's q and x), each of the terms' magnitudes, which the
        # moment may cancel to a fraction of them: 30 half-ulps, 15 eps of those magnitudes; a wrong sign or
        # factor of one term is off by that term
        scale = theodorsen_load_magnitudes(k, rho=rho, V=V, b=b, a=a, h0=x[0], alpha0=x[1])
        assert np.all(np.abs(F - [-L, M]) <= 15 * EPS * scale)


def test_quasi_steady_limit():
    b, a = 2.0, -0.2
    Q0 = section_gaf(0.0, b=b, a=a)
    # F_h = -L = q Q_h,alpha alpha and L = q (2 b) 2 pi alpha: Q_h,alpha(0) = -4 pi b
    expected = [[0, -4 * np.pi * b], [0, 4 * np.pi * b**2 * (a + 0.5)]]
    # C(0) = 1 exactly, and the entries are these products of pi, b and a (measured: equal); 1e-14 is
    # under 2 ulps of the largest entry (25)
    np.testing.assert_allclose(Q0, expected, atol=1e-14)
    # the lift acts at the quarter chord: moment arm b (a + 1/2)
    assert np.isclose(Q0[1, 1] / -Q0[0, 1], b * (a + 0.5))
    # and C(k) -> 1 smoothly: Q(k) - Q(0) = O(k ln k)
    assert np.abs(section_gaf(1e-6, b=b, a=a) - Q0).max() < 1e-3


@pytest.mark.parametrize("c", [-0.4, 0.0, 0.5, 0.8])
def test_steady_flap_lift_and_moment(c):
    """Steady thin-airfoil results for a plain flap.

    With Theodorsen's T10 = sqrt(1 - c^2) + arccos(c), the steady lift is
    2 pi rho V b (T10 V beta / pi), i.e. C_L_beta = 2 T10
    = 2 (pi - theta_h + sin theta_h) with the Glauert hinge angle
    theta_h = arccos(-c) (x = -b cos theta). The classical quarter-chord
    moment is C_m_beta = -(1/2) sin(theta_h) (1 - cos(theta_h))
    = -(1/2) sqrt(1 - c^2) (1 + c).
    """
    b = 1.5
    Q0 = section_gaf(0.0, b=b, a=-0.5, c=c, coordinates=ALL).real
    theta_h = np.arccos(-c)
    cl_beta = -Q0[0, 2] / (2 * b)
    # the library's C_L_beta is -(-4 pi b)(T10 / pi) / (2 b), T10 = sqrt(1 - c^2) + arccos(c) formed as the
    # second line writes it: 4 roundings apart from it (4 pi b, T10 / pi, the product, the quotient), 2 eps.
    # Against the Glauert form: arccos(-c), arccos(c) and sin, each within 4 ulp (numpy's SIMD paths
    # included) of values below pi, whose ulp is 2 eps: 24 eps, and the sums and products (8 half-ulps of
    # values up to 2 pi): 32 eps absolute
    assert np.isclose(cl_beta, 2 * (np.pi - theta_h + np.sin(theta_h)), rtol=0, atol=32 * EPS)
    assert np.isclose(cl_beta, 2 * (np.sqrt(1 - c**2) + np.arccos(c)), rtol=2 * EPS, atol=0)
    cm_beta = Q0[1, 2] / (2 * b) ** 2
    # the library's -2 (T4 + T10) b^2 / (2 b)^2 (the pitch's r is 0 at a = -1/2): T4 + T10 = sqrt(1 - c^2)
    # (1 + c) with the same arccos added and taken off, 6 roundings of terms below pi (ulp 2 eps): 12 eps;
    # the Glauert form's theta_h (4 ulp of ~2, 8 eps) carried by sin and cos (slopes <= 1) and their own 4 ulp
    # (2 eps each) and the three products and difference, halved: 12 eps; 24 eps absolute
    assert np.isclose(cm_beta, -0.5 * np.sin(theta_h) * (1 - np.cos(theta_h)), rtol=0, atol=24 * EPS)


def test_split_reproduces_gaf():
    b, a, c = 0.127, -0.5, 0.5
    m = section_matrices(b, a, c, ALL)
    k = np.linspace(0, 3, 13)
    for circulation, C in [("theodorsen", theodorsen(k)), ("rt_jones", rt_jones(k))]:
        Q = section_gaf(k, b=b, a=a, c=c, coordinates=ALL, circulation=circulation)
        for j, kj in enumerate(k):
            p = 1j * kj
            ref = m.A0 + m.A1 * p + m.A2 * p**2 + C[j] * np.outer(m.r, m.s0 + m.s1 * p)
            # the split's terms summed against the GAF's own assembly, which multiplies C r first: each side
            # at most 10 roundings (two complex products of ~3 each, the powers of p, three sums) of the terms'
            # magnitudes; the exact zeros of the plunge column are zero on both sides
            magnitude = (np.abs(m.A0) + np.abs(m.A1) * kj + np.abs(m.A2) * kj**2
                         + abs(C[j]) * np.outer(np.abs(m.r), np.abs(m.s0) + np.abs(m.s1) * kj))
            assert np.all(np.abs(Q[j] - ref) <= 10 * EPS * magnitude)
    for name in ("A0", "A1", "A2", "r", "s0", "s1"):
        assert np.isrealobj(getattr(m, name))


def test_plunge_pitch_split_as_documented():
    b, a = 3.0, 0.2
    m = section_matrices(b, a)
    pi = np.pi
    A2 = 2 * pi * np.array([[-1, a * b], [a * b, -(b**2) * (1 / 8 + a**2)]])
    np.testing.assert_allclose(m.A2, A2)
    np.testing.assert_allclose(m.A1, -2 * pi * b * np.array([[0, 1], [0, (0.5 - a) * b]]))
    np.testing.assert_array_equal(m.A0, 0)
    np.testing.assert_allclose(m.r, 4 * pi * b * np.array([-1, b * (a + 0.5)]))
    np.testing.assert_allclose(m.s0, [0, 1])
    np.testing.assert_allclose(m.s1, [1 / b, 0.5 - a])


@pytest.mark.parametrize("a, c", [(-0.5, 0.5), (0.3, -0.2), (0.0, 0.9)])
def test_apparent_mass_symmetric_positive_definite(a, c):
    A2 = section_matrices(0.4, a, c, ALL).A2
    # symmetric by construction: the plunge pairs are one assignment, and the pitch-flap pair is
    # 2 (T7 + (c - a) T1) b^2 against -4 T13 b^2 with T13 = (-T7 - (c - a) T1) / 2: the same roundings up to
    # exact negations and powers of 2, so exactly symmetric
    np.testing.assert_array_equal(A2, A2.T)
    assert np.all(np.linalg.eigvalsh(-A2) > 0)


@pytest.mark.parametrize("c", [-0.6, 0.1, 0.7])
def test_circulatory_vectors_by_quadrature(c):
    """r and s against the flat-plate loading and the Kutta weighting.

    The C(k) part of the load has the flat-plate distribution
    (r_h / (pi b)) sqrt((b - x)/(b + x)) (downward force per length), and the
    effective downwash angle is (1/(pi b V)) int w sqrt((b + x)/(b - x)) dx.
    The plunge row of A2 is -(4/b^2) int z_j sqrt(b^2 - x^2) dx (apparent
    mass of the plate: 2 rho int z_j sqrt(b^2 - x^2) dx).
    """
    b, a = 1.0, -0.3
    m = section_matrices(b, a, c, ALL)
    kutta = lambda u: np.sqrt((1 + u) / (1 - u))  # noqa: E731
    plate = lambda u: np.sqrt((1 - u) / (1 + u))  # noqa: E731

    def integral(f, lo, hi):
        return quad(f, lo, hi, limit=200)[0]

    assert np.isclose(m.s0[2], integral(kutta, c, 1) / np.pi, rtol=1e-8)
    assert np.isclose(m.s1[2], integral(lambda u: (u - c) * kutta(u), c, 1) / np.pi, rtol=1e-8)
    r_density = m.r[0] / np.pi
    assert np.isclose(m.r[1], r_density * integral(lambda u: (u - a) * plate(u), -1, 1), rtol=1e-8)
    assert np.isclose(m.r[2], r_density * integral(lambda u: (u - c) * plate(u), c, 1), rtol=1e-8)
    hinge_mass = quad(lambda u: (u - c) * np.sqrt(1 - u * u), c, 1)[0]
    assert np.isclose(m.A2[0, 2], -4 * hinge_mass, rtol=1e-10)


def test_hinge_at_leading_edge_is_pitch_about_leading_edge():
    """c -> -1: beta rotates the whole plate about x = -b.

    Pitch about the leading edge is alpha = beta with h = (1 + a) b beta, and
    the hinge moment is M_alpha + (1 + a) b F_h, i.e. Q_beta = T^T Q T with
    T mapping beta onto (h, alpha).
    """
    b, a = 0.8, 0.25
    k = np.array([0.0, 0.2, 1.5])
    Q = section_gaf(k, b=b, a=a, c=-1 + 1e-12, coordinates=ALL)
    T = np.array([[1, 0, (1 + a) * b], [0, 1, 1]])
    Qha = Q[:, :2, :2]
    expected = np.einsum("ji,kjl,lm->kim", T, Qha, T)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(Q, expected, rtol=0, atol=2e-5 * scale)


def test_flap_terms_vanish_as_hinge_reaches_trailing_edge():
    # the flap lift 2 T10 ~ 4 sqrt(2 (1 - c)) is the slowest term to vanish
    b, a = 1.0, -0.5
    k = np.array([0.0, 0.3, 2.0])
    gaps = np.array([1e-6, 1e-10, 1e-14])
    sizes = []
    for gap in gaps:
        Q = section_gaf(k, b=b, a=a, c=1 - gap, coordinates=ALL)
        # the plunge-pitch block does not involve the flap's terms: the same operations on the same
        # numbers, entry by entry, exact
        np.testing.assert_array_equal(Q[:, :2, :2], section_gaf(k, b=b, a=a))
        sizes.append(max(np.abs(Q[:, 2, :]).max(), np.abs(Q[:, :, 2]).max()))
    np.testing.assert_allclose(sizes / np.sqrt(gaps), 4 * np.sqrt(2) * 2, rtol=1e-2)
    assert sizes[-1] < 2e-6


def _vortex_lattice_gaf(k, b, a, c, n):
    """Independent check: frequency-domain lumped-vortex model (V = rho = 1).

    Bound vortices at panel quarter points, collocation at three-quarter
    points, hinge on a panel edge, and the shed wake
    gamma_w = -(ik/b) Gamma exp(-ik (x - b)/b) integrated exactly with E1.
    Loads from the unsteady Bernoulli jump rho (V gamma + d/dt int gamma).
    """
    n1 = int(round(n * (c + 1) / 2))
    edges = np.concatenate([np.linspace(-b, c * b, n1 + 1), np.linspace(c * b, b, n - n1 + 1)[1:]])
    x0, x1 = edges[:-1], edges[1:]
    dx = x1 - x0
    xv, xc = x0 + dx / 4, x0 + 3 * dx / 4
    shapes = [np.ones_like, lambda x: x - a * b, lambda x: np.maximum(x - c * b, 0.0)]
    slopes = [np.zeros(n), np.ones(n), (xc > c * b).astype(float)]
    A = -1 / (2 * np.pi * (xc[:, None] - xv[None, :]))
    if k > 0:
        d = (b - xc) * k / b
        A = A - (1j * k / b / (2 * np.pi)) * (np.exp(1j * d) * exp1(1j * d))[:, None]
    W = np.stack([1j * (k / b) * z(xc) + s for z, s in zip(shapes, slopes)], axis=1)
    G = np.linalg.solve(A, -W)
    before = np.cumsum(G, axis=0) - G
    Q = np.empty((3, 3), complex)
    for i, z in enumerate(shapes):
        # the shapes are linear on each panel, so the midpoint rule is exact
        unsteady = (dx * z((x0 + x1) / 2)) @ before + ((x1 - xv) * z((xv + x1) / 2)) @ G
        Q[i] = -2 * (z(xv) @ G + 1j * (k / b) * unsteady)
    return Q


@pytest.mark.parametrize("a, c", [(-0.3, 0.5), (0.4, 0.2)])
@pytest.mark.parametrize("k", [0.0, 0.2, 1.0])
def test_flapped_section_against_vortex_lattice(a, c, k):
    # the lattice error decays like n**-1/2; Richardson-extrapolate it
    coarse = _vortex_lattice_gaf(k, 1.0, a, c, 400)
    fine = _vortex_lattice_gaf(k, 1.0, a, c, 800)
    lattice = (np.sqrt(2) * fine - coarse) / (np.sqrt(2) - 1)
    Q = section_gaf(k, b=1.0, a=a, c=c, coordinates=ALL)
    err = np.abs(lattice - Q)
    assert np.all(err <= 3e-3 * np.abs(Q) + 1e-3)


def test_subsets_select_consistently():
    b, a, c = 0.5, -0.1, 0.6
    k = np.array([0.0, 0.4, 1.2])
    full = section_gaf(k, b=b, a=a, c=c, coordinates=ALL)
    for coords in [("beta", "h"), ("alpha",), ("alpha", "beta", "h"), ("h", "alpha")]:
        idx = [ALL.index(n) for n in coords]
        sub = section_gaf(k, b=b, a=a, c=c, coordinates=coords)
        np.testing.assert_array_equal(sub, full[:, idx][:, :, idx])
        m = section_matrices(b, a, c, coords)
        assert m.coordinates == coords
        assert m.A2.shape == (len(coords), len(coords))
    # c is irrelevant without the flap
    np.testing.assert_array_equal(section_gaf(k, b=b, a=a), full[:, :2, :2])


def test_shapes_scalar_and_array():
    assert section_gaf(0.3, b=1, a=0).shape == (2, 2)
    assert section_gaf([0.3], b=1, a=0).shape == (1, 2, 2)
    assert section_gaf(np.linspace(0, 1, 5), b=1, a=0, c=0.5, coordinates=ALL).shape == (5, 3, 3)


def test_circulation_options():
    k = np.array([0.1, 0.7])
    ref = section_gaf(k, b=1, a=0.1, circulation="rt_jones")
    np.testing.assert_array_equal(section_gaf(k, b=1, a=0.1, circulation=rt_jones), ref)
    assert not np.allclose(section_gaf(k, b=1, a=0.1, circulation="wp_jones"), ref)
    quasi_steady = section_gaf(k, b=1, a=0.1, circulation=lambda k: np.ones_like(k))
    m = section_matrices(1, 0.1)
    p = 0.7j
    assert np.allclose(quasi_steady[1], m.A0 + m.A1 * p + m.A2 * p**2 + np.outer(m.r, m.s0 + p * m.s1))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(b=0.0, a=0), r"b \(semichord\) must be > 0"),
        (dict(b=np.nan, a=0), "b must be finite"),
        (dict(b=1, a="x"), "a must be a real number"),
        (dict(b=1, a=0, c=1.0, coordinates=ALL), r"-1 < c < 1; got 1\.0"),
        (dict(b=1, a=0, coordinates=ALL), "coordinate 'beta' .* needs the hinge position c"),
        (dict(b=1, a=0, coordinates=("h", "theta")), r"unknown coordinate 'theta'; choose from"),
        (dict(b=1, a=0, coordinates=("h", "h")), "must be unique"),
        (dict(b=1, a=0, coordinates="alpha"), r"got the string 'alpha': write \('alpha',\)"),
        (dict(b=1, a=0, coordinates=()), "at least one"),
        (dict(b=1, a=0, circulation="sears"), "circulation must be one of"),
        (dict(b=1, a=0, circulation=lambda k: 1.0), "one value per k"),
    ],
)
def test_invalid_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        section_gaf([0.1, 0.2], **kwargs)


def test_invalid_k():
    with pytest.raises(ValueError, match=r"k\[1\] = -0\.2"):
        section_gaf([0.1, -0.2], b=1, a=0)
    with pytest.raises(ValueError, match="1-D"):
        section_gaf([[0.1, 0.2]], b=1, a=0)


def test_errors_are_parameter_errors():
    with pytest.raises(ParameterError):
        section_matrices(-1.0, 0.0)
