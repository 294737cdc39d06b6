"""A bound on a physical output that combines the modes (the stabilator's tip deflection): every
back end stops where c . x passes it, at the time an independent root-finding on the unbounded
record gives."""

import numpy as np
import pytest
from scipy.optimize import brentq

from aeroelastic.transient.bounds import linear_bound
from aeroelastic.casefiles.loader import load_case
from aeroelastic.errors import ParameterError
from aeroelastic.transient.outputs import case_outputs, output_limits
from aeroelastic.transient.simulation import simulate_batch

EPS = np.finfo(float).eps
BOUND, SPAN, STEP = 0.5, 0.12, 2e-4   # m, s, s (the reference's sampling step)
START = {"pitch": "2deg"}             # tip at -0.039 m; growing past the flutter speed, 0.5 m near 0.079 s


@pytest.fixture(scope="module")
def growing():
    """The freeplay stabilator at 650 m/s (above its flutter speed: the motion grows), its tip
    deflection, the bound on it, and the crossing time and slope of an independent evaluation."""
    case = load_case("stabilator-freeplay")
    system = case.compile(speed=650.0)
    outputs = case_outputs(case, system)
    tip = next(o for o in outputs if o.name == "tip_deflection")
    n = system.n_coordinates
    limits, _ = output_limits(outputs, system, {"tip_deflection": f"{BOUND}m"})
    # the unbounded record, c . x of its coordinates, and the first sample past the bound; then the
    # crossing between that sample and the one before, by Brent's method on |c . x(t)| - bound with x(t)
    # propagated exactly from the sample before (the same matrices, no bound, no event location)
    ref = system.simulate(SPAN, START, solver="exact", max_step=STEP)
    c = tip.values(system, ref.y[:, :n])
    k = int(np.argmax(np.abs(c) > BOUND))
    assert k > 1 and abs(c[0]) < BOUND

    def excess(t):
        if t == ref.t[k - 1]:
            return abs(c[k - 1]) - BOUND
        run = system.simulate(t, ref.y[k - 1], t_start=ref.t[k - 1], solver="exact", max_step=STEP)
        return abs(tip.values(system, run.y[-1, :n])[0]) - BOUND

    # Brent's method to its finest: 1e-15 s absolutely (1e-14 of the 0.08 s crossing) and brentq's smallest
    # relative tolerance, 4 eps, so that the reference's own stop is far inside the 1e-12 s compared below
    t_cross = brentq(excess, ref.t[k - 1], ref.t[k], xtol=1e-15, rtol=4 * EPS)
    slope = abs(c[k] - c[k - 1]) / (ref.t[k] - ref.t[k - 1])   # |d(c . x)/dt| there, about 80 m/s
    return system, tip, limits, t_cross, slope


def _stopped_at_the_bound(system, tip, solution, slope):
    n = system.n_coordinates
    hit = solution.info["exceeded"]
    assert solution.status == "exceeded" and hit["name"] == "tip_deflection" and hit["quantity"] == "displacement"
    values = tip.values(system, solution.y[:, :n])
    # the last state lies on the bound, every earlier one inside. c . x summed over n terms is exact to
    # n eps |c| . |x|; the event's root is the guard's to that round-off, and CVODE's root to its time
    # tolerance 100 eps (|t| + |h|) <= 200 eps t (SUNDIALS' rootfinding), moving c . x by the slope times it
    dot = n * EPS * (np.abs(tip.row) @ np.abs(solution.y[-1, :n]))
    assert abs(abs(values[-1]) - BOUND) <= 2 * dot + slope * 200 * EPS * hit["t"]
    # the event's value is the same product on the full state (the lag states' weights are zero)
    assert abs(hit["value"] - values[-1]) <= 2 * dot
    assert np.all(np.abs(values[:-1]) < BOUND)
    return hit["t"]


@pytest.mark.parametrize("compiled", [True, False], ids=["numba", "numpy"])
def test_the_exact_propagator_stops_at_the_crossing(growing, compiled):
    system, tip, limits, t_cross, slope = growing
    t = _stopped_at_the_bound(system, tip, system.simulate(SPAN, START, solver="exact", compiled=compiled,
                                                           limits=limits), slope)
    # the same exponentials as the reference: the root of the guard's series against Brent's root, both to
    # round-off of states carried over ~400 steps (1e-13 relative at most) over a slope of 80 m/s: 1e-15 s;
    # 1e-12 s leaves room for other BLAS kernels (measured 4e-15 s)
    assert t == pytest.approx(t_cross, abs=1e-12)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "sksundae"])
def test_cvode_stops_at_the_crossing(growing, compiled):
    system, tip, limits, t_cross, slope = growing
    rtol = 1e-10
    t = _stopped_at_the_bound(system, tip, system.simulate(SPAN, START, solver="cvode", compiled=compiled,
                                                           rtol=rtol, limits=limits), slope)
    # CVODE's root of c . x on its own solution: the time is off by the state's global error over the slope,
    # rtol per step grown over the run's ~1e3 steps at most: 1e3 rtol |c . x| / slope = 6e-10 s
    # (measured 1.3e-13 s compiled, 1.0e-13 s through scikit-sundae)
    assert t == pytest.approx(t_cross, abs=1e3 * rtol * BOUND / slope)


def test_a_batch_stops_each_member_at_its_own_crossing(growing):
    system, tip, limits, t_cross, slope = growing
    alone = system.simulate(SPAN, {"pitch": "3deg"}, solver="exact", limits=limits)
    runs = simulate_batch(system, SPAN, [START, {"pitch": "3deg"}], solver="exact", limits=limits)
    # stepped as one (B, n) array, the members in one mode by one matrix-matrix product, each member is its
    # run alone to the products' round-off (the batch tests' 1e-10 s on switch times), the first the crossing
    assert _stopped_at_the_bound(system, tip, runs[0], slope) == pytest.approx(t_cross, abs=1e-12)
    assert _stopped_at_the_bound(system, tip, runs[1], slope) == pytest.approx(
        _stopped_at_the_bound(system, tip, alone, slope), abs=1e-10)


def test_a_bound_inside_the_start_and_bad_bounds_are_refused(growing):
    system, _, limits, _, _ = growing
    inside = {"tip_deflection": {**limits["tip_deflection"], "bound": 0.01}}   # the start is at 0.039 m
    with pytest.raises(ParameterError, match=r"limit on 'tip_deflection': the bound 0.01 m is at or inside the "
                                             r"initial state \(\|tip_deflection\| = 0.03895 m"):
        system.simulate(SPAN, START, solver="exact", limits=inside)
    with pytest.raises(ParameterError, match="its weights are all zero"):
        system.simulate(SPAN, START, limits={"nothing": linear_bound({"wing.mode1": 0.0}, 1.0)})
    with pytest.raises(ParameterError, match="the bound on 'x' is a table"):
        system.simulate(SPAN, START, limits={"x": {"bound": 1.0, "row": {"wing.mode1": "1"}}})


def test_exudyn_refuses_bounds_by_name(growing):
    pytest.importorskip("exudyn")
    from aeroelastic.transient.exudyn_backend import simulate_exudyn

    system, _, limits, _, _ = growing
    with pytest.raises(ParameterError, match="limits tip_deflection: the Exudyn back end does not stop at bounds"):
        simulate_exudyn(system, SPAN, START, step=1e-4, limits=limits)
