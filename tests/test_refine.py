"""The output-error refinement (``--refine oe``): what it minimises, and its redraws."""

import numpy as np
import pytest

from intervalsysid.data import IOData
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify.bootstrap import bootstrap_nominal, surrogate_residual
from intervalsysid.identify.nominal import identify_nominal, response_with_initial_state
from intervalsysid.identify.refine import (
    OutputErrorRefit,
    modal_basis,
    modal_coordinates,
    refine_output_error,
)


@pytest.fixture(scope="module")
def record():
    return minimast.generate(seed=11)


@pytest.fixture(scope="module")
def era_model(record):
    return identify_nominal(record.data, 6, num_degree=5)


def _sse(model, data):
    yhat = response_with_initial_state(model, data)
    return float(np.sum((data.y[:, 0] - np.ravel(yhat)) ** 2))


def test_the_refinement_never_raises_the_cost_it_minimises(record, era_model):
    res = refine_output_error(era_model, record.data)
    assert res.cost <= res.cost_initial
    # The cost at ERA's poles (with least-squares B, D, x0) is at most ERA's own model's.
    assert res.cost_initial <= _sse(era_model, record.data) * (1 + 1e-9)
    # And the refined model's simulated output error, recomputed independently, is its cost.
    assert _sse(res.model, record.data) == pytest.approx(res.cost, rel=1e-6)
    # A start that is already the minimum stays there.
    again = refine_output_error(res.model, record.data)
    assert again.cost <= res.cost * (1 + 1e-12)


def test_noise_free_data_give_the_actual_system_exactly():
    rec = minimast.generate(seed=0, process_noise_std=0, measurement_noise_std=0)
    model = identify_nominal(rec.data, 6, num_degree=5, refine="oe")
    actual = minimast.actual_system()
    np.testing.assert_allclose(model.den, actual.den, atol=1e-10)
    np.testing.assert_allclose(model.num[0, 0], actual.num, rtol=1e-8, atol=1e-18)
    assert model.refinement["method"] == "oe" and model.refinement["cost"] < 1e-30


def test_the_refinement_is_deterministic_and_keeps_the_modes(record, era_model):
    a = identify_nominal(record.data, 6, num_degree=5, refine="oe")
    b = identify_nominal(record.data, 6, num_degree=5, refine="oe")
    assert a.parameters().tobytes() == b.parameters().tobytes()
    assert a.refinement == b.refinement
    # ERA's three modes, each moved a little; the table follows the refined poles.
    assert len(a.modes) == len(era_model.modes) == 3
    for old, new in zip(era_model.modes, a.modes, strict=True):
        assert abs(new.frequency_hz - old.frequency_hz) < 0.01 * old.frequency_hz
        assert new.pole in a.poles or np.min(np.abs(a.poles - new.pole)) < 1e-12


def test_the_basis_derivatives_are_those_of_the_basis():
    rng = np.random.default_rng(0)
    u = rng.standard_normal(300)
    theta, kinds = np.array([0.9, 0.3, 0.5]), ["pair", "real"]
    basis = modal_basis(theta, kinds, u, feedthrough=True)
    for i, (idx, d) in enumerate(basis.dphi):
        h = 1e-7
        step = np.zeros_like(theta)
        step[i] = h
        up = modal_basis(theta + step, kinds, u, True).phi[:, idx]
        down = modal_basis(theta - step, kinds, u, True).phi[:, idx]
        np.testing.assert_allclose(d, (up - down) / (2 * h), rtol=1e-5, atol=1e-6)


def test_modal_coordinates_pair_the_poles():
    A = np.diag([0.3, -0.2])
    A = np.block([[np.array([[0.8, 0.4], [-0.4, 0.8]]), np.zeros((2, 2))], [np.zeros((2, 2)), A]])
    theta, kinds = modal_coordinates(A)
    assert kinds == ["pair", "real", "real"]
    np.testing.assert_allclose(theta, [0.8, 0.4, -0.2, 0.3])


def test_a_redraw_refit_agrees_with_a_full_refinement(record):
    """Two Gauss-Newton steps from the refined estimate against a refinement started at
    the redraw's own OKID/ERA model: within 1 % of the redraws' spread."""
    model = identify_nominal(record.data, 6, num_degree=5, refine="oe")
    theta, kinds = modal_coordinates(model.A)
    refit = OutputErrorRefit(theta, kinds, record.data.u[:, 0], False, model)
    yhat = np.ravel(response_with_initial_state(model, record.data))
    e = record.data.y[:, 0] - yhat
    fast, full = [], []
    for b in range(5):
        yb = yhat + surrogate_residual(e, np.random.default_rng([3, b]), "phase", None)
        fast.append(refit.model(yb)[0].parameters())
        data_b = IOData(u=record.data.u, y=yb[:, None], dt=record.data.dt)
        full.append(identify_nominal(data_b, 6, num_degree=5, refine="oe").parameters())
    fast, full = np.array(fast), np.array(full)
    spread = np.std(full - model.parameters(), axis=0)
    assert np.max(np.abs(fast - full) / spread) < 0.01


def test_the_bootstrap_redraws_with_the_refined_estimator(record):
    model = identify_nominal(record.data, 6, num_degree=5, refine="oe")
    draws = bootstrap_nominal(record.data, model, draws=20, seed=1, jobs=1, inner=3, inner_for=2)
    assert draws.parameters.shape == (20, 12) and not draws.failed
    # The redraws scatter about the refined estimate, not about ERA's.
    era = identify_nominal(record.data, 6, num_degree=5)
    mean = draws.parameters.mean(axis=0)
    sd = draws.parameters.std(axis=0)
    assert np.max(np.abs(mean - model.parameters())[:6] / sd[:6]) < 1.0
    assert np.max(np.abs(mean - era.parameters())[:6] / sd[:6]) > np.max(
        np.abs(mean - model.parameters())[:6] / sd[:6]
    )


def _one_mode_record(seed: int) -> IOData:
    """One lightly damped mode (|z| = 0.97) driven by white noise, 300 samples, white
    measurement noise twice the input's size."""
    from scipy.signal import lfilter

    rng = np.random.default_rng(seed)
    u = rng.standard_normal(300)
    y = lfilter(ONE_MODE_NUM, ONE_MODE_DEN, u) + 2.0 * rng.standard_normal(300)
    return IOData(u=u[:, None], y=y[:, None], dt=1.0)


ONE_MODE_DEN = np.array([1.0, -2 * 0.97 * np.cos(0.6), 0.97**2])
ONE_MODE_NUM = np.array([0.0, 1.0, 0.5])


def test_bootstrap_bias_estimates_match_a_monte_carlo_of_the_estimator():
    """The bootstrap's bias estimate (mean of the redraws about the estimate, averaged over
    records) against the estimator's bias over 100 independent records, on a case with
    white measurement noise where OKID/ERA's denominator is biased by about 1.6 standard
    deviations and the output-error estimate (maximum likelihood here) is not: equal
    within three standard errors of the difference, for both estimators."""
    from intervalsysid.transfer import params_from_tf

    truth = params_from_tf(ONE_MODE_NUM[1:], ONE_MODE_DEN)
    bias_to_sd = {}
    for refine in ("none", "oe"):
        est, boot = [], []
        for s in range(100):
            data = _one_mode_record(s)
            model = identify_nominal(data, 2, num_degree=1, refine=refine)
            est.append(model.parameters())
            if s < 15:
                d = bootstrap_nominal(data, model, draws=30, seed=s, jobs=1)
                boot.append(d.parameters.mean(axis=0) - model.parameters())
        est, boot = np.array(est), np.array(boot)
        mc_bias = est.mean(axis=0) - truth
        se = np.sqrt(est.var(axis=0, ddof=1) / len(est) + boot.var(axis=0, ddof=1) / len(boot))
        z = (boot.mean(axis=0) - mc_bias) / se
        assert np.max(np.abs(z)) < 3.0, (refine, np.round(z, 2))
        bias_to_sd[refine] = np.abs(mc_bias[:2]) / est.std(axis=0)[:2]
    assert np.min(bias_to_sd["none"]) > 1.0  # a bias to estimate ...
    assert np.max(bias_to_sd["oe"]) < 0.3  # ... that the refinement removes


def test_several_channels_are_refused_in_one_line():
    rng = np.random.default_rng(0)
    data = IOData(u=rng.standard_normal((400, 1)), y=rng.standard_normal((400, 2)), dt=1.0)
    with pytest.raises(InputError, match="one input and one output"):
        identify_nominal(data, 2, refine="oe")
    with pytest.raises(InputError, match="unknown refinement"):
        identify_nominal(data, 2, refine="pem")


def test_the_run_records_the_refinement(run_cli, tmp_path, record):
    import json

    from intervalsysid.data import write_csv

    data = tmp_path / "mm.csv"
    write_csv(data, record.data)
    out = tmp_path / "run"
    res = run_cli("identify", str(data), "--order", "6", "--refine", "oe", "--out", str(out))
    assert res.code == 0, res.err
    assert "Refined by output error" in res.out
    rec = json.loads((out / "result.json").read_text())
    ref = rec["nominal"]["refinement"]
    assert ref["method"] == "oe" and ref["cost"] <= ref["cost_initial"]
    assert rec["settings"]["refine"] == "oe"
