import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.realize.lsfit import (
    WEIGHTINGS,
    realization_problem,
    realize,
    realize_at_points,
    realize_at_points_full,
)
from intervalsysid.selection import choose_frequencies
from intervalsysid.spectrum import error_spectrum


@pytest.fixture(scope="module")
def setting():
    rec = minimast.generate(seed=0)
    nom = identify_nominal(rec.data, 6, num_degree=5)
    spec = error_spectrum(rec.data, nom)
    sel = choose_frequencies(spec, 5e-8, modes=nom.modes)
    return nom, spec, sel


@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_realisation_of_the_nominal_spectrum_returns_p0(setting, weighting):
    nom, spec, _ = setting
    prob = realization_problem(spec.z, nom.num[0, 0], nom.den, weighting)
    p = realize(spec.g0, spec.z, 6, 5, prob.weights)
    p0 = nom.parameters()
    assert np.max(np.abs(p - p0) / np.abs(p0)) < 1e-9


def test_noise_free_spectrum_of_a_known_system_is_recovered():
    s = minimast.actual_system()
    f = np.linspace(0, 25, 801)
    g = s.frequency_response(f)
    z = np.exp(2j * np.pi * f * s.dt)
    p = realize(g, z, 6, 5, 1.0 / np.abs(np.polyval(s.den, z)))
    np.testing.assert_allclose(p, s.parameters, rtol=1e-9)


def _block_errors(a, b, m=6):
    out = []
    for sl in (slice(0, m), slice(m, None)):
        out.append(np.linalg.norm(a[:, sl] - b[:, sl], axis=1) / np.linalg.norm(b[:, sl], axis=1))
    return np.max(out)


@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_low_rank_updates_equal_full_re_solves(setting, weighting):
    nom, spec, sel = setting
    prob = realization_problem(spec.z, nom.num[0, 0], nom.den, weighting)
    deltas = spec.g_e[sel.indices]
    fast = realize_at_points(prob, sel.indices, deltas)
    full = realize_at_points_full(prob, sel.indices, deltas)
    # numerator and denominator blocks separately: their scales differ by 1e5
    assert _block_errors(fast, full) < 1e-9
    # a different spectral change at the same points (the Delta g_perp solve)
    deltas2 = 0.1j * deltas
    assert (
        _block_errors(
            realize_at_points(prob, sel.indices, deltas2),
            realize_at_points_full(prob, sel.indices, deltas2),
        )
        < 1e-9
    )


def test_one_point_change_solves_the_perturbed_least_squares(setting):
    # Independent check: form the perturbed spectrum of Eq. 12 and call R on it directly.
    nom, spec, sel = setting
    prob = realization_problem(spec.z, nom.num[0, 0], nom.den, "sk")
    i = int(sel.indices[3])
    ghat = spec.g0.copy()
    ghat[i] += spec.g_e[i]
    p = realize(ghat, spec.z, 6, 5, prob.weights)
    dp = realize_at_points(prob, [i], [spec.g_e[i]])[0]
    # the absolute solve carries cond * eps * |p0| of noise; the deviation is far larger
    np.testing.assert_allclose(p - prob.p0, dp, rtol=1e-4, atol=1e-9 * np.abs(prob.p0).max())


def test_unknown_weighting(setting):
    nom, spec, _ = setting
    with pytest.raises(InputError, match="unknown weighting"):
        realization_problem(spec.z, nom.num[0, 0], nom.den, "ls")
