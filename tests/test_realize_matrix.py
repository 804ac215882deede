"""Per-point realisations of a q x r spectrum (realize/matrix.py) and the MIMO families."""

from __future__ import annotations

import numpy as np
import pytest

from intervalsysid.families.matrix import (
    matrix_bilinear_deltas,
    matrix_structure1_family,
    matrix_structure2_family,
)
from intervalsysid.realize.lsfit import realization_problem
from intervalsysid.realize.matrix import (
    matrix_parameters,
    matrix_realization_problem,
    realize_matrix_deltas,
    realize_matrix_deltas_full,
    realize_matrix_deltas_projected,
    realize_matrix_points,
)
from intervalsysid.realize.points import realize_chosen_points


def _random_model(rng: np.random.Generator, q: int, r: int, m: int = 4):
    poles = 0.9 * np.exp(1j * np.array([0.3, 1.1]))
    den = np.real(np.poly(np.concatenate([poles, poles.conj()])[:m]))
    num = rng.standard_normal((q, r, m)) * 0.1  # strictly proper: degree m - 1
    return num, den


@pytest.mark.parametrize("weighting", ["levy", "sk"])
@pytest.mark.parametrize("shape", [(1, 1), (2, 1), (2, 3)])
def test_low_rank_equals_fresh_solve(weighting: str, shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(1)
    q, r = shape
    num, den = _random_model(rng, q, r)
    z = np.exp(1j * np.linspace(0, np.pi, 50))
    prob = matrix_realization_problem(z, num, den, weighting)
    idx = np.array([3, 17, 40])
    dl = (rng.standard_normal((3, 2, q, r)) + 1j * rng.standard_normal((3, 2, q, r))) * 1e-2
    fast = realize_matrix_deltas(prob, idx, dl)
    full = realize_matrix_deltas_full(prob, idx, dl)
    projected = realize_matrix_deltas_projected(prob, idx, dl)
    assert np.allclose(fast, full, rtol=1e-8, atol=1e-12 * np.abs(full).max())
    assert np.allclose(projected, full, rtol=1e-8, atol=1e-12 * np.abs(full).max())


def test_nominal_spectrum_gives_no_change() -> None:
    # R(G(z, p0)) = p0: a zero spectral change realises the nominal model itself.
    rng = np.random.default_rng(2)
    num, den = _random_model(rng, 3, 2)
    z = np.exp(1j * np.linspace(0, np.pi, 40))
    prob = matrix_realization_problem(z, num, den, "sk")
    out = realize_matrix_deltas(prob, [5], np.zeros((1, 1, 3, 2), complex))
    assert np.abs(out).max() < 1e-12
    assert np.array_equal(prob.p0, matrix_parameters(num, den))


@pytest.mark.parametrize("shape", [(2, 1), (3, 2)])
def test_realised_models_fit_every_entry_at_their_point(shape: tuple[int, int]) -> None:
    rng = np.random.default_rng(3)
    q, r = shape
    num, den = _random_model(rng, q, r)
    z = np.exp(1j * np.linspace(0, np.pi, 80))
    prob = matrix_realization_problem(z, num, den, "sk")
    ge = np.zeros((80, q, r), complex)
    idx = np.array([10, 30, 55])
    ge[idx] = (rng.standard_normal((3, q, r)) + 1j * rng.standard_normal((3, q, r))) * 0.02
    res = realize_matrix_points(prob, idx, ge)
    assert not res["singular"].any()
    # Evaluate each realised model at its point, entry by entry (2 q r real equations).
    m, n1 = den.size - 1, num.shape[2]
    for k, i in enumerate(idx):
        p = prob.p0 + res["delta_p"][k]
        d = np.concatenate([[1.0], p[:m]])
        N = p[m:].reshape(q, r, n1)
        G = np.array([[np.polyval(N[a, b], z[i]) for b in range(r)] for a in range(q)])
        G /= np.polyval(d, z[i])
        target = prob.g0[i].reshape(q, r) + ge[i]
        assert np.abs(G - target).max() < 1e-9 * np.abs(target).max()
    full = realize_matrix_points(prob, idx, ge, method="full")
    assert np.allclose(full["delta_p"], res["delta_p"], rtol=1e-7, atol=1e-12)


def test_one_by_one_is_the_paper_construction() -> None:
    # A 1 x 1 spectrum through the matrix path gives the SISO Eq. 12-19 models.
    rng = np.random.default_rng(4)
    num, den = _random_model(rng, 1, 1)
    z = np.exp(1j * np.linspace(0, np.pi, 70))
    ge = np.zeros(70, complex)
    idx = np.array([8, 21, 50])
    ge[idx] = [0.01 + 0.02j, -0.015j, 0.004 - 0.001j]
    siso = realize_chosen_points(
        realization_problem(z, num[0, 0], den, "sk"), idx, ge, np.arange(70.0)
    )
    mimo = realize_matrix_points(
        matrix_realization_problem(z, num, den, "sk"), idx, ge[:, None, None]
    )
    scale = np.abs(siso.delta_p).max()
    assert np.abs(mimo["delta_p"] - siso.delta_p).max() < 1e-9 * scale
    assert np.allclose(mimo["tau"], siso.tau, rtol=1e-8)


def test_structures_hold_every_realised_model() -> None:
    rng = np.random.default_rng(5)
    q, r, m = 2, 2, 4
    num, den = _random_model(rng, q, r, m)
    dp = rng.standard_normal((7, m + num.size)) * 1e-3
    for build in (matrix_structure1_family, matrix_structure2_family):
        fam = build(dp, num, den, ["u1", "u2"], ["y1", "y2"], "z", 0.1)
        for row in dp:
            a_d = row[:m]
            a_n = row[m:]
            # Coordinates of the row in the family's bases (least squares: they are exact).
            bd = fam.denominator.basis[:, 1:]
            bn = fam.numerator.basis.reshape(fam.numerator.n_params, -1)
            cd = np.linalg.lstsq(bd.T, a_d, rcond=None)[0]
            cn = np.linalg.lstsq(bn.T, a_n, rcond=None)[0]
            assert np.allclose(bd.T @ cd, a_d, atol=1e-14)
            assert np.allclose(bn.T @ cn, a_n, atol=1e-14)
            assert fam.denominator.contains(cd, rtol=1e-9)
            assert fam.numerator.contains(cn, rtol=1e-9)


def test_structure2_keeps_only_directions_with_spread() -> None:
    rng = np.random.default_rng(6)
    num, den = _random_model(rng, 3, 2)
    dp = rng.standard_normal((4, 4 + num.size)) * 1e-3
    fam = matrix_structure2_family(dp, num, den, ["a", "b"], ["x", "y", "z"], "z", 0.1)
    assert fam.numerator.n_params == 4  # rank of Delta_n, not q r (M + 1) = 24
    assert fam.denominator.n_params == 4


def test_continuous_deltas_entry_by_entry() -> None:
    from intervalsysid.families.continuous import bilinear_deltas

    rng = np.random.default_rng(7)
    num, den = _random_model(rng, 2, 1)
    p0 = matrix_parameters(num, den)
    dp = rng.standard_normal((3, p0.size)) * 1e-4
    ps0, dps = matrix_bilinear_deltas(dp, p0, 4, 3, 2, 0.05)
    for e in range(2):
        pe0 = np.concatenate([p0[:4], p0[4 + 4 * e : 8 + 4 * e]])
        dpe = np.concatenate([dp[:, :4], dp[:, 4 + 4 * e : 8 + 4 * e]], axis=1)
        s0, ds = bilinear_deltas(dpe, pe0, 4, 3, 0.05)
        assert np.allclose(ps0[:4], s0[:4]) and np.allclose(dps[:, :4], ds[:, :4])
        assert np.allclose(ps0[4 + 5 * e : 9 + 5 * e], s0[4:])
        assert np.allclose(dps[:, 4 + 5 * e : 9 + 5 * e], ds[:, 4:])


def test_one_by_one_gives_the_single_channel_families() -> None:
    # The Mini-Mast run through the matrix path: the same structure 1 and 2 families.
    from intervalsysid.examples.demo import example_run

    res = example_run()
    nom = res.nominal
    problem = matrix_realization_problem(res.spectrum.z, nom.num, nom.den, "sk")
    pts = realize_matrix_points(problem, res.realizations.indices, res.spectrum.g_e[:, None, None])
    for name, build in (
        ("discrete_structure1", matrix_structure1_family),
        ("discrete_structure2", matrix_structure2_family),
    ):
        mimo = build(pts["delta_p"], nom.num, nom.den, ["u"], ["y"], "z", nom.dt).entry(0, 0)
        siso = res.families[name]
        for part in ("numerator", "denominator"):
            a, b = getattr(mimo, part), getattr(siso, part)
            assert np.allclose(a.nominal, b.nominal, rtol=0, atol=0)
            # Axes may differ in sign; the spanned box is the same.
            width_a = np.sort(np.abs(a.upper - a.lower) * np.linalg.norm(a.basis, axis=1))
            width_b = np.sort(np.abs(b.upper - b.lower) * np.linalg.norm(b.basis, axis=1))
            width_b = width_b[width_b > 0]
            assert np.allclose(width_a[-width_b.size :], width_b, rtol=1e-6)
