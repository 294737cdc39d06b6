"""Modes a tracking may have swapped, and when that leaves "no flutter" standing.

Fung's bridge (cases.md section 2) with steady aerodynamics, x_alpha = 0 and a = 0 has known
roots. The lift, 2 pi rho V^2 b alpha per span, acts on the heave equation but depends on the
pitch only, and its moment about midchord, L b / 2, on the pitch only: the equations are block
triangular. The heave root stays at omega_h; the pitch root is omega(V)^2 = omega_alpha^2 -
V^2 / (mu r_alpha^2 b^2) (I_alpha = mu pi rho b^4 r_alpha^2), real and zero at the divergence
speed V_D = omega_alpha b sqrt(mu r_alpha^2), and it passes omega_h at
V_x = b sqrt(mu r_alpha^2 (omega_alpha^2 - omega_h^2)). There the two roots meet with parallel
shapes (the pitch mode's heave part grows without bound), so no tracking can tell them apart;
yet both are undamped at every speed, so no labelling of them flutters.
"""

import math
import re

import numpy as np
import pytest

from aeroelastic.casefiles.loader import load_case
from aeroelastic.cli import main
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.flutter.result import Crossing
from aeroelastic.flutter.tracking import Doubts, ModeSwapWarning, settled, swaps_cannot_hide_flutter, undecided
from conftest import eig_atol


@pytest.fixture(scope="module")
def steady_bridge(tmp_path_factory):
    source = load_case("fung-bridge").tables["section"]
    path = tmp_path_factory.mktemp("steady") / "steady.toml"
    lines = ['units = "US"', "[section]"] + [f"{k} = {v!r}" for k, v in source.items()] + \
            ["[aero]", 'model = "steady"']
    path.write_text("\n".join(lines) + "\n")
    return path, source


def analytic(source):
    """omega_h, the pitch root's omega(V) (rad/s), V_x and V_D (ft/s)."""
    b, mu, r2 = source["b"], source["mu"], source["r_alpha2"]
    wh, wa = source["omega_h"], source["omega_alpha"]
    return wh, (lambda v: np.sqrt(wa ** 2 - v ** 2 / (mu * r2 * b ** 2))), \
        b * math.sqrt(mu * r2 * (wa ** 2 - wh ** 2)), wa * b * math.sqrt(mu * r2)


@pytest.mark.parametrize("method", ["pk", "statespace"])
def test_swapped_undamped_modes_leave_no_flutter(steady_bridge, method):
    path, source = steady_bridge
    wh, pitch, v_cross, v_div = analytic(source)
    with pytest.warns(ModeSwapWarning, match="ambiguous between 191"):
        result = case_flutter(load_case(path), method, progress=lambda text: None)
    # the roots are the analytic ones below the divergence (steady aerodynamics: p-k's roots are exact
    # eigenvalues; 1e-9 relative, the root solvers' convergence), undamped (|Re p| round-off)
    v = result.speeds[:, 0]
    below = v < 0.999 * v_div
    roots = np.sort(result.eigenvalues[below].imag, axis=1)
    expected = np.sort(np.column_stack([np.full(below.sum(), wh), pitch(v[below])]), axis=1)
    assert np.abs(roots - expected).max() <= 1e-9 * source["omega_alpha"]
    # undamped: the real parts are the eigensolver's round-off on A(V) = [[0, I], [-M^-1 (K - q Q(0)), 0]]
    # (p-k's matrix too, Q being real), conftest.eig_atol at each speed
    system = load_case(path).compile()
    atol = max(eig_atol(system.at(speed=float(speed)).state_matrix()[0]) for speed in v[below])
    assert np.abs(result.eigenvalues[below].real).max() <= atol
    # the frequencies cross at V_x = 191.37 ft/s, inside the stretch the tracking could not settle
    lo, hi = (float(x) for x in re.search(r"between ([\d.]+) ft/s and ([\d.]+) ft/s even", result.settled).groups())
    assert lo < v_cross < hi
    # no labelling of undamped roots flutters: "none", with that evidence; the divergence is V_D (1e-6)
    assert result.flutter_speed is None and result.undecided is None
    assert "no labelling of the modes has a flutter onset" in result.settled
    assert result.divergence_speed == pytest.approx(v_div, rel=1e-6)


def test_the_cli_says_none_and_why(steady_bridge, capsys):
    path, _ = steady_bridge
    with pytest.warns(ModeSwapWarning):
        assert main(["flutter", str(path), "--method", "pk"]) == 0
    out, _ = capsys.readouterr()
    assert "flutter speed      none up to" in out
    assert "settled            mode tracking is ambiguous between 191" in out


def test_swaps_hide_nothing_only_when_no_root_is_unstable():
    # two undamped oscillatory roots at 3 points: any labelling is neutral
    p = np.array([[1j, 2j], [1.5j, 1.6j], [2j, 1j]])
    g = np.zeros((3, 2))
    oscillatory = np.ones((3, 2), bool)
    assert "no labelling" in swaps_cannot_hide_flutter(p, g, oscillatory, 1e-8)
    # one oscillatory root unstable at one point: a swap could hide its onset
    unstable = g.copy()
    unstable[1, 0] = 0.01
    assert swaps_cannot_hide_flutter(p, unstable, oscillatory, 1e-8) is None
    # ... unless it is not of the kind a flutter crossing is on (a real root: divergence's business)
    assert swaps_cannot_hide_flutter(p, unstable, oscillatory & (unstable <= 0), 1e-8) is not None
    # a damping without value, or two modes on one root (another root may be missing there)
    assert swaps_cannot_hide_flutter(p, np.where(unstable > 0, np.nan, g), oscillatory, 1e-8) is None
    assert swaps_cannot_hide_flutter(np.array([[1j, 1j], [1j, 2j]]), np.zeros((2, 2)), np.ones((2, 2), bool),
                                     1e-8) is None


def test_only_the_swaps_are_cleared_by_the_evidence():
    reasons = Doubts(["modes may be swapped", "damping jumps"], ["modes may be swapped"])
    evidence = "no labelling of the modes has a flutter onset"
    assert undecided([], reasons) == "modes may be swapped; damping jumps"
    assert undecided([], reasons, evidence) == "damping jumps"  # a jump is no swap: still undecided
    assert settled([], reasons, evidence) == f"modes may be swapped; {evidence}"
    swaps = Doubts(["modes may be swapped"], ["modes may be swapped"])
    assert undecided([], swaps, evidence) is None and settled([], swaps, None) is None
    onset = [Crossing("flutter", 0, 100.0, 1.0, 0.1, 1, 1j)]
    assert undecided(onset, reasons) is None and settled(onset, swaps, evidence) is None


def test_swaps_above_the_flutter_onset_leave_it_standing():
    # up to the first onset every root was tracked without doubt, so its crossing stands whatever the
    # labels above it; a doubt met below it (or at an unknown place, or on a sweep in another parameter
    # than the speed) could hide an earlier onset, and settles nothing
    onset = [Crossing("flutter", 0, 100.0, 1.0, 0.1, 1, 1j), Crossing("flutter", 0, 120.0, 1.0, 0.1, -1, 1j),
             Crossing("flutter", 1, 90.0, 1.0, 0.1, -1, 1j)]   # a recovery below it is no onset
    above = Doubts(["ambiguous between 101 m/s and 102 m/s"], ["ambiguous between 101 m/s and 102 m/s"],
                   [(101.0, 102.0)])
    text = settled(onset, above, speed_unit="m/s")
    assert text.startswith("ambiguous between 101 m/s and 102 m/s; all above the flutter speed 100 m/s")
    assert undecided(onset, above) is None
    below = Doubts(above, above.swaps, [(99.0, 101.0)])
    assert settled(onset, below, speed_unit="m/s") is None
    assert settled(onset, above) is None                       # a sweep in k: its spans are no speeds
    assert settled(onset, Doubts(above, above.swaps), speed_unit="m/s") is None   # where unknown


def test_the_tracking_warning_carries_its_span_and_unit():
    # two roots that meet with one shape at x = 1: no pairing is clear there
    from aeroelastic.flutter.tracking import ModeSet, track_modes, tracking_doubts

    def solve(x, reference):
        return ModeSet(np.array([1j * (1 + x), 1j * (3 - x)]), np.ones((2, 2)) + 0j)

    with pytest.warns(ModeSwapWarning, match=r"between [\d.]+ m/s and [\d.]+ m/s"), tracking_doubts() as reasons:
        track_modes(np.linspace(0.0, 2.0, 5), solve, describe=lambda x: f"{x:.6g} m/s")
    assert reasons.spans and all(0.0 <= lo < hi <= 2.0 for lo, hi in reasons.spans)
