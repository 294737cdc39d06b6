"""Reading time histories: classification and measures on analytic signals and real simulations.

The freeplay oscillator (mass m on a dead band of half-width delta and slope k,
released at rest at X + delta) repeats with the period
T = 2 pi/omega + 4 delta/(omega X), omega = sqrt(k/m), crossing the band at the
constant speed omega X and switching four times per period.
"""

import json

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import FreeplaySpring, Mass, ModalStructure, TypicalSection
from aeroelastic.transient.response import (KINDS, Response, classify, plot_bifurcation, plot_phase_portrait,
                                            plot_poincare, poincare_section, spectrum)

M, K, DELTA, X = 2.0, 800.0, 0.01, 0.04
OMEGA = np.sqrt(K / M)
PERIOD = 2 * np.pi / OMEGA + 4 * DELTA / (OMEGA * X)


@pytest.fixture(scope="module")
def freeplay():
    return load_case("freeplay-oscillator").simulate()


def oscillator(damping, stiffness=400.0, t_end=10.0):
    """Unit mass on a linear spring with viscous damping (negative: self-excited)."""
    g = ae.SystemGraph("oscillator", units="SI")
    g.add(ModalStructure("body", coordinates=["x"], mass=[[1.0]], stiffness=[[stiffness]],
                         damping=[[damping]], quantities=["displacement"]))
    return g.compile().simulate(t_end, {"body.x": 0.1}, rtol=1e-10)


def gap(damping, linear=0.0, t_end=5.0):
    """The freeplay oscillator with damping and an optional linear spring beside the stop."""
    g = ae.SystemGraph("gap", units="SI")
    body = g.add(ModalStructure("body", coordinates=["x"], mass=[[M]], stiffness=[[linear]],
                                damping=[[damping]], quantities=["displacement"]))
    stop = g.add(FreeplaySpring("stop", stiffness=K, half_width=DELTA, quantity="displacement"))
    g.connect(stop.flange_a, g.ground)
    g.connect(stop.flange_b, body.port["x"])
    return g.compile().simulate(t_end, {"body.x": DELTA + X}, rtol=1e-10)


def signal(x, t_end, n=20001, quantity="displacement"):
    """A Solution holding an analytic signal x(t) (no rate state: a cubic spline is used)."""
    t = np.linspace(0.0, t_end, n)
    return ae.Solution(t, x(t)[:, None], ["x"], info={"coordinates": ["x"], "units": "SI"},
                       quantities=[quantity])


# -- the five kinds --------------------------------------------------------------------------------

def test_damped_linear_oscillator_decays_at_its_damped_frequency():
    c, k = 0.8, 400.0
    r = classify(oscillator(c, k))
    assert r.kind == "decayed" and r.period_multiplicity is None
    assert r.frequency_hz == pytest.approx(np.sqrt(k - c**2 / 4) / (2 * np.pi), rel=1e-6)
    assert r.growth_rate == pytest.approx(-c / 2, rel=1e-5)
    assert abs(r.equilibrium["body.x"]) < 1e-8


def test_freeplay_oscillator_is_a_period_one_limit_cycle(freeplay):
    r = freeplay.response()  # the Solution's own reading, as classify(freeplay)
    assert r.kind == "limit_cycle" and r.period_multiplicity == 1
    assert r.frequency_hz == pytest.approx(1 / PERIOD, rel=1e-6)
    assert r.amplitude["body.x"] == pytest.approx(DELTA + X, rel=1e-6)
    assert abs(r.mean["body.x"]) < 1e-8
    assert r.events_per_cycle == 4
    assert sorted(r.event_pattern) == ["stop:above", "stop:below", "stop:inside", "stop:inside"]
    assert abs(r.growth_rate) < 1e-5
    # 2.5 s of record resolve the fundamental to a bin of 0.4 Hz
    f_peak, _ = r.peaks()[0]
    assert f_peak == pytest.approx(1 / PERIOD, abs=0.2)


def test_negatively_damped_oscillator_grows_at_the_analytic_rate_and_diverges_at_its_bound():
    c = -0.4
    r = classify(oscillator(c))
    # growth alone is no verdict: the envelope is read, the word waits for a bound
    assert r.kind == "undecided" and r.pending == "growing" and r.growth_law == "exponential"
    assert r.growth_rate == pytest.approx(-c / 2, rel=1e-5)  # sigma = -c/(2m)
    g = ae.SystemGraph("oscillator", units="SI")
    g.add(ModalStructure("body", coordinates=["x"], mass=[[1.0]], stiffness=[[400.0]], damping=[[c]],
                         quantities=["displacement"]))
    sol = g.compile().simulate(60.0, {"body.x": 0.1}, rtol=1e-10, limits={"x": 1.0})
    r = classify(sol)
    hit = sol.info["exceeded"]
    assert r.kind == "divergent" and sol.outcome == "divergent" and "passed its bound 1 m" in r.reason
    # the run stops where |x| reaches the bound, found as a root: the state that passed it is the bound
    # itself to the integration's tolerance, and the analytic motion has not reached it before
    sigma, wd = -c / 2, np.sqrt(400.0 - c**2 / 4)

    def x(t):
        return 0.1 * np.exp(sigma * t) * (np.cos(wd * t) - sigma / wd * np.sin(wd * t))

    assert abs(hit["value"]) == pytest.approx(1.0, rel=1e-6) and abs(x(hit["t"])) == pytest.approx(1.0, rel=1e-6)
    assert np.abs(x(np.linspace(0.0, hit["t"] - 1e-3, 200001))).max() < 1.0
    assert sol.t[-1] == hit["t"] and np.isfinite(sol.y).all()


def test_linear_growth_is_read_as_linear():
    # (1 + 0.05 t) sin(2 pi t): its envelope has no exponential rate
    r = classify(signal(lambda t: (1.0 + 0.05 * t) * np.sin(2 * np.pi * t), 100.0))
    assert r.kind == "undecided" and r.pending == "growing" and r.growth_law == "linear"
    assert "linearly by 0.05" in r.reason


@pytest.mark.parametrize("t_end", [0.5, 1.0, 1.5])
def test_a_window_shorter_than_two_cycles_is_undecided(t_end):
    # The freeplay oscillator (period 0.364 s) coasts through its band at omega X = 0.8 m/s: neither
    # divergent nor at rest, whatever part of a cycle the window ends in.
    sol = load_case("freeplay-oscillator").simulate(t_end=t_end)
    r = classify(sol)
    assert r.kind == "undecided" and r.pending == "too few cycles", r.reason


def test_the_window_is_extended_until_the_reading_is_settled():
    from aeroelastic.transient.settle import settled_run

    case = load_case("freeplay-oscillator")
    sol, r, windows = settled_run(case.compile(), 0.5, case.initial, rtol=1e-9)
    # doubled twice, to 2 s: more than two whole periods in its second half
    assert windows == [0.5, 1.0, 2.0] and sol.t[-1] == 2.0
    assert r.kind == "limit_cycle" and r.frequency_hz == pytest.approx(1 / PERIOD, rel=1e-6)
    assert r.amplitude["body.x"] == pytest.approx(DELTA + X, rel=1e-6)
    # the continued run is the run: the same switches as one integration over 2 s
    whole = case.simulate(t_end=2.0)
    np.testing.assert_allclose([e.t for e in sol.events], [e.t for e in whole.events], rtol=1e-7)
    _, r, windows = settled_run(case.compile(), 0.5, case.initial, max_t_end=0.8, rtol=1e-9)
    assert windows == [0.5, 0.8] and r.kind == "undecided"  # the stated maximum is kept


def test_overdamped_mass_rests_at_the_band_edge():
    r = classify(gap(damping=200.0))  # zeta = 2.5: it creeps to the edge and never enters the band
    assert r.kind == "static_offset"
    assert r.equilibrium["body.x"] == pytest.approx(DELTA, rel=1e-6)


def test_damped_mass_stops_inside_the_band():
    sol = gap(damping=2.0, t_end=10.0)
    r = classify(sol)
    assert r.kind == "static_offset"
    # inside the band only the damper acts: the approach is exponential and extrapolates exactly
    assert 0 < abs(r.equilibrium["body.x"]) < DELTA
    x, v = sol["body.x"][-1], sol["body.x_dot"][-1]
    assert r.equilibrium["body.x"] == pytest.approx(x + v * M / 2.0, rel=1e-6)


def test_with_a_linear_spring_beside_the_gap_the_motion_decays_to_zero():
    r = classify(gap(damping=2.0, linear=50.0, t_end=20.0))
    assert r.kind == "decayed"
    # at small amplitude only the linear spring acts: omega = sqrt(50/2) = 5 rad/s, zeta = 0.1
    assert r.frequency_hz == pytest.approx(np.sqrt(25 - 0.25) / (2 * np.pi), rel=1e-4)


def test_subharmonic_signal_is_period_two_with_both_peaks():
    f = 0.194  # the seed paper's limit cycle, with its 0.097 Hz plunge subharmonic
    sol = signal(lambda t: np.sin(2 * np.pi * f * t) + 0.3 * np.sin(np.pi * f * t), 400.0)
    r = classify(sol)
    assert r.kind == "limit_cycle" and r.period_multiplicity == 2
    assert r.frequency_hz == pytest.approx(f / 2, rel=1e-6)
    (f1, a1), (f2, a2) = r.peaks()[:2]
    assert f1 == pytest.approx(f, rel=1e-3) and a1 == pytest.approx(1.0, rel=2e-2)
    assert f2 == pytest.approx(f / 2, rel=1e-3) and a2 == pytest.approx(0.3, rel=2e-2)


def test_quasi_periodic_signal_is_non_periodic():
    sol = signal(lambda t: np.sin(2 * np.pi * t) + 0.5 * np.sin(2 * np.pi * np.sqrt(2) * t), 100.0)
    r = classify(sol)
    assert r.kind == "non_periodic"
    assert [round(f, 3) for f, _ in r.peaks()[:2]] == [1.0, round(np.sqrt(2), 3)]


def test_growth_without_oscillation_is_drifting_until_it_passes_a_bound():
    r = classify(signal(lambda t: 1e-3 * np.exp(0.3 * t), 20.0))
    assert r.kind == "undecided" and r.pending == "drifting"
    assert r.growth_rate == pytest.approx(0.3, rel=1e-6)
    r = classify(signal(lambda t: 1e-3 * np.exp(0.3 * t), 20.0), max_amplitude=0.1)
    assert r.kind == "divergent" and "t = 15.35" in r.reason  # 1e-3 exp(0.3 t) = 0.1 at t = 15.35


def test_offset_decay_extrapolates_the_equilibrium():
    r = classify(signal(lambda t: 0.3 + np.exp(-0.1 * t) * np.cos(2 * np.pi * t), 50.0))
    assert r.kind == "static_offset"
    assert r.equilibrium["x"] == pytest.approx(0.3, rel=1e-8)
    assert r.growth_rate == pytest.approx(-0.1, rel=1e-6)


def test_conner_section_with_flap_freeplay_settles_on_a_limit_cycle():
    # Conner et al. 1997 (cases.md section 4) with a +-2.12 deg flap gap, at 0.75 of linear flutter
    p = dict(load_case("conner-3dof").tables["section"])
    k_beta = p["mu"] * np.pi * p["rho"] * p["b"] ** 4 * p["r_beta2"] * p["omega_beta"] ** 2
    delta = np.radians(2.12)
    g = ae.SystemGraph("conner-freeplay", units="SI")
    sec = g.add(TypicalSection("section", **p, aero="jones", springs={
        "beta": FreeplaySpring("beta_fp", stiffness=k_beta, half_width=delta, quantity="rotation")}))
    support = g.add(Mass("support", mass=1.832))
    g.connect(support.flange, sec.port["h"])
    sol = g.compile(speed=18.0, density=p["rho"]).simulate(10.0, {"alpha": "2deg"}, rtol=1e-8)
    r = classify(sol, t_transient=5.0)
    assert r.kind == "limit_cycle" and r.period_multiplicity == 1
    assert r.reference == "section.structure.beta" and r.events_per_cycle == 4
    assert r.amplitude["section.structure.beta"] > delta  # the flap swings through the gap and out
    assert r.peaks("beta")[0][0] == pytest.approx(r.frequency_hz, rel=1e-3)


def test_failed_run_is_undecided_and_amplitude_limit_divergent(freeplay):
    failed = ae.Solution(freeplay.t, freeplay.y, freeplay.state_names, status="incomplete",
                         message="CVODE failed at t = 1", info=freeplay.info, quantities=freeplay.quantities)
    r = classify(failed)
    assert r.kind == "undecided" and r.pending == "failed" and "CVODE failed" in r.reason
    y = freeplay.y.copy()
    y[-5:] = np.nan
    overflow = ae.Solution(freeplay.t, y, freeplay.state_names, info=freeplay.info, quantities=freeplay.quantities)
    assert classify(overflow).pending == "failed"
    r = classify(freeplay, max_amplitude={"x": 0.04})
    assert r.kind == "divergent" and "max_amplitude" in r.reason


# -- sections, plots, output ----------------------------------------------------------------------

def test_poincare_sections_of_the_freeplay_cycle(freeplay):
    up = poincare_section(freeplay, "x", level=0.0)
    # inside the band the mass coasts at omega X
    np.testing.assert_allclose(up.values["body.x_dot"], OMEGA * X, rtol=1e-6)
    np.testing.assert_allclose(np.diff(up.times), PERIOD, rtol=1e-6)
    top = poincare_section(freeplay, "x", kind="maximum")
    np.testing.assert_allclose(top.values["body.x"], DELTA + X, rtol=1e-6)


def test_spectrum_of_a_sinusoid_has_its_amplitude():
    s = spectrum(signal(lambda t: 0.2 * np.sin(2 * np.pi * 3.0 * t), 20.0), "x", t_transient=0.0)
    f, a = s.peaks[0]
    assert f == pytest.approx(3.0, rel=1e-4) and a == pytest.approx(0.2, rel=1e-3)


def test_to_dict_is_json(freeplay):
    r = classify(freeplay)
    out = json.loads(json.dumps(r.to_dict(spectra=True)))
    assert out["kind"] == "limit_cycle" and out["period_multiplicity"] == 1
    assert out["amplitude"]["body.x"] == pytest.approx(0.05, rel=1e-6)
    assert len(out["spectra"]["body.x"]["frequency_hz"]) == len(r.spectra["body.x"].frequency)
    assert set(KINDS) >= {out["kind"]}


def test_plots_carry_units(freeplay):
    ax = plot_phase_portrait(freeplay, "x")
    assert ax.get_xlabel() == "body.x [m]" and ax.get_ylabel() == "body.x rate [m/s]"
    pitch = signal(lambda t: np.radians(2.0) * np.sin(2 * np.pi * t), 10.0, quantity="rotation")
    ax = plot_phase_portrait(pitch, "x")
    assert ax.get_xlabel() == "x [deg]" and ax.get_ylabel() == "x rate [deg/s]"
    assert np.max(ax.lines[-1].get_xdata()) == pytest.approx(2.0, rel=1e-3)
    ax = plot_poincare(freeplay, "x", kind="maximum")
    assert ax.get_xlabel() == "body.x [m], return i"
    ax = plot_poincare(poincare_section(pitch, "x"), x="x", y="x_dot")
    assert ax.get_ylabel() == "x rate [deg/s]"


def test_bifurcation_diagram_marks_each_kind(freeplay):
    responses = [classify(freeplay), classify(oscillator(0.8)), classify(oscillator(-0.4)),
                 classify(freeplay, max_amplitude=0.01)]
    ax = plot_bifurcation([1.0, 2.0, 3.0, 4.0], responses, coordinate="x")
    assert {line.get_label() for line in ax.lines} == {"limit_cycle", "decayed", "divergent", "undecided"}
    assert ax.get_ylabel() == "amplitude of x [m]" and ax.get_xlabel() == "airspeed [m/s]"
    ax = plot_bifurcation([1.0, 2.0], [[0.01, 0.02], 0.5], kinds=["limit_cycle", "non_periodic"],
                          quantity="rotation", units="US")
    assert ax.get_ylabel() == "amplitude [deg]" and ax.get_xlabel() == "airspeed [ft/s]"
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.degrees([0.01, 0.02]))


@pytest.mark.parametrize("kwargs, match", [
    (dict(tol=2.0), "tol = 2.0"),
    (dict(divergence_factor=0.5), "divergence_factor"),
    (dict(t_transient=99.0), "t_transient = 99"),
    (dict(max_period=0), "max_period"),
    (dict(max_amplitude={"x": -1.0}), r"max_amplitude\['x'\] must be positive"),
    (dict(scale=[1.0]), r"scale must be a dict of coordinate name -> magnitude, got list"),
    (dict(scale={"x": -1.0}), r"scale\['body.x'\] = -1 is a magnitude"),
    (dict(scale={"y": 1.0}), r"coordinate 'y' is not in the classified coordinates"),
    (dict(span={"x": (1.0, 0.0)}), r"span\['body.x'\] = \(1, 0\): the least value exceeds the largest"),
    (dict(span={"x": 1.0}), r"span\['body.x'\] must be a \(least, largest\) pair"),
    (dict(span={"x": (0.0, np.nan)}), r"span\['body.x'\]"),
])
def test_bad_options_name_the_item(freeplay, kwargs, match):
    with pytest.raises(ae.ParameterError, match=match):
        classify(freeplay, **kwargs)


def test_unknown_coordinate_and_bad_input():
    with pytest.raises(ae.ModelError, match="unknown state 'y'"):
        classify(signal(np.sin, 10.0), coordinates=["y"])
    with pytest.raises(ae.ParameterError, match="expected an aeroelastic.Solution"):
        classify(np.zeros(10))
    assert isinstance(classify(signal(np.sin, 100.0)), Response)


def test_names_are_full_or_a_unique_suffix():
    t = np.linspace(0.0, 20.0, 20001)
    names = ["wing.h", "wing.flap.h"]
    two = ae.Solution(t, np.column_stack([np.sin(2 * np.pi * t), 0.5 * np.sin(2 * np.pi * t)]),
                      names, info={"coordinates": names, "units": "SI"}, quantities=["displacement"] * 2)
    r = classify(two)
    assert r.peaks("flap.h") == r.peaks("wing.flap.h")
    with pytest.raises(ae.ParameterError, match="coordinate 'h' is ambiguous in the response; it has wing"):
        r.peaks("h")
    with pytest.raises(ae.ParameterError, match="coordinate 'y' is not in the response"):
        r.peaks("y")
    section = poincare_section(two, "wing.h")
    assert plot_poincare(section, x="wing.h_dot", y="flap.h").get_ylabel() == "wing.flap.h [m]"
    with pytest.raises(ae.ParameterError, match="state 'h' is ambiguous in the section"):
        plot_poincare(section, x="h", y="flap.h")


def test_dop853_is_read_on_its_dense_output():
    # DOP853 steps a third of a period: read on its 11 step points per cycle joined by cubics, this
    # decay rested at 7.8e-6 (0.008 % of the release, beside an exact 0) at rate -0.399997. Sampled
    # from the method's own interpolant, the reading is the analytic one to the integration tolerance.
    c = 0.8
    g = ae.SystemGraph("oscillator", units="SI")
    g.add(ModalStructure("body", coordinates=["x"], mass=[[1.0]], stiffness=[[400.0]], damping=[[c]],
                         quantities=["displacement"]))
    sol = g.compile().simulate(10.0, {"body.x": 0.1}, solver="scipy", method="DOP853", rtol=1e-8)
    r = classify(sol)
    # measured 1.0e-8 (1e-7 of the release): a margin of 10 that the step-point reading misses by 78
    assert r.kind == "decayed" and abs(r.equilibrium["body.x"]) < 1e-7
    assert r.growth_rate == pytest.approx(-c / 2, rel=1e-7)
    assert r.frequency_hz == pytest.approx(np.sqrt(400.0 - c**2 / 4) / (2 * np.pi), rel=1e-7)


def test_the_cycles_reductions_are_those_of_each_cycle_alone():
    # classify cuts a window's extrema into cycles by index ranges (one reduceat for all cycles): checked
    # against each cycle's own slice, on sorted times with cycles holding none, one or several extrema and
    # an extremum exactly at a crossing (strictly inside excludes it); max and min are exact, so equal
    from aeroelastic.transient.response import _inside, _per_cycle

    rng = np.random.default_rng(3)
    times = np.sort(rng.uniform(0.0, 10.0, 40))
    values = rng.normal(size=40)
    up = np.array([-1.0, 0.5, 0.5000001, times[7], 4.0, 4.0 + 1e-9, 9.0, 12.0])
    i0, i1 = _inside(times, up)
    for ufunc, empty, pick in ((np.maximum, -np.inf, np.max), (np.minimum, np.inf, np.min)):
        got = _per_cycle(values, i0, i1, ufunc, empty)
        for k, (a, b) in enumerate(zip(up[:-1], up[1:])):
            inside = values[(times > a) & (times < b)]
            assert got[k] == (pick(inside) if inside.size else empty)
    none = _per_cycle(np.empty(0), *_inside(np.empty(0), up), np.maximum, -np.inf)  # a window without extrema
    assert none.shape == (len(up) - 1,) and (none == -np.inf).all()


def _two(a, b, t_end=40.0, n=40001):
    t = np.linspace(0.0, t_end, n)
    names = ["a", "b"]
    return ae.Solution(t, np.column_stack([a(t), b(t)]), names, info={"coordinates": names, "units": "SI"},
                       quantities=["displacement"] * 2)


def test_a_harmonic_on_the_reference_does_not_hide_the_limit_cycle():
    # b moves most relative to its scale (a's start decays from three times its cycle), so it is the reference;
    # its 11th harmonic crosses its mean 11 times a period, beyond max_period = 8. The state (a, b) is periodic
    # at 1 Hz all the same, which a's section shows: its returns repeat every crossing
    def a(t):
        return np.sin(2 * np.pi * t) + 2.0 * np.exp(-t)

    def b(t):
        return np.sin(22 * np.pi * t) + 0.5 * np.sin(2 * np.pi * t)

    r = classify(_two(a, b))
    assert r.kind == "limit_cycle" and r.period_multiplicity == 1 and r.reference == "a"
    # the crossing times are roots of a spline through samples 1e-3 s apart (error ~ (2 pi f dt)^4 / 384)
    assert r.frequency_hz == pytest.approx(1.0, rel=1e-6)
    assert "b" in r.reason  # the section that did not repeat is said


def test_no_section_of_a_quasi_periodic_state_repeats():
    # each coordinate alone is periodic, the state (a, b) is not: no coordinate's returns may repeat
    r = classify(_two(lambda t: np.sin(2 * np.pi * t), lambda t: 0.7 * np.sin(2 * np.pi * np.sqrt(2) * t)))
    assert r.kind == "non_periodic"
