"""The gallery examples double as regression tests.

Each script in ``examples/`` is run once with :func:`runpy.run_path` in a
temporary folder (matplotlib on Agg, so the figures land there) and the
module-level results it exposes are checked against the references of
``../shared/reference/cases.md``: [pub] published, [calc] an independent
calculation; a value without either is a regression value of this library.
"""

import math
import runpy
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pytest

from conftest import EPS

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


@pytest.fixture(scope="module")
def run_example(tmp_path_factory):
    """``run_example(name) -> (namespace, folder)``; each script runs once per module."""
    done = {}

    def run(name):
        if name not in done:
            folder = tmp_path_factory.mktemp(name)
            with pytest.MonkeyPatch.context() as mp:
                mp.chdir(folder)
                namespace = runpy.run_path(str(EXAMPLES / f"{name}.py"), run_name="__main__")
            plt.close("all")
            done[name] = namespace, folder
        return done[name]

    return run


# examples whose results are checked in another test module
TESTED_ELSEWHERE = {"plot_seed_fig2": "test_seed_examples.py"}


def test_every_example_is_tested():
    tested = {"plot_freeplay_oscillator", "plot_fung_bridge_flutter", "plot_hodges_pierce_flutter",
              "plot_conner_3dof_flutter", "plot_bah_plane_flutter", "plot_conner_lco", "plot_seed_fig3",
              "plot_goland_wing", "plot_goland_dlm", "plot_seed_fig3_basins", "plot_stabilator", "plot_fmu_export",
              "plot_bah_aileron", "plot_goland_aileron",
              "plot_swept_wing_freeplay", "plot_supersonic_section"}
    present = {p.stem for p in EXAMPLES.glob("plot_*.py")}
    assert present == tested | set(TESTED_ELSEWHERE)
    for module in TESTED_ELSEWHERE.values():
        assert (ROOT / "tests" / module).is_file()


def test_the_gallery_and_the_docs_read_only_files_of_the_project():
    # a clean clone builds the docs and runs the gallery: every file a gallery case file names resolves
    # inside the checkout and exists, and no script or the docs' configuration reaches beside it
    import re
    import tomllib

    def strings(value):
        if isinstance(value, dict):
            return [s for v in value.values() for s in strings(v)]
        if isinstance(value, list):
            return [s for v in value for s in strings(v)]
        return [value] if isinstance(value, str) else []

    named = []
    for case_file in sorted(EXAMPLES.glob("*.toml")):
        for text in strings(tomllib.loads(case_file.read_text())):
            if re.search(r"\.(bdf|dat|nas|f06|op4|csv|toml)$", text):
                path = (case_file.parent / text).resolve()
                named.append(path)
                assert path.is_relative_to(ROOT) and path.is_file(), (case_file.name, text)
    assert len(named) >= 4  # bah-plane's f06, bdf and op4, bah-deck's bdf
    for source in [*EXAMPLES.glob("*.py"), ROOT / "docs" / "conf.py"]:
        assert not re.search(r"\.\./shared|shared/data", source.read_text()), source.name
    # the pyNastran files travel with their licence
    assert (EXAMPLES / "data" / "bah_plane_qhh" / "LICENSE-pyNastran.md").is_file()


def test_freeplay_oscillator(run_example):
    ns, folder = run_example("plot_freeplay_oscillator")
    # Analytic period T = 2 pi/w + 4 delta/(w X) = 0.36415927 s; the switches are
    # located to the integration tolerance (rtol 1e-9 in the case). The example's period_analytic is this
    # formula in this order on the same numbers (sqrt(800 / 2) is 20 and 0.05 - 0.01 is 0.04 in binary too):
    # the same IEEE operations, exact; a wrong constant in the example is off by percents
    assert ns["period_analytic"] == 2 * math.pi / 20 + 4 * 0.01 / (20 * 0.04)
    assert abs(ns["relative_error"]) < 1e-6
    assert abs(ns["relative_error_scipy"]) < 1e-6
    assert ns["period_spread"] < 1e-6             # s: every period the same
    assert ns["n_events"] >= 4 * int(5.0 / ns["period"])   # 4 switches per period over 5 s
    assert ns["energy_drift"] < 1e-4              # undamped: energy is conserved
    assert (folder / "freeplay_oscillator.png").is_file()


def test_fmu_export(run_example):
    pytest.importorskip("fmpy")
    ns, folder = run_example("plot_fmu_export")
    # fmpy (its own CVODE at rtol 1e-11, its event handling) against the exact propagator: the issue's
    # bounds, 1e-6 s on every switch and 1e-6 of the largest state at 60 s (measured 1.3e-7 s, 5.8e-8)
    assert ns["validation_problems"] == []
    assert ns["n_switches"] > 10
    assert ns["max_switch_difference"] < 1e-6
    assert ns["final_state_difference"] < 1e-6
    assert (folder / "fmu_export.png").is_file()


def test_bah_aileron(run_example):
    ns, folder = run_example("plot_bah_aileron")
    # the clamped deck's eight modes (the aileron's mass lowers them a little) and the hinge mode
    assert ns["modes"].frequencies_hz.size == 9
    # between the free hinge's flutter (the smallest cycles, K_eq -> 0) and the linear flutter the
    # rest is unstable inside the band and the motion bounded outside it: it oscillates through the
    # band (amplitude above the half-width 0.5 deg) and stays far below the default bound
    assert ns["lco"].speeds[0] < 150.0 < 250.0 < ns["linear"].flutter_speed
    for speed, amplitude in ns["amplitudes"].items():
        assert 0.5 < amplitude < 5.0, (speed, amplitude)
    assert (folder / "bah_aileron.png").is_file()


def test_goland_aileron(run_example):
    ns, folder = run_example("plot_goland_aileron")
    # the clean wing is the goland case's (Goland's 137.2 m/s); the unbalanced aileron lowers its flutter
    assert ns["wing"].flutter_speed == pytest.approx(137.29, abs=0.05)
    assert 100.0 < ns["linear"].flutter_speed < ns["wing"].flutter_speed
    # a massless aileron on a stiffening hinge: back to the clean wing's speed as 1/K (measured 1.9e-3,
    # 2.0e-4, 1.1e-5 per decade of stiffness)
    errors = [abs(v / ns["wing"].flutter_speed - 1) for v in ns["stiff"].values()]
    assert errors[2] < errors[1] / 5 < errors[0] / 25
    # the histories' cycles against the describing function on its branch past the free hinge's flutter
    # (the lowest onset from the second amplitude up rises with the speed): the dead band's higher harmonics
    # at amplitudes of 2 half-widths are large, and the describing function keeps only the first (measured
    # 7 to 10 % apart)
    lco, half_width = ns["lco"], ns["half_width"]
    for speed, amplitude in ns["amplitudes"].items():
        predicted = np.interp(speed, lco.speeds[1:], lco.amplitudes[1:])
        assert amplitude == pytest.approx(predicted, rel=0.2), speed
        assert half_width < amplitude < 5 * half_width
    assert (folder / "goland_aileron.png").is_file()


def test_fung_bridge(run_example):
    ns, folder = run_example("plot_fung_bridge_flutter")
    # [calc] 161.76 ft/s at 0.1993 Hz, 1/k_F = 4.305 (exact Theodorsen, k or p-k).
    assert ns["flutter_speed_k"] == pytest.approx(161.76, rel=1e-3)
    assert ns["flutter_speed_pk"] == pytest.approx(161.76, rel=1e-3)
    assert ns["flutter_frequency_pk"] == pytest.approx(0.1993, abs=5e-4)
    assert 1 / ns["reduced_frequency_pk"] == pytest.approx(4.305, rel=2e-3)
    # [pub] transient (Roger) flutter within 1 % of the standard solution.
    assert ns["flutter_speed_statespace"] == pytest.approx(ns["flutter_speed_pk"], rel=1e-2)
    assert ns["flutter_speed_statespace"] == pytest.approx(161.76, rel=2e-3)   # regression, 4 lags
    # [calc] divergence sqrt(mu r_alpha2/(1 + 2a)) b omega_alpha = 232.3 ft/s.
    assert ns["divergence_speed_analytic"] == pytest.approx(232.3, abs=0.1)
    assert ns["divergence_speed"] == pytest.approx(ns["divergence_speed_analytic"], rel=1e-3)
    assert ns["divergence_speed_statespace"] == pytest.approx(ns["divergence_speed_analytic"], rel=1e-3)
    assert (folder / "fung_bridge_vg.png").is_file()


def test_hodges_pierce(run_example):
    ns, folder = run_example("plot_hodges_pierce_flutter")
    # cases.md gives no flutter value: the methods must agree, and the built-in
    # case must give what the Python-built model gives.
    assert ns["flutter_speed_k"] == pytest.approx(ns["flutter_speed_pk"], rel=1e-5)
    assert ns["flutter_speed_statespace"] == pytest.approx(ns["flutter_speed_pk"], rel=1e-3)
    assert ns["flutter_speed_case"] == pytest.approx(ns["flutter_speed_pk"], rel=1e-9)
    assert ns["flutter_speed_pk"] == pytest.approx(2.1839, rel=1e-3)      # regression, U/(b omega_alpha)
    assert ns["flutter_frequency_pk"] == pytest.approx(0.6490, rel=1e-3)  # regression, omega/omega_alpha
    # Closed form: sqrt(mu r_alpha2 / (1 + 2a)) = sqrt(8): the decimals 0.24 and 0.2 (a half-ulp each, a's
    # weighed by 2a / (1 + 2a) = 2/3), the product, 1 + 2a and the quotient: 4.7 half-ulps, halved by the
    # square root, plus its own: 3.3 half-ulps, under 2 eps
    assert ns["divergence_speed_analytic"] == pytest.approx(math.sqrt(8.0), rel=2 * EPS, abs=0)
    assert ns["divergence_speed"] == pytest.approx(math.sqrt(8.0), rel=1e-3)
    assert ns["max_growth_below"] < 0.0 < ns["max_growth_above"]
    assert (folder / "hodges_pierce_vg.png").is_file()


def test_conner_3dof(run_example):
    ns, folder = run_example("plot_conner_3dof_flutter")
    # [pub] numerical results of Conner et al. 1997 (R.T. Jones aerodynamics).
    published = {"alpha": 9.218, "beta": 19.442, "h": 4.455}
    for name, value in published.items():
        assert ns["coupled_frequencies"][name] == pytest.approx(value, rel=5e-3), name
    assert ns["flutter_speed_pk"] == pytest.approx(23.9, rel=1e-2)
    assert ns["flutter_frequency_pk"] == pytest.approx(6.112, rel=1e-2)
    # One rational model under both methods: the same crossing.
    assert ns["flutter_speed_statespace"] == pytest.approx(ns["flutter_speed_pk"], rel=1e-4)
    assert ns["flutter_frequency_statespace"] == pytest.approx(ns["flutter_frequency_pk"], rel=1e-4)
    assert (folder / "conner_3dof.png").is_file()


@pytest.fixture
def bah(run_example):
    return run_example("plot_bah_plane_flutter")


def test_bah_plane(bah):
    ns, folder = bah
    # [f06] Nastran's Mach 0.2 p-k: flutter at about 394.0 m/s and 3.18 Hz, 3.754 Hz mode.
    assert ns["flutter_speed_nastran"] == pytest.approx(394.0, rel=1e-3)
    assert ns["flutter_speed_pk"] == pytest.approx(394.0, rel=5e-3)
    assert ns["flutter_frequency_pk"] == pytest.approx(3.18, abs=0.01)
    assert ns["critical_mode_pk"] == ns["critical_mode_nastran"] == 4   # mode numbers from 1
    assert ns["flutter_speed_statespace"] == pytest.approx(394.0, rel=5e-3)
    assert ns["flutter_frequency_statespace"] == pytest.approx(3.18, abs=0.01)
    # Point by point against the f06 on the aerodynamically coupled elastic modes.
    assert ns["damping_error"] < 2e-3
    assert ns["frequency_error"] < 0.01     # Hz
    assert (folder / "bah_plane_vg.png").is_file()


@pytest.mark.parametrize("method", ["statespace", "pk", "k"])
def test_bah_plane_case_from_the_command_line(method, capsys):
    from aeroelastic.cli import main

    code = main(["flutter", str(EXAMPLES / "bah-plane.toml"), "--method", method])
    out, err = capsys.readouterr()
    assert code == 0, err
    speed = float(out.split("flutter speed")[1].split()[0])
    assert speed == pytest.approx(394.0, rel=5e-3)


def test_conner_lco(run_example):
    ns, folder = run_example("plot_conner_lco")
    assert ns["flutter_speed"] == pytest.approx(23.9, rel=1e-2)          # [pub] Conner et al. 1997, numerical
    # the dead band is homogeneous: with the initial state scaled by the gap, A/delta is the same
    # for every gap to the integration tolerance (rtol 1e-8 over 16 s)
    assert ns["collapse_kinds_agree"] and max(ns["collapse_error"].values()) < 1e-6
    assert 0.15 < ns["lco_lower_ratio"] < 0.16                           # describing-function bound, regression
    assert ns["lco_onset_ratio"] == pytest.approx(0.30)                 # first LCO of the scan, regression
    assert ns["divergence_ratio"] == pytest.approx(1.05)                # first divergent point: above U_F
    kinds = dict(zip(ns["speed_ratios"].tolist(), ns["kinds"]))
    assert all(kinds[r] == "decayed" for r in (0.1, 0.15, 0.2, 0.25))
    assert all(kinds[r] == "limit_cycle" for r in (0.3, 0.35, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85,
                                                   0.9, 0.95))
    assert all(r["kind"] == "limit_cycle" for _, r in ns["pitch_starts"])
    assert (folder / "conner_lco_bifurcation.png").is_file() and (folder / "conner_lco_collapse.png").is_file()


def test_seed_fig3_map_at_its_two_ends(run_example, monkeypatch):
    # The map at alpha(0) = 0.1 and 20 deg only (2 x 3 bands x 2 definitions, on 2
    # worker processes); the full map is in docs/seed-reproduction.md.
    monkeypatch.setenv("SEED_FIG3_N", "2")
    ns, folder = run_example("plot_seed_fig3")
    linear = ns["linear_flutter_speed"]
    assert linear == pytest.approx(162.78, rel=1e-3)                     # one-pole model, as test_statespace
    short, growth = (ns["table"][name] for name in ns["DEFINITIONS"])
    for band in ns["bands_deg"]:
        # from alpha(0) = 0.1 deg a 300 s growth window sees the linear onset (bisection to 2e-3) ...
        assert linear <= growth[band][0] <= linear * 1.005
        # ... and a 60 s window needs the fast growth of 188-193 ft/s [regression; the seed: 188.3]
        assert 185.0 < short[band][0] < 195.0
    # far outside the +-0.2 deg band (100 half-widths) the slow approach to the large
    # sub-linear limit cycle reads as growth below V_F [regression, 161.3]
    assert growth[0.2][1] < linear
    assert (folder / "seed_fig3.png").is_file()


def test_goland_wing(run_example):
    ns, folder = run_example("plot_goland_wing")
    # cases.md section 5: about 7.66, 15.24, 38.8 Hz (0.5 %: the spread of the quoted values)
    assert list(ns["frequencies_hz"][:3]) == pytest.approx([7.66, 15.24, 38.8], rel=5e-3)
    # Goland: 137.2 m/s at 70.7 rad/s; 137.29 m/s and 70.09 rad/s here. The exact solution of Goland's
    # equations is 137.26 m/s at 70.07 rad/s (tests/test_strip.py), so the frequency is checked
    # against Patil, Hodges & Cesnik's 70.2 rad/s (finite-state inflow, 1 %; docs/lifting-surfaces.md)
    assert ns["flutter_speed_pk"] == pytest.approx(137.2, rel=5e-3)
    assert ns["flutter_omega_pk"] == pytest.approx(70.2, rel=1e-2)
    assert ns["flutter_speed_statespace"] == pytest.approx(ns["flutter_speed_pk"], rel=3e-3)  # Roger fit error
    assert (folder / "goland_modes.png").is_file() and (folder / "goland_vg.png").is_file()


def test_goland_strip_against_doublet_lattice(run_example):
    # the doublet-lattice tables come from the user GAF cache after the first run
    ns, folder = run_example("plot_goland_dlm")
    assert list(ns["frequencies_hz"][:3]) == pytest.approx([7.66, 15.24, 38.8], rel=5e-3)  # cases.md section 5
    # [pub] Goland 1945, strip theory: 137.2 m/s (0.5 %, as test_goland_wing)
    assert ns["flutter_speed_strip"] == pytest.approx(137.2, rel=5e-3)
    # the tip relief of the 3-D flow raises the flutter speed well above strip theory's
    assert ns["flutter_speed_dlm"] > 1.1 * ns["flutter_speed_strip"]
    # the state-space method on each case's Roger fit finds the same onset as p-k, within the
    # fit error near the flutter k (1.8e-3 on the lattice, docs/doublet-lattice.md): 4e-3
    assert ns["statespace_speed_dlm"] == pytest.approx(ns["flutter_speed_dlm"], rel=4e-3)
    assert ns["statespace_speed_strip"] == pytest.approx(ns["flutter_speed_strip"], rel=4e-3)
    # the mesh study converges from below and monotonically: each refinement raises the flutter
    # speed by less than the one before (measured 125.9, 151.0, 154.2, 155.5 m/s)
    steps = np.diff(ns["mesh_speeds"])
    assert np.all(steps > 0) and np.all(np.diff(steps) < 0)
    assert ns["mesh_speeds"][-1] == pytest.approx(ns["flutter_speed_dlm"], rel=1e-9)  # the case's own mesh
    # [calc] SHARPy's UVLM Goland test: 169 m/s within 1 % at rho = 1.02 kg/m^3; 8 x 20 boxes are
    # 0.4 % under 10 x 25 (167.1 against 167.8 m/s) and converge from below: 3 %
    assert ns["flutter_speed_rho_102"] == pytest.approx(169.0, rel=3e-2)
    for name in ("goland_dlm_modes.png", "goland_strip_vs_dlm_vg.png", "goland_dlm_mesh.png"):
        assert (folder / name).is_file()


def test_seed_fig3_basins_small_map(run_example):
    # The default grid, 6 speeds x 8 initial pitches (0.5-100 half-widths); the full map is in
    # docs/seed-reproduction.md. Branch points: the Hopf speed is the one-pole model's linear flutter
    # (test_statespace); torus, fold and period doubling are regression values of this library (the
    # doubling and the torus are checked by time marching in test_basins.py).
    ns, folder = run_example("plot_seed_fig3_basins")
    result = ns["result"]
    band, hopf = ns["BAND"], ns["hopf"].speed
    assert hopf == pytest.approx(162.78, abs=0.01)
    assert ns["torus"].parameter == pytest.approx(68.7, abs=0.1)
    assert ns["fold"].parameter == pytest.approx(50.5, abs=0.1)
    assert ns["doubling"].parameter == pytest.approx(78.1, abs=0.1)
    # the period-2 cycles switched there (checked by time marching in test_basins.py) are one of the map's
    # attractors, stable between the two period doublings; no speed of the default grid lies there
    doubled = ns["doubled"]
    assert doubled.origin is ns["doubling"] and doubled.period_multiple == 2
    assert doubled.stable[0] and "period-2 asymmetric cycle" in ns["branches"]
    for speed, row, mean in zip(result["speeds"], result["attractor"], result["mean"]):
        x = result["values"] / band
        if speed > hopf:  # the rest point and every cycle are gone: each start diverges
            assert set(row) == {"divergence"}
            continue
        if speed < ns["fold"].parameter:  # below both folds no cycle exists: every start rests
            assert set(row) == {"rest"}
            continue
        # below the asymmetric saddle's largest excursion a start rests on its own side of the band
        # (the smooth lower edge of the map: starts between 0.83 and 1.04 times it first go elsewhere)
        low = x < 0.8 * ns["saddle_peak"](speed)
        assert low.any() and all(row[low] == "rest") and np.all(mean[low] > 0)
        # far above the saddles (4 half-widths; the intertwined band ends below 3.8 everywhere on the
        # full map) every start between the torus point and the Hopf speed reaches the symmetric cycle,
        # which is unstable below the torus point and reached by none there
        high = x > 4.0
        if speed > ns["torus"].parameter:
            assert all(row[high] == "symmetric cycle")
        else:
            assert "symmetric cycle" not in set(row)
    assert (folder / "seed_fig3_basins.png").is_file()


def test_stabilator_figs_5_and_6(run_example, monkeypatch):
    # Figs. 5-6 only (STABILATOR_N=0); Fig. 7 and the map are in docs/stabilator.md, the map's
    # homogeneity on the sweep engine in test_stabilator_transient.py
    monkeypatch.setenv("STABILATOR_N", "0")
    ns, folder = run_example("plot_stabilator")
    # the seed's check: the onset interpolated from the histories' rates is the eigenvalues' (0.2 %, as
    # test_stabilator_transient: the rate is not linear in V; measured 0.9238 against 0.9237)
    assert ns["onset_ratio"] == pytest.approx(ns["linear_ratio"], rel=2e-3)
    for row in ns["fig5"]:
        # the histories' rate (read after 0.5 s) is the least damped eigenvalue's: 0.3 1/s, as the other
        # roots (the next near -9 1/s) are not gone after 0.5 s where the flutter root decays at -5.9 1/s
        # (measured -6.06, -0.765, +3.25 against -5.89, -0.792, +3.17 at 0.90-0.94 V_r)
        assert row["rate"] == pytest.approx(row["eigen_rate"], abs=0.3)
        # its frequency too, 0.5 % (measured <= 0.25 %): the 100 Hz fourth mode at 0.86 V_r, the flutter
        # root's 25 Hz from 0.90 on, where the traces have cleaned up
        assert row["frequency_hz"] == pytest.approx(row["eigen_frequency_hz"], rel=5e-3)
    assert ns["fig5"][0]["frequency_hz"] > 90.0 and ns["fig5"][-1]["frequency_hz"] < 30.0
    # below 0.61 V_r (the describing function's lowest cycle) the pitch comes to rest inside the band
    slow, *cycles = ns["fig6"]
    assert slow["kind"] in ("decayed", "static_offset") and slow["pitch_deg"] < 1.0
    branch = ns["branch"]
    on = np.isfinite(branch.speeds) & branch.stable
    assert branch.speeds[on].min() / 600.0 > 0.6
    for row in cycles[:2]:
        # the cycles at 0.80 and 0.87 V_r against harmonic balance, which keeps the first harmonic only
        # and reads a first-harmonic amplitude where the history gives half its peak-to-peak: 8 %
        # (measured 4.6 % and 4.7 % below, 2.7 % at 500 m/s in test_stabilator_transient)
        predicted = np.interp(row["ratio"] * 600.0, branch.speeds[on], np.degrees(branch.amplitudes[on]))
        assert row["pitch_deg"] == pytest.approx(predicted, rel=0.08)
        assert row["beating"] < 0.02  # a clean cycle; the bending beats only as the cycle nears 30 deg
    for name in ("stabilator_fig5.png", "stabilator_fig6.png", "stabilator_cycle_branch.png"):
        assert (folder / name).is_file()


def test_swept_wing_built_from_components(run_example):
    ns, folder = run_example("plot_swept_wing_freeplay")
    assert (folder / "swept_wing_freeplay.png").is_file()
    beam = ns["wing"].beam
    # at t = 0 only the hinge is turned, 3 deg nose up about the spindle at 0.4 x 0.8 m normal to the
    # plane of symmetry: the tip's elastic axis moves down by (x - x_s) theta, exactly (a rigid rotation);
    # at t = 0 that is the output row times the initial state, whose one nonzero entry is the pitch (the
    # other products are exact zeros): each side forms the tip's x from the planform (at most 8 roundings of
    # terms of |x_tip|, the library's interpolation included), the arm x - x_s (amplified by
    # |x_tip| / |x_tip - x_s|) and the product by theta: 2 x 8 half-ulps times that amplification plus 2, and
    # the hinge angle degrees(radians(3)): two products and the two constants pi/180, 180/pi, 2 eps
    x_tip = float(beam.leading_edge(beam.semispan)) + 0.4 * float(beam.chord(beam.semispan))
    arm_rtol = (8 * abs(x_tip) / abs(x_tip - 0.32) + 1) * EPS
    assert ns["tip_deflection"][0] == pytest.approx(-(x_tip - 0.32) * math.radians(3.0), rel=arm_rtol, abs=0)
    assert ns["hinge_angle"][0] == pytest.approx(3.0, rel=2 * EPS, abs=0)
    # below the flutter speed the motion does not grow: the last half second moves less than the start
    assert ns["hinge_amplitude"] < 3.0 and ns["n_switches"] > 0
    # the state-space flutter speed of the Roger fit against p-k on the strip table itself (a second
    # method): 0.07 % measured, 0.5 % is the fit error allowed over its k range
    from aeroelastic.flutter.analysis import flutter_sweep

    pk = flutter_sweep(ns["system"], "pk", np.linspace(40.0, 300.0, 53))
    assert ns["flutter_speed"] == pytest.approx(pk.flutter_speed, rel=5e-3)


def test_supersonic_section(run_example):
    ns, folder = run_example("plot_supersonic_section")
    # [calc] the Routh-Hurwitz root of the section's quartic, U_F = 22.5624692 (tests/test_piston.py):
    # quasi-steady loads, so the three methods solve one determinant (their crossings refined to 1e-6)
    for speed in ns["flutter_speeds"].values():
        assert speed == pytest.approx(22.5624692, rel=1e-6)
    # the first-order history from a continued cycle repeats it; its sampled amplitude (200 samples a
    # period) reads low by at most 1 - cos(pi / 200) = 1.2e-4
    assert ns["amplitudes"][1] == pytest.approx(ns["cycle_amplitude"], rel=2e-4)
    # the cubic is (gamma + 1)/12 M^2 (w/U)^2 = 0.6 % of the load at Mach 2 and 5 deg: the third-order
    # cycle moves by less than that
    assert abs(ns["amplitudes"][3] / ns["amplitudes"][1] - 1.0) < 6e-3
    assert np.all(np.diff(ns["branch_speeds"]) < 0) and np.all(np.diff(ns["branch_amplitudes"]) < 0)
    assert (folder / "supersonic_section_vg.png").is_file() and (folder / "supersonic_section_lco.png").is_file()
