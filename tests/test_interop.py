"""python-control on the identification side: data in, nominal models in, spectra out."""

import control
import numpy as np
import pytest

from intervalsysid.data import IOData, load_data
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.identify.nominal import NominalModel, identify_nominal
from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify

UNC = UncertaintySettings(bound=5e-8, bootstrap=0)


@pytest.fixture(scope="module")
def data():
    return minimast.generate(seed=0).data


@pytest.fixture(scope="module")
def native(data):
    return quantify(data, IdentifySettings(6, num_degree=5), UNC, analyze=False)


# ---------------------------------------------------------------------------- data in
def test_a_forced_response_is_a_record():
    t = np.arange(300) * 0.05
    u = np.random.default_rng(1).standard_normal((2, 300))
    sys = control.ss(
        [[0.9, 0.1], [0.0, 0.7]], np.eye(2), [[1.0, 0.0]], [[0.0, 0.0]], 0.05,
        inputs=["force", "torque"], outputs=["tip"],
    )  # fmt: skip
    resp = control.forced_response(sys, t, u)
    rec = IOData.from_control(resp)
    np.testing.assert_array_equal(rec.u, u.T)
    np.testing.assert_array_equal(rec.y[:, 0], resp.y[0])
    assert rec.dt == pytest.approx(0.05, rel=1e-15)
    assert (rec.input_names, rec.output_names) == (("force", "torque"), ("tip",))
    picked = load_data(resp, inputs="torque", dt=0.05)
    np.testing.assert_array_equal(picked.u[:, 0], u[1])
    assert picked.input_names == ("torque",) and picked.source.startswith("python-control")


def test_time_response_errors_are_one_line():
    t = np.arange(50) * 0.1
    u = np.random.default_rng(2).standard_normal(50)
    resp = control.forced_response(control.tf([1.0], [1.0, -0.5], 0.1), t, u)
    jitter = t.copy()
    jitter[10] += 0.01
    cases = [
        (lambda: IOData(u=resp, y=resp, dt=0.1), "IOData.from_control"),
        (lambda: IOData.from_control(resp, dt=0.2), "disagrees with the response's time step"),
        (lambda: IOData.from_control(resp, outputs="tip"), "no output named 'tip'"),
        (lambda: IOData.from_control(u), "expected a control.TimeResponseData"),
        (
            lambda: IOData.from_control(control.TimeResponseData(jitter, u, inputs=u)),
            "not uniform",
        ),
        (
            lambda: IOData.from_control(control.TimeResponseData(t, u, issiso=True)),
            "records no inputs",
        ),
        (lambda: load_data(resp, time="t"), "drop time="),
    ]
    for call, message in cases:
        with pytest.raises(InputError, match=message) as err:
            call()
        assert "\n" not in str(err.value)


def test_a_multi_trace_response_needs_a_trace():
    t = np.arange(40) * 0.1
    u = np.random.default_rng(3).standard_normal((1, 2, 40))  # two experiments
    resp = control.TimeResponseData(t, 2 * u, inputs=u, multi_trace=True)
    with pytest.raises(InputError, match="2 traces: choose one with trace=K"):
        IOData.from_control(resp)
    with pytest.raises(InputError, match="trace 2 is out of range"):
        IOData.from_control(resp, trace=2)
    np.testing.assert_array_equal(IOData.from_control(resp, trace=1).u[:, 0], u[0, 1])
    steps = control.step_response(control.tf([1.0], [1.0, -0.5], 0.1), t)  # one trace
    with pytest.raises(InputError, match="is constant"):
        IOData.from_control(steps)


# ---------------------------------------------------------------------------- nominal in
def test_quantify_around_a_state_space_gives_the_native_numbers(data, native):
    given = quantify(data, unc=UNC, nominal=native.nominal.to_statespace(), analyze=False)
    assert given.nominal.origin == "python-control" and given.nominal.okid is None
    from intervalsysid.record import nominal_record

    assert nominal_record(given.nominal)["origin"] == "python-control"  # and in result.json
    np.testing.assert_array_equal(given.nominal.parameters(), native.nominal.parameters())
    np.testing.assert_array_equal(given.spectrum.g_e, native.spectrum.g_e)
    np.testing.assert_array_equal(given.selection.indices, native.selection.indices)
    np.testing.assert_array_equal(given.realizations.delta_p, native.realizations.delta_p)
    assert sorted(given.families) == sorted(native.families)
    for name, fam in native.families.items():
        other = given.families[name]
        for a, b in ((fam.numerator, other.numerator), (fam.denominator, other.denominator)):
            for part in ("nominal", "basis", "lower", "upper"):
                np.testing.assert_array_equal(getattr(b, part), getattr(a, part))
    assert [m.frequency_hz for m in given.nominal.modes] == pytest.approx(
        [m.frequency_hz for m in native.nominal.modes], rel=1e-12
    )


def test_quantify_around_a_transfer_function(data, native):
    tf = native.nominal.to_transfer_function()
    model = NominalModel.from_control(tf, data)
    np.testing.assert_array_equal(model.parameters(), native.nominal.parameters())
    given = quantify(data, unc=UNC, nominal=tf, analyze=False)
    # Its own canonical state space simulates yhat: the same spectrum up to rounding.
    scale = np.max(np.abs(native.spectrum.g_e))
    np.testing.assert_allclose(given.spectrum.g_e, native.spectrum.g_e, rtol=0, atol=1e-8 * scale)
    np.testing.assert_array_equal(given.selection.indices, native.selection.indices)


def test_a_native_nominal_model_runs_the_bootstrap_and_a_given_one_does_not(data, native):
    model = identify_nominal(data, 6, num_degree=5)
    assert quantify(data, unc=UNC, nominal=model, analyze=False).nominal is model
    skipped = quantify(
        data,
        unc=UncertaintySettings(bound=5e-8, bootstrap=50),
        nominal=native.nominal.to_statespace(),
        analyze=False,
    )
    assert skipped.calibrated is None
    assert any(w.startswith("no calibrated families") for w in skipped.warnings)


def test_a_multichannel_run_around_a_state_space_gives_the_native_numbers():
    from intervalsysid.examples import modal
    from intervalsysid.multichannel import quantify_multichannel

    rec = modal.generate(seed=0, samples=2048).data
    model = identify_nominal(rec, 10)
    runs = [
        quantify_multichannel(
            rec, unc=UncertaintySettings(bootstrap=0), nominal=nominal, analyze=False
        )
        for nominal in (model, model.to_statespace())
    ]
    np.testing.assert_array_equal(runs[1].nominal.num, model.num)
    np.testing.assert_array_equal(runs[1].spectrum.g_e, runs[0].spectrum.g_e)
    for name, fam in runs[0].families.items():
        np.testing.assert_array_equal(runs[1].families[name].numerator.upper, fam.numerator.upper)
    frd = runs[1].spectrum.to_frd("g0")
    assert (frd.noutputs, frd.ninputs) == (6, 2) and frd.input_labels == list(rec.input_names)


def test_nominal_model_errors_are_one_line(data, native):
    ss = native.nominal.to_statespace()
    cases = [
        (lambda: NominalModel.from_control(control.tf([1.0], [1.0, 1.0]), data), "continuous"),
        (
            lambda: NominalModel.from_control(control.ss(ss.A, ss.B, ss.C, ss.D, 0.01), data),
            "dt = 0.01 s differs",
        ),
        (lambda: NominalModel.from_control(control.frd([1.0], [1.0]), data), "StateSpace"),
        (lambda: NominalModel.from_control(ss, data, num_degree=3), "numerator degree 3"),
        (
            lambda: NominalModel.from_control(
                control.ss(ss.A, ss.B, ss.C, [[1.0]], 0.02), data, num_degree=5
            ),
            "D is not zero",
        ),
        (
            lambda: NominalModel.from_control(
                control.ss(ss.A, np.hstack([ss.B, ss.B]), ss.C, [[0.0, 0.0]], 0.02), data
            ),
            "1 output\\(s\\) x 2 input\\(s\\)",
        ),
        (lambda: quantify(data, unc=UNC), "needs identification settings"),
        (lambda: quantify(data, IdentifySettings(4), UNC, nominal=ss), "order 4"),
    ]
    for call, message in cases:
        with pytest.raises(InputError, match=message) as err:
            call()
        assert "\n" not in str(err.value)


# ---------------------------------------------------------------------------- spectra out
def test_spectra_as_frds(native):
    spec = native.spectrum
    ghat = spec.to_frd()
    np.testing.assert_array_equal(ghat.frdata[0, 0], spec.g_hat[spec.valid])
    np.testing.assert_array_equal(ghat.omega, 2 * np.pi * spec.frequency_hz[spec.valid])
    assert ghat.dt == spec.dt
    g0 = spec.to_frd("g0", valid_only=False)
    np.testing.assert_array_equal(g0.frdata[0, 0], spec.g0)
    np.testing.assert_array_equal(spec.to_frd("g_e").frdata[0, 0], spec.g_e[spec.valid])
    with pytest.raises(InputError, match="'g_hat', 'g0' or 'g_e'"):
        spec.to_frd("ghat")
    np.testing.assert_array_equal(
        native.nominal.frequency_response(omega=g0.omega[:3])[:, 0, 0], spec.g0[:3]
    )


# ---------------------------------------------------------------------------- notebooks
def test_results_show_short_reprs_and_escaped_tables(native):
    d = native.data
    rec = IOData(u=d.u, y=d.y, dt=d.dt, input_names=("<i>f</i>",), output_names=("y&1",))
    for obj in (rec, native.nominal, native.identified, native, native.spectrum):
        text = repr(obj)
        assert text.startswith("<") and "\n" not in text and "array(" not in text
        assert obj._repr_html_().startswith("<table") and obj.summary()
    html = rec._repr_html_()
    assert "&lt;i&gt;f&lt;/i&gt;" in html and "y&amp;1" in html and "<i>" not in html
    rows = dict(native._display_rows())
    assert rows["discrete_structure2"] == "not analysed" and rows["origin"] == "OKID/ERA"
