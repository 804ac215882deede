"""Eq. 12-19: every realised model fits the data at its own frequency exactly."""

import numpy as np
import pytest

from intervalsysid.examples import minimast
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.realize.lsfit import WEIGHTINGS, realization_problem
from intervalsysid.realize.points import realize_chosen_points
from intervalsysid.selection import choose_frequencies
from intervalsysid.spectrum import error_spectrum


@pytest.fixture(scope="module")
def setting():
    rec = minimast.generate(seed=1)
    nom = identify_nominal(rec.data, 6, num_degree=5)
    spec = error_spectrum(rec.data, nom)
    sel = choose_frequencies(spec, 5e-8, modes=nom.modes)
    return nom, spec, sel


@pytest.mark.parametrize("weighting", WEIGHTINGS)
def test_each_realised_model_reproduces_ghat_at_its_point(setting, weighting):
    nom, spec, sel = setting
    prob = realization_problem(spec.z, nom.num[0, 0], nom.den, weighting)
    res = realize_chosen_points(prob, sel.indices, spec.g_e, spec.frequency_hz)
    assert res.n_points == sel.n_points and not res.skipped
    p0 = prob.p0
    for k, i in enumerate(res.indices):
        p = p0 + res.delta_p[k]
        g = np.polyval(p[6:], spec.z[i]) / np.polyval(np.r_[1.0, p[:6]], spec.z[i])
        assert abs(g - spec.g_hat[i]) <= 1e-9 * abs(spec.g_hat[i])
    assert np.all(res.fit_error < 1e-9)


def test_decomposition_of_fig_2_and_eq_18(setting):
    nom, spec, sel = setting
    prob = realization_problem(spec.z, nom.num[0, 0], nom.den, "sk")
    res = realize_chosen_points(prob, sel.indices, spec.g_e, spec.frequency_hz)
    ge = spec.g_e[res.indices]
    # g_e = tau dg + dg_perp with dg_perp orthogonal to dg as plane vectors
    np.testing.assert_allclose(res.tau * res.delta_g + res.delta_g_perp, ge, rtol=1e-12)
    dot = (res.delta_g_perp * np.conj(res.delta_g)).real
    assert np.all(np.abs(dot) <= 1e-9 * np.abs(res.delta_g_perp) * np.abs(res.delta_g) + 1e-300)
    np.testing.assert_allclose(
        res.delta_p, res.mu[:, None] * res.delta_p1 + res.nu[:, None] * res.delta_p2, rtol=1e-12
    )
    np.testing.assert_allclose(res.perp_ratio, np.abs(res.delta_g_perp) / np.abs(ge))
    # Eq. 14: the change of g at the point due to Delta p_1
    zi = spec.z[res.indices]
    p1 = prob.p0 + res.delta_p1
    g1 = np.array(
        [
            np.polyval(p[6:], z) / np.polyval(np.r_[1.0, p[:6]], z)
            for p, z in zip(p1, zi, strict=True)
        ]
    )
    np.testing.assert_allclose(res.delta_g, g1 - spec.g0[res.indices], rtol=1e-6)


def test_low_rank_and_full_paths_give_the_same_models(setting):
    nom, spec, sel = setting
    prob = realization_problem(spec.z, nom.num[0, 0], nom.den, "sk")
    a = realize_chosen_points(prob, sel.indices, spec.g_e, spec.frequency_hz)
    b = realize_chosen_points(prob, sel.indices, spec.g_e, spec.frequency_hz, method="full")
    for blk in (slice(0, 6), slice(6, None)):
        err = np.linalg.norm(a.delta_p[:, blk] - b.delta_p[:, blk], axis=1)
        assert np.all(err <= 1e-9 * np.linalg.norm(b.delta_p[:, blk], axis=1))


def test_a_singular_point_is_skipped_and_reported_not_nan(setting):
    nom, spec, sel = setting
    prob = realization_problem(spec.z, nom.num[0, 0], nom.den, "sk")
    ge = spec.g_e.copy()
    i = int(sel.indices[2])
    ge[i] = 0.0  # no error there: both sensitivities vanish, Eq. 17 is singular
    res = realize_chosen_points(prob, sel.indices, ge, spec.frequency_hz)
    assert res.n_points == sel.n_points - 1
    assert [s["index"] for s in res.skipped] == [i]
    assert "singular" in res.skipped[0]["reason"]
    assert np.all(np.isfinite(res.delta_p))
