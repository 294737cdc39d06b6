"""Ground: the fixed reference, potential zero, against closed forms.

A port connected to ground is fixed at zero: its coordinate leaves the
independent set and its port map points at the extra "ground" slot of the
extended coordinates, which always holds 0. Whatever a component adds on that
slot (a stiffness, a preload, a load) is dropped, so an element whose ports all
sit on ground contributes nothing. The flow the ground takes is the reaction; the
compiler does not keep the grounded rows, so the only reactions it exposes are
those of constraints held in a mode: the force a sticking friction element
carries to ground, read from its guards.
"""

import numpy as np
import pytest

from conftest import EPS, eig_atol

import aeroelastic as ae
from aeroelastic.components import (CoulombFriction, ExternalForce, FreeplaySpring, Ground, LinearDamper, LinearSpring,
                                    Mass, ModalStructure, Preload, PrescribedMotion)

M, K1, K2 = 2.0, 300.0, 500.0
OMEGA = np.sqrt((K1 + K2) / M)  # 20 rad/s


def between_two_springs(extra=None):
    """ground -k1- m -k2- ground; ``extra(graph, mass)`` may add more."""
    g = ae.SystemGraph("between")
    m = g.add(Mass("m", mass=M))
    k1, k2 = g.add(LinearSpring("k1", stiffness=K1)), g.add(LinearSpring("k2", stiffness=K2))
    g.connect(k1.flange_a, g.ground)
    g.connect(k1.flange_b, m.flange, k2.flange_a)
    g.connect(k2.flange_b, g.ground)
    if extra is not None:
        extra(g, m)
    return g.compile()


def test_ground_is_one_component_per_graph_and_drives_its_port():
    g = ae.SystemGraph("g")
    assert g.ground is g.ground
    assert [c.name for c in g.components] == ["ground"] and isinstance(g.components[0], Ground)
    assert g.ground.full_name == "ground.flange" and g.ground.quantity == "generalized"
    assert Ground.drives and not g.ground.owns_coordinate


def test_a_grounded_port_leaves_the_independent_coordinates():
    system = between_two_springs()
    assert system.coordinates == ["m.flange"] and system.n_states == 2
    # both springs' grounded flanges point at the ground slot, index n = 1 of [q, 0]
    assert system.port_indices("k1").tolist() == [1, 0]
    assert system.port_indices("k2").tolist() == [0, 1]
    assert system.port_indices("ground").tolist() == [1]
    with pytest.raises(ae.ModelError, match="'k1.flange_a' is grounded and has no state"):
        system.state_index("k1.flange_a")
    np.testing.assert_array_equal(system.matrices.K, [[K1 + K2]])


@pytest.mark.parametrize("solver", ["cvode", "scipy", "exact"])
def test_mass_between_two_springs_to_ground(solver):
    # both springs hold the mass against the same fixed reference: omega = sqrt((k1 + k2)/m)
    system = between_two_springs()
    np.testing.assert_allclose(system.eigenvalues(), [-1j * OMEGA, 1j * OMEGA], rtol=0, atol=eig_atol(system.linearize()))
    t = np.linspace(0.0, 1.0, 51)
    sol = system.simulate(1.0, {"m.flange": 0.01}, solver=solver, t_eval=t, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(sol["m.flange"], 0.01 * np.cos(OMEGA * t), rtol=0, atol=1e-9)


def test_ground_is_at_potential_zero():
    # a spring of unstretched length s0 from ground pulls the mass to x = s0, measured from ground:
    # released at rest from 0, x = s0 (1 - cos w t)
    s0, k = 0.2, 800.0
    g = ae.SystemGraph("pull")
    m = g.add(Mass("m", mass=M))
    spring = g.add(LinearSpring("k", stiffness=k, unstretched=s0))
    g.connect(spring.flange_a, g.ground)
    g.connect(spring.flange_b, m.flange)
    t = np.linspace(0.0, 0.5, 26)
    sol = g.compile().simulate(0.5, solver="exact", t_eval=t)
    # the propagator's 40 steps a cycle (64 here) each round the state by gamma_2 of |x| <= 2 s0 and its clock
    # by eps/2 of t, which moves x by that times the rate w s0: 64 x 2 eps (2 s0 + w s0 t) = 7e-14 m at most,
    # the errors adding (no growth); 1e-12 m is 15 times it
    np.testing.assert_allclose(sol["m.flange"], s0 * (1 - np.cos(np.sqrt(k / M) * t)), rtol=0, atol=1e-12)


def test_an_element_with_all_its_ports_on_ground_contributes_nothing():
    # a stiff, preloaded spring and a damper with both flanges on ground, in one n-ary connection or
    # in two: nothing of theirs reaches the mass
    def grounded_elements(g, m):
        k3 = g.add(LinearSpring("k3", stiffness=1e6, unstretched=0.3))
        d = g.add(LinearDamper("d", damping=50.0))
        g.connect(g.ground, k3.flange_a, k3.flange_b)
        g.connect(d.flange_a, g.ground)
        g.connect(d.flange_b, g.ground)

    plain, padded = between_two_springs(), between_two_springs(grounded_elements)
    assert padded.coordinates == plain.coordinates
    for a, b in zip(plain.state_matrix(), padded.state_matrix()):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(padded.state_matrix()[1], [0.0, 0.0])  # no static load either


def test_a_load_connected_only_to_ground_does_nothing():
    def loads(g, m):
        p = g.add(Preload("p", force=7.0))
        f = g.add(ExternalForce("f", force=lambda t: 3.0 * np.sin(t)))
        g.connect(p.flange, g.ground)
        g.connect(f.flange, g.ground)

    system = between_two_springs(loads)
    np.testing.assert_array_equal(system.state_matrix()[1], [0.0, 0.0])
    np.testing.assert_array_equal(system.applied_forces(0.4, np.zeros(2)), [0.0])
    sol = system.simulate(0.3, {"m.flange": 0.01}, rtol=1e-10, atol=1e-14, n_output=7)
    np.testing.assert_allclose(sol["m.flange"], 0.01 * np.cos(OMEGA * sol.t), rtol=0, atol=1e-9)


def test_n_ary_connection_of_several_flanges_to_ground():
    # one connect(ground, a, b, c) is the same as connecting each to ground
    g = ae.SystemGraph("star")
    m = g.add(Mass("m", mass=M))
    k1, k2 = g.add(LinearSpring("k1", stiffness=K1)), g.add(LinearSpring("k2", stiffness=K2))
    d = g.add(LinearDamper("d", damping=4.0))
    g.connect(g.ground, k1.flange_a, k2.flange_a, d.flange_a)
    g.connect(m.flange, k1.flange_b, k2.flange_b, d.flange_b)
    system = g.compile()
    assert system.coordinates == ["m.flange"]
    Mm, C, Km = system.second_order()
    np.testing.assert_array_equal(Mm, [[M]])
    np.testing.assert_array_equal(C, [[4.0]])
    np.testing.assert_array_equal(Km, [[K1 + K2]])
    # damped: lambda = -zeta w +- i w sqrt(1 - zeta^2), zeta = c / (2 m w)
    zeta = 4.0 / (2 * M * OMEGA)
    np.testing.assert_allclose(system.eigenvalues(), OMEGA * (-zeta + np.array([-1j, 1j]) * np.sqrt(1 - zeta**2)),
                               rtol=0, atol=eig_atol(system.linearize()))


def test_grounding_coordinates_of_a_structure_clamps_them():
    # three coupled coordinates; grounding h (a displacement) and alpha (a rotation) in one n-ary
    # connection (ground's flange is "generalized", so it joins either) leaves beta alone, with
    # the frequency of its own diagonal terms
    mass = np.array([[3.0, 0.4, 0.2], [0.4, 2.0, 0.3], [0.2, 0.3, 1.0]])
    stiff = np.array([[900.0, -50.0, 10.0], [-50.0, 400.0, -30.0], [10.0, -30.0, 250.0]])
    g = ae.SystemGraph("clamped")
    wing = g.add(ModalStructure("wing", coordinates=["h", "alpha", "beta"], mass=mass, stiffness=stiff,
                                quantities=["displacement", "rotation", "rotation"]))
    g.connect(g.ground, wing.port["h"], wing.port["alpha"])
    system = g.compile()
    assert system.coordinates == ["wing.beta"] and system.quantity(0) == "rotation"
    np.testing.assert_allclose(system.eigenvalues().imag, [-np.sqrt(250.0), np.sqrt(250.0)], rtol=0,
                               atol=eig_atol(system.linearize()))
    with pytest.raises(ae.ModelError, match="'wing.alpha' is grounded"):
        system.state_index("wing.alpha")


def test_every_ground_is_the_same_reference():
    # a ground of its own (a "wall"), the graph's and a composite's: all potential zero, and one
    # coordinate may be tied to several of them (unlike a ground and a prescribed motion)
    class Mount(ae.Composite):
        def __init__(self, name):
            super().__init__(name)
            spring = self.add(LinearSpring("k", stiffness=K2))
            self.connect(spring.flange_a, self.ground)
            self.flange = spring.flange_b

    g = ae.SystemGraph("grounds")
    m = g.add(Mass("m", mass=M))
    wall = g.add(Ground("wall"))
    mount = g.add(Mount("mount"))
    k1 = g.add(LinearSpring("k1", stiffness=K1))
    g.connect(k1.flange_a, wall.flange)
    g.connect(k1.flange_b, m.flange, mount.flange)
    g.connect(wall.flange, g.ground, mount.ground)
    system = g.compile()
    assert system.coordinates == ["m.flange"]
    assert {c.name for c in system.components if isinstance(c, Ground)} == {"wall", "ground", "mount.ground"}
    np.testing.assert_allclose(system.eigenvalues(), [-1j * OMEGA, 1j * OMEGA], rtol=0, atol=eig_atol(system.linearize()))


def test_an_unconnected_ground_is_harmless():
    g = ae.SystemGraph("spare")
    m = g.add(Mass("m", mass=M))
    k = g.add(LinearSpring("k", stiffness=K1))
    wall = g.add(Ground("wall"))
    g.connect(k.flange_a, wall.flange)
    g.connect(k.flange_b, m.flange)
    assert g.ground is not None  # created, never connected
    system = g.compile()
    np.testing.assert_allclose(system.eigenvalues().imag, [-np.sqrt(K1 / M), np.sqrt(K1 / M)], rtol=0,
                               atol=eig_atol(system.linearize()))


def test_connections_the_compiler_refuses():
    # everything on ground: nothing left to integrate
    g = ae.SystemGraph("welded")
    m = g.add(Mass("m", mass=M))
    g.connect(m.flange, g.ground)
    with pytest.raises(ae.ModelError, match="graph 'welded' has no free coordinate: everything is grounded"):
        g.compile()
    # ground and a prescribed motion on one coordinate
    g = ae.SystemGraph("fight")
    m = g.add(Mass("m", mass=M))
    k = g.add(LinearSpring("k", stiffness=K1))
    base = g.add(PrescribedMotion("base", position="0.01*sin(t)"))
    g.connect(k.flange_b, m.flange)
    g.connect(k.flange_a, g.ground, base.flange)
    with pytest.raises(ae.ConnectionError, match="doubly driven by 'base.flange', 'ground.flange'"):
        g.compile()
    # a vector port is grounded one coordinate at a time
    g = ae.SystemGraph("vector")
    wing = g.add(ModalStructure("wing", coordinates=["h", "alpha"], mass=np.eye(2), stiffness=np.eye(2)))
    with pytest.raises(ae.ConnectionError, match=r"cannot connect 'wing.port' \(2 coordinates\) to 'ground.flange' "
                                                 r"\(1 coordinates\)"):
        g.connect(wing.port, g.ground)


# -- reactions -------------------------------------------------------------------------------------
def held_by_friction(static_force, *, x0=0.05, k=100.0, push=0.0):
    """A mass on a spring to ground, stretched to x0 and held by dry friction to ground."""
    g = ae.SystemGraph("held")
    m = g.add(Mass("m", mass=M))
    spring = g.add(LinearSpring("k", stiffness=k))
    fr = g.add(CoulombFriction("fr", slip_force=0.5 * static_force, static_force=static_force))
    p = g.add(Preload("p", force=push))
    for e in (spring, fr):
        g.connect(e.flange_a, g.ground)
        g.connect(e.flange_b, m.flange)
    g.connect(p.flange, m.flange)
    return g.compile(), {"m.flange": x0}


def friction_reaction(system, y):
    """The flow lambda the sticking element takes at its flange_b, from its guards (F_s - lambda, F_s + lambda)."""
    key = system.mode_key({"fr": "stick"})
    g = system.guard_values(0.0, y, key)
    return 0.5 * (g[1] - g[0])


@pytest.mark.parametrize("solver", ["cvode", "scipy", "exact"])
def test_reaction_on_ground_balances_the_spring(solver):
    # the stuck element carries to ground what the spring and the preload put on the mass:
    # lambda = P - k x0 (so it pushes the mass with k x0 - P: minus the spring force, minus the preload)
    k, x0, P = 100.0, 0.05, 1.5
    system, initial = held_by_friction(10.0, k=k, x0=x0, push=P)
    y = system.initial_state(initial)
    # lambda = -3.5 from the library's P - k x0 (terms up to 5, with its stuck mode's one-row solve: a
    # product and a quotient), read back through the guards F_s -+ lambda (13.5, 6.5) and their half
    # difference (7), against k x0 and the difference here: 54 half-ulps of unit terms, 27 eps absolute; a
    # sign or a lost preload is off by 1.5 or more
    assert friction_reaction(system, y) == pytest.approx(P - k * x0, rel=0, abs=27 * EPS)
    assert system.guard_values(0.0, y, system.mode_key({"fr": "stick"})) == pytest.approx([13.5, 6.5])
    sol = system.simulate(1.0, initial, solver=solver)
    assert sol.n_events == 0 and sol.info["final_mode"]["fr"] == "stick"
    assert np.all(sol["m.flange"] == x0) and np.all(sol["m.flange_dot"] == 0.0)


@pytest.mark.parametrize("solver", ["cvode", "scipy"])
def test_reaction_above_the_static_force_breaks_away(solver):
    # k x0 = 5 > F_s = 4: the reaction the ground would have to give exceeds stiction, so the mass
    # slips at once, towards the spring's rest: m x'' = -k x + F_k
    system, initial = held_by_friction(4.0)
    assert abs(friction_reaction(system, system.initial_state(initial))) == pytest.approx(5.0)
    t = np.linspace(0.0, 0.2, 11)
    sol = system.simulate(0.2, initial, solver=solver, t_eval=t, rtol=1e-10, atol=1e-14)
    assert [(e.t, e.before, e.after) for e in sol.events] == [(0.0, "stick", "slip_negative")]
    w, fk = np.sqrt(100.0 / M), 2.0
    np.testing.assert_allclose(sol["m.flange"], fk / 100.0 + (0.05 - fk / 100.0) * np.cos(w * t), rtol=0, atol=1e-9)


def test_freeplay_to_ground_measures_its_band_from_zero():
    # a stop between the mass and ground sees s = -x (flange_b on ground): its band in x is mirrored
    g = ae.SystemGraph("band")
    m = g.add(Mass("m", mass=M))
    stop = g.add(FreeplaySpring("stop", stiffness=K1, half_width=0.01, offset=0.004))
    g.connect(stop.flange_a, m.flange)
    g.connect(stop.flange_b, g.ground)
    assert g.compile().bands() == {"m.flange": pytest.approx((-0.014, 0.006))}
