"""Ranges a user did not give: the speeds of a flutter sweep chosen from the structure,
the time window of a run from its lowest frequency, and progress on stderr.

Each published section (cases.md sections 2, 3, 4, 6) is run twice by one method: on
its case's [flutter] speeds and with none; both refine the crossing to the method's
1e-6, so the two flutter speeds agree to about 1e-6 (measured 1e-9 ... 8e-8).
"""

import json
import math

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.cli import main
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.flutter.tracking import TrackingWarning
from aeroelastic.flutter.analysis import K_END, POINTS_PER_DOUBLING
from aeroelastic.transient.window import PERIODS, observation_window

from conftest import EPS, ROOT, pencil_eig_atol


def without_speeds(spec):
    case = load_case(spec)
    case.tables = {key: value for key, value in case.tables.items() if key != "flutter"}
    return case


@pytest.mark.parametrize("spec, method, published", [
    ("fung-bridge", "pk", 161.76),        # ft/s, cases.md section 2
    ("fung-bridge", "k", 161.76),
    ("conner-3dof", "statespace", 23.9),  # m/s, cases.md section 4 (23.87 as the library gives it)
    ("hodges-pierce", "pk", None),        # cases.md section 3: computed, checked elsewhere
])
def test_the_automatic_range_finds_the_flutter_of_the_explicit_one(spec, method, published):
    explicit = case_flutter(load_case(spec), method)
    automatic = case_flutter(without_speeds(spec), method)
    assert automatic.flutter_speed == pytest.approx(explicit.flutter_speed, rel=2e-6)
    assert automatic.flutter_frequency_hz == pytest.approx(explicit.flutter_frequency_hz, rel=1e-5)
    if published is not None:
        assert automatic.flutter_speed == pytest.approx(published, rel=2e-3)


def test_the_automatic_range_finds_the_bah_plane_flutter():
    # the Nastran case (cases.md section 6): flutter near 394 m/s at Mach 0.2; two rigid
    # modes (omega = 0) are left out of the range; the sweep doubles up to 493 m/s
    spec = str(ROOT / "examples" / "bah-plane.toml")
    explicit = case_flutter(load_case(spec), "pk")
    automatic = case_flutter(without_speeds(spec), "pk")
    assert automatic.flutter_speed == pytest.approx(explicit.flutter_speed, rel=2e-6)
    assert automatic.flutter_speed == pytest.approx(394.0, rel=2e-3)


def test_no_flutter_is_reported_with_the_speed_searched_to(tmp_path, capsys):
    # Fung's bridge with steady aerodynamics and x_alpha = 0: lift and moment do not couple
    # the modes, so there is no flutter at any speed; the search ends where the highest
    # mode's reduced frequency is K_END and says so
    path = tmp_path / "steady.toml"
    case = load_case("fung-bridge")
    source = dict(case.tables)
    lines = ['units = "US"', "[section]"] + [f"{k} = {v!r}" for k, v in source["section"].items()] + \
            ["[aero]", 'model = "steady"']
    path.write_text("\n".join(lines) + "\n")
    with pytest.warns(TrackingWarning, match="ambiguous between 191"):
        result = case_flutter(load_case(path), "pk", progress=lambda text: None)
    omega = max(np.sqrt(0.775), np.sqrt(2.41))
    assert result.flutter_speed is None
    # the uncoupled modes' frequencies cross near 191 ft/s, where the tracking cannot tell them apart;
    # both roots are undamped at every speed, so no labelling of them flutters: the verdict is "none",
    # with that evidence (tests/test_swapped_modes.py: the roots against the analytic ones)
    assert result.undecided is None and "ambiguous between 191" in result.settled
    v_max = omega * 30.0 / K_END  # 931 ft/s; the last point of the geometric grid at or past it
    assert v_max <= result.searched_up_to < v_max * 2 ** (1 / POINTS_PER_DOUBLING)
    assert main(["flutter", str(path), "--method", "pk"]) == 0
    out, err = capsys.readouterr()
    assert f"flutter speed      none up to {result.searched_up_to:.6g} ft/s" in out
    assert "flutter (pk): speeds" in err  # progress on stderr, one line per extension
    assert main(["flutter", str(path), "--method", "pk", "--json"]) == 0
    out, _ = capsys.readouterr()
    # the same sweep of the same case ends on the same point of the same geometric grid (a grid point, not
    # an iterate), printed with 17 digits, which round-trip a double: exact
    assert json.loads(out)["searched_up_to"] == result.searched_up_to
    assert json.loads(out)["undecided"] is None and "ambiguous between 191" in json.loads(out)["settled"]
    # the k method, on the same case, cannot tell them apart either (near k = 0.138), and settles it alike
    with pytest.warns(TrackingWarning, match="ambiguous"):
        k_result = case_flutter(load_case(path), "k")
    assert k_result.flutter_speed is None and k_result.undecided is None
    assert k_result.settled.startswith("in reduced frequency k: mode tracking is ambiguous")


def test_a_clean_sweep_without_flutter_says_none():
    # Fung's bridge below its flutter speed (161.76 ft/s, cases.md section 2): the modes stay apart,
    # nothing is in doubt, so p-k answers "none", not undecided; the k method sweeps every reduced
    # frequency of these speeds' modes, finds the flutter (0.2 %, as test_statespace asks) and is decided
    case = load_case("fung-bridge")
    result = case_flutter(case, "pk", speeds=np.linspace(20.0, 140.0, 25))
    assert result.flutter_speed is None and result.undecided is None
    result = case_flutter(case, "k", speeds=np.linspace(20.0, 140.0, 25))
    assert result.flutter_speed == pytest.approx(161.76, rel=2e-3) and result.undecided is None


def test_a_structure_without_elastic_modes_asks_for_speeds():
    g = ae.SystemGraph("free", units="SI")
    from aeroelastic.components import ModalStructure

    g.add(ModalStructure("body", coordinates=["x"], mass=[[1.0]], stiffness=[[0.0]]))
    with pytest.raises(ae.ParameterError, match="no elastic mode .* give t_end"):
        observation_window(g.compile())


def _window_rtol(system):
    """Round-off bound of observation_window relative to periods 2 pi / omega: the pencil K - omega^2 M's
    lowest eigenvalue to its dense solver's bound (conftest.pencil_eig_atol), halved by the square root,
    plus the square root's, 2 pi's and the quotient's roundings and those of 2 pi / omega here (5 half-ulps)."""
    M, _, K = system.at(speed=0.0, density=0.0).second_order(None)
    lam, atol = pencil_eig_atol(K, M)
    i = np.argmin(np.where(np.abs(lam) > 0, np.abs(lam), np.inf))
    return atol[i] / (2 * abs(lam[i])) + 2.5 * EPS


def test_the_window_is_a_stated_number_of_periods_of_the_lowest_mode():
    # the freeplay oscillator: 800 N/m on 2 kg with the stop engaged (its reference
    # mode), omega = 20 rad/s; Fung's bridge: the plunge, omega_h = 0.88034084 rad/s: the window to the
    # round-off of the pencil's eigenvalue (_window_rtol, a few eps), where the next mode's window (the
    # pitch's) is 2.7 times shorter. The run's last instant is its t_end, the window itself.
    oscillator = load_case("freeplay-oscillator")
    system = oscillator.compile()
    assert observation_window(system) == pytest.approx(PERIODS * 2 * math.pi / 20.0, rel=_window_rtol(system), abs=0)
    bridge = load_case("fung-bridge").compile()
    assert observation_window(bridge) == pytest.approx(PERIODS * 2 * math.pi / 0.88034084,  # the file's omega_h
                                                       rel=_window_rtol(bridge), abs=0)
    # the same window at any speed: a system at() another condition shares the structure without air
    # (still_air), so its frequencies are not made again and are those of a system compiled afresh
    fast = bridge.at(speed=230.0)
    assert fast.still_air() is bridge.still_air() and fast.at(speed=100.0).still_air() is bridge.still_air()
    assert observation_window(fast) == observation_window(load_case("fung-bridge").compile().at(speed=230.0))
    # a case without t_end runs over that window
    oscillator.simulate_options.pop("t_end")
    sol = oscillator.simulate(n_output=11)
    assert sol.t[-1] == pytest.approx(PERIODS * 2 * math.pi / 20.0, rel=_window_rtol(system), abs=0)


def test_progress_goes_to_stderr_and_only_for_long_loops(capsys):
    from aeroelastic.progress import Ticker

    quiet = Ticker("sweep", 10)  # silent for its first second
    for i in range(10):
        quiet.step(i + 1)
    loud = Ticker("sweep", 3, after=0.0, every=0.0)
    for i in range(3):
        loud.step(i + 1)
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines()[0].startswith("sweep: 1/3") and len(err.splitlines()) == 3


def test_a_counter_never_reads_past_its_total(capsys):
    from aeroelastic.progress import Ticker

    # a sweep that inserts points where its tracking needs them solves more than it planned
    loud = Ticker("flutter", 3, after=0.0, every=0.0)
    for i in range(5):
        loud.step(i + 1)
    lines = capsys.readouterr().err.splitlines()
    assert lines[2].startswith("flutter: 3/3") and lines[4].startswith("flutter: 5 (3 planned, 2 added)")


@pytest.mark.parametrize("method, line", [("k", "flutter (k): reduced frequencies solved: 1/"),
                                          ("statespace", "flutter (state space): speeds solved: 1/"),
                                          ("pk", "flutter (p-k): speeds solved: 1/")])
def test_every_flutter_method_reports_progress_on_stderr_only(monkeypatch, capsys, method, line):
    import json

    from aeroelastic import progress
    from aeroelastic.cli import main

    # a ticker that speaks from the first point (a real one waits a second): each method counts its
    # points on stderr, and --json's stdout stays one JSON document
    start = progress.Ticker.__init__
    monkeypatch.setattr(progress.Ticker, "__init__",
                        lambda self, what, total, **_: start(self, what, total, after=0.0, every=0.0))
    assert main(["flutter", "fung-bridge", "--method", method, "--json"]) in (0, 1)
    out, err = capsys.readouterr()
    assert json.loads(out)["method"] == method
    assert any(text.startswith(line) for text in err.splitlines()), err
