"""
An interval family written by hand
==================================

Interval models do not only come from this package's identification: coefficient bounds
from a tolerance study, a data sheet or another tool can be written in the family format
(:doc:`/interval`, section 1) and analysed the same way.  The analysis is exact: the
envelopes are the true extremes over the box, and the robust-stability verdict is
certified (zero exclusion; Kharitonov for continuous interval polynomials).

What an engineer learns here: how to write a family, read its envelope, root clusters
and stability margin, and what the margin means when a box is too wide.
"""

# %%
# A lightly damped mode with uncertain coefficients
# -------------------------------------------------
# One mode at 5 Hz with 2 % damping, sampled at 100 Hz, unit static gain:
# ``G(z) = (n1 z + n0) / (z^2 + d1 z + d0)``.  Each coefficient but the leading one may
# deviate from its nominal value within an interval (unit basis vectors: "structure 1"
# of the paper).  Polynomials are written in descending powers; the basis polynomials
# have the length of the nominal, so the denominator stays monic.
import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from intervalsysid.interval import (
    AffineFamily,
    analyze_family,
    frequency_envelope,
    load_family,
    plot_envelope,
    value_set,
)

spec = {
    "domain": "z",
    "dt": 0.01,
    "name": "one mode, coefficient intervals",
    "numerator": {
        "nominal": [0.0, 0.07, 0.02726],
        "basis": [[0, 1, 0], [0, 0, 1]],
        "lower": [-0.005, -0.005],
        "upper": [0.005, 0.005],
    },
    "denominator": {
        "nominal": [1.0, -1.89025, 0.98751],
        "basis": [[0, 1, 0], [0, 0, 1]],
        "lower": [-0.005, -0.005],
        "upper": [0.005, 0.005],
    },
}
family = AffineFamily.from_dict(spec)  # validated: a bad field gets a one-line InputError
print(family.summary())

# %%
# The same dictionary saved as JSON is a file that ``intervalsysid analyze family.json --out DIR``
# reads, and :func:`~intervalsysid.load_family` in Python:
path = Path(tempfile.mkdtemp()) / "family.json"
path.write_text(json.dumps(spec, indent=2))
print("read back the same family:", load_family(path).to_dict() == family.to_dict())

# %%
# Everything at once
# ------------------
# :func:`~intervalsysid.analyze_family` computes the envelope on a default frequency grid,
# the root clusters of the denominator and the robust stability, in the layout of
# ``analysis.json``.
analysis = analyze_family(family)
print(analysis.summary())

# %%
# The stability margin is the factor by which the box could grow (about its centre,
# every interval scaled alike) before some member had a pole on the unit circle.  Above
# 1 the family is robustly stable; the margin says by how much.
#
# The envelope: the largest and smallest magnitude, and the phase range, that any member
# reaches at each frequency.  Near the resonance the coefficient intervals move the peak,
# so the envelope there is wide.
fig_envelope = analysis.plot_envelope(title="one mode: magnitude and phase envelopes")

# %%
# The root clusters: where the poles of the members can be.  The panel titles give the
# cluster's ranges of natural frequency and damping, the numbers a designer takes away.
fig_clusters = analysis.plot_root_clusters()
clusters = analysis.root_clusters.to_list()  # the pole and its mirror image: two clusters
f_lo, f_hi = clusters[0]["frequency_hz"]
z_lo, z_hi = clusters[0]["damping_ratio"]
print(
    f"{len(clusters)} clusters; natural frequency {f_lo:.3f} to {f_hi:.3f} Hz, "
    f"damping {100 * z_lo:.2f} to {100 * z_hi:.2f} %"
)

# %%
# A box three times as wide
# -------------------------
# Triple every interval.  Now the margin is below 1: the family holds unstable members,
# and the analysis gives one, verified by its roots, and says where the family first
# reaches the boundary.
wide_spec = json.loads(json.dumps(spec))
for part in ("numerator", "denominator"):
    for side in ("lower", "upper"):
        wide_spec[part][side] = [3 * v for v in spec[part][side]]
wide = AffineFamily.from_dict(wide_spec)
wide_analysis = analyze_family(wide)
stability = wide_analysis.stability
print(wide_analysis.summary())
member = stability.destabilizing_member
print("destabilising member: denominator coordinates", np.round(member.denominator, 5))
print("its poles:", np.round(member.roots, 4), "moduli", np.round(np.abs(member.roots), 4))
print(json.dumps(stability.explanation["mode"]))

# %%
# Why: zero exclusion
# -------------------
# A polynomial family of constant degree with one stable member is robustly stable exactly
# when, at every point of the unit circle, its value set (a polygon, for an affine family)
# keeps 0 outside.  Here are the denominator's value sets of both boxes at frequencies
# around the mode: the wide box's reach 0 (that is where its poles cross), the original
# box's stay clear of it.
frequencies = np.linspace(4.6, 5.4, 9)
points = np.exp(2j * np.pi * frequencies * family.dt)
fig_values, axes = plt.subplots(1, 2, figsize=(9, 4), sharex=True, sharey=True)
for ax, fam, title in ((axes[0], family, "the box"), (axes[1], wide, "three times as wide")):
    values = value_set(fam.denominator, points)
    for f, polygon in zip(frequencies, values.vertices, strict=True):
        closed = np.append(polygon, polygon[0])
        ax.fill(closed.real, closed.imag, alpha=0.35)
        ax.plot(closed.real, closed.imag, lw=0.8, label=f"{f:.1f} Hz")
    ax.plot(0, 0, "k+", ms=12, mew=2)
    ax.set_title(f"{title}: 0 inside at {int(values.contains_origin.sum())} of {points.size}")
    ax.set_xlabel("Re D(z)")
    ax.grid(True, alpha=0.3)
axes[0].set_ylabel("Im D(z)")
axes[1].legend(fontsize=7, ncol=1, loc="center left", bbox_to_anchor=(1.0, 0.5))
fig_values.tight_layout()

# %%
# The envelopes of the wide family are unbounded wherever a member has a pole on the
# circle: the analysis marks those frequencies rather than returning a number.
envelope = frequency_envelope(wide, np.linspace(0.1, 50, 500))
print(
    f"unbounded at {int(envelope.unbounded.sum())} of {envelope.frequency_hz.size} "
    "frequencies, e.g.",
    np.round(envelope.frequency_hz[envelope.unbounded][:3], 2),
    "Hz",
)
fig_wide = plot_envelope(envelope, title="three times as wide: unbounded near the mode")
