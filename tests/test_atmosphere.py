"""The ICAO standard atmosphere in the case's units, and [flight] altitude, Mach, EAS."""

import json
import math

import numpy as np
import pytest

from aeroelastic.conditions import atmosphere as isa
from aeroelastic.casefiles.loader import load_case
from aeroelastic.errors import FileFormatError, ParameterError
from aeroelastic.flutter.analysis import case_flutter
from conftest import EPS

R_EARTH = 6356766.0   # m, the ISA's nominal Earth radius for geopotential altitude
G0, R_AIR, LAPSE = 9.80665, 287.05287, 0.0065   # ISA constants (ICAO Doc 7488/3)


def test_sea_level_against_the_published_isa_in_both_unit_systems():
    # ICAO Doc 7488/3 (1993) sea level: 1.225 kg/m^3, 340.294 m/s, 101325 Pa, 288.15 K, and the same
    # in US customary units (U.S. Standard Atmosphere 1976): 0.0023769 slug/ft^3, 1116.45 ft/s,
    # 2116.22 lbf/ft^2, 518.67 degR; 5e-6 is the last digit printed in the tables
    si = isa.standard_atmosphere(0.0)
    assert (si.density, si.speed_of_sound, si.pressure, si.temperature) == pytest.approx(
        (1.225, 340.294, 101325.0, 288.15), rel=5e-6)
    us = isa.standard_atmosphere(0.0, units="US")
    assert (us.density, us.speed_of_sound, us.pressure, us.temperature) == pytest.approx(
        (0.0023769, 1116.45, 2116.22, 518.67), rel=5e-5)


@pytest.mark.parametrize("h", [1000.0, 3000.0, 10500.0])
def test_troposphere_against_its_closed_form(h):
    """Below 11 km geopotential T = T0 - L H and rho = rho0 (T/T0)^(g0/(R L) - 1), H = r0 h / (r0 + h)."""
    H = R_EARTH * h / (R_EARTH + h)
    T = 288.15 - LAPSE * H
    rho = 1.225 * (T / 288.15) ** (G0 / (R_AIR * LAPSE) - 1.0)
    a = math.sqrt(1.4 * R_AIR * T)
    # the same formulas in the package: agreement to round-off of a power (1e-12), but its constants
    # are given to 6-8 digits, so 1e-6
    assert isa.temperature(h) == pytest.approx(T, rel=1e-9)
    assert isa.density(h) == pytest.approx(rho, rel=1e-6)
    assert isa.speed_of_sound(h) == pytest.approx(a, rel=1e-6)


def test_feet_and_metres_give_one_atmosphere():
    # 10000 ft = 3048 m exactly: the US density is the SI one over 515.3788 (kg/m^3 per slug/ft^3). Feet to
    # metres is 10000 x 0.3048 (the stored 0.3048 and the product: two roundings of half an ulp, 1 eps); metres
    # to feet is 3048 x (1 / 0.3048) (the stored 0.3048, the reciprocal and the product: 1.5 eps); a wrong
    # factor would be off by percents. The range is 0 + i x 1000 m with linspace's exact step: exact
    assert isa.altitude_value("10000 ft", units="SI") == pytest.approx(3048.0, rel=EPS, abs=0)
    assert isa.altitude_value("3048 m", units="US") == pytest.approx(10000.0, rel=1.5 * EPS, abs=0)
    assert isa.density(10000.0, units="US") * 515.378818 == pytest.approx(isa.density(3048.0), rel=1e-8)
    np.testing.assert_array_equal(isa.altitude_range("0:12000m:13"), np.arange(0.0, 12001.0, 1000.0))


def test_equivalent_airspeed_is_equal_dynamic_pressure():
    rho = isa.density(6000.0)
    eas = isa.equivalent_airspeed(200.0, rho)
    # eas = 200 sqrt(rho / 1.225): the quotient, the square root (which halves the quotient's error) and the
    # product, 2.5 roundings of half an ulp; squared, 5, plus the square's and the product by 1.225: 7; the right
    # side's product by 40000 (exact) one more: 8 half-ulps, 4 eps. Back to TAS: eas's 2.5, the quotient 0.5
    # (through the square root), the square root and the product: 5 half-ulps, 2.5 eps. A wrong rho_0 is off by %
    assert 0.5 * 1.225 * eas**2 == pytest.approx(0.5 * rho * 200.0**2, rel=4 * EPS, abs=0)
    assert isa.true_airspeed(eas, rho) == pytest.approx(200.0, rel=2.5 * EPS, abs=0)


@pytest.mark.parametrize("value, match", [("3000 furlongs", "cannot read"), ("100 km", "outside the standard"),
                                          (True, "expected a number")])
def test_bad_altitudes(value, match):
    with pytest.raises(ParameterError, match=match):
        isa.altitude_value(value)


def test_nondimensional_has_no_atmosphere():
    with pytest.raises(ParameterError, match="nondimensional case has no atmosphere"):
        isa.density(0.0, units="nondimensional")


def _alt(data):
    data["aero"].pop("density")
    data["flight"] = {"altitude": "3000 m"}


def test_altitude_gives_the_flutter_speed_of_its_isa_density():
    speeds = np.linspace(120.0, 200.0, 17)
    at_altitude = case_flutter(load_case("goland", edit=_alt), "pk", speeds)
    at_density = case_flutter(load_case("goland", edit=lambda d: d["aero"].update(density=0.909254)), "pk",
                              speeds)
    # ISA at 3000 m: 0.9092543 kg/m^3; the printed 0.909254 differs by 4e-7, the flutter speed (about
    # 1/sqrt(rho)) by half that, and the p-k crossing is refined to 1e-9
    assert at_altitude.flutter_speed == pytest.approx(at_density.flutter_speed, rel=1e-6)


def test_mach_at_an_altitude_sets_the_true_airspeed_and_eas_converts():
    def edit(data):
        _alt(data)
        data["flight"]["mach"] = 0.0   # strip theory is incompressible: the table's Mach is 0
    case = load_case("goland", edit=edit)
    assert case.flight["speed"] == 0.0
    def eas(data):
        _alt(data)
        data["flight"].update(speed=100.0, speed_type="EAS")
    case = load_case("goland", edit=eas)
    assert case.flight["speed"] == pytest.approx(100.0 * math.sqrt(1.225 / 0.9092543452517), rel=1e-9)


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.setdefault("flight", {}).update(density=0.5),
     r"\[flight\] density = 0.5 and \[aero\] density = 1.225 both give the air density"),
    (lambda d: d.setdefault("flight", {}).update(altitude="1000 m"),
     r"altitude = '1000 m' and \[aero\] density = 1.225 both give the air density"),
    (lambda d: (_alt(d), d["flight"].update(density=0.9)), r"and \[flight\] density = 0.9 both"),
    (lambda d: d.setdefault("flight", {}).update(mach=0.3), "strip theory here is incompressible"),
    (lambda d: (_alt(d), d["flight"].update(speed_type="CAS")), "speed_type = 'CAS'"),
    (lambda d: (_alt(d), d["flight"].update(speed=100.0, mach=0.0)), "both give the airspeed"),
])
def test_one_value_per_quantity(edit, match):
    with pytest.raises(FileFormatError, match=match):
        load_case("goland", edit=edit)


def test_aero_mach_against_flight_mach():
    def edit(data):
        data["aero"]["mach"] = 0.0
        data["flight"] = {"mach": 0.2}
    with pytest.raises(FileFormatError, match=r"\[aero\] mach = 0.0 and \[flight\] mach = 0.2 both give the Mach"):
        load_case("goland", edit=edit)


def test_simulate_speed_of_an_eas_case_is_eas(capsys, tmp_path):
    from aeroelastic.casefiles.loader import builtin_case_text
    from aeroelastic.cli import main

    text = builtin_case_text("fung-bridge-freeplay").replace("[flight]\nspeed = 175.0",
                                                             "[flight]\nspeed_type = \"EAS\"\nspeed = 175.0")
    path = tmp_path / "eas.toml"
    path.write_text(text)
    # the density is the section's rho (0.002378 slug/ft^3): --speed 150 is EAS, so the true airspeed
    # is 150 sqrt(rho_0 / rho) with the ISA's rho_0 = 0.0023769 slug/ft^3
    rho = load_case(path).flight["density"]
    main(["simulate", str(path), "--speed", "150", "--t-end", "1", "--json"])  # its status: 1 s is short
    out = json.loads(capsys.readouterr().out)
    # the library's quotient, square root and product on the same density, and the test's: 2.5 roundings of
    # half an ulp each side (the quotient's halved by the square root), no BLAS; the JSON's 17 digits round-trip
    # exactly: 2.5 eps, far below a wrong speed type's 3 %
    assert out["speed"] == pytest.approx(150.0 * math.sqrt(isa.sea_level_density("US") / rho), rel=2.5 * EPS, abs=0)
