"""Natural modes of a case's structure in vacuum, with a one-word kind per mode."""

import numpy as np
import scipy.linalg

from ..errors import ParameterError

__all__ = ["CaseModes", "case_modes", "surface_stations", "plot_modes"]

#: kind of a mode whose strain energy lies mostly in one coordinate of a section
_SECTION_KINDS = {"h": "plunge", "alpha": "pitch", "beta": "flap"}
#: share of the strain energy that names a mode's kind; below it the mode is "coupled"
DOMINANT = 0.8


class CaseModes:
    """Natural frequencies and shapes of a case without air.

    Attributes
    ----------
    omega : (n,) array
        Natural frequencies (rad per time unit), increasing.
    vectors : (n, n) array
        Mode shapes on the system's coordinates (columns), mass-normalized.
    coordinates : list of str
    kinds : list of str
        ``bending``, ``torsion``, ``pitch``, ``flap`` (a control surface's rotation) or
        ``coupled`` on a lifting surface (the share of the strain energy above 0.8);
        ``plunge``, ``pitch``, ``flap`` or the coordinate's name otherwise.
    shares : list of dict
        Share of each mode's strain energy by kind (the numbers `kinds` reads): what a
        ``coupled`` mode is mostly, e.g. the rigid pitch of a swept surface, whose spindle
        rotation twists and bends the surface against its actuator.
    """

    def __init__(self, omega, vectors, coordinates, kinds, shares=None):
        self.omega, self.vectors, self.coordinates, self.kinds = omega, vectors, coordinates, kinds
        self.shares = shares

    @property
    def frequencies_hz(self):
        return self.omega / (2.0 * np.pi)


def _kind(shares, names):
    best = int(np.argmax(shares))
    return names[best] if shares[best] > DOMINANT else "coupled"


def structure_only(data):
    """Edit of a case's TOML content (``load_case(spec, edit=structure_only)``) that leaves out the
    aerodynamic tables of a lifting surface or modal model: the natural modes in vacuum do not use
    them, and a doublet-lattice table takes far longer to build than the modes."""
    if "beam" in data or "nastran" in data:
        data.pop("aero", None)
    if "modal" in data:
        data.pop("gaf", None)


def case_modes(case):
    """The natural modes of a case's structure (air density 0, switching elements in
    their linear reference modes).

    Parameters
    ----------
    case : Case

    Returns
    -------
    CaseModes
    """
    system = case.compile(speed=0.0, density=0.0)
    M, _, K = system.second_order()
    w2, vectors = scipy.linalg.eigh(K, M)
    omega = np.sqrt(np.clip(w2, 0.0, None))
    names = list(system.coordinates)
    energy = vectors * (K @ vectors)  # strain energy per coordinate, exact where K is block diagonal
    wing = case.extras.get("beam")
    hinges = {block.delta.full_name for block in case.extras.get("control_surfaces", {}).values()}
    kinds, all_shares = [], []
    for j in range(len(omega)):
        e = np.clip(energy[:, j], 0.0, None)
        total = e.sum()
        if total <= 0.0:
            kinds.append("rigid")
            all_shares.append({})
            continue
        if wing is None:
            labels = [_SECTION_KINDS.get(n.rsplit(".", 1)[-1], n.rsplit(".", 1)[-1]) for n in names]
            kinds.append(_kind(e / total, labels))
            section = dict.fromkeys(labels, 0.0)
            for label, x in zip(labels, e):
                section[label] += float(x / total)
            all_shares.append(section)
            continue
        bending, torsion = wing.beam.energy_split(wing.phi)
        shares = {"bending": 0.0, "torsion": 0.0, "pitch": 0.0, **dict.fromkeys(["flap"] if hinges else [], 0.0)}
        for i, name in enumerate(names):
            coordinate = name.split(".", 1)[-1]
            if name.startswith(f"{wing.name}.") and coordinate in wing.coordinates:
                m = wing.coordinates.index(coordinate)
                shares["bending"] += e[i] * bending[m]
                shares["torsion"] += e[i] * torsion[m]
            elif name in hinges:  # a control surface's rotation against its hinge spring
                shares["flap"] += e[i]
            else:
                shares["pitch"] += e[i]
        kinds.append(_kind(np.array(list(shares.values())) / total, list(shares)))
        all_shares.append({kind: float(x / total) for kind, x in shares.items()})
    return CaseModes(omega, vectors, names, kinds, all_shares)


def surface_stations(case, modes, eta):
    """Deflection at the elastic axis (length) and twist (rad) along the span of each mode of
    a lifting-surface case, the rigid pitch included: two (n_modes, npts) arrays."""
    wing = case.extras.get("beam")
    if wing is None:
        raise ParameterError(f"case {case.name!r} has no [beam]: the span-wise mode shapes belong to a lifting "
                             "surface")
    spindle = case.extras.get("pitch")
    dofs = np.zeros((wing.beam.n_dof, len(modes.omega)))
    for i, name in enumerate(modes.coordinates):
        coordinate = name.split(".", 1)[-1]
        if name.startswith(f"{wing.name}.") and coordinate in wing.coordinates:
            dofs += np.outer(wing.phi[:, wing.coordinates.index(coordinate)], modes.vectors[i])
        elif spindle is not None and name == spindle.pitch.full_name:
            dofs += np.outer(spindle.r, modes.vectors[i])
    w, _, twist, _ = wing.beam.station(np.asarray(eta, float) * wing.beam.length, dofs)
    return w, twist


def plot_modes(case, modes, path=None, n_max=None):
    """Deflection and twist along the span of the modes of a lifting-surface case (every one, or the
    first ``n_max``), each scaled to a unit largest tip motion, the legend beside the axes; saved to
    ``path`` if given."""
    from ..plotting import new_figure
    from ..units import SYSTEMS

    eta = np.linspace(0.0, 1.0, 101)
    w, twist = surface_stations(case, modes, eta)
    chord = case.extras["beam"].beam.tip_chord
    length = SYSTEMS.get(case.units, {}).get("length", "length")
    fig, (ax_w, ax_t) = new_figure(2, height=3.0, width=10.0)
    for j in range(len(modes.omega) if n_max is None else min(n_max, len(modes.omega))):
        scale = max(np.abs(w[j, -1]), np.abs(twist[j, -1]) * chord, 1e-300)
        label = f"{j + 1}: {modes.frequencies_hz[j]:.4g} Hz, {modes.kinds[j]}"
        ax_w.plot(eta, w[j] / scale, label=label)
        ax_t.plot(eta, np.degrees(twist[j] / scale), label=label)
    ax_w.set(xlabel="span fraction eta = y / semispan", ylabel=f"deflection at the elastic axis ({length})",
             title="bending (up), per unit tip motion")
    ax_t.set(xlabel="span fraction eta = y / semispan", ylabel="twist (deg, same scaling)",
             title="twist (nose up)")
    ax_w.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
    return fig
