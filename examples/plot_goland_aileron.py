"""
An aileron with hinge freeplay on the Goland wing
=================================================

The built-in case ``goland-aileron`` hinges an outboard aileron on the Goland
wing's beam-rod model: the trailing 25 % of the chord from 60 % to 90 % of the
span, 6 kg spread evenly over it (not mass balanced: its centre of mass lies
0.23 m aft of the hinge), on a 3000 N m/rad spring with a +-0.5 deg freeplay.
Strip theory carries Theodorsen's flapped section on the aileron's strips.

The unbalanced aileron lowers the wing's flutter speed. Held by an ever
stiffer massless hinge, the flutter speed returns to the clean wing's. With the
freeplay, the hinge is free for small motions, and a free aileron flutters at a
low speed: between that speed and the linear flutter a limit cycle lives, whose
amplitude the describing function predicts from the flutter speed at each
equivalent hinge stiffness, and the time histories find it.
"""

import matplotlib.pyplot as plt
import numpy as np

from aeroelastic.casefiles.loader import load_case
from aeroelastic.flutter.analysis import case_flutter
from aeroelastic.periodic.describing_function import describing_function_lco
from aeroelastic.structures.modes import case_modes

quiet = dict(progress=lambda text: None)
case = load_case("goland-aileron")
modes = case_modes(case)
for f, kind in zip(modes.frequencies_hz, modes.kinds):
    print(f"  {f:8.3f} Hz  {kind}")


def clean(data):
    del data["control_surface"], data["output"], data["initial"]


wing = case_flutter(load_case("goland-aileron", edit=clean), "pk", **quiet)
linear = case_flutter(case, "pk", **quiet)
print(f"clean wing: flutter {wing.flutter_speed:.2f} m/s at {wing.flutter_frequency_hz:.2f} Hz")
print(f"with the aileron: flutter {linear.flutter_speed:.2f} m/s at {linear.flutter_frequency_hz:.2f} Hz")

# %%
# A massless aileron on a stiffening hinge: the flutter speed tends to the clean wing's as 1/K
stiff = {}
for stiffness in (3e4, 3e5, 3e6):
    def held(data, stiffness=stiffness):
        data["control_surface"][0].update(mass=0.0, inertia=1e-3, hinge_stiffness=stiffness)
        data["flutter"]["speeds"] = [110.0, 160.0, 11]
    stiff[stiffness] = case_flutter(load_case("goland-aileron", edit=held), "pk", **quiet).flutter_speed
    print(f"  hinge {stiffness:8.0e} N m/rad: {stiff[stiffness]:.3f} m/s "
          f"({stiff[stiffness] / wing.flutter_speed - 1:+.1e} of the clean wing's)")

# %%
# The describing function of the hinge's dead band, on the state-space model
half_width = np.radians(0.5)
system = case.compile(speed=90.0)
lco = describing_function_lco(system, "aileron_hinge", half_width * np.geomspace(1.05, 20.0, 12),
                              speeds=np.linspace(20.0, 140.0, 25), method="statespace")
for a, v in zip(lco.amplitudes / half_width, lco.speeds):
    print(f"  amplitude / half-width {a:6.2f}: {v:7.2f} m/s")

# %%
# Time histories from 2 deg: the cycle's amplitude over the last second, and the hinge moment
fig, (ax_t, ax_a) = plt.subplots(1, 2, figsize=(11, 4))
amplitudes = {}
for speed, colour in ((60.0, "C0"), (90.0, "C1"), (110.0, "C2")):
    run = case.compile(speed=speed).simulate(t_end=4.0, initial={"aileron.delta": np.radians(2.0)}, solver="exact")
    delta = run["aileron.delta"]
    late = run.t > 3.0
    amplitudes[speed] = 0.5 * (delta[late].max() - delta[late].min())
    print(f"{speed:.0f} m/s: aileron amplitude {np.degrees(amplitudes[speed]):.3f} deg "
          f"({amplitudes[speed] / half_width:.2f} x the half-width), {run.n_events} switches")
    ax_t.plot(run.t, np.degrees(delta), colour, lw=0.7, label=f"{speed:.0f} m/s")
    ax_a.plot(speed, amplitudes[speed] / half_width, "o", color=colour)
for edge in (-0.5, 0.5):
    ax_t.axhline(edge, color="k", lw=0.6, ls="--")
ax_t.set(xlabel="time (s)", ylabel="aileron deflection (deg)", xlim=(0.0, 1.5),
         title="histories from 2 deg; freeplay band dashed")
ax_t.legend(loc="upper right")
ax_a.plot(lco.speeds, lco.amplitudes / half_width, "k-", label="describing function")
ax_a.plot([], [], "ko", label="time histories")
ax_a.axvline(linear.flutter_speed, color="0.5", ls=":", label="linear flutter (p-k)")
ax_a.axvline(wing.flutter_speed, color="0.5", ls="--", label="clean wing's flutter (p-k)")
ax_a.set(xlabel="speed (m/s)", ylabel="amplitude / half-width (-)", yscale="log", title="limit-cycle amplitude")
ax_a.legend(loc="upper left")
fig.tight_layout()
fig.savefig("goland_aileron.png", dpi=110)
plt.show()
