"""The bounded-force theorem and the verdicts it and the periodic orbits settle."""

import json

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.transient.bounded_force import bounded_force_theorem, outer_flutter_speed, outer_system
from aeroelastic.casefiles.loader import load_case
from aeroelastic.cli import main
from aeroelastic.components import FreeplaySpring, LinearDamper, ModalStructure
from aeroelastic.flutter.statespace import statespace_method
from aeroelastic.transient.settle import settled_run
from aeroelastic.transient.window import PERIODS, observation_window
from conftest import dot_atol

HP = """name = "hp-freeplay"
description = "Hodges-Pierce section, quasi-steady, +-0.01 rad pitch freeplay"
units = "nondimensional"
[section]
units = "nondimensional"
mu = 20.0
a = -0.2
x_alpha = 0.1
r_alpha2 = 0.24
omega_h = 0.4
[aero]
model = "quasi_steady"
[[nonlinear]]
type = "freeplay"
coordinate = "alpha"
half_width = 0.01
[flight]
speed = 0.8
[initial]
alpha = 0.05
[simulate]
t_end = 1500.0
"""


def _damped_gap(zeta, m=2.0, k=800.0, delta=0.01):
    g = ae.SystemGraph("gap", units="SI")
    body = g.add(ModalStructure("body", coordinates=["x"], mass=[[m]], stiffness=[[0.0]]))
    gap = g.add(FreeplaySpring("stop", stiffness=k, half_width=delta))
    damper = g.add(LinearDamper("damper", damping=2.0 * zeta * np.sqrt(k * m)))
    for element in (gap, damper):
        g.connect(element.flange_a, body.port["x"])
        g.connect(element.flange_b, g.ground)
    return g.compile()


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.3])
def test_the_ultimate_bound_of_a_damped_gap_is_its_analytic_l1_norm(zeta):
    # outer system m x'' + c x' + k x = u, |u| <= k delta: the bound k delta int |h| is
    # delta coth(zeta pi / (2 sqrt(1 - zeta^2))) (the damped sine's L1 norm summed over half periods).
    # The computed one adds a tail bound of 1e-6 of the crude bound: an upper bound within 2e-6.
    delta = 0.01
    bound = bounded_force_theorem(_damped_gap(zeta, delta=delta)).ultimate_bound["body.x"]
    exact = delta / np.tanh(zeta * np.pi / (2.0 * np.sqrt(1.0 - zeta**2)))
    assert exact <= bound <= exact * (1.0 + 2e-6)


def test_the_l1_norms_of_many_responses_are_each_ones_alone():
    # the 48-state stabilator's outer system below its outer flutter speed: its 8 coordinates' responses to the
    # freeplay's force share the grid and its exponentials, which is all that is shared, so each row's norm is
    # its own computed alone but for the order of the products' sums over the poles. Each of the N + 1 values
    # of a row's primitive is then off by at most (poles) eps times its crude bound sum |r| / |sigma|, and the
    # norm, N differences of them, by twice N times that. A row without the slowest-decaying pair has a
    # shorter horizon, its own grid, and its norm alone too
    import scipy.linalg

    from aeroelastic.transient.bounded_force import _TAIL, _grid, _horizon, _l1_norms

    outer = outer_system(load_case("stabilator-freeplay").compile())
    lam, V = scipy.linalg.eig(outer.A)
    W = np.linalg.inv(V).conj().T
    rows = V[:8] * (W.conj().T @ outer.forces[0][1])
    short = rows[0].copy()
    short[lam.real >= lam.real.max()] = 0.0  # the slowest pair's two poles
    horizon = [_horizon(lam, np.abs(r) / -lam.real, _TAIL) for r in (rows[0], short)]
    assert horizon[1] < horizon[0]
    rows = np.vstack([rows, short])
    together = _l1_norms(lam, rows)
    alone = np.array([_l1_norms(lam, r)[0] for r in rows])
    assert together.shape == (9,) and (together > 0).all() and together[-1] != together[0]
    crude = np.abs(rows) @ (1.0 / -lam.real)
    samples = [len(_grid(lam, _horizon(lam, np.abs(r) / -lam.real, _TAIL))) for r in rows]
    rounding = 2.0 * np.array(samples) * len(lam) * np.finfo(float).eps * crude
    assert (np.abs(together - alone) <= rounding).all()
    assert (rounding < 1e-6 * together).all()  # far below the norms: rows mixed up would not pass


def test_an_undamped_outer_system_is_outside_the_theorem():
    reading = bounded_force_theorem(load_case("freeplay-oscillator").compile())
    assert not reading.applies and "neutrally stable" in reading.reason


def test_the_outer_flutter_speed_is_the_engaged_models_state_space_flutter_speed():
    # Brent on the largest real part against the state-space sweep's own refinement (crossing_rtol 1e-6)
    system = load_case("fung-bridge-freeplay").compile()
    speeds = np.linspace(20.0, 300.0, 57)
    outer = outer_flutter_speed(system, speeds)
    assert outer == pytest.approx(statespace_method(system, speeds).flutter_speed, rel=2e-6)
    assert outer == pytest.approx(162.778, abs=5e-4)


def test_a_history_below_the_outer_flutter_speed_stays_within_the_bound():
    # 140 ft/s, from 25 band half-widths: the whole history under the bound from its start, and the
    # settled cycle (7.4 half-widths) under the ultimate bound; the inequality is the theorem's
    system = load_case("fung-bridge-freeplay").compile(speed=140.0)
    reading = bounded_force_theorem(system)
    solution = system.simulate(300.0, {"alpha": "5deg"})
    i = system.state_index("alpha")
    assert np.abs(solution.y[:, i]).max() <= reading.peak_bound(solution.y[0], i)
    tail = solution.t > 250.0
    assert np.abs(solution.y[tail, i]).max() <= reading.ultimate_bound[system.coordinates[i]]


def test_past_the_escape_amplitude_the_modal_amplitude_only_grows():
    system = load_case("fung-bridge-freeplay").compile(speed=175.0)
    reading = bounded_force_theorem(system)
    solution, response, _ = settled_run(system, 600.0, {"alpha": "0.1deg"}, max_t_end=600.0,
                                        limits={"alpha": "100deg"}, decisive=True)
    assert response.kind == "divergent" and response.evidence.level == "proven"
    t_escape = response.evidence.figures["escape_time"]
    past = solution.y[solution.t >= t_escape]
    z = reading.modal_amplitude(past)
    # d|z|/dt >= sigma |z| - beta > 0 there: every sample above the one before, to the rounding of the two
    # complex dot products |w^H y| (conftest.dot_atol on the real and the imaginary part: sqrt(2) n eps
    # |w| . |y| each)
    rounding = np.sqrt(2) * dot_atol(np.abs(past), np.abs(reading.left_vector))
    assert z.size > 10 and np.all(np.diff(z) > -(rounding[1:] + rounding[:-1]))


@pytest.mark.parametrize("name", ["fung-bridge-freeplay", "conner-3dof-freeplay", "supersonic-section-freeplay"])
def test_no_history_below_the_outer_flutter_speed_is_called_divergent(name):
    # a bound of twice the band edge that every run passes at once (from the centre with a pitch rate that
    # swings it 20 edges at the lowest structural frequency): below the outer flutter speed the reading is
    # "exceeded" (an allowable passed), proven, never "divergent", over the case's range
    case = load_case(name)
    system = case.compile()
    lo, hi, _ = case.tables["flutter"]["speeds"]
    outer = outer_flutter_speed(system, np.linspace(lo, hi, 30))
    (coordinate, (_, edge)), = system.bands().items()
    for speed in np.linspace(lo, outer, 6)[1:-1]:
        at = system.at(speed=speed)
        rate = 20.0 * edge * 2.0 * np.pi * PERIODS / observation_window(at)
        _, response, _ = settled_run(at, 20.0, {coordinate + "_dot": rate}, max_t_end=20.0, n_output=20000,
                                     limits={coordinate: 2 * edge}, decisive=True)
        assert response.kind == "exceeded" and response.evidence.level == "proven", (speed, response.reason)


def test_a_converging_cycle_read_as_non_periodic_is_a_confirmed_limit_cycle(capsys, tmp_path):
    # The returns contract by 2 % a period and have not met the tolerance after 1500 time units: the window
    # reads non-periodic; shooting from the last return finds the stable cycle (period 7.311326, pitch peak
    # 0.0704844 rad, multipliers 1, 0.979749, -0.683129 +- 0.204072i), which the answer must be within 0.1 %
    case = tmp_path / "hp.toml"
    case.write_text(HP)
    assert main(["simulate", str(case), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    figures = report["evidence"]["figures"]
    assert report["outcome"] == "limit_cycle" and report["evidence"]["level"] == "confirmed"
    assert figures["period"] == pytest.approx(7.311326, rel=1e-3)
    assert figures["peak"]["section.structure.alpha"] == pytest.approx(0.0704844, rel=1e-3)
    mu = sorted(complex(*m).real for m in figures["multipliers"])
    np.testing.assert_allclose(mu, [-0.683129, -0.683129, 0.979749, 1.0], atol=1e-5)
    assert 1.0 / report["frequency_hz"] == pytest.approx(7.311326, rel=1e-3)
    assert main(["simulate", str(case)]) == 0
    assert "evidence confirmed: periodic orbit by shooting" in capsys.readouterr().out


def test_the_exceedance_speed_of_an_allowable_is_where_the_attracting_cycle_reaches_it(capsys):
    # From 25 band half-widths the start is drawn to the large symmetric cycle, whose amplitude reaches 10 deg
    # (50 half-widths) at about 159.6 ft/s on the continued branch: both ends of the row's bracket are settled
    # by the cycle shot from the slow transient (confirmed), its peak under 10 deg below and over it above
    code, out, _ = run(capsys, "boundary", "fung-bridge-freeplay", "--initial", "alpha=5deg:5deg:1", "--allowable",
                       "alpha=10deg", "--speeds", "150:162", "--t-end", "100", "--engine", "serial", "--json")
    row, = json.loads(out)["rows"]
    assert code == 0 and row["outcome"] == "found" and row["exceedance_speed"] == pytest.approx(159.6, abs=0.3)
    below, above = row["evidence"]["below"], row["evidence"]["above"]
    assert below["level"] == above["level"] == "confirmed"
    alpha = "section.structure.alpha"
    assert below["figures"]["peak"][alpha] < np.radians(10.0) < above["figures"]["peak"][alpha]


def test_a_bracket_around_the_outer_flutter_speed_is_closed_from_either_side_of_it():
    # verdicts that cannot be had within 0.1 of the pivot (growth and decay too slow there): bisection would
    # run into them; the pivot's steps (2 rtol-widths above, 1 below) close the bracket around it instead
    pivot, rtol, asked = 162.78, 2e-3, []

    def verdict(speed):
        asked.append(speed)
        return None if abs(speed - pivot) < 0.1 else speed > pivot

    from aeroelastic.transient.nonlinear_flutter import _search

    outcome, (lo, hi), note, _ = _search(verdict, [120.0, 220.0], rtol, [], 60, pivot=pivot)
    assert lo < pivot < hi and hi - lo == pytest.approx(3 * rtol * pivot, rel=1e-9)
    assert outcome == "undecided" and "outer flutter speed" in note and all(abs(v - pivot) >= 0.1 for v in asked)


def test_the_boundary_plot_draws_brackets_as_error_bars_and_counts_them():
    from aeroelastic.plotting import plot_boundary

    rows = [{"band": None, "initial": 0.01, "divergence_speed": 160.0, "bracket": [159.9, 160.1], "outcome": "found"},
            {"band": None, "initial": 0.02, "divergence_speed": None, "bracket": [162.4, 163.4],
             "outcome": "undecided"}]
    ax = plot_boundary(rows, quantity="rotation", speed_unit="ft/s", coordinate="alpha").axes[0]
    assert ax.get_title() == "2 rows, 1 of them brackets (error bars)"
    bars = [c for c in ax.collections if c.get_segments()]
    (lo, hi), = [(seg[:, 1].min(), seg[:, 1].max()) for c in bars for seg in c.get_segments()]
    assert (lo, hi) == pytest.approx((162.4, 163.4))


def test_equal_brackets_of_two_bands_are_drawn_apart_and_an_undrawn_row_is_counted():
    # Two bands giving the same bracket at the same start (as the Fig. 3 map does above the outer flutter speed):
    # each band's bar must stand at its own abscissa, within 1 % of the log axis of the start it belongs to
    from aeroelastic.plotting import plot_boundary

    same = {"initial": 0.01, "divergence_speed": None, "bracket": [162.4, 163.4], "outcome": "undecided"}
    rows = [dict(same, band=0.01), dict(same, band=0.02),
            {"band": 0.01, "initial": 0.1, "divergence_speed": 150.0, "outcome": "found"},
            {"band": 0.02, "initial": 0.1, "divergence_speed": None, "bracket": None, "outcome": "none"}]
    ax = plot_boundary(rows, quantity="length", speed_unit="m/s", coordinate="h").axes[0]
    assert ax.get_title() == "4 rows, 2 of them brackets (error bars); 1 without a speed or bracket (not drawn)"
    xs = [seg[0, 0] for c in ax.collections for seg in c.get_segments()]
    assert len(xs) == 2 and xs[0] != xs[1]
    assert all(abs(np.log10(x / 0.01)) <= 0.01 for x in xs)


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_a_root_beyond_the_fitted_reduced_frequencies_is_a_fit_artefact_not_undecided_flutter():
    # The stabilator with its actuator twice as stiff: mode 4 (about 110 Hz) lies at k = 16 at 50 m/s, far beyond
    # the fitted 0-2, and the rational fit makes it unstable there. It is flagged and the sweep goes on: the
    # flutter speed by the state space against p-k on the tables, 1 % (the acceptance; the fit's error
    # at the flutter point is 0.45 % here)
    from aeroelastic.flutter.analysis import case_flutter

    def stiffer(data):
        data["pitch"]["stiffness"] = 3.0e6

    case = load_case("stabilator", edit=stiffer)
    speeds = np.linspace(50.0, 800.0, 76)
    ss, pk = case_flutter(case, "statespace", speeds), case_flutter(case, "pk", speeds)
    assert ss.undecided is None and "mode 4 is unstable at the first speed 50" in ss.settled
    assert "fit artefact" in ss.settled and ss.extrapolated[0, 3] and not ss.extrapolated[0, 0]
    assert ss.flutter_speed == pytest.approx(pk.flutter_speed, rel=0.01)
    crossing = ss.flutter
    assert not ss.extrapolated[np.argmin(np.abs(ss.speeds[:, 0] - ss.flutter_speed)), crossing.mode]
    # the artefact is judged on the table, not on the fit's range: p-k at 50 m/s finds that mode stable, and its
    # g there is the p-k sweep's own at its first speed (the same root solved to rtol 1e-9: g to 1e-6 of itself)
    from aeroelastic.flutter import pk_roots
    from aeroelastic.flutter.analysis import frequency_domain_model

    assert "but p-k on the tabulated Q(k) (g = -0.00407 at 108.9 Hz" in ss.settled
    _, _, g = pk_roots(frequency_domain_model(case.compile()), 50.0)
    j = int(np.argmin(np.abs(pk.eigenvalues[0].imag / (2 * np.pi) - 108.9)))
    assert g[j] == pytest.approx(pk.damping[0, j], rel=1e-6) and g[j] < 0


def test_a_root_unstable_at_the_first_speed_on_the_table_too_is_no_fit_artefact():
    # Fung's bridge from 170 ft/s, above its flutter speed: the state space finds the coupled mode unstable at the
    # first speed inside the fitted k, and p-k on the exact Theodorsen Q(k) finds it unstable too: no answer
    # (start lower), not an artefact
    from aeroelastic.flutter.analysis import case_flutter

    ss = case_flutter(load_case("fung-bridge"), "statespace", np.linspace(170.0, 300.0, 14))
    assert ss.flutter_speed is None and ss.settled is None
    assert "mode 2 is already unstable at the first speed 170" in ss.undecided
    assert "p-k on the exact Q(k) (g = 0.0277" in ss.undecided and "agrees" in ss.undecided


def _five_degree_band(speed):
    from aeroelastic.transient.nonlinear_flutter import set_band

    case = load_case("fung-bridge-freeplay", edit=lambda data: set_band(data, "alpha", np.radians(5.0)))
    return case, case.compile().at(speed=speed)


def test_a_rest_read_above_the_outer_flutter_speed_is_refuted_and_the_run_goes_on_to_the_escape():
    # The 90-point map's row that was only observed: +-5 deg band, 2.23 deg at 163.429 ft/s (0.65 ft/s above the
    # outer flutter speed). Its first 300 s window reads a steady decay to a rest outside the band; the only
    # equilibrium of that mode is the outer system's, unstable at the outer growth rate (the same matrix), so
    # the rest is refuted and the run, continued, passes the escape amplitude: divergence proven
    case, system = _five_degree_band(163.42887075478225)
    reading = bounded_force_theorem(system)
    _, response, _ = settled_run(system, 300.0, {**case.initial, "alpha": 0.03897238823220622}, max_t_end=2400.0,
                                 limits={"alpha": 8.726646259971647}, decisive=True)
    assert response.kind == "divergent" and response.evidence.level == "proven"
    statement = response.evidence.statement
    assert "the window read a rest" in statement and "is unstable" in statement
    assert f"linearization {reading.growth_rate:.6g} per time unit" in statement
    assert response.evidence.figures["escape_time"] > 300.0


def test_a_run_stopped_at_its_bound_is_continued_until_it_passes_the_escape_amplitude():
    # the same band at 166 ft/s, 3.2 ft/s above the outer flutter speed, from 0.62 deg: the run passes its 20 deg
    # bound at 94 s, inside the longest window (300 s), with the escape amplitude still ahead; continued past the
    # window for the time the outer growth rate needs, it passes the escape amplitude. (Closer to the outer
    # flutter speed, at 163.43 ft/s, the run's path over 1800 s changed with the BLAS kernel: there the growth
    # rate is 1.3e-3 /s and round-off decides which band crossing comes first. Here the switch times of Haswell,
    # Sandybridge, Prescott, Nehalem and SkylakeX agree to 1e-12 s.)
    case, system = _five_degree_band(166.0)
    solution, response, _ = settled_run(system, 100.0, {**case.initial, "alpha": np.radians(0.62)}, max_t_end=300.0,
                                        limits={"alpha": np.radians(20.0)}, decisive=True)
    assert solution.t[-1] < 100.0 and abs(solution.y[-1, solution.index("alpha")]) == pytest.approx(np.radians(20.0))
    assert response.kind == "divergent" and response.evidence.level == "proven"
    assert "continued past its bound" in response.evidence.statement
    assert response.evidence.figures["escape_time"] > 300.0


def test_no_stabilator_history_below_its_outer_flutter_speed_is_called_divergent():
    # The stabilator's outer system (the actuator engaged) is unstable below about 140 m/s only through the mode
    # at 103 Hz, at k = 15 there, far beyond the fitted 0-2: the rational fit's artefact (as with the stiffer
    # actuator above), where the compiled model itself flutters. Over its stable range up to the outer flutter
    # speed (554 m/s) a run that passes twice the band edge has exceeded an allowable, never diverged (as above)
    from aeroelastic.flutter.statespace import _fitted_range, _semichord

    case = load_case("stabilator-freeplay")
    system = case.compile()
    lam = np.linalg.eigvals(outer_system(system.at(speed=50.0)).A)
    top = lam[np.argmax(lam.real)]
    assert top.real > 0 and abs(top.imag) * _semichord(system) / 50.0 > 5 * _fitted_range(system)[1]
    outer = outer_flutter_speed(system, np.linspace(200.0, 700.0, 30))
    (coordinate, (_, edge)), = system.bands().items()
    for speed in np.linspace(200.0, outer, 4)[1:-1]:
        at = system.at(speed=speed)
        rate = 20.0 * edge * 2.0 * np.pi * PERIODS / observation_window(at)
        _, response, _ = settled_run(at, 0.5, {coordinate + "_dot": rate}, max_t_end=0.5, n_output=20000,
                                     limits={coordinate: 2 * edge}, decisive=True)
        assert response.kind == "exceeded" and response.evidence.level == "proven", (speed, response.reason)
