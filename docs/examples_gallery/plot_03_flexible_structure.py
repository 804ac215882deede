"""
Several inputs and outputs: the DaISy flexible structure
========================================================

A steel subframe driven by two shakers with white-noise forces, 28 accelerometers,
8523 samples at 1024 Hz (DaISy record 96-013, shipped with the package).  The model of
several channels shares one denominator (the structure's poles) and has a matrix of
numerators; its interval families are boxes over both (:doc:`/mimo`).

To keep this example quick it uses the first **4 of the 28 accelerometers** (the README's
quick look, ``--output flexible_structure_dat:3-6``), order 20, and no bootstrap (so no
calibrated family); it analyses structure 2 only, on the spectrum's own grid.  All 28
sensors with the default double bootstrap take about four minutes on two cores
(:doc:`/mimo`, "Speed of the 2 x 28 run").

What an engineer learns here: how a run of several channels reads, how to look at its
family channel by channel and as a matrix (the largest singular value), and that the
shared denominator is what decides robust stability.
"""

# %%
# The record, with short channel names
# ------------------------------------
# :func:`~intervalsysid.load_data` names the channels after their columns
# (``flexible_structure_dat:3``); short names keep the figures readable.
import numpy as np

import intervalsysid as isd
from intervalsysid.examples import flexible_structure_path
from intervalsysid.interval import analyze_family, family_stability

record = isd.load_data(
    flexible_structure_path(),
    inputs="flexible_structure_dat:1-2",
    outputs="flexible_structure_dat:3-6",
    dt=1 / 1024,
)
data = isd.IOData(
    record.u,
    record.y,
    record.dt,
    input_names=("shaker1", "shaker2"),
    output_names=("acc1", "acc2", "acc3", "acc4"),
)
print(data.u.shape, data.y.shape)

# %%
# Identify and build the families
# -------------------------------
# :func:`~intervalsysid.quantify` hands a record of several channels to the
# multi-channel flow (:func:`~intervalsysid.multichannel.quantify_multichannel`).  The
# analysis of every family is left for the next step, which analyses one.
result = isd.quantify(
    data, isd.IdentifySettings(order=20), isd.UncertaintySettings(bootstrap=0), analyze=False
)
print(result.summary())
print(result.nominal.summary())

# %%
# The fit, per accelerometer, on the whole record and cross-validated (identified on the
# first 70 %, checked on the rest):
identified = result.identified
for name, fit, cv in zip(
    data.output_names, identified.fit_percent, identified.cross_validated_fit, strict=True
):
    print(f"{name}: fit {fit:.1f} %, cross-validated {cv:.1f} %")

# %%
# The family of several channels
# ------------------------------
# Structure 2 is a :class:`~intervalsysid.interval.MIMOFamily`: the shared denominator's
# box and the numerator matrix's box, and a nonparametric bound per channel (the 95 %
# quantile of the channel's model error outside the parametric ranges).
family = result.families["discrete_structure2"]
print(family.summary())
print("bound per channel [outputs][inputs]:")
print(np.round(family.bound_matrix, 3))

# %%
# Its analysis: exact envelopes per channel, the envelope of the largest singular value,
# the root clusters and the robust stability of the shared denominator.
analysis = analyze_family(family, frequency_hz=result.spectrum.frequency_hz)
print(analysis.summary())

# %%
# Each channel's magnitude envelope (outputs down, shakers across), with the bound drawn
# dashed above and below:
fig_channels = analysis.plot_envelope()

# %%
# The largest singular value of the family over frequency, its upper bound and the value
# a member attains; the gap between them is the analysis's accuracy (exact for few
# numerator coordinates, a bracket otherwise: :doc:`/interval`, section 8).
fig_sigma = analysis.plot_singular_values()

# %%
# Structure 1 on the same data
# ----------------------------
# A box of independent denominator coefficients around twenty lightly damped poles
# (damping 0.1 to 0.9 %) holds unstable members at a small fraction of its size; every
# channel shares that denominator, so one channel, ``entry(0, 0)``, answers for all.
structure1 = result.families["discrete_structure1"]
stability1 = family_stability(structure1.entry(0, 0))
print(f"structure 1 robustly stable: {stability1.robustly_stable}, margin {stability1.margin:.2g}")
print(
    f"structure 2 robustly stable: {analysis.stability.robustly_stable}, "
    f"margin {analysis.stability.margin:.3g}"
)
