"""A hinged control surface on a [beam]: its rotation field, inertia, strip and doublet-lattice loads, flutter
limits, freeplay homogeneity and the case file's refusals."""

import numpy as np
import pytest

from conftest import EPS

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


def _independent_energy(case, q_dot, delta_dot, *, mass, with_pitch):
    """1/2 int m v^2 over the aileron, its mass even over its area: 6 x 3 Gauss points on each beam element's
    share of its span and chord (the implementation takes 4 x 2; both exact on the polynomial pieces)."""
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
    return energy


@pytest.mark.parametrize("with_pitch", [False, True])
def test_the_mass_matrix_is_the_kinetic_energy_of_the_aileron_and_positive_definite(with_pitch):
    def edit(data):
        if with_pitch:
            data["pitch"] = {"spindle": 0.33, "stiffness": 1e6, "inertia": 0.5}
        structure_only(data)
    case = load_case("goland-aileron", edit=edit)
    block = case.extras["control_surfaces"]["aileron"]
    assert block.mass == pytest.approx(6.0, rel=1e-14)  # a sum of 72 point masses: 72 eps
    # the aileron's static moment and hinge inertia, of an even plate 0.457 m deep: m c_f / 2 and m c_f^2 / 3
    flap_chord = 0.25 * 1.8288
    assert block.static_moment == pytest.approx(6.0 * flap_chord / 2, rel=1e-13)
    assert block.hinge_inertia == pytest.approx(6.0 * flap_chord**2 / 3, rel=1e-13)
    M = block.contribution(None).M
    rng = np.random.default_rng(7)
    v = rng.normal(size=M.shape[0])
    expected = _independent_energy(case, v[:-1], v[-1], mass=6.0, with_pitch=with_pitch)
    # two exact quadratures of the same polynomial pieces, summed in different orders over some 100 points:
    # round-off of 1e3 eps of the energy, bounded here by 1e-12 of it
    assert 0.5 * v @ M @ v == pytest.approx(expected, rel=1e-12)
    # the whole system's mass (the wing's modes, the pitch, the aileron) is symmetric positive definite
    system = case.compile(speed=0.0, density=0.0)
    total, _, _ = system.second_order()
    # the assembly adds each entry's few contributions (modes, pitch, aileron) in its own order either side
    np.testing.assert_allclose(total, total.T, rtol=0, atol=4 * EPS * np.abs(total).max())
    assert np.linalg.eigvalsh(total).min() > 0.0
