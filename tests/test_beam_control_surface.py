"""A hinged control surface on a [beam]: its rotation field, inertia, strip and doublet-lattice loads, flutter
limits, freeplay homogeneity and the case file's refusals."""

import numpy as np
import pytest

from conftest import EPS, eigh_rtol, form_atol

from aeroelastic.aero.dlm import beam_surface_gaf, surface_mesh
from aeroelastic.aero.section import section_gaf
from aeroelastic.aero.strip import strip_gaf
from aeroelastic.casefiles.loader import load_case
from aeroelastic.errors import FileFormatError
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.structures.beam_rod import rigid_pitch_field
from aeroelastic.structures.modes import case_modes, structure_only

QUIET = dict(progress=lambda text: None)


def _surface(**keys):
    """Edit of goland-aileron's [[control_surface]] table."""
    return lambda data: data["control_surface"][0].update(keys)


def _near_flutter(edit, speeds=(110.0, 160.0, 11)):
    """`edit`, and a p-k sweep over the speeds around the flutter only (the case's starts at 20 m/s)."""
    def edited(data):
        edit(data)
        data["flutter"]["speeds"] = list(speeds)
    return edited


def test_the_strip_theory_flap_terms_against_a_quadrature_of_theodorsens_flapped_section():
    case = load_case("goland-aileron")
    gaf, wing, flap = case.extras["gaf"], case.extras["beam"], case.extras["flaps"]["aileron"]
    beam, k, n = wing.beam, case.extras["gaf"].k, wing.phi.shape[1]
    assert list(gaf.coordinates) == [*wing.coordinates, "aileron"]
    b = 0.5 * beam.root_chord
    # an independent quadrature: 4 Gauss points on each piece between the beam's nodes and the aileron's ends,
    # exact there (the section's loads are quadratic in the shapes, cubic in y on an element, the chord uniform),
    # the section taken from the beam's own shapes at mid-chord and Theodorsen's flapped section on the aileron
    y0, y1 = flap.span_limits
    edges = np.unique(np.r_[beam.nodes, y0, y1])
    g, wg = np.polynomial.legendre.leggauss(4)
    Q = np.zeros((k.size, n + 1, n + 1), complex)
    for lo, hi in zip(edges[:-1], edges[1:]):
        for point, weight in zip(0.5 * (lo + hi) + 0.5 * (hi - lo) * g, 0.5 * (hi - lo) * wg):
            w, slope = beam.planform_shapes(np.array([b]), np.array([point]), wing.phi)
            T = np.zeros((3, n + 1))
            T[0, :n], T[1, :n], T[2, n] = -w[:, 0], -slope[:, 0], 1.0
            on = y0 < point < y1
            Qs = section_gaf(k, b=b, a=0.0, c=0.5 if on else None, coordinates=("h", "alpha", "beta")[:2 + on])
            Q += weight * np.einsum("am,kab,bn->kmn", T[:2 + on], Qs, T[:2 + on])
    # the hinge moment of the aileron's own rotation is a constant over its span: the case's rule, split at
    # the span ends, integrates it exactly (an unsplit 40-point rule errs by O(1/40)); a sum of its 12 strips
    # against one product: 12 eps and the reference's rounding
    assert np.abs(gaf.Q[:, n, n] - Q[:, n, n]).max() <= 2 * 12 * EPS * np.abs(Q[:, n, n]).max()
    # the aileron's column and row (its lift and moments on the wing's modes, the hinge moment of their motion):
    # the 40-point rule over the twist's kinks at the beam's nodes (linear torsion elements) errs as it does on
    # the wing's own block, which the flap does not touch (measured 1.2e-4 and 1.5e-4 against 4.1e-4)
    own = np.abs(gaf.Q[:, :n, :n] - Q[:, :n, :n]).max() / np.abs(Q[:, :n, :n]).max()
    for part in ((slice(None), slice(0, n), n), (slice(None), n, slice(0, n))):
        error = np.abs(gaf.Q[part] - Q[part]).max() / np.abs(Q[part]).max()
        assert error < own < 1e-3, (error, own)
    # and they converge with the strips as the wing's block does: 8 x the strips, 27 x less (measured)
    modes = wing.planform_modes.with_control_surfaces([flap])
    fine = strip_gaf(modes, beam, k, strips=320).Q
    part = (slice(None), slice(0, n), n)
    assert np.abs(fine[part] - Q[part]).max() < np.abs(gaf.Q[part] - Q[part]).max() / 10


def _independent_energy(case, q_dot, delta_dot, *, mass, with_pitch, balance=(0.0, 0.0)):
    """1/2 int m v^2 over the aileron, its mass even over its area and its balance (mass, arm) even along the
    span: 6 x 3 Gauss points on each beam element's share of its span and chord (the implementation takes
    4 x 2; both exact on the polynomial pieces)."""
    wing, flap = case.extras["beam"], case.extras["flaps"]["aileron"]
    beam = wing.beam
    density = mass / (flap.chord_fraction * beam.root_chord * (flap.span_limits[1] - flap.span_limits[0]))
    edges = np.unique(np.r_[flap.span_limits[0], beam.nodes[(beam.nodes > flap.span_limits[0])
                                                            & (beam.nodes < flap.span_limits[1])], flap.span_limits[1]])
    gs, ws = np.polynomial.legendre.leggauss(6)
    gc, wc = np.polynomial.legendre.leggauss(3)
    x_hinge, flap_chord = 0.75 * beam.root_chord, 0.25 * beam.root_chord
    energy = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        y = np.repeat(0.5 * (lo + hi) + 0.5 * (hi - lo) * gs, 3)
        x = np.tile(x_hinge + 0.5 * flap_chord * (1 + gc), 6)
        area = np.outer(0.5 * (hi - lo) * ws, 0.5 * flap_chord * wc).ravel()
        w, _ = beam.planform_shapes(x, y, wing.phi)
        v = q_dot[:w.shape[0]] @ w - (x - x_hinge) * delta_dot
        if with_pitch:
            v = v + q_dot[-1] * rigid_pitch_field(x, y, *case.extras["pitch"].planform_modes.spindle)[0]
        energy += 0.5 * density * area @ v**2
        # the balance line, arm ahead of the hinge: it falls by -arm per unit delta
        yb, xb = 0.5 * (lo + hi) + 0.5 * (hi - lo) * gs, np.full(6, x_hinge - balance[1])
        w, _ = beam.planform_shapes(xb, yb, wing.phi)
        v = q_dot[:w.shape[0]] @ w + balance[1] * delta_dot
        if with_pitch:
            v = v + q_dot[-1] * rigid_pitch_field(xb, yb, *case.extras["pitch"].planform_modes.spindle)[0]
        energy += 0.5 * balance[0] / (flap.span_limits[1] - flap.span_limits[0]) * (0.5 * (hi - lo) * ws) @ v**2
    return energy


@pytest.mark.parametrize("with_pitch, balance", [(False, (0.0, 0.0)), (True, (0.0, 0.0)), (True, (4.0, 0.3))])
def test_the_mass_matrix_is_the_kinetic_energy_of_the_aileron_and_positive_definite(with_pitch, balance):
    def edit(data):
        if with_pitch:
            data["pitch"] = {"spindle": 0.33, "stiffness": 1e6, "inertia": 0.5}
        if balance[0]:
            data["control_surface"][0].update(balance_mass=balance[0], balance_arm=balance[1])
        structure_only(data)
    case = load_case("goland-aileron", edit=edit)
    block = case.extras["control_surfaces"]["aileron"]
    # a sum of at most 128 positive point masses (96 here), each its share of the mass to a few roundings
    assert block.mass == pytest.approx(6.0 + balance[0], rel=128 * EPS, abs=0)
    # the aileron's static moment and hinge inertia, of an even plate 0.457 m deep, m c_f / 2 and m c_f^2 / 3,
    # and of its balance, -m_b a and m_b a^2: sums of at most 128 products m_p a_p (or m_p a_p^2) rounded
    # to 128 eps of the sum of their magnitudes, each arm a_p = x_p - x_hinge to eps of the chord (1.83 m)
    flap_chord, chord = 0.25 * 1.8288, 1.8288
    moment = 6.0 * flap_chord / 2 + balance[0] * balance[1]            # the sum of |m_p a_p|
    arms = (6.0 + balance[0]) * chord * EPS                             # the arms' rounding, times the masses
    assert block.static_moment == pytest.approx(6.0 * flap_chord / 2 - balance[0] * balance[1], rel=0,
                                                abs=128 * EPS * moment + arms)
    inertia = 6.0 * flap_chord**2 / 3 + balance[0] * balance[1]**2
    assert block.hinge_inertia == pytest.approx(inertia, rel=128 * EPS, abs=2 * arms * max(flap_chord, balance[1]))
    M = block.contribution(None).M
    rng = np.random.default_rng(7)
    v = rng.normal(size=M.shape[0])
    expected = _independent_energy(case, v[:-1], v[-1], mass=6.0, with_pitch=with_pitch, balance=balance)
    # two exact quadratures of the same polynomial pieces, summed in different orders: the block's form to
    # form_atol of its entries; the entries and the independent sum, sums of at most 256 products (96 and 234
    # points here) of a positive weight and squares, to 256 eps of the energy of |v| on |M|
    scale = 0.5 * np.abs(v) @ np.abs(M) @ np.abs(v)
    assert 0.5 * v @ M @ v == pytest.approx(expected, rel=0, abs=0.5 * form_atol(v, M, v) + 2 * 256 * EPS * scale)
    # the whole system's mass (the wing's modes, the pitch, the aileron) is symmetric positive definite
    system = case.compile(speed=0.0, density=0.0)
    total, _, _ = system.second_order()
    # the assembly adds each entry's few contributions (modes, pitch, aileron) in its own order either side
    np.testing.assert_allclose(total, total.T, rtol=0, atol=4 * EPS * np.abs(total).max())
    assert np.linalg.eigvalsh(total).min() > 0.0


def test_a_stiff_massless_hinge_gives_the_wings_own_flutter_speed():
    def clean(data):
        del data["control_surface"], data["output"], data["initial"]
    wing = case_flutter(load_case("goland-aileron", edit=_near_flutter(clean)), "pk", **QUIET).flutter_speed
    speeds = [case_flutter(load_case("goland-aileron", edit=_near_flutter(_surface(mass=0.0, inertia=1e-3,
                                                                                   hinge_stiffness=k))),
                           "pk", **QUIET).flutter_speed for k in (3e4, 3e5, 3e6)]
    # a massless aileron adds no inertia to the modes, and held stiffly its deflection under the hinge moment
    # vanishes like 1/K: the flutter speed tends to the clean wing's (137.29 m/s) at least 5 x a decade
    # (measured 1.9e-3, 2.0e-4 and 1.1e-5 at 3e4, 3e5 and 3e6 N m/rad; at 3e7 the p-k solution's own
    # tolerance, 7e-6, is reached)
    errors = [abs(v - wing) / wing for v in speeds]
    assert errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5 and errors[2] < 5e-5, (wing, speeds)
    assert wing == pytest.approx(137.3, abs=0.1)  # Goland's 137.2 m/s on this beam and strip model (goland)


def test_a_mass_balance_ahead_of_the_hinge_raises_the_flutter_speed():
    # the classic cure of aileron flutter: the unbalanced aileron (centre of mass 0.23 m aft of the hinge)
    # flutters below the wing with its aileron locked (125.37 m/s, the hinge at 3e6 N m/rad), as its inertia
    # couples it to the wing's torsion; a balance mass 0.2 m ahead of the hinge, bringing the centre of mass
    # onto the hinge and then 0.04 m ahead of it, raises the flutter speed step by step (measured 120.48,
    # 125.88, 129.46 m/s), above the locked wing's with the same masses
    flap_chord, wide = 0.25 * 1.8288, (100.0, 160.0, 13)  # from below the unbalanced aileron's flutter
    speeds = []
    for share in (0.0, 1.0, 1.5):  # of the mass that balances the aileron statically
        edit = _surface(balance_mass=share * 6.0 * flap_chord / 2 / 0.2, balance_arm=0.2) if share else _surface()
        speeds.append(case_flutter(load_case("goland-aileron", edit=_near_flutter(edit, wide)), "pk",
                                   **QUIET).flutter_speed)
    locked = case_flutter(load_case("goland-aileron", edit=_near_flutter(_surface(hinge_stiffness=3e6), wide)), "pk",
                          **QUIET).flutter_speed
    assert speeds[0] < locked < speeds[1] < speeds[2], (speeds, locked)


def test_a_free_hinge_is_a_rigid_mode_and_a_massless_aileron_leaves_the_wings_modes():
    # no hinge stiffness (a linear hinge: a dead band needs a spring outside it): the aileron's rotation is a
    # mode of zero frequency, the rotation alone (K [0, 1] = 0)
    def free_hinge(data):
        _surface(hinge_stiffness=0.0)(data)
        del data["control_surface"][0]["freeplay"]
        structure_only(data)
    free = case_modes(load_case("goland-aileron", edit=free_hinge))
    index = free.coordinates.index("aileron.delta")
    assert free.omega[0] < 1e-6 * free.omega[1]
    assert np.abs(free.vectors[:, 0]).argmax() == index
    # no mass: the modes' own frequencies and the hinge's sqrt(K / I) of its added inertia, uncoupled
    massless = case_modes(load_case("goland-aileron", edit=lambda d: (_surface(mass=0.0, inertia=0.5)(d),
                                                                      structure_only(d))))
    wing = load_case("goland-aileron", edit=structure_only).extras["beam"]
    expected = np.sort(np.r_[wing.omega, np.sqrt(3000.0 / 0.5)])
    # the same frequencies out of a 5 x 5 pencil's eigensolve: omega^2 to eigh_rtol, omega (a square root) to
    # half of it and an ulp, and sqrt(K / I) to two
    M, _, K = load_case("goland-aileron", edit=lambda d: (_surface(mass=0.0, inertia=0.5)(d), structure_only(d))
                        ).compile(speed=0.0, density=0.0).second_order()
    bound = (0.5 * eigh_rtol(K, M, expected**2) + 2 * EPS) * expected
    assert np.all(np.abs(massless.omega - expected) <= bound)


def test_freeplay_alone_makes_the_limit_cycle_amplitude_proportional_to_the_gap():
    amplitudes = []
    for gap in (0.5, 1.0):
        case = load_case("goland-aileron", edit=_surface(freeplay=f"{gap}deg"))
        system = case.compile(speed=90.0)
        run = system.simulate(t_end=4.0, initial={"aileron.delta": np.radians(4 * gap)}, solver="exact")
        delta = run["aileron.delta"][run.t > 3.0]
        amplitudes.append(0.5 * (delta.max() - delta.min()) / np.radians(gap))
    # a linear system with a dead band and no preload is homogeneous of degree one: twice the gap and the start
    # give twice the motion at every time. The exact propagator has no tolerance but its chatter resolution,
    # itself a fraction of the half-width (scale-free too); its switch times are Newton's on the exact flow, to
    # rounding, so the runs differ by the rounding of some 140 switches and 4 s of steps, which 1e-8 bounds
    # (measured ratio 1 - 2e-16; the cycle is 1.85 x the gap)
    assert amplitudes[1] == pytest.approx(amplitudes[0], rel=1e-8)
    assert 1.2 < amplitudes[0] < 3.0


def _aero(model, *, pitch=False, rational="roger"):
    """goland-aileron with strip theory or a small doublet lattice, with or without a [pitch], by a rational form."""
    def edit(data):
        data["aero"]["rational"] = rational
        if rational == "burkhart":
            del data["aero"]["n_lags"]
        if model == "dlm":
            data["aero"].update(model="dlm", chordwise_boxes=4, spanwise_boxes=10,
                                reduced_frequencies=[0.0, 0.05, 0.1, 0.2, 0.35, 0.5, 0.7, 1.0])
        if pitch:
            data["pitch"] = {"spindle": 0.33, "stiffness": 2e6}
        data["flutter"]["speeds"] = [20.0, 200.0, 46]
    return edit


@pytest.mark.parametrize("model, pitch, rational", [("strip", True, "burkhart"), ("strip", False, "minimum_state"),
                                                    ("dlm", True, "roger"), ("dlm", False, "minimum_state")])
def test_the_state_space_of_every_rational_form_flutters_where_p_k_on_the_table_does(model, pitch, rational,
                                                                                      tmp_path, monkeypatch):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    case = load_case("goland-aileron", edit=_aero(model, pitch=pitch, rational=rational))
    coordinates = case.extras["gaf"].coordinates
    assert list(coordinates)[-1] == "aileron" and ("pitch" in coordinates) == pitch
    pk, ss = (case_flutter(case, method, **QUIET) for method in ("pk", "statespace"))
    # p-k reads the table, the state space its fit: the flutter speeds differ by about the fit's force error
    # at the flutter's k, under 1 % for these fits (measured 0.01 to 0.43 %)
    assert ss.flutter_speed == pytest.approx(pk.flutter_speed, rel=1e-2)
    assert 90.0 < pk.flutter_speed < 140.0  # below the clean wing's (137 m/s strip, 155 m/s doublet lattice)


def test_the_doublet_lattice_boxes_have_edges_on_the_hinge_and_the_span_ends():
    case = load_case("goland-aileron", edit=structure_only)
    wing, flap = case.extras["beam"], case.extras["flaps"]["aileron"]
    # 7 chordwise boxes do not divide the chord at 75 %: 5 ahead of the hinge and 2 on the aileron do
    mesh = surface_mesh(wing.beam, 7, 10, [flap])
    x, y = mesh.surface[:, :, 0], mesh.surface[:, :, 1]
    scale = 1e-12 * wing.beam.semispan  # the stations are a few products and sums of lengths: a few eps
    aft = np.all(x >= flap.hinge_x(y) - scale, axis=1)
    ahead = np.all(x <= flap.hinge_x(y) + scale, axis=1)
    inside = np.all((y >= flap.span_limits[0] - scale) & (y <= flap.span_limits[1] + scale), axis=1)
    outside = np.all((y <= flap.span_limits[0] + scale) | (y >= flap.span_limits[1] - scale), axis=1)
    assert np.all(aft | ahead) and np.all(inside | outside)  # no box straddles the hinge or an end
    assert np.count_nonzero(aft & inside) == 2 * 3 and mesh.n_boxes == 70
    # the aligned boxes load the aileron nearer the converged lattice (32 chordwise boxes) than as many
    # uniform boxes across the hinge, which smear its discontinuous rotation (measured 5.4 % against 10.7 %)
    from aeroelastic.aero.dlm import doublet_lattice_gaf
    from aeroelastic.aero.planform import Planform

    modes = wing.planform_modes.with_control_surfaces([flap])
    k, b = [0.0, 0.3], 0.5 * wing.beam.root_chord
    column = lambda Q: np.r_[Q[:, :, -1].ravel(), Q[:, -1, :].ravel()]  # noqa: E731
    fine = column(beam_surface_gaf(modes, wing.beam, k, chordwise=32, spanwise=10, cache=None).Q)
    aligned = column(beam_surface_gaf(modes, wing.beam, k, chordwise=7, spanwise=10, cache=None).Q)
    uniform = Planform.rectangular(chord=wing.beam.root_chord, semispan=wing.beam.semispan).mesh(7, 10)
    smeared = column(doublet_lattice_gaf(modes, uniform, k, semichord=b, cache=None).Q)
    assert np.abs(aligned - fine).max() < 0.7 * np.abs(smeared - fine).max()


def test_the_doublet_lattice_aileron_column_converges_with_the_boxes():
    case = load_case("goland-aileron", edit=structure_only)
    wing, flap = case.extras["beam"], case.extras["flaps"]["aileron"]
    modes = wing.planform_modes.with_control_surfaces([flap])

    def column(chordwise, spanwise):
        Q = beam_surface_gaf(modes, wing.beam, [0.0, 0.3], chordwise=chordwise, spanwise=spanwise, cache=None).Q
        return np.r_[Q[:, :, -1].ravel(), Q[:, -1, :].ravel()]
    # the pressure's singularity at the hinge makes the lattice converge at first order in the box size:
    # each halving of the boxes halves the change (measured chordwise 7.6 % then 3.2 %, spanwise 2.0 % then
    # 1.0 %); 0.6 allows for the pre-asymptotic coarse meshes
    for meshes in (((4, 10), (8, 10), (16, 10)), ((4, 10), (4, 20), (4, 40))):
        a, b, c = (column(*m) for m in meshes)
        first, second = np.abs(b - a).max() / np.abs(c).max(), np.abs(c - b).max() / np.abs(c).max()
        assert second < 0.6 * first and second < 0.05, (meshes, first, second)


def test_strip_theory_and_the_doublet_lattice_agree_loosely_on_a_slender_wing_at_low_k():
    case = load_case("goland-aileron", edit=lambda d: (structure_only(d), d["beam"].update(semispan=30.0)))
    wing, flap = case.extras["beam"], case.extras["flaps"]["aileron"]
    modes = wing.planform_modes.with_control_surfaces([flap])
    k = [0.0, 0.05]
    strip = strip_gaf(modes, wing.beam, k, strips=80).Q[1]
    lattice = beam_surface_gaf(modes, wing.beam, k, chordwise=8, spanwise=40, cache=None).Q[1]
    # aspect ratio 33 at k = 0.05: the aileron's own hinge moment is a local, nearly two-dimensional load
    # (measured 0.6 % apart); its lift on the first bending mode is 13 % below strip theory's in the lattice,
    # as the aileron spans only 9 m (aspect ratio 5 on its own) and the vortices that trail from its ends
    # take lift off its strips, which strip theory does not see, and the lattice's first-order error at the
    # hinge (8 chordwise boxes) is some 5 % of it: 10 % and 25 %
    assert lattice[-1, -1] == pytest.approx(strip[-1, -1], rel=0.1)
    assert lattice[0, -1] == pytest.approx(strip[0, -1], rel=0.25)
    assert abs(lattice[0, -1]) < abs(strip[0, -1])


@pytest.mark.parametrize("edit, message", [
    (_surface(span=[0.9, 0.6]), r"aileron\.span = \[0\.9, 0\.6\] must satisfy 0 <= inboard < outboard <= 1"),
    (_surface(span=[0.5, 1.2]), r"aileron\.span = \[0\.5, 1\.2\] must satisfy"),
    (_surface(span=[0.6]), r"span must be \[inboard, outboard\] fractions"),
    (_surface(chord_fraction=1.2), r"aileron\.chord_fraction = 1\.2 must lie strictly between 0 and 1"),
    (_surface(chord_fraction=0.0), r"aileron\.chord_fraction = 0 must lie strictly between 0 and 1"),
    (lambda d: d["control_surface"][0].pop("chord_fraction"), r"\[\[control_surface\]\] 1 is missing chord_fraction"),
    (lambda d: d["control_surface"][0].pop("mass"), r"\[\[control_surface\]\] 1 is missing mass"),
    (lambda d: d["control_surface"][0].pop("span"), r"is missing span"),
    (_surface(panel=601), r"panel = 601 names a \[nastran\] deck's panel or AESURF: on a \[beam\]"),
    (_surface(aesurf="AIL"), r"aesurf = 'AIL' names a \[nastran\] deck's panel or AESURF.*remove aesurf"),
    (_surface(hinge_line=0.7), r"unknown key 'hinge_line' in \[control_surface\]"),
    (_surface(mass=-1.0), r"aileron\.mass must be"),
    (_surface(balance_mass=2.0), r"aileron\.balance_mass needs balance_arm"),
    (_surface(balance_mass=2.0, balance_arm=1.5), r"aileron\.balance_arm = 1\.5 puts the balance ahead of the "
                                                  r"leading edge: the chord ahead of the hinge is 1\.3716"),
    (lambda d: d["control_surface"].append(dict(d["control_surface"][0], name="tab", span=[0.8, 1.0])),
     r"tab\.span = \[0\.8, 1\.0\] overlaps aileron's \[0\.6, 0\.9\]"),
    (lambda d: d["aero"].update(model="piston", mach=2.0), r"piston theory here has no hinged surfaces"),
    (lambda d: d["aero"].update(model="dlm", spanwise_boxes=2), r"spanwise = 2 boxes cannot put box edges at the "
                                                                  r"control surfaces' span ends \[0\.6, 0\.9\]"),
    (lambda d: d["aero"].update(model="dlm", chordwise_boxes=1), r"chordwise = 1 boxes cannot put box edges at the "
                                                                   r"hinges \[0\.75\]"),
])
def test_bad_control_surfaces_on_a_beam_are_named(edit, message):
    with pytest.raises(FileFormatError, match=message):
        load_case("goland-aileron", edit=edit)


def test_every_command_runs_the_built_in_aileron_case(capsys):
    import json

    from aeroelastic.cli import main

    def run(*args):
        assert main([*args, "--json"]) == 0
        return json.loads(capsys.readouterr().out)

    modes = run("modes", "goland-aileron")
    assert modes["coordinates"][-1] == "aileron.delta" and len(modes["frequencies_hz"]) == 5
    statespace = case_flutter(load_case("goland-aileron"), "statespace", **QUIET).flutter_speed
    flutter = run("flutter", "goland-aileron")
    # p-k on the table against the state space of its Roger fit: the fit's error at the flutter (measured 0.1 %)
    assert flutter["flutter_speed"] == pytest.approx(statespace, rel=1e-2)
    simulated = run("simulate", "goland-aileron")
    # released at 2 deg, the hinge's spring acts on the 1.5 deg past the band's edge: its moment is largest
    # there, K (2 - 0.5) deg. The angles' conversions (2 roundings each), their difference (1, and the
    # inputs' eps of 2 deg over 1.5: 1.4), the product by K (1) against 3 for the expected side: 8 eps
    hinge = simulated["outputs"]["hinge_moment"]
    assert hinge["unit"] == "N m"
    assert hinge["max_abs"] == pytest.approx(3000.0 * np.radians(1.5), rel=8 * EPS, abs=0)
    assert simulated["outcome"] == "limit_cycle"
    # the bounded-force theorem proves divergence from the outer (spring-on) system's flutter speed, the state
    # space's on the same matrices: two root finders on one crossing (the sweep's crossing_rtol 1e-6)
    boundary = run("boundary", "goland-aileron", "--initial", "aileron.delta=2deg:2deg:1", "--speeds", "110:130",
                   "--t-end", "1", "--engine", "serial", "--rtol", "0.05")  # a coarse bracket: the theorem is the check
    assert boundary["divergence_speed"] == pytest.approx(statespace, rel=1e-6)
    continued = run("continue", "goland-aileron", "--points", "3", "--marched", "0", "--speeds", "100:125:11")
    assert continued["hopf"]["speed"] == pytest.approx(statespace, rel=1e-6)
    assert continued["branches"][0][0]["amplitude"]["aileron.delta"] > np.radians(0.5)
