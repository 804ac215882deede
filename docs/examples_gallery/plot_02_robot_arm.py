"""
A measured record: the DaISy robot arm
======================================

A flexible robot arm driven by a torque sweep, its acceleration measured: 1024 samples of
DaISy record 96-009, shipped with the package.  The database gives no sampling period,
so ``dt = 1`` and frequencies are in cycles/sample.  :doc:`/real-data` has the full story;
this example runs the settings it recommends and shows why.

What an engineer learns here: how to load a record, read the nominal model's fit and the
run's warnings, and choose the frequency ranges of the parametric family so that the
family is one a controller can be designed against.
"""

# sphinx_gallery_thumbnail_number = 3

# %%
# Load the record
# ---------------
# :func:`~intervalsysid.examples.robot_arm_path` locates the ``.mat`` file; the input and
# output are columns 1 and 2 of its matrix ``robot_arm_dat``.
import numpy as np

import intervalsysid as isd
from intervalsysid.examples import robot_arm_path
from intervalsysid.report import figures

data = isd.load_data(robot_arm_path(), inputs="robot_arm_dat:1", outputs="robot_arm_dat:2", dt=1.0)
print(data.u.shape, data.y.shape)

# %%
# The run docs/real-data.md recommends
# ------------------------------------
# Order 6 (three modes) and one parametric range around the first mode only,
# ``0.057:0.0595`` cycles/sample (``--ranges 0.057:0.0595`` on the command line).  Every
# other setting is the default: SK weighting, the bound from the 95 % quantile of the
# model error outside the ranges, and the calibrated family from a double bootstrap of
# 100 redraws.
ident = isd.IdentifySettings(order=6)
unc = isd.UncertaintySettings(ranges=((0.057, 0.0595),))
result = isd.quantify(data, ident, unc)
print(result.summary())

# %%
# Reading it: the simulation fit is 84 % and the cross-validated fit (identified on the
# first 70 % of the record, checked on the rest) 97 %; the three modes are at 0.058,
# 0.127 and 0.339 cycles/sample.  The warnings say what matters for design:
#
# * the input does not excite the arm above 0.22 cycles/sample, so the third mode is the
#   model's extrapolation and those frequencies are left out;
# * the constant bound ``|Delta G|`` exceeds ``|g0|`` over most of the modal band: away
#   from the first mode the bound, not the family, is the model's uncertainty;
# * the calibrated families are not robustly stable: the bootstrap spreads the first
#   mode (damping 0.31 %) across the unit circle, so this record determines it poorly.
#
# Structure 2 is robustly stable with a margin of 21.
fits = result.identified.fit_percent, result.identified.cross_validated_fit
print("fit %:", np.round(fits[0], 1), "cross-validated %:", np.round(fits[1], 1))
for name, analysis in result.analysis.items():
    stability = analysis.stability
    print(
        f"{name:24s} robustly stable: {stability.robustly_stable!s:5s} "
        f"margin {stability.margin:.3g}"
    )

# %%
# The measured output against the model's simulation over the record:
fig_fit = figures.fit_figure(result)

# %%
# The model error is largest at the first two modes, and there is none above 0.22
# cycles/sample, where the input has no power.  Its ragged values between the modes are
# the sweep's even DFT bins, which carry little input power (:doc:`/real-data`): they set
# the constant bound.
fig_error = figures.error_figure(result)

# %%
# The structure-2 envelope widened by the bound, and its root clusters: the first mode's
# poles stay within a narrow band of frequency and damping, well inside the unit circle.
fig_envelope = figures.envelope_figure(result, "discrete_structure2")
fig_clusters = figures.cluster_figure(result, "discrete_structure2")

# %%
# Why one range: the automatic choice
# -----------------------------------
# Left to choose the ranges itself, the run takes points around the first two modes.  The
# realised models at the second mode (damping 0.45 %) move its poles across the unit
# circle, and structure 2 is no longer robustly stable; the analysis says at which mode the
# family first reaches the boundary.  (No bootstrap here: the structures do not depend on
# it, and it keeps the example quick.)
automatic = isd.quantify(data, ident, isd.UncertaintySettings(bootstrap=0))
print(automatic.selection.summary())
explained = automatic.analysis["discrete_structure2"].stability
print("structure 2 robustly stable:", explained.robustly_stable, f"margin {explained.margin:.3g}")
mode = explained.explanation["mode"]
print(
    f"first reaches the boundary at the mode at {mode['frequency_hz']:.4f} cycles/sample, "
    f"damping {100 * mode['damping_ratio']:.2f} %"
)
