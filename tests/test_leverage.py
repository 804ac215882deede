"""Putting back what a fit absorbed from its residual (identify.leverage, bootstrap correction)."""

import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify import leverage
from intervalsysid.identify.bootstrap import (
    _surrogate_channels,
    bootstrap_nominal,
    surrogate_residual,
)
from intervalsysid.identify.leverage import response_space, restore_absorbed
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.simulate import simulate


def _model(q, m, seed=0):
    rng = np.random.default_rng(seed)
    blocks = []
    for r, w in ((0.97, 0.3), (0.93, 1.1)):
        blocks.append(r * np.array([[np.cos(w), np.sin(w)], [-np.sin(w), np.cos(w)]]))
    A = np.block([[blocks[0], np.zeros((2, 2))], [np.zeros((2, 2)), blocks[1]]])
    T = rng.standard_normal((4, 4)) + 3 * np.eye(4)  # not in modal form
    A = T @ A @ np.linalg.inv(T)
    return A, rng.standard_normal((4, m)), rng.standard_normal((q, 4)), rng.standard_normal((q, m))


@pytest.mark.parametrize("q, m", [(1, 1), (2, 2)])
def test_the_space_holds_every_first_order_change_of_the_response(q, m):
    A, B, C, D = _model(q, m)
    rng = np.random.default_rng(1)
    u = rng.standard_normal((300, m))
    x0 = rng.standard_normal(4)
    y = simulate(A, B, C, D, u, x0=x0)
    full = response_space(A, B, C, D, u, y)
    fixed_poles = response_space(A, B, C, D, u, y, poles=False)
    eps = 1e-6

    def left(space, dy):
        v = dy.reshape(-1, order="F")
        return np.linalg.norm(v - space @ (space.T @ v)) / np.linalg.norm(v)

    moves = {
        "B": (A, B + eps * rng.standard_normal(B.shape), C, D, x0),
        "C": (A, B, C + eps * rng.standard_normal(C.shape), D, x0),
        "D": (A, B, C, D + eps * rng.standard_normal(D.shape), x0),
        "x0": (A, B, C, D, x0 + eps * rng.standard_normal(4)),
        "A": (A + eps * rng.standard_normal(A.shape), B, C, D, x0),
    }
    for name, (A2, B2, C2, D2, x2) in moves.items():
        dy = simulate(A2, B2, C2, D2, u, x0=x2) - y
        assert left(full, dy) < 1e-4, name
        if name != "A":
            assert left(fixed_poles, dy) < 1e-4, name
    # Without the poles' columns a change of A is not held: the columns are needed.
    dy = simulate(*moves["A"][:4], u, x0=x0) - y
    assert left(fixed_poles, dy) > 1e-2
    assert np.allclose(full.T @ full, np.eye(full.shape[1]), atol=1e-10)


def _decaying_sine(n=256, tau=40.0, k=8):
    t = np.arange(n)
    Q, _ = np.linalg.qr(
        np.exp(-t / tau)[:, None]
        * np.column_stack([np.cos(2 * np.pi * k * t / n), np.sin(2 * np.pi * k * t / n)])
    )
    return Q


def test_kept_shares_are_the_expectation_over_the_phase_surrogates():
    Q = _decaying_sine()
    e = np.random.default_rng(0).standard_normal(256)
    r = e - Q @ (Q.T @ e)
    _, kept = restore_absorbed(r, Q, iterations=1)
    # The share is clipped to [floor, 1]; compare where it is inside.
    E = np.fft.rfft(r)
    rng = np.random.default_rng(5)
    left = np.zeros(E.size)
    n_mc = 3000
    for _ in range(n_mc):
        z = surrogate_residual(r, rng, "phase", spectrum=E)
        left += np.abs(np.fft.rfft(z - Q @ (Q.T @ z))) ** 2
    mc = left / n_mc / np.abs(E) ** 2
    inside = (mc > leverage.KEPT_FLOOR + 0.05) & (mc < 0.95)
    assert inside.sum() >= 4
    assert np.max(np.abs(kept[inside] - mc[inside])) < 0.05


def test_kept_shares_of_several_outputs_follow_their_common_phase_surrogates():
    rng = np.random.default_rng(2)
    n = 256
    mode = _decaying_sine(n)
    # A mode seen by two outputs in proportion (1, -2), rows weighted per output.
    w = np.array([1.0, 0.25])
    Q, _ = np.linalg.qr(np.vstack([1.0 * mode * w[0], -2.0 * mode * w[1]]))
    e = np.column_stack([rng.standard_normal(n), 4.0 * rng.standard_normal(n)])
    _, kept = restore_absorbed(e, Q, weights=w, iterations=1)
    E = np.fft.rfft(e, axis=0)
    left = np.zeros(E.shape)
    n_mc = 3000
    for _ in range(n_mc):
        z = _surrogate_channels(e, rng, "phase", None, E)
        flat = (z * w).reshape(-1, order="F")
        flat -= Q @ (Q.T @ flat)
        left += np.abs(np.fft.rfft(flat.reshape(n, 2, order="F") / w, axis=0)) ** 2
    mc = left / n_mc / np.abs(E) ** 2
    inside = (mc > leverage.KEPT_FLOOR + 0.05) & (mc < 0.95)
    assert inside.sum() >= 4
    assert np.max(np.abs(kept[inside] - mc[inside])) < 0.05


def test_the_restored_residual_has_the_noise_power_a_fit_took():
    # White noise with a mode's free response fitted out: the residual is short of power
    # about the mode's bin; restored, it has the noise's power there on average.
    Q = _decaying_sine()
    raw, restored, true = (np.zeros(129) for _ in range(3))
    for s in range(200):
        e = np.random.default_rng(s).standard_normal(256)
        r = e - Q @ (Q.T @ e)
        fixed, _ = restore_absorbed(r, Q)
        raw += np.abs(np.fft.rfft(r)) ** 2
        restored += np.abs(np.fft.rfft(fixed)) ** 2
        true += np.abs(np.fft.rfft(e)) ** 2
    band = slice(6, 11)
    assert np.all(raw[band] / true[band] < 0.97) and raw[8] / true[8] < 0.75
    assert np.all(np.abs(restored[band] / true[band] - 1.0) < 0.25)
    far = slice(40, 120)
    np.testing.assert_allclose(restored[far], raw[far], rtol=1e-3)


@pytest.fixture(scope="module")
def record():
    rec = minimast.generate(seed=3)
    return rec.data, identify_nominal(rec.data, 6, num_degree=5)


def test_the_corrected_bootstrap_spreads_wider_where_the_fit_absorbed(record):
    data, nom = record
    plain = bootstrap_nominal(
        data, nom, draws=30, seed=4, jobs=1, correction="none", inner=3, inner_for=2
    )
    fixed = bootstrap_nominal(
        data, nom, draws=30, seed=4, jobs=1, correction="leverage", inner=3, inner_for=2
    )
    again = bootstrap_nominal(
        data, nom, draws=30, seed=4, jobs=1, correction="leverage", inner=3, inner_for=2
    )
    np.testing.assert_array_equal(fixed.parameters, again.parameters)
    assert plain.correction == "none" and plain.kept_power is None
    assert fixed.correction == "leverage" and 0.05 < fixed.kept_power < 0.6
    d = slice(0, nom.order)  # the denominator: the poles
    ratio = fixed.parameters[:, d].std(axis=0) / plain.parameters[:, d].std(axis=0)
    assert np.median(ratio) > 1.2

    # The second level is restored as well (by the nominal model's gain).
    def inner_spread(draws):
        return np.concatenate([x[:, d] - x[:, d].mean(axis=0) for x in draws.second_level()[0]])

    assert np.median(inner_spread(fixed).std(axis=0) / inner_spread(plain).std(axis=0)) > 1.2
    meta = fixed.to_dict()
    assert meta["correction"] == "leverage" and meta["kept_power"] == fixed.kept_power


def test_a_long_record_is_resampled_as_it_is(record, monkeypatch):
    data, nom = record
    monkeypatch.setattr(leverage, "MAX_SAMPLES", data.samples - 1)
    long = bootstrap_nominal(data, nom, draws=20, seed=4, jobs=1, correction="leverage")
    plain = bootstrap_nominal(data, nom, draws=20, seed=4, jobs=1, correction="none")
    assert long.correction == "none" and long.kept_power is None
    np.testing.assert_array_equal(long.parameters, plain.parameters)


def test_an_unknown_correction_is_refused(record):
    data, nom = record
    with pytest.raises(InputError, match="unknown residual correction 'oops': use one of"):
        bootstrap_nominal(data, nom, draws=20, correction="oops")


def test_an_unstable_mode_that_overflows_is_left_out_of_the_space():
    A = np.diag([1.5, 0.5])  # 1.5^t overflows over 2000 samples
    u = np.random.default_rng(0).standard_normal(2000)
    Q = response_space(A, np.ones((2, 1)), np.ones((1, 2)), np.zeros((1, 1)), u, u)
    assert np.all(np.isfinite(Q)) and 1 <= Q.shape[1] < 7
    fixed, kept = restore_absorbed(u, Q)
    assert np.all(np.isfinite(fixed)) and np.all((kept >= leverage.KEPT_FLOOR) & (kept <= 1))
