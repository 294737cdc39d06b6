"""The compile passes, each on the smallest graph that exercises it, with counts."""

import numpy as np
import pytest

import aeroelastic as ae
from aeroelastic.model.compiler import GROUNDED, assemble, collect_switching, flatten, layout, resolve_connections
from aeroelastic.components import FreeplaySpring, LinearSpring, Mass, ModalStructure


def chain_graph():
    g = ae.SystemGraph("chain")
    a, b = g.add(Mass("a", mass=1.0)), g.add(Mass("b", mass=2.0))
    k1, k2 = g.add(LinearSpring("k1", stiffness=10.0)), g.add(LinearSpring("k2", stiffness=5.0))
    g.connect(k1.flange_a, g.ground)
    g.connect(k1.flange_b, a.flange, k2.flange_a)  # n-ary connection
    g.connect(k2.flange_b, b.flange)
    return g


def test_flatten_counts_components_and_scalar_pairs():
    comps, pairs = flatten(chain_graph())
    assert [c.name for c in comps] == ["a", "b", "k1", "k2", "ground"]
    assert len(pairs) == 4  # the 3-port connection is two pairs


def test_resolve_merges_ports_and_removes_ground():
    comps, pairs = flatten(chain_graph())
    coords = resolve_connections(comps, pairs)
    assert coords.names == ["a.flange", "b.flange"]  # named by the inertial port
    assert coords.aliases["k1.flange_b"] == coords.aliases["k2.flange_a"] == 0
    assert coords.aliases["k1.flange_a"] == GROUNDED


def test_layout_and_assembly():
    comps, pairs = flatten(chain_graph())
    coords = resolve_connections(comps, pairs)
    lay = layout(comps, coords)
    assert lay.state_names == ["a.flange", "b.flange", "a.flange_dot", "b.flange_dot"]
    assert lay.ports["k1"].tolist() == [2, 0]  # grounded flange maps to the zero slot n = 2
    a = assemble(comps, lay, ae.FlightCondition())
    np.testing.assert_array_equal(a.M, np.diag([1.0, 2.0]))
    np.testing.assert_array_equal(a.K, [[15.0, -5.0], [-5.0, 5.0]])


def test_collect_switching_gives_guard_slots():
    g = ae.SystemGraph("two gaps")
    m = g.add(Mass("m", mass=1.0))
    f1 = g.add(FreeplaySpring("f1", stiffness=1.0, half_width=0.1))
    f2 = g.add(FreeplaySpring("f2", stiffness=1.0, half_width=0.2))
    for f in (f1, f2):
        g.connect(f.flange_a, g.ground)
        g.connect(f.flange_b, m.flange)
    comps, _ = flatten(g)
    sw = collect_switching(comps)
    assert sw.names == ["f1", "f2"] and sw.n_guards == 4
    assert [(s.start, s.stop) for s in sw.guard_slices] == [(0, 2), (2, 4)]


def test_state_matrix_is_cached_per_mode_and_recomputed_per_condition():
    g = chain_graph()
    system = g.compile()
    A1, _ = system.state_matrix()
    assert system.state_matrix()[0] is A1
    other = system.at(speed=10.0)
    assert other.state_matrix()[0] is not A1 and other.components is system.components


def test_the_guards_of_a_mode_without_a_constraint_are_shared_by_every_flight_condition():
    # a freeplay's guards read the states alone: the systems at() makes share the matrices (made once), which
    # are those of the same system compiled afresh at that speed, to the bit
    from aeroelastic.casefiles.loader import load_case

    base = load_case("fung-bridge-freeplay").compile()
    G, g0 = base.guard_matrix((0,))
    fast = base.at(speed=230.0)
    assert fast.guard_matrix((0,))[0] is G
    fresh = load_case("fung-bridge-freeplay").compile().at(speed=230.0).guard_matrix((0,))
    assert np.array_equal(fresh[0], G) and np.array_equal(fresh[1], g0) and fresh[0] is not G


def test_name_resolution():
    system = chain_graph().compile()
    assert system.state_index("a.flange") == 0
    assert system.state_index("k2.flange_b") == 1  # alias of b.flange
    assert system.state_index("k2.flange_b_dot") == 3
    with pytest.raises(ae.ModelError, match="ambiguous"):
        system.state_index("flange")
    with pytest.raises(ae.ModelError, match="unknown coordinate or state 'c.flange'"):
        system.state_index("c.flange")
    with pytest.raises(ae.ModelError, match="grounded"):
        system.state_index("k1.flange_a")


def test_unconnected_port_is_named():
    g = ae.SystemGraph("loose")
    m = g.add(Mass("m", mass=1.0))
    k = g.add(LinearSpring("k", stiffness=1.0))
    g.connect(k.flange_b, m.flange)
    with pytest.raises(ae.ConnectionError, match="port 'k.flange_a' is not connected"):
        g.compile()


def test_component_not_in_graph():
    g = ae.SystemGraph("g")
    m = g.add(Mass("m", mass=1.0))
    k = LinearSpring("k", stiffness=1.0)
    g.connect(k.flange_b, m.flange)
    with pytest.raises(ae.ConnectionError, match="add 'k' with graph.add"):
        g.compile()


def test_size_and_quantity_mismatch_are_refused_at_connect():
    g = ae.SystemGraph("g")
    s = g.add(ModalStructure("s", coordinates=["h", "alpha"], mass=np.eye(2), stiffness=np.eye(2),
                             quantities=["displacement", "rotation"]))
    m = g.add(Mass("m", mass=1.0))
    with pytest.raises(ae.ConnectionError, match=r"'s.port' \(2 coordinates\) to 'm.flange' \(1 coordinates\)"):
        g.connect(s.port, m.flange)
    with pytest.raises(ae.ConnectionError, match=r"'s.alpha' \(rotation\) to 'm.flange' \(displacement\)"):
        g.connect(s.port["alpha"], m.flange)


def test_duplicate_component_name():
    g = ae.SystemGraph("g")
    g.add(Mass("m", mass=1.0))
    with pytest.raises(ae.ModelError, match="a component named 'm' is already"):
        g.add(Mass("m", mass=2.0))


def test_doubly_driven_coordinate():
    from aeroelastic.components import PrescribedMotion

    g = ae.SystemGraph("g")
    m = g.add(Mass("m", mass=1.0))
    k = g.add(LinearSpring("k", stiffness=1.0))
    base = g.add(PrescribedMotion("base", position=lambda t: 0.0, velocity=lambda t: 0.0,
                                  acceleration=lambda t: 0.0))
    g.connect(k.flange_b, m.flange)
    g.connect(k.flange_a, base.flange, g.ground)
    with pytest.raises(ae.ConnectionError, match="doubly driven by 'base.flange', 'ground.flange'"):
        g.compile()


@pytest.mark.filterwarnings("ignore:overflow")
@pytest.mark.parametrize("solver", ["cvode", "scipy"])
def test_solver_failure_reports_the_time(solver):
    from aeroelastic.components import SymbolicSpring

    g = ae.SystemGraph("blow-up")
    m = g.add(Mass("m", mass=1.0))
    s = g.add(SymbolicSpring("s", force="-s**3"))  # x'' = x^3 escapes to infinity in finite time
    g.connect(s.flange_a, g.ground)
    g.connect(s.flange_b, m.flange)
    # x(0) = 1, x'(0) = 1/sqrt(2) follows x' = x^2/sqrt(2): x = 1/(1 - t/sqrt(2)), infinite at t = sqrt(2)
    with pytest.raises(ae.SolverError, match="failed at t = 1.414") as info:
        g.compile().simulate(3.0, {"m.flange": 1.0, "m.flange_dot": 2**-0.5}, rtol=1e-8, solver=solver)
    assert abs(info.value.t - 2**0.5) < 1e-3


def test_150_state_model_compiles_fast_enough_to_sweep():
    # not a timing test (see benchmarks/): just that a 75-mode model builds at all
    n = 75
    rng = np.random.default_rng(0)
    g = ae.SystemGraph("big")
    g.add(ModalStructure("wing", coordinates=[f"q{i}" for i in range(n)], mass=np.eye(n),
                         stiffness=np.diag(rng.uniform(1, 100, n))))
    system = g.compile()
    assert system.n_states == 150
