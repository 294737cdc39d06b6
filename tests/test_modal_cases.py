"""Case files with a [modal] structure and a [gaf] table, and [section] cases with
[aero] model = "roger" and given lags: linear flutter by the k, p-k and state-space
methods against Fung's bridge (the project's reference cases.md, section 2), and the
errors of bad [modal] / [gaf] input.

Reference (Fung 1955, ch. 6; cases.md section 2): b = 30 ft, mu = 40, a = 0,
x_alpha = 0, r_alpha2 = 0.6222, omega_h^2 = 0.775, omega_alpha^2 = 2.41 (rad/s)^2,
rho = 0.002378 slug/ft^3: flutter 161.76 ft/s at 0.1993 Hz, divergence 232.3 ft/s.
"""

import textwrap

import numpy as np
import pytest

from aeroelastic.aero.gaf import GafTable
from aeroelastic.aero.section import section_gaf
from aeroelastic.casefiles.loader import load_case
from aeroelastic.errors import AeroelasticError, FileFormatError, ParameterError
from aeroelastic.flutter.analysis import case_flutter

# Fung's bridge (cases.md section 2)
B, MU, A, R_ALPHA2, OMEGA_H2, OMEGA_ALPHA2, RHO = 30.0, 40.0, 0.0, 0.6222, 0.775, 2.41, 0.002378
MASS = MU * np.pi * RHO * B**2  # slug/ft: m = mu pi rho b^2
INERTIA = MASS * R_ALPHA2 * B**2  # slug ft^2/ft: I_alpha = m r_alpha2 b^2
M = np.diag([MASS, INERTIA])
K = np.diag([MASS * OMEGA_H2, INERTIA * OMEGA_ALPHA2])

FLUTTER_SPEED, FLUTTER_HZ, DIVERGENCE_SPEED = 161.76, 0.1993, 232.3  # ft/s, Hz, ft/s
CROSSING_RTOL = 1e-6  # relative tolerance of the flutter and divergence speeds (the methods' default)
# the closed form behind the published 232.3: U_D = sqrt(mu r_alpha2 / (1 + 2a)) b omega_alpha
DIVERGENCE_EXACT = np.sqrt(MU * R_ALPHA2 / (1 + 2 * A)) * B * np.sqrt(OMEGA_ALPHA2)  # 232.3404 ft/s
# A coarse sweep keeps the file fast: every method refines the damping crossing
# between sweep points, and [100, 250] brackets flutter (161.8) and divergence (232.3).
# (The k method on a table sweeps the tabulated k instead and ignores it.)
SPEEDS = "[100.0, 250.0, 7]"

# The table: Theodorsen's exact section Q(k) on k = 0, 0.025, ..., 1 (41 points, the
# grid TypicalSection fits its own Roger models on); flutter is at k_F = 1/4.305 = 0.232.
K_GRID = np.linspace(0.0, 1.0, 41)


def _matrix(a):
    return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in row) + "]" for row in np.atleast_2d(a)) + "]"


def modal_case(directory, gaf_line, *, coordinates='["h", "alpha"]', mass=M, stiffness=K):
    """Write a [modal] + [gaf] case to `directory`/case.toml and return its path."""
    coords = "" if coordinates is None else f"coordinates = {coordinates}\n"
    text = (
        'name = "fung-modal"\nunits = "US"\n\n'
        f"[modal]\n{coords}mass = {_matrix(mass)}\nstiffness = {_matrix(stiffness)}\n\n"
        f"[gaf]\n{gaf_line}\nn_lags = 4\nk_max = 0.5\n\n"
        f"[flight]\ndensity = {RHO!r}\n\n[flutter]\nspeeds = {SPEEDS}\n"
    )
    path = directory / "case.toml"
    path.write_text(text)
    return path


SECTION = """
name = "fung-bridge-roger"
units = "US"

[section]
b = 30.0
mu = 40.0
a = 0.0
x_alpha = 0.0
r_alpha2 = 0.6222
omega_h = 0.88034084     # rad/s, sqrt(0.775)
omega_alpha = 1.55241747 # rad/s, sqrt(2.41)
rho = 0.002378

[aero]
{aero}

[flutter]
speeds = {speeds}
"""


def section_case(directory, aero):
    path = directory / "section.toml"
    path.write_text(textwrap.dedent(SECTION).format(aero=aero, speeds=SPEEDS))
    return path


def fung_table(names=("h", "alpha"), **kwargs):
    """Fung's exact section Q(k) tabulated on K_GRID, its coordinates labelled `names`."""
    return GafTable.from_function(lambda k: section_gaf(k, b=B, a=A, **kwargs), K_GRID,
                                  coordinates=names, semichord=B)


@pytest.fixture(scope="module")
def tables(tmp_path_factory):
    """The Fung table written as npz and csv (GafTable's own writers) to one directory."""
    directory = tmp_path_factory.mktemp("gaf")
    table = fung_table()
    table.save_npz(directory / "fung.npz")
    table.to_csv(directory / "fung.csv")
    return directory


@pytest.fixture(scope="module")
def modal_results(tables):
    """{fmt: {method: FlutterResult}} of the [modal] Fung case read from npz and from csv."""
    out = {}
    for fmt in ("npz", "csv"):
        case = load_case(modal_case(tables, f'{fmt} = "fung.{fmt}"'))  # relative to the case file
        out[fmt] = {method: case_flutter(case, method, None) for method in ("k", "pk", "statespace")}
    return out


# --- 1. Fung's bridge as a [modal] case with a tabulated GAF -------------------------------

@pytest.mark.parametrize("fmt", ["npz", "csv"])
@pytest.mark.parametrize("method", ["k", "pk"])
def test_modal_table_k_and_pk_match_fung(modal_results, fmt, method):
    # 0.2 %: k and p-k use the table's cubic-spline interpolation of the exact
    # Theodorsen Q(k); that interpolation is the only difference from the exact
    # section (test_modal_table_matches_the_exact_section), and the published values
    # carry 4-5 digits. Measured (both formats): k and p-k 161.7629 ft/s (+0.002 %),
    # 0.199335 Hz (+0.018 %), divergence 232.340 ft/s (+0.017 %).
    result = modal_results[fmt][method]
    assert result.flutter_speed == pytest.approx(FLUTTER_SPEED, rel=2e-3)
    assert result.flutter_frequency_hz == pytest.approx(FLUTTER_HZ, rel=2e-3)
    assert result.divergence_speed == pytest.approx(DIVERGENCE_SPEED, rel=2e-3)


@pytest.mark.parametrize("fmt", ["npz", "csv"])
def test_modal_table_statespace_matches_fung(modal_results, fmt):
    # The state-space model is the 4-lag Roger fit ([gaf] n_lags = 4, k_max = 0.5) of
    # the table; the k method on the same table is the standard solution it
    # approximates. Measured: 161.7716 against 161.7629 ft/s (+5.4e-5), 0.199332
    # against 0.199335 Hz (-1.5e-5); divergence 232.34042 against the closed form
    # 232.34042 (6e-10: a Roger fit holds Q(0) exactly). Tolerances: 2e-4 and 1e-4
    # (about 4x the fit's error), 1e-6. The seed's 1 % would let a lag rate 10 % off
    # pass: that moves this flutter by -0.14 % (x1.1) / +0.05 % (x0.9) and its
    # frequency by -0.29 % / +0.38 % (measured), each outside these bounds
    # (test_statespace.py::test_a_lag_ten_percent_off_fails_the_state_space_check).
    result, standard = modal_results[fmt]["statespace"], modal_results[fmt]["k"]
    assert result.flutter_speed == pytest.approx(standard.flutter_speed, rel=2e-4)
    assert result.flutter_frequency_hz == pytest.approx(standard.flutter_frequency_hz, rel=1e-4)
    assert result.divergence_speed == pytest.approx(DIVERGENCE_EXACT, rel=1e-6)


@pytest.mark.parametrize("method", ["k", "pk", "statespace"])
def test_npz_and_csv_give_the_same_answer(tables, modal_results, method):
    # the CSV is written with 17 significant digits, which round-trip a double: both files hold the
    # same table to the last bit, so both runs do the same operations on the same numbers
    read = [load_case(modal_case(tables, f'{fmt} = "fung.{fmt}"')).extras["gaf"] for fmt in ("npz", "csv")]
    np.testing.assert_array_equal(read[0].Q, read[1].Q)
    np.testing.assert_array_equal(read[0].k, read[1].k)
    npz, csv = modal_results["npz"][method], modal_results["csv"][method]
    for key in ("flutter_speed", "flutter_frequency_hz", "divergence_speed"):
        # the results then differ at most by a BLAS that sums in another order (memory alignment), and a
        # round-off change can at most flip the speed search's last bracket: its tolerance CROSSING_RTOL
        assert getattr(csv, key) == pytest.approx(getattr(npz, key), rel=CROSSING_RTOL), key


def test_modal_table_keeps_the_table_and_fits_it(tables):
    case = load_case(modal_case(tables, 'npz = "fung.npz"'))
    gaf, fit = case.extras["gaf"], case.extras["roger"]
    assert gaf.coordinates == ("h", "alpha") and gaf.semichord == B
    np.testing.assert_allclose(gaf.Q, fung_table().Q, rtol=0, atol=0)
    assert len(fit.lags) == 4  # [gaf] n_lags = 4


@pytest.mark.parametrize("method", ["k", "pk"])
def test_modal_table_matches_the_exact_section(tables, modal_results, tmp_path, method):
    # The same bridge as a [section] case with exact Theodorsen aerodynamics: the
    # structure is the same M, K, so the two differ only by interpolating Q(k) in
    # the 41-point table. 1e-4 allows for that (measured: 161.762939 against
    # 161.762901 ft/s, 2.4e-7 relative; frequencies 1.0e-7).
    exact = case_flutter(load_case(section_case(tmp_path, 'model = "theodorsen"')), method, None)
    table = modal_results["npz"][method]
    assert table.flutter_speed == pytest.approx(exact.flutter_speed, rel=1e-4)
    assert table.flutter_frequency_hz == pytest.approx(exact.flutter_frequency_hz, rel=1e-4)


# --- 2. [section] with [aero] model = "roger" and given lags -------------------------------

# (lags, [aero] k_max or None for the default 1.0) -> measured state-space flutter:
#   [0.0455], k_max 0.3             161.621 ft/s (-0.09 %), 0.198976 Hz
#   [0.0455, 0.3]                   160.492 ft/s (-0.78 %), 0.199804 Hz  (cf. R.T. Jones's C(k) 160.43)
#   [0.05, 0.2, 0.6]                161.774 ft/s (+0.01 %), 0.199271 Hz
#   [0.05, 0.15, 0.4, 0.8]          161.465 ft/s (-0.18 %), 0.199414 Hz
# The one slow pole 0.0455 fitted over the default 0 <= k <= 1 is not enough:
# 147.29 ft/s (-8.9 %); over 0 <= k <= 0.5, 154.08 ft/s (-4.7 %). A fit range about
# the flutter k (0.23) is what makes one fixed pole work.
# Measured against the published 161.76 ft/s / 0.1993 Hz (the latter rounded to
# +-0.025 %): 1-lag -0.086 % / -0.163 %, 2-lags -0.784 % / +0.253 %, 3-lags +0.009 % /
# -0.015 %, 4-lags -0.183 % / +0.057 %. Each case's tolerance (speed, frequency) is its
# measured error plus 0.05 % (and the frequency's rounding): the fit, not the method,
# sets the error, so each is held to its own.
ROGER_CASES = [
    pytest.param([0.0455], 0.3, (1.4e-3, 2.4e-3), id="1-lag"),
    pytest.param([0.0455, 0.3], None, (8.4e-3, 3.3e-3), id="2-lags"),
    pytest.param([0.05, 0.2, 0.6], None, (6e-4, 9e-4), id="3-lags"),
    pytest.param([0.05, 0.15, 0.4, 0.8], None, (2.4e-3, 1.4e-3), id="4-lags"),
]


@pytest.mark.parametrize("lags, k_max, tolerance", ROGER_CASES)
def test_section_roger_lags_flutter(tmp_path, lags, k_max, tolerance):
    aero = f'model = "roger"\nlags = {lags!r}' + ("" if k_max is None else f"\nk_max = {k_max!r}")
    case = load_case(section_case(tmp_path, aero))
    # the lags are held as given (model = "theodorsen" would optimize them)
    np.testing.assert_array_equal(case.extras["section"].rational.lags, lags)

    results = {method: case_flutter(case, method, None) for method in ("statespace", "k", "pk")}
    ss = results["statespace"]
    # within the seed paper's 1 % for 1-4 Roger poles, each held to its measured error
    # (table above); the divergence to the closed form (measured 6e-10: Q(0) is fitted exactly)
    assert ss.flutter_speed == pytest.approx(FLUTTER_SPEED, rel=tolerance[0])
    assert ss.flutter_frequency_hz == pytest.approx(FLUTTER_HZ, rel=tolerance[1])
    assert ss.divergence_speed == pytest.approx(DIVERGENCE_EXACT, rel=1e-6)
    # With model = "roger" the k and p-k methods use the same Roger Q(k) in the
    # frequency domain, so all three methods solve one aerodynamic model and differ
    # only by their root-finding. Measured: they agree to 2.6e-8 relative or better
    # (e.g. 2 lags: 160.491907 ft/s by all three, 0.1998037 Hz, to 1e-10); 1e-6 is
    # the refinement tolerance with margin. A lag rate off in the time-domain block
    # alone (the frequency-domain Q(k) unchanged) moves the state-space answer by
    # 1e-3 or more and fails here.
    for method in ("k", "pk"):
        result = results[method]
        assert result.flutter_speed == pytest.approx(ss.flutter_speed, rel=1e-6), method
        assert result.flutter_frequency_hz == pytest.approx(ss.flutter_frequency_hz, rel=1e-6), method


# --- 3. bad [modal] / [gaf] input -------------------------------------------------------

@pytest.mark.parametrize("fmt", ["npz", "csv"])
def test_missing_gaf_file_is_named(tmp_path, fmt):
    # load_case checks data files when it reads [gaf]: FileFormatError (a ValueError)
    # naming the file.
    path = modal_case(tmp_path, f'{fmt} = "nothere.{fmt}"')
    with pytest.raises(FileFormatError, match=rf"nothere\.{fmt}' does not exist"):
        load_case(path)


@pytest.mark.parametrize("coordinates, mass, stiffness, message", [
    pytest.param('["h", "alpha"]', M[:1, :1], K, r"structure\.mass has shape \(1, 1\), expected \(2, 2\)",
                 id="mass-1x1"),
    pytest.param('["h", "alpha"]', M, np.diag([1.0, 2.0, 3.0]),
                 r"structure\.stiffness has shape \(3, 3\), expected \(2, 2\)", id="stiffness-3x3"),
    pytest.param(None, M, K[:1, :1], r"structure\.stiffness has shape \(1, 1\), expected \(2, 2\)",
                 id="no-coordinates"),
])
def test_mass_and_stiffness_of_different_sizes(tables, tmp_path, coordinates, mass, stiffness, message):
    # ModalStructure rejects the matrices while load_case builds [modal]: ParameterError
    # naming structure.mass / structure.stiffness and both shapes.
    (tmp_path / "fung.npz").write_bytes((tables / "fung.npz").read_bytes())
    path = modal_case(tmp_path, 'npz = "fung.npz"', coordinates=coordinates, mass=mass, stiffness=stiffness)
    with pytest.raises(ParameterError, match=message):
        load_case(path)


def test_a_table_of_more_coordinates_gives_the_forces_among_the_retained_ones(tmp_path):
    # a flapped (h, alpha, beta) table on the 2-coordinate [modal]: with the flap
    # locked, its (h, alpha) block is the plain section's Q, so the flutter point
    # is Fung's (0.2 %, the tolerance of the tabulated cases above)
    fung_table(("h", "alpha", "beta"), c=0.5, coordinates=("h", "alpha", "beta")).save_npz(tmp_path / "three.npz")
    result = case_flutter(load_case(modal_case(tmp_path, 'npz = "three.npz"')), "pk", None)
    assert result.flutter_speed == pytest.approx(FLUTTER_SPEED, rel=2e-3)


def test_table_coordinates_differ_from_modal(tmp_path):
    # the table names (h, theta), [modal] names (h, alpha): the error names both
    fung_table(("h", "theta")).save_npz(tmp_path / "theta.npz")
    with pytest.raises(AeroelasticError, match=r"no coordinate\(s\) \['alpha'\].*'theta'"):
        load_case(modal_case(tmp_path, 'npz = "theta.npz"'))


def test_table_in_another_coordinate_order(tmp_path):
    # a table stored as (alpha, h) is put in [modal]'s order (h, alpha) before it
    # is connected by position: the same flutter point as the table in order
    fung_table().save_npz(tmp_path / "ordered.npz")
    fung_table().select(("alpha", "h")).save_npz(tmp_path / "reversed.npz")
    ordered = case_flutter(load_case(modal_case(tmp_path, 'npz = "ordered.npz"')), "pk", None)
    reversed_ = case_flutter(load_case(modal_case(tmp_path, 'npz = "reversed.npz"')), "pk", None)
    # the permuted matrices give the same roots up to the eigensolver's backward error (a few eps of
    # |K|/|M| ~ 1 here); that round-off can at most flip the speed search's last bracket, whose
    # tolerance is CROSSING_RTOL (a wrong coordinate order moves the speed by percents)
    assert reversed_.flutter_speed == pytest.approx(ordered.flutter_speed, rel=CROSSING_RTOL)
    assert reversed_.flutter_speed == pytest.approx(FLUTTER_SPEED, rel=2e-3)
