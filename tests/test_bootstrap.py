"""The bootstrap of the identification: seeded, spread over processes, honest about failures."""

import numpy as np
import pytest

import intervalsysid.identify.bootstrap as bs
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify.bootstrap import MIN_DRAWS, bootstrap_nominal, surrogate_residual
from intervalsysid.identify.nominal import identify_nominal


@pytest.fixture(scope="module")
def setting():
    rec = minimast.generate(seed=3)
    return rec.data, identify_nominal(rec.data, 6, num_degree=5)


def test_seeded_and_independent_of_the_processes(setting):
    data, nom = setting
    a = bootstrap_nominal(data, nom, draws=24, seed=7, jobs=1)
    b = bootstrap_nominal(data, nom, draws=24, seed=7, jobs=2)
    c = bootstrap_nominal(data, nom, draws=24, seed=8, jobs=1)
    np.testing.assert_array_equal(a.parameters, b.parameters)
    assert not np.array_equal(a.parameters, c.parameters)
    assert a.parameters.shape == (24, 12) and a.failed == [] and a.unstable == 0


def test_gram_okid_of_the_redraws_gives_the_qr_estimates(setting, monkeypatch):
    # The redraws' fast OKID must not move the draws: the same draws by the QR agree to
    # far below their spread.
    data, nom = setting
    fast = bootstrap_nominal(data, nom, draws=20, seed=2, jobs=1)
    monkeypatch.setattr(bs, "OKID_SOLVER", "qr")
    slow = bootstrap_nominal(data, nom, draws=20, seed=2, jobs=1)
    spread = fast.parameters.std(axis=0)
    assert np.all(np.abs(fast.parameters - slow.parameters) < 1e-5 * spread)
    np.testing.assert_allclose(fast.parameters, slow.parameters, rtol=1e-7)
    assert fast.to_dict()["okid_solver"] == "gram"


def test_noise_free_data_collapse_to_the_nominal(noise_free_minimast):
    nom = identify_nominal(noise_free_minimast.data, 6, num_degree=5)
    res = bootstrap_nominal(noise_free_minimast.data, nom, draws=20, jobs=1)
    p0 = nom.parameters()
    np.testing.assert_allclose(res.parameters, np.tile(p0, (20, 1)), rtol=1e-7, atol=1e-15)


def test_the_surrogates_keep_what_the_residual_looks_like():
    rng = np.random.default_rng(0)
    e = np.convolve(rng.standard_normal(513), [1.0, 0.8, 0.3], mode="same")
    s = surrogate_residual(e, np.random.default_rng(1), "phase")
    np.testing.assert_allclose(np.abs(np.fft.rfft(s)), np.abs(np.fft.rfft(e)), rtol=1e-9)
    assert not np.allclose(s, e)
    b = surrogate_residual(e, np.random.default_rng(2), "block", block_length=50)
    assert b.size == e.size
    # every block of the redraw is a stretch of the residual
    for start in range(0, 500, 50):
        seg = b[start : start + 50]
        hits = [i for i in range(e.size - seg.size + 1) if np.array_equal(e[i : i + seg.size], seg)]
        assert hits
    with pytest.raises(InputError, match="unknown resampling"):
        surrogate_residual(e, rng, "shuffle")


def test_initial_state_is_estimated_for_a_record_that_does_not_start_at_rest():
    rec = minimast.generate(seed=0, warm_up=3000)
    nom = identify_nominal(rec.data, 6, num_degree=5)
    from intervalsysid.simulate import simulate

    zero_state = rec.data.y[:, 0] - simulate(nom.A, nom.B, nom.C, nom.D, rec.data.u)[:, 0]
    fitted = rec.data.y[:, 0] - bs._response_with_initial_state(nom, rec.data)
    # the initial transient is most of the zero-state residual, and gone from the fitted one
    assert np.std(fitted) < 0.5 * np.std(zero_state)


def test_an_overflowing_unstable_model_is_refused_with_the_fix():
    # An unstable nominal model on a long record: its response overflows; no redraw can
    # be made around it, and the message says so instead of a linear-algebra traceback.
    import dataclasses

    rec = minimast.generate(seed=0, samples=60_000)
    nom = identify_nominal(rec.data, 6, num_degree=5)
    unstable = dataclasses.replace(nom, A=1.02 * nom.A)
    with pytest.raises(InputError, match="unstable .* overflows .*--bootstrap 0"):
        bootstrap_nominal(rec.data, unstable, draws=MIN_DRAWS, jobs=1)


def test_too_few_redraws_and_unknown_resampling(setting):
    data, nom = setting
    with pytest.raises(InputError, match=f"at least {MIN_DRAWS}"):
        bootstrap_nominal(data, nom, draws=MIN_DRAWS - 1)
    with pytest.raises(InputError, match="unknown resampling"):
        bootstrap_nominal(data, nom, draws=MIN_DRAWS, resampling="shuffle")


def test_failed_and_unstable_redraws_are_counted_never_dropped(setting, monkeypatch):
    data, nom = setting
    real = bs._identify
    calls = {"n": 0}

    def flaky(st, y):
        calls["n"] += 1
        if calls["n"] % 10 == 0:
            return None, "order 6 is above what the data support"
        return real(st, y)

    monkeypatch.setattr(bs, "_identify", flaky)
    res = bootstrap_nominal(data, nom, draws=30, jobs=1)
    assert len(res.failed) == 3 and res.parameters.shape[0] == 27
    assert all("above what the data support" in f["reason"] for f in res.failed)
    assert res.to_dict()["failed"] == 3

    def failing(st, y):
        calls["n"] += 1
        return (None, "boom") if calls["n"] % 3 == 0 else real(st, y)

    monkeypatch.setattr(bs, "_identify", failing)
    with pytest.raises(InputError, match="bootstrap redraws failed to identify"):
        bootstrap_nominal(data, nom, draws=30, jobs=1)


def test_double_bootstrap_carries_a_second_level(setting):
    data, nom = setting
    res = bootstrap_nominal(data, nom, draws=20, jobs=2, inner=5, inner_for=4)
    assert len(res.inner) == 4 and all(r.shape == (5, 12) for r in res.inner)
    np.testing.assert_array_equal(res.inner_parameters_of, res.parameters[:4])


def test_multichannel_bootstrap():
    # Several channels: the stacked parameters of every redraw, the same estimator of B, D
    # as the nominal model, and draws independent of how they are spread.
    from intervalsysid.examples import modal

    d = modal.generate(seed=3, samples=2048).data
    nom = identify_nominal(d, 10)
    serial = bootstrap_nominal(d, nom, draws=20, jobs=1)
    assert serial.parameters.shape == (20, nom.parameters().size)
    assert not serial.failed
    again = bootstrap_nominal(d, nom, draws=20, jobs=2)
    assert np.array_equal(serial.parameters, again.parameters)
    # The spread is about the nominal model, not about something else.
    dev = serial.parameters - nom.parameters()
    assert np.all(np.abs(dev.mean(axis=0)) < 5 * dev.std(axis=0) + 1e-12)


def test_surrogate_of_channels_keeps_cross_spectra():
    rng = np.random.default_rng(0)
    common = rng.standard_normal(512)
    e = np.stack([common, 0.5 * common + 0.1 * rng.standard_normal(512)], axis=1)
    s = surrogate_residual(e, np.random.default_rng(1))
    E, S = np.fft.rfft(e, axis=0), np.fft.rfft(s, axis=0)
    assert np.allclose(np.abs(S), np.abs(E))
    assert np.allclose(S[:, 0] * np.conj(S[:, 1]), E[:, 0] * np.conj(E[:, 1]))


@pytest.mark.parametrize("method", ["phase", "gaussian"])
@pytest.mark.parametrize("channels", [1, 3])
def test_a_shared_transform_gives_the_same_surrogates(method, channels):
    rng = np.random.default_rng(4)
    e = rng.standard_normal((400, channels)) if channels > 1 else rng.standard_normal(400)
    spectrum = np.fft.rfft(e, axis=0)
    a = surrogate_residual(e, np.random.default_rng(9), method)
    b = surrogate_residual(e, np.random.default_rng(9), method, spectrum=spectrum)
    np.testing.assert_array_equal(a, b)


def test_a_redraw_is_the_record_with_its_output_and_an_overflow_fails_it(setting):
    data, _ = setting
    st = bs.DrawState(
        u=data.u,
        dt=data.dt,
        yhat=data.y[:, 0],
        y_e=data.y[:, 0],
        seed=0,
        method="phase",
        block_length=None,
        inner=0,
        inner_for=0,
        settings={},
        base=data,
    )
    y = data.y[:, 0] * 2.0
    redraw = bs._redraw_data(st, y)
    assert redraw.u is data.u and redraw.dt == data.dt
    np.testing.assert_array_equal(redraw.y[:, 0], y)
    np.testing.assert_array_equal(data.y[:, 0] * 2.0, y)  # the record itself is untouched
    y[5] = np.inf
    with pytest.raises(InputError, match="non-finite value .* sample 6"):
        bs._redraw_data(st, y)
