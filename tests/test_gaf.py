import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from aeroelastic.aero.gaf import GafTable
from aeroelastic.aero.section import section_gaf
from aeroelastic.errors import FileFormatError, ParameterError
from conftest import EPS

ALL = ("h", "alpha", "beta")
B = 0.127
K_LOG = np.r_[0.0, np.geomspace(1e-3, 3.0, 30)]


def flapped(k):
    return section_gaf(k, b=B, a=-0.5, c=0.5, coordinates=ALL)


def spline_lebesgue(k):
    """sum_i |w_i(k)|, w_i the weights by which the not-a-knot cubic spline through K_LOG gives its value at
    k from the data: the scale (with max |data|) of the round-off of its coefficients' banded solve and of
    their evaluation, each a few eps."""
    return np.abs(CubicSpline(K_LOG, np.eye(K_LOG.size))(k)).sum()


@pytest.fixture
def table():
    return GafTable.from_function(flapped, K_LOG, coordinates=ALL, semichord=B, name="Conner")


@pytest.fixture
def mach_table():
    Q = np.stack([flapped(K_LOG), 2 * flapped(K_LOG), 5 * flapped(K_LOG)])
    return GafTable(K_LOG, Q, coordinates=ALL, semichord=B, mach=[0.0, 0.4, 0.8])


def test_properties(table):
    assert table.n == 3
    assert table.coordinates == ALL
    assert table.semichord == B
    assert table.mach is None
    assert table.name == "Conner"
    np.testing.assert_array_equal(table.k, K_LOG)
    np.testing.assert_array_equal(table.Q, flapped(K_LOG))
    assert table.Q.shape == (31, 3, 3)
    assert "Conner" in repr(table)


def test_arrays_are_read_only(table):
    with pytest.raises(ValueError):
        table.Q[0, 0, 0] = 1.0
    with pytest.raises(ValueError):
        table.k[0] = 1.0


def test_interpolation_at_grid_points_is_exact(table):
    # at a knot the spline returns the constant term of the piece that starts there, the datum itself:
    # exact; at the last knot it sums the last piece's cubic (Horner: 6 roundings) whose coefficients come
    # from the banded solve (a few roundings): 10 eps of the spline's scale there (Lebesgue sum times max |Q|)
    np.testing.assert_array_equal(table.at(K_LOG[:-1]), flapped(K_LOG[:-1]))
    last = flapped(K_LOG[-1])
    scale = spline_lebesgue(0.5 * (K_LOG[-2] + K_LOG[-1])) * np.abs(flapped(K_LOG[-2:])).max()
    assert np.abs(table.at(K_LOG[-1]) - last).max() <= 10 * EPS * scale


def test_interpolation_off_grid_reproduces_section_gaf(table):
    # stated tolerance: 1e-3 of each element's peak magnitude over k (measured 2.7e-4)
    k = np.linspace(0, 3, 997)
    exact = flapped(k)
    peak = np.abs(exact).max(axis=0)
    err = np.abs(table.at(k) - exact) / peak
    assert err.max() < 1e-3


def test_scalar_and_shapes(table):
    assert table.at(0.37).shape == (3, 3)
    assert table.at([0.37]).shape == (1, 3, 3)


def test_range_and_extrapolation(table):
    match = r"k = 3\.5 is outside the tabulated range \[0\.0, 3\.0\]"
    with pytest.raises(ValueError, match=match):
        table.at([1.0, 3.5])
    extrapolated = table.at(3.05, extrapolate=True)
    assert np.abs(extrapolated - flapped(3.05)).max() < 1e-3 * np.abs(flapped(3.05)).max()


def test_mach_interpolation(mach_table):
    assert mach_table.Q.shape == (3, 31, 3, 3)
    np.testing.assert_array_equal(mach_table.mach, [0.0, 0.4, 0.8])
    base = mach_table.at(0.5, mach=0.0)
    # between two Mach tables a convex combination of them. At Mach 0.2 the weight is 0.2 / 0.4 = 1/2 and
    # the tables y and 2 y, whose splines are exactly in ratio 2 (a power of 2 commutes with every rounding):
    # one sum against one product, 1 eps. At 0.6 and 0.8 the table 5 y is rounded (half an ulp of 5 |y|) and
    # splined by its own solve and evaluation (10 half-ulps of 5 |y| times the Lebesgue sum L), the weight
    # (0.6 - 0.4) / (0.8 - 0.4) carries 10 half-ulps over the tables' difference (3 |y|), and the products and
    # sums 14 more: at most 65 half-ulps of L max |Q|, 33 eps (a wrong weight is off by percents)
    np.testing.assert_allclose(mach_table.at(0.5, mach=0.2), 1.5 * base, rtol=EPS, atol=0)
    scale = spline_lebesgue(0.5) * np.abs(base).max()
    assert np.abs(mach_table.at(0.5, mach=0.6) - 3.5 * base).max() <= 33 * EPS * scale
    assert np.abs(mach_table.at(0.5, mach=0.8) - 5 * base).max() <= 33 * EPS * scale
    with pytest.raises(ValueError, match=r"3 Mach numbers \[0\.0, 0\.4, 0\.8\]: pass mach="):
        mach_table.at(0.5)
    match = r"mach = 0\.9 is outside the tabulated Mach range \[0\.0, 0\.8\]"
    with pytest.raises(ValueError, match=match):
        mach_table.at(0.5, mach=0.9)


def test_at_mach(mach_table):
    single = mach_table.at_mach(0.4)
    assert single.mach == 0.4
    assert single.Q.shape == (31, 3, 3)
    np.testing.assert_array_equal(single.Q, 2 * flapped(K_LOG))
    # the data themselves, no spline: the weight's 10 half-ulps over the tables' difference 3 |y|, 5 y's
    # rounding, the two products, the sum and 3.5 y here: 32 half-ulps of |y|, 16 eps
    np.testing.assert_allclose(mach_table.at_mach(0.6).Q, 3.5 * flapped(K_LOG), rtol=16 * EPS, atol=0)
    np.testing.assert_array_equal(single.at(0.3, mach=0.4), single.at(0.3))
    with pytest.raises(ValueError, match="outside the tabulated Mach range"):
        single.at(0.3, mach=0.5)
    with pytest.raises(ValueError, match="needs a Mach number"):
        mach_table.at_mach(None)


def test_no_mach_table_rejects_mach(table):
    with pytest.raises(ValueError, match="no Mach dependence; omit mach"):
        table.at(0.3, mach=0.5)
    with pytest.raises(ValueError, match="no Mach dependence"):
        table.at_mach(0.5)


def test_select(table, mach_table):
    sub = table.select(["beta", "h"])
    assert sub.coordinates == ("beta", "h")
    np.testing.assert_array_equal(sub.Q, flapped(K_LOG)[:, [2, 0]][:, :, [2, 0]])
    np.testing.assert_array_equal(sub.at(0.77), table.at(0.77)[[2, 0]][:, [2, 0]])
    assert sub.semichord == B and sub.name == table.name
    msub = mach_table.select(("alpha",))
    assert msub.Q.shape == (3, 31, 1, 1)
    match = r"unknown coordinate 'theta'; this table has \['h', 'alpha', 'beta'\]"
    with pytest.raises(ValueError, match=match):
        table.select(["h", "theta"])
    with pytest.raises(ValueError, match="duplicate coordinate name 'h'"):
        table.select(["h", "h"])


@pytest.mark.parametrize("mach", [None, 0.3, "sequence"])
def test_npz_round_trip_exact(tmp_path, mach):
    Q = flapped(K_LOG)
    if mach == "sequence":
        mach, Q = [0.0, 0.7], np.stack([Q, 1j * Q])
    table = GafTable(K_LOG, Q, coordinates=ALL, semichord=B, mach=mach, name="t é")
    path = tmp_path / "table.bin"
    table.save_npz(path)
    back = GafTable.load_npz(path)
    np.testing.assert_array_equal(back.Q, table.Q)
    np.testing.assert_array_equal(back.k, table.k)
    assert back.coordinates == table.coordinates
    assert back.semichord == table.semichord
    assert back.name == table.name
    assert type(back.mach) is type(table.mach)
    np.testing.assert_array_equal(back.mach, table.mach)


@pytest.mark.parametrize("mach", [None, 0.3, "sequence"])
def test_csv_round_trip_exact(tmp_path, mach):
    Q = flapped(K_LOG) * np.pi
    if mach == "sequence":
        mach, Q = [0.0, 0.7], np.stack([Q, 1j * Q / 3])
    name = 'a "quoted", name'
    table = GafTable(K_LOG, Q, coordinates=ALL, semichord=1 / 3, mach=mach, name=name)
    path = tmp_path / "table.csv"
    table.to_csv(path)
    back = GafTable.from_csv(path)
    np.testing.assert_array_equal(back.Q, table.Q)
    np.testing.assert_array_equal(back.k, table.k)
    assert back.coordinates == table.coordinates
    assert back.semichord == table.semichord
    assert back.name == table.name
    np.testing.assert_array_equal(back.mach, table.mach)


def test_csv_format_is_documented_long_format(tmp_path):
    Q = np.arange(8).reshape(2, 2, 2) * (1 + 2j)
    table = GafTable([0.0, 1.0], Q, coordinates=("h", "alpha"), semichord=2.0)
    path = tmp_path / "t.csv"
    table.to_csv(path)
    lines = path.read_text().splitlines()
    assert lines[:6] == [
        "# aeroelastic GafTable, format 1",
        '# name: ""',
        "# semichord: 2.0",
        '# coordinates: ["h", "alpha"]',
        "# mach: none",
        "mach,k,row,col,real,imag",
    ]
    assert lines[6:8] == [",0.0,0,0,0.0,0.0", ",0.0,0,1,1.0,2.0"]
    assert len(lines) == 6 + 8


def test_csv_missing_entry(tmp_path):
    table = GafTable([0.0, 1.0], np.ones((2, 2, 2)), coordinates=("h", "alpha"), semichord=2.0)
    path = tmp_path / "t.csv"
    table.to_csv(path)
    text = path.read_text().splitlines()
    path.write_text("\n".join(text[:-1]) + "\n")
    with pytest.raises(FileFormatError, match=r"missing entry mach=None, k=1\.0, row=1, col=1"):
        GafTable.from_csv(path)
    path.write_text("\n".join(text + [text[-1]]) + "\n")
    with pytest.raises(ValueError, match="line 15: duplicate entry"):
        GafTable.from_csv(path)
    path.write_text("mach,k\n")
    with pytest.raises(ValueError, match="not a GafTable CSV"):
        GafTable.from_csv(path)


def test_load_npz_rejects_other_archives(tmp_path):
    path = tmp_path / "other.npz"
    np.savez(path, x=np.zeros(3))
    with pytest.raises(FileFormatError, match="is not a GafTable archive"):
        GafTable.load_npz(path)


def test_from_function_with_mach_sequence():
    table = GafTable.from_function(
        lambda k, mach: (1 + mach) * flapped(k), [0.0, 0.5, 1.0],
        coordinates=ALL, semichord=B, mach=[0.0, 0.5],
    )
    np.testing.assert_allclose(table.Q[1], 1.5 * flapped([0.0, 0.5, 1.0]))


def _good(**overrides):
    kwargs = dict(k=[0.0, 0.5, 1.0], Q=np.ones((3, 2, 2)), coordinates=("h", "alpha"),
                  semichord=1.0)
    kwargs.update(overrides)
    k, Q = kwargs.pop("k"), kwargs.pop("Q")
    return GafTable(k, Q, **kwargs)


@pytest.mark.parametrize(
    "overrides, match",
    [
        (dict(Q=np.ones((3, 3, 3))),
         r"Q must have shape \(nk, n, n\) = \(3, 2, 2\) .* got shape \(3, 3, 3\)"),
        (dict(mach=[0.0, 0.5]), r"Q must have shape \(nmach, nk, n, n\) = \(2, 3, 2, 2\)"),
        (dict(Q=np.where(np.arange(12).reshape(3, 2, 2) == 9, np.nan, 1.0)),
         r"NaN or inf entry at k index 2 \(k = 1\.0\), element \('h', 'alpha'\)"),
        (dict(Q=np.full((3, 2, 2), np.inf)), "NaN or inf entry at k index 0"),
        (dict(coordinates=("h", "h")), "duplicate coordinate name 'h'"),
        (dict(coordinates="h"), r"got the string 'h': write \('h',\)"),
        (dict(coordinates=("h", 3)), r"coordinates\[1\] must be a non-empty string"),
        (dict(k=[0.0, 1.0, 0.5]),
         r"k must be strictly increasing; got k\[1\] = 1\.0 followed by k\[2\] = 0\.5"),
        (dict(k=[0.0, 0.0, 1.0]), "strictly increasing"),
        (dict(k=[-0.1, 0.5, 1.0]), r"k must be finite and >= 0; got k\[0\] = -0\.1"),
        (dict(k=[0.0, np.nan, 1.0]), r"k\[1\] = nan"),
        (dict(k=[[0.0, 0.5, 1.0]]), "1-D"),
        (dict(k=[0.5], Q=np.ones((1, 2, 2))), "at least 2 values"),
        (dict(semichord=0.0), r"semichord must be finite and > 0"),
        (dict(mach=[0.5, 0.2], Q=np.ones((2, 3, 2, 2))), "mach must be strictly increasing"),
        (dict(mach=-0.1), "mach must be finite and >= 0"),
        (dict(name=3), "name must be a string"),
        (dict(Q="abc"), "Q must be a complex array"),
    ],
)
def test_validation(overrides, match):
    with pytest.raises(ParameterError, match=match):
        _good(**overrides)


def test_a_file_of_the_other_format_is_named(tmp_path):
    # a csv given where an npz is expected, and the other way round: the error
    # names the file and what it is not, rather than numpy's pickle refusal or a
    # UnicodeDecodeError
    table = GafTable.from_function(lambda k: section_gaf(k, b=1.0, a=0.0), [0.0, 0.5, 1.0],
                                   coordinates=("h", "alpha"), semichord=1.0)
    table.to_csv(tmp_path / "t.csv")
    table.save_npz(tmp_path / "t.npz")
    with pytest.raises(FileFormatError, match=r"t\.csv is not a GafTable archive"):
        GafTable.load_npz(tmp_path / "t.csv")
    with pytest.raises(FileFormatError, match=r"t\.npz is not text"):
        GafTable.from_csv(tmp_path / "t.npz")
