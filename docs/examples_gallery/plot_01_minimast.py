"""
Mini-Mast end to end
====================

The paper's example: NASA's Mini-Mast truss, one input and one output, three lightly
damped modes, sampled at 50 Hz.  The package rebuilds the paper's "actual" model and
generates a seeded record from it (:doc:`/minimast`), so unlike on measured data we can
check every family against the truth.

What an engineer learns here: what the method produces from one record (a nominal model,
the model-error spectrum, interval families, a bound for the rest), how to read the
envelope and the root clusters, and which families hold the actual system.  This is what
``intervalsysid demo minimast`` computes; the last section runs the same stages one by
one.
"""

# %%
# The whole method in one call
# ----------------------------
# :func:`intervalsysid.minimast_demo` generates the record (seed 0, 2000 samples, the
# documented noise levels), identifies the nominal model of order 6 (numerator degree 5),
# and runs every stage with the paper's constant bound ``|Delta G| = 5e-8``, including
# the calibrated family from a double bootstrap of the identification (100 redraws).
import numpy as np

import intervalsysid as isd
from intervalsysid.examples import minimast
from intervalsysid.examples.demo import paper_bound
from intervalsysid.report import figures

demo = isd.minimast_demo()
result = demo.result
print(result.summary())

# %%
# The nominal model's three modes are those of the truss (0.80, 4.36 and 6.16 Hz).  The
# structure-1 family (independent coefficient intervals) is not robustly stable: its
# box reaches the unit circle at 0.5 % of its size, the warning says at which mode.  The
# structure-2 family (intervals along the singular vectors of the realised parameter
# errors) describes the same data along the directions they move, and is robustly stable
# with a margin above 2: its box could grow twice before a member became unstable.
#
# The model error and the noise
# -----------------------------
# The estimated model error ``|g_e|`` (the paper's Fig. 4) against the nominal model.
# Points above the level are chosen only in ranges around the identified modes (shaded):
# there the parametric family has to cover the error, elsewhere the bound does.  On the
# benchmark the actual error ``|g - g0|`` is known: it peaks at the modes and lies far
# below ``|g_e|`` between them, where the estimate is mostly noise.
inputs = demo.figure_inputs
fig_error = figures.error_figure(result, inputs["actual_response"])

# %%
# The output spectra of the noise-free model and of the two noise sources (Fig. 5):
# the error from process noise dominates up to the modes, measurement noise above about
# 10 Hz.
fig_noise = figures.noise_figure(result.spectrum.frequency_hz, *inputs["noise"])

# %%
# Envelope and root clusters of structure 2
# -----------------------------------------
# The exact magnitude envelope of the family, widened by the bound (Fig. 7): every
# member's response lies between the curves.  The dotted line is the measured
# ``|ghat|``.
fig_envelope = figures.envelope_figure(result, "discrete_structure2")

# %%
# Where the poles of the family can go (Fig. 8): one cluster per pole, zoomed, with the
# frequency and damping ranges in the titles.  A designer reads them as intervals of
# natural frequency and damping per mode.
fig_clusters = figures.cluster_figure(result, "discrete_structure2")

# %%
# Does each family hold the actual system?
# ----------------------------------------
# Two questions: is the actual parameter vector a member (every coordinate inside its
# interval), and does the actual frequency response lie inside the envelope widened by
# the bound?  The calibrated family's box is sized from the bootstrap for a stated 95 %,
# the paper's structures are not sized for a probability at all (:doc:`/coverage`).
membership = demo.benchmark["membership"]
response = demo.benchmark["true_response_check"]
for name, entry in membership.items():
    line = f"{name:24s} actual parameters inside: {entry['inside']}"
    if name in response:
        line += f"; actual response inside at {100 * response[name]['fraction']:.1f} %"
    print(line)

# %%
# Both hold the truth on this seed, at very different widths.  Structure 2's intervals
# come from the per-point sensitivities of one record and are much wider than the error
# they cover; the calibrated family's box is sized from the bootstrap's spread for the
# stated level.  The median width of the envelope relative to ``|g0|``:
g0 = np.abs(result.spectrum.g0)
for name in ("discrete_structure2", "discrete_calibrated"):
    env = result.analysis[name].envelope
    width = np.median((env.magnitude_upper - env.magnitude_lower) / g0)
    print(f"{name}: {width:.3f}")

fig_calibrated = figures.envelope_figure(result, "discrete_calibrated")

# %%
# The same run, stage by stage
# ----------------------------
# Each stage is a function with a typed result (and a ``summary()``), in the order of
# the method (:doc:`/method`).  Run on the same record with the same settings they give
# the same families as the one call above.
data = demo.record.data
bound_value = paper_bound()

nominal = isd.identify_nominal(data, order=6, num_degree=5)
spectrum = isd.error_spectrum(data, nominal)
selection = isd.choose_frequencies(spectrum, bound_value, modes=nominal.modes)
points = isd.realize_points(spectrum, selection, nominal)
structures = isd.build_families(points, nominal)
calibrated = isd.calibrate(data, nominal, structures, isd.UncertaintySettings(bound=bound_value))
bound = isd.design_bound(spectrum, selection, value=bound_value)
families = {**structures.families, **calibrated.families}
run = isd.analyze(families, spectrum, bound)
print(selection.summary())
print(run.summary())
for name in ("discrete_structure2", "discrete_calibrated"):
    same = families[name].to_dict() == result.families[name].to_dict()
    print(f"{name}: the same family as minimast_demo's: {same}")

# %%
# The nominal model's parameters against the actual ones: relative errors of 1e-5 to 1e-2,
# the numerator's the larger.
actual = minimast.actual_system()
relative = np.abs(nominal.parameters() - actual.parameters) / np.abs(actual.parameters)
print(np.array2string(relative, precision=1))
