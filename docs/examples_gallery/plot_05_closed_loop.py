"""
Closed-loop robust stability with a fixed controller
====================================================

An interval model is there to design against.  Given a controller ``C``, the closed loop
of every member (negative feedback) has the characteristic polynomial ``D D_c + N N_c``;
over the family it is again an affine family, in the plant's numerator and denominator
coordinates together, and the same exact tests decide whether every closed loop is stable
and by how much both boxes could grow (:doc:`/interval`, "Closed loop").

What an engineer learns here: how far a gain can be raised when the plant is a family
rather than one model, and how to check a controller of several inputs and outputs
against a family written in the JSON format of ``docs/examples/``.
"""

# %%
# One channel: a gain on the Mini-Mast stand-in
# ---------------------------------------------
# The stand-in family is built from the paper's tables (structure 2: intervals along
# orthonormal directions of the parameter errors; :doc:`/interval`, section 5).  The
# controller is a constant gain ``C = k`` in the family's domain and sampling period.
import json
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from intervalsysid.interval import (
    Controller,
    MIMOController,
    analyze_family,
    family_stability,
    load_controller,
    load_family,
    mimo_closed_loop_stability,
    mimo_example,
    minimast_standin,
)

plant = minimast_standin(structure=2)
print(plant.summary())

for k in (1e5, 3e5):
    loop = analyze_family(plant, Controller("z", plant.dt, [k], [1.0]))
    print(f"k = {k:.0e}: {loop.summary().splitlines()[0]}")

# %%
# At ``k = 3e5`` the nominal closed loop is still stable, but some members' loops are
# not: the analysis gives one of them, verified by its roots.
loop = analyze_family(plant, Controller("z", plant.dt, [3e5], [1.0]))
member = loop.stability.destabilizing_member
largest = float(np.abs(member.roots).max())
print(f"that member's closed loop: largest pole modulus {largest:.5f}")


# %%
# How far can the gain go?
# ------------------------
# The closed-loop margin as the gain grows, beside the nominal model's closed loop (the
# largest modulus of the roots of ``D0 + k N0``).  The robust limit is where the margin
# falls to 1; the nominal limit where a root of the nominal loop reaches the unit circle.
def margin(k):
    return family_stability(plant, Controller("z", plant.dt, [k], [1.0])).margin


def nominal_radius(k):
    characteristic = np.polyadd(plant.denominator.nominal, k * plant.numerator.nominal)
    return float(np.abs(np.roots(characteristic)).max())


def crossing(f, lo, hi, target, steps=12):
    """Bisection on a geometric scale: f(lo) on one side of target, f(hi) on the other."""
    above = f(lo) > target
    for _ in range(steps):
        mid = np.sqrt(lo * hi)
        if (f(mid) > target) == above:
            lo = mid
        else:
            hi = mid
    return np.sqrt(lo * hi)


gains = np.geomspace(1e4, 1e6, 17)
margins = np.array([margin(k) for k in gains])
radii = np.array([nominal_radius(k) for k in gains])
k_robust = crossing(margin, 1e5, 1.5e5, 1.0)
k_nominal = crossing(nominal_radius, 3e5, 4.5e5, 1.0)
print(f"largest gain for the whole family: about {k_robust:.3g}")
print(f"largest gain for the nominal model alone: about {k_nominal:.3g}")

fig_gain, (ax_m, ax_r) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
ax_m.semilogx(gains, margins, "o-")
ax_m.axhline(1.0, color="k", lw=0.8)
ax_m.axvline(k_robust, color="C1", ls="--", label=f"robust limit {k_robust:.3g}")
ax_m.set_ylabel("closed-loop stability margin")
ax_m.legend()
ax_r.semilogx(gains, radii, "s-", color="C2")
ax_r.axhline(1.0, color="k", lw=0.8)
ax_r.axvline(k_nominal, color="C3", ls="--", label=f"nominal limit {k_nominal:.3g}")
ax_r.set_ylabel("nominal loop: largest |root|")
ax_r.set_xlabel("gain k")
ax_r.legend()
fig_gain.tight_layout()

# %%
# The family allows about a third of the gain the nominal model does: a design checked on
# the nominal model alone would overstate the usable gain nearly threefold.
#
# Several inputs and outputs: a controller from a file
# ----------------------------------------------------
# ``docs/examples/`` holds a 3-output, 2-input family sampled at 0.1 s and a 2 x 3
# controller with one common denominator, the files the README's ``analyze`` example
# reads.  (Run from a clone: the gallery runs each script in its own folder,
# ``docs/examples_gallery``.)  The family is the package's ``mimo_example()``.
examples = Path("..", "examples")
family = load_family(examples / "mimo_family.json")
controller = load_controller(examples / "mimo_controller.json")
print(family.summary())
print("the same family as mimo_example():", family.to_dict() == mimo_example().to_dict())
print(json.dumps(controller.to_dict()))

# %%
# The analysis with the controller, on the grid of
# ``intervalsysid analyze docs/examples/mimo_family.json --controller
# docs/examples/mimo_controller.json --freq-hz 0.01:5:200 --log``: the open-loop family's
# envelopes and the closed loop's verdict.  With several channels the closed loop is
# decided by a small-gain test on the boundary (sufficient: "proved"), or by a member whose
# closed loop has a root outside the circle ("member found"); otherwise "undecided".
analysis = analyze_family(family, controller, frequency_hz=np.geomspace(0.01, 5, 200))
print(analysis.summary())
fig_channels = analysis.plot_envelope()
fig_sigma = analysis.plot_singular_values()

# %%
# Raising the controller's gain: at twice the gain the loop is still proved robustly
# stable; at three times the small-gain test cannot prove it and the search finds no
# unstable member (the verdict says "undecided" rather than guess); at four times a
# member's loop is unstable.
for scale in (1, 2, 3, 4):
    scaled = MIMOController(
        controller.domain,
        controller.dt,
        scale * np.asarray(controller.numerator),
        controller.denominator,
        controller.inputs,
        controller.outputs,
    )
    print(f"x{scale}: {mimo_closed_loop_stability(family, scaled).summary()}")
