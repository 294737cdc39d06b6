"""A motion that reaches a sliding motion on a band edge through ever smaller bounces across it.

A mass m = 1 pushed by F = 0.5 into a stop with the ``rate_switch`` law (k = 100, band +-0.01: the force
jumps from 0 to k delta = 1 at the edge) and held back by a damper c. Released at rest in the band it flies
to the edge and bounces on it: in the band F pushes it out, past the edge k delta - F pushes it back, each
with the acceleration a = 0.5 (F = k delta / 2). A bounce leaving the edge at speed u lasts 2 u / a, and the
damper takes from it the energy c int(v^2 dt) = c (2 u^3) / (3 a): u falls by c u^2 / (3 a) a bounce, which is
(c / 3m) u per unit time. The bounce speeds fall exponentially in time, u ~ exp(-c t / 3m), never reaching
zero: without end, and ever faster (u / a apart), which no event limit survives. The limit of the bounces
is the sliding motion (the mass at rest on the edge, the stop taking F, between its sides' 0 and k delta);
the loop enters it at the first bounce that would leave the edge by less than rtol times the half-width
(excursion u^2 / (2 a)), from where the bouncing motion stays within that excursion of it.
"""

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.casefiles.loader import load_case
from aeroelastic.components import FreeplaySpring, LinearDamper, Mass, Preload
from aeroelastic.transient.simulation import simulate_batch
from aeroelastic.solvers import propagate

M, K, DELTA, F, C = 1.0, 100.0, 0.01, 0.5, 1.0
A = F / M  # = (k delta - F) / m: the bounces' acceleration on both sides
RATE = C / (3 * M)  # the bounce speeds' decay rate, 1/3 per unit time
RTOL = 1e-6
U_SLIDE = np.sqrt(2 * A * RTOL * DELTA)  # excursion u^2 / (2 a) = rtol delta: u = 1e-4


def damped_stop():
    g = ae.SystemGraph("damped")
    mass = g.add(Mass("m", mass=M))
    stop = g.add(FreeplaySpring("stop", stiffness=K, half_width=DELTA, law="rate_switch"))
    push = g.add(Preload("push", force=F))
    damper = g.add(LinearDamper("c", damping=C))
    g.connect(stop.flange_a, g.ground)
    g.connect(damper.flange_a, g.ground)
    g.connect(stop.flange_b, push.flange, mass.flange, damper.flange_b)
    return g.compile()


def bounce_speeds(sol):
    """Switch times and the speed of the mass at each (the bounces' u)."""
    times = sol.event_times()
    return times, np.abs(sol["m.flange_dot"][np.searchsorted(sol.t, times)])


@pytest.mark.parametrize("numba", ["1", "0"])
def test_bounces_decay_as_the_damper_says_and_end_sliding_on_the_edge(numba, monkeypatch):
    monkeypatch.setenv("AEROELASTIC_NUMBA", numba)
    sol = damped_stop().simulate(40.0, solver="exact", rtol=RTOL, record="events")
    entry = sol.events[-1]
    assert (entry.component, entry.after) == ("stop", "upper_edge") and sol.status == "completed"
    times, u = bounce_speeds(sol)
    times, u, u_entry = times[1:-1], u[1:-1], u[-1]  # the bounces between the first contact and the entry
    # the decay rate of the bounce speeds: the leading-order energy balance above neglects terms of relative size
    # c u / F (the damper's change of the acceleration over a bounce): 2e-3 for u <= 1e-3 (measured 6e-6)
    late = (u < 1e-3) & (u > 2 * U_SLIDE)
    rate = -np.polyfit(times[late], np.log(u[late]), 1)[0]
    assert rate == pytest.approx(RATE, rel=2e-3)
    # the entry at the first bounce below the tolerance, where a = 0.5 + c u (the damper, 2e-4 of it); then at
    # rest on the edge. Its time from the decay law through the first bounce slower than 1e-3: the rate's 2e-3
    # over ln(10) / (1/3) = 6.9 s, 0.014 s
    threshold = np.sqrt(2 * (A + C * U_SLIDE) * RTOL * DELTA)
    assert u_entry <= threshold < u[-1]
    ref = np.flatnonzero(u < 1e-3)[0]
    assert entry.t == pytest.approx(times[ref] + np.log(u[ref] / U_SLIDE) / RATE, abs=0.02)
    assert sol.final["m.flange"] == DELTA and sol.final["m.flange_dot"] == 0.0
    # one switch a bounce, 2 u / a apart: their number up to u_slide is a / (2 RATE u_slide) = 7500, to the first
    # contact's 1/(2 RATE u_0 / a) and the law's 2e-3
    assert len(times) == pytest.approx(A / (2 * RATE * U_SLIDE), rel=0.01)


def test_cvode_ends_sliding_on_the_edge_too():
    # CVODE's own error damps the bounces (at rtol 1e-6 they decay at 0.73 per unit time instead of 1/3, at 1e-8
    # at 0.49): it reaches the tolerance sooner, and enters the same sliding motion there
    sol = damped_stop().simulate(40.0, solver="cvode", rtol=RTOL, atol=1e-14, record="events")
    entry = sol.events[-1]
    assert (entry.component, entry.after) == ("stop", "upper_edge") and sol.status == "completed"
    assert bounce_speeds(sol)[1][-1] <= np.sqrt(2 * (A + C * U_SLIDE) * RTOL * DELTA)
    assert sol.final["m.flange"] == DELTA and sol.final["m.flange_dot"] == 0.0


def test_the_event_limit_holds_inside_a_kernel_segment(monkeypatch):
    # the compiled loop passes through the bounces' switches itself; with max_events = 100 it must stop within one
    # buffer of events (256) past the limit, not at t_end (7500 switches here), and the loop raise at the 101st
    made, real = [], propagate.Propagator.run_batch
    monkeypatch.setattr(propagate.Propagator, "run_batch", lambda self, starts, *a, **kw: made.append(
        out := real(self, starts, *a, **kw)) or out)
    system = damped_stop()
    with pytest.raises(ae.ChatteringError, match="more than 100 switches") as info:
        system.simulate(40.0, solver="exact", rtol=RTOL, max_events=100)
    switches = sum(len(instant) for run in made for r in run for instant in r.instants)
    assert 100 < switches <= 100 + 256
    # the same run without the limit, on the same steps (a record of events samples the motion more coarsely):
    # the same arithmetic, so the same 101st switch to the bit
    unlimited = system.simulate(40.0, solver="exact", rtol=RTOL, max_events=10 ** 6)
    assert info.value.t == unlimited.event_times()[100]
    assert info.value.partial.n_events == 101


def test_batch_members_approach_and_slide_as_their_single_runs():
    system = damped_stop()
    starts = [{"m.flange": x} for x in (0.0, -0.005, 0.009)]
    many = simulate_batch(system, 30.0, starts, solver="exact", rtol=RTOL, record="events")
    for start, sol in zip(starts, many):
        alone = system.simulate(30.0, start, solver="exact", rtol=RTOL, record="events")
        # the batch steps its members in one mode as one matrix-matrix product (BLAS's sums in another order
        # than a lone run's matrix-vector product): the same switches, their times to the batch tests' 1e-10 s
        # (measured 2e-14 s over 7495 switches)
        assert len(sol.event_times()) == len(alone.event_times())
        np.testing.assert_allclose(sol.event_times(), alone.event_times(), rtol=0, atol=1e-10)
        assert sol.events[-1].after == "upper_edge"


@pytest.fixture(scope="module")
def fung_rate_switch():
    """Fung's bridge at the seed's Fig. 2 condition (175 ft/s, +-0.2 deg) with the rate-switch law, from
    0.1 deg: the pitch settles against the upper band edge through bounces whose speed falls by e every 36 s
    (the aerodynamic damping), 35892 switches by 260 s and ever more. Before it ran for hours (exact) or
    stopped at max_events (CVODE)."""
    return load_case("fung-bridge-freeplay", edit=lambda d: d["nonlinear"][0].update(law="rate_switch")
                     ).compile().at(speed=175.0)


def sliding_rest(system, edge):
    """The rest of the sliding mode by hand: pitch held at the edge, pitch rate 0, and the other states the
    solution of their own rows of A y + c = 0 with those two given."""
    key = system.mode_key({"section.alpha_freeplay": "upper_edge"})
    A_, c = system.state_matrix(key)
    held = [system.state_index("alpha"), system.state_index("alpha_dot")]
    free = [i for i in range(system.n_states) if i not in held]
    y = np.zeros(system.n_states)
    y[held[0]] = edge
    y[free] = np.linalg.solve(A_[np.ix_(free, free)], -(c[free] + A_[free][:, held] @ y[held]))
    return key, y


@pytest.mark.parametrize("solver", ["exact", "cvode"])
def test_fung_with_the_rate_switch_law_comes_to_rest_sliding_on_its_band_edge(fung_rate_switch, solver):
    system = fung_rate_switch
    sol = system.simulate(600.0, {"alpha": "0.1deg"}, solver=solver, rtol=1e-6, record="events")
    assert sol.status == "completed" and sol.info["final_mode"] == {"section.alpha_freeplay": "upper_edge"}
    # entered at 223.1 s after 12976 switches (exact); CVODE's error damps the bounces, 152.9 s after 2426
    assert sol.events[-1].after == "upper_edge" and sol.n_events < 20000
    edge = system.bands()["section.structure.alpha"][1]
    key, rest = sliding_rest(system, edge)
    # 377 s (exact) of the sliding mode's slowest decay bring the motion to its rest to 1e-9 of the plunge
    # (measured: the two back ends' final plunges agree to 5e-9; CVODE's rtol 1e-6 on the states)
    final = np.array([sol.final[n] for n in system.state_names])
    # held on the edge: exactly by the exponential, by CVODE to its corrector's rounding of alpha' = 0 (2 ulps seen)
    assert final[system.state_index("alpha")] == pytest.approx(edge, rel=0, abs=1e-15)
    np.testing.assert_allclose(final, rest, rtol=0, atol=1e-6 * np.abs(rest).max())
    # the rest is a sliding motion: the stop's reaction lies between its sides' moments, 0 and k delta
    reaction = system.guard_values(600.0, rest, key)
    assert (reaction > 0).all()
