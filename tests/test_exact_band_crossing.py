"""The exact propagator through the dead-band crossings of the stabilator (case `stabilator-freeplay`),
against CVODE. Its switches were once refused as "no consistent mode": at a crossing the new mode's
guard sat a round-off below zero while rising, and the look-ahead of the guard test (1e-7 of a time
scale that the realization's 1e15 rows made 2e-16 s) did not get past that round-off. On the
surface only the guard's rates decide now. Roger's realization also lost digits in the matrix
exponential until it was balanced (7e-4 s off CVODE's switch times over 2 s), and in the Taylor
series over a step (2e-7 s) until its clustered lags were chained (components/roger_aero.py)."""

import numpy as np
import pytest

from aeroelastic.casefile import load_case

PATHS = ["1", "0"]  # AEROELASTIC_NUMBA: the compiled kernel, the plain numpy path


def switch_times(system, t_end, initial, **options):
    return np.array([e.t for e in system.simulate(t_end, initial, **options).events])


@pytest.fixture(scope="module")
def roger():
    system = load_case("stabilator-freeplay").compile().at(speed=540.0)
    # CVODE at rtol 1e-9 is converged here: against rtol 1e-12 its 196 switch times differ by 1.5e-11 s at most
    return system, switch_times(system, 2.0, {"pitch": "10deg"}, solver="cvode", rtol=1e-9)


@pytest.mark.parametrize("numba", PATHS)
def test_roger_stabilator_runs_through_the_band_crossing_of_1_24_s(roger, monkeypatch, numba):
    """The issue's reproducer (refused at t = 1.2406 s): all 196 switches of CVODE, to 1e-9 s at the
    default step and at 5e-4 s (measured 1.5e-11 s, CVODE's own error at rtol 1e-9). With the lags in
    parallel (coefficients of 7.8e6) the Taylor series over a step lost digits: 2.3e-7 s, and 7e-6 s at
    the coarse step."""
    monkeypatch.setenv("AEROELASTIC_NUMBA", numba)
    system, reference = roger
    for step in (None, 5e-4):
        exact = switch_times(system, 2.0, {"pitch": "10deg"}, solver="exact", max_step=step)
        assert len(exact) == len(reference) == 196
        assert np.abs(exact - reference).max() < 1e-9


@pytest.mark.parametrize("numba", PATHS)
def test_burkhart_stabilator_runs_through_its_band_crossings(monkeypatch, numba):
    """Burkhart's 144 states at 620 m/s from 0.5 deg, refused at t = 1.450 s before: the same 163
    switches as CVODE at rtol 1e-10, to 1e-9 s (measured 8.7e-12 s; CVODE's own error at that rtol)."""
    monkeypatch.setenv("AEROELASTIC_NUMBA", numba)
    case = load_case("stabilator-freeplay", edit=lambda data: (data["aero"].update(rational="burkhart"),
                                                                data["aero"].pop("n_lags")))
    system = case.compile().at(speed=620.0)
    assert system.n_states == 144
    reference = switch_times(system, 1.6, {"pitch": "0.5deg"}, solver="cvode", rtol=1e-10, atol=1e-12)
    # at the default step (40 samples per cycle of the fastest oscillation: 2.8e-5 s here, where 1/40 of the
    # period of the fastest eigenvalue, a real lag, gave 1.7e-5 s before) and a coarser one: the same switches
    for step in (None, 5e-4):
        exact = switch_times(system, 1.6, {"pitch": "0.5deg"}, solver="exact", max_step=step)
        assert len(exact) == len(reference) == 163
        assert np.abs(exact - reference).max() < 1e-9
