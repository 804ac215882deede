"""python-control in and out of the interval analysis: controllers, FRDs, omega, given axes."""

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure

from intervalsysid.errors import InputError
from intervalsysid.interval import (
    AffineFamily,
    Controller,
    MIMOController,
    analyze_family,
    channel_envelopes,
    family_root_clusters,
    family_stability,
    frequency_envelope,
    mimo_closed_loop_stability,
    mimo_example,
    mimo_example_controller,
    minimast_standin,
    plot_channel_envelopes,
    plot_envelope,
    plot_root_clusters,
    plot_singular_value_envelope,
    singular_value_envelope,
)
from intervalsysid.interval.interop import as_controller, controller_from_control

GRID = np.array([0.5, 0.8, 1.0, 4.4, 10.0])
NATIVE = Controller("z", 0.02, [100.0, -95.0], [1.0, -0.9])


@pytest.fixture(scope="module")
def family():
    return minimast_standin()


@pytest.fixture(scope="module")
def envelope(family):
    return frequency_envelope(family, GRID)


# ---------------------------------------------------------------------------- controllers in
def test_a_transfer_function_controller_gives_the_native_numbers(family):
    tf = control.tf(list(NATIVE.numerator), list(NATIVE.denominator), NATIVE.dt)
    got = controller_from_control(tf)
    assert isinstance(got, Controller) and (got.domain, got.dt) == ("z", 0.02)
    np.testing.assert_array_equal(got.numerator, NATIVE.numerator)
    np.testing.assert_array_equal(got.denominator, NATIVE.denominator)
    native, given = family_stability(family, NATIVE), family_stability(family, tf)
    assert given.closed_loop and given.robustly_stable == native.robustly_stable
    assert given.margin == native.margin
    np.testing.assert_array_equal(
        given.characteristic_family.nominal, native.characteristic_family.nominal
    )


def test_analyze_family_takes_a_state_space_controller(family):
    ss = control.ss(control.tf(list(NATIVE.numerator), list(NATIVE.denominator), 0.02))
    got = analyze_family(family, ss, frequency_hz=GRID[:2])
    assert isinstance(got.controller, Controller)
    np.testing.assert_allclose(got.controller.numerator, NATIVE.numerator, rtol=1e-12)
    np.testing.assert_allclose(got.controller.denominator, NATIVE.denominator, rtol=1e-12)
    assert got.stability.margin == pytest.approx(family_stability(family, NATIVE).margin, 1e-9)


def test_controller_timebase_from_dt():
    s = controller_from_control(control.tf([2.0], [1.0, 1.0]))  # dt = 0: continuous
    assert (s.domain, s.dt) == ("s", None)
    unspecified = control.tf([2.0], [1.0, 0.5], True)
    assert as_controller(unspecified, 0.02).dt == 0.02  # dt=True takes the family's
    with pytest.raises(InputError, match="unspecified sampling period"):
        controller_from_control(unspecified)


def test_controller_errors_are_one_line(family):
    cases = [
        (control.tf([1.0], [1.0, 1.0]), "in domain 's' but the family is in 'z'"),
        (control.tf([1.0], [1.0, 0.5], 0.01), "dt = 0.01 s differs"),
        (control.frd([1.0, 2.0], [1.0, 2.0]), "got FrequencyResponseData"),
        ("PID", "a controller must be"),
        (control.ss(np.eye(2) * 0.5, np.eye(2), np.eye(2), np.zeros((2, 2)), 0.02), "MIMO"),
    ]
    for controller, message in cases:
        with pytest.raises(InputError, match=message) as err:
            analyze_family(family, controller, frequency_hz=[1.0])
        assert "\n" not in str(err.value)


def test_a_mimo_transfer_function_controller_gives_the_native_numbers():
    fam, native = mimo_example(), mimo_example_controller()
    rows, cols = native.shape
    num = [[list(native.numerator[i, j]) for j in range(cols)] for i in range(rows)]
    den = [[list(native.denominator)] * cols for _ in range(rows)]
    got = controller_from_control(control.tf(num, den, native.dt))
    assert isinstance(got, MIMOController) and got.inputs is None  # default names dropped
    np.testing.assert_array_equal(got.numerator, native.numerator)
    np.testing.assert_array_equal(got.denominator, native.denominator)
    a = mimo_closed_loop_stability(fam, native)
    b = mimo_closed_loop_stability(fam, control.tf(num, den, native.dt))
    assert (a.verdict, a.certificate.max_gain) == (b.verdict, b.certificate.max_gain)


def test_mimo_controllers_share_one_denominator():
    # Two entries over different denominators: over their product, each made monic.
    tf = control.tf([[[1.0], [2.0]]], [[[2.0, -1.0], [1.0, -0.2]]], 0.1)
    got = controller_from_control(tf)
    np.testing.assert_allclose(got.denominator, np.convolve([1.0, -0.5], [1.0, -0.2]))
    np.testing.assert_allclose(got.numerator[0, 0], [0.0, 0.5, -0.1])
    np.testing.assert_allclose(got.numerator[0, 1], [0.0, 2.0, -1.0])
    # A state space: the characteristic polynomial; user-given names are kept.
    ss = control.ss(
        [[0.5, 0.0], [0.0, 0.2]], np.eye(2), [[1.0, 1.0]], [[0.0, 0.0]], 0.1, outputs=["u1"]
    )
    k = controller_from_control(ss)
    np.testing.assert_allclose(k.denominator, [1.0, -0.7, 0.1])
    np.testing.assert_allclose(k.numerator[0], [[0.0, 1.0, -0.2], [0.0, 1.0, -0.5]], atol=1e-15)
    assert k.outputs == ("u1",) and k.inputs is None


# ---------------------------------------------------------------------------- FRDs out
def test_envelope_curves_as_frds(envelope):
    center = envelope.to_frd()
    np.testing.assert_array_equal(center.omega, 2 * np.pi * GRID)
    np.testing.assert_array_equal(center.frdata[0, 0], envelope.center_response)
    assert center.dt == 0.02
    upper, lower = envelope.to_frd("upper"), envelope.to_frd("lower")
    np.testing.assert_array_equal(upper.frdata[0, 0].real, envelope.magnitude_upper)
    np.testing.assert_array_equal(lower.frdata[0, 0].real, envelope.magnitude_lower)
    assert not upper.frdata.imag.any() and not lower.frdata.imag.any()
    with pytest.raises(InputError, match="'center', 'upper' or 'lower'"):
        envelope.to_frd("nominal")


def test_a_continuous_envelope_is_a_continuous_frd():
    fam = AffineFamily.from_dict(
        {
            "domain": "s",
            "numerator": [1.0],
            "denominator": {"nominal": [1.0, 1.0], "basis": [[0, 1]], "lower": [-2], "upper": [1]},
        }
    )
    frd = frequency_envelope(fam, [0.0, 1.0]).to_frd("upper")
    assert frd.dt == 0 and np.isinf(frd.frdata[0, 0, 0])  # a pole on the axis at 0 Hz


# ---------------------------------------------------------------------------- omega
def test_omega_gives_the_grid_in_rad_per_s(family, envelope):
    by_omega = frequency_envelope(family, omega=2 * np.pi * GRID)
    np.testing.assert_allclose(by_omega.frequency_hz, GRID, rtol=1e-15)
    np.testing.assert_allclose(by_omega.magnitude_upper, envelope.magnitude_upper, rtol=1e-12)
    np.testing.assert_allclose(envelope.omega, 2 * np.pi * GRID, rtol=0)
    sv = singular_value_envelope(mimo_example(), omega=[2 * np.pi])
    np.testing.assert_allclose(sv.frequency_hz, [1.0], rtol=1e-15)
    with pytest.raises(InputError, match="got both frequency_hz and omega"):
        analyze_family(family, frequency_hz=[1.0], omega=[6.0])
    with pytest.raises(InputError, match="needs a frequency grid"):
        frequency_envelope(family)


def test_omega_wherever_frequencies_in_hz_are_taken(family):
    # Members, boundary points, the MIMO family and its check of a response, the bound.
    from intervalsysid.families.bound import NonparametricBound
    from intervalsysid.interval.mimo_analysis import response_inside

    w = 2 * np.pi * GRID
    a, b = family.center()
    np.testing.assert_array_equal(family.points(omega=w), family.points(GRID))
    np.testing.assert_array_equal(
        family.frequency_response(a, b, omega=w), family.frequency_response(a, b, GRID)
    )
    mimo = mimo_example()  # dt = 0.1 s: up to 5 Hz
    am, bm = mimo.center()
    fm = np.array([0.1, 1.0, 4.5])
    g = mimo.frequency_response(am, bm, fm)
    np.testing.assert_array_equal(mimo.frequency_response(am, bm, omega=2 * np.pi * fm), g)
    inside, lower, _ = response_inside(mimo, None, g, omega=2 * np.pi * fm)
    assert inside.all() and np.array_equal(lower, response_inside(mimo, fm, g)[1])
    # A weight W(z) = 1e-7 / (z - 0.5): a magnitude that changes with frequency.
    bound = NonparametricBound(
        kind="weight",
        value=None,
        num=np.array([1e-7]),
        den=np.array([1.0, -0.5]),
        num_s=None,
        den_s=None,
        dt=family.dt,
        rule="test",
        coverage_target=1.0,
        must_cover_hz=GRID,
    )
    assert np.ptp(bound.magnitude(GRID)) > 0
    np.testing.assert_array_equal(bound.magnitude(omega=w), bound.magnitude(GRID))
    with pytest.raises(InputError, match="points got both frequency_hz and omega"):
        family.points(GRID, w)
    with pytest.raises(InputError, match="needs frequencies: give frequency_hz"):
        family.frequency_response(a, b)


# ---------------------------------------------------------------------------- given axes
def test_plot_envelope_overlays_a_bode_plot(family, envelope):
    num, den = family.member(*family.center())
    centre = control.tf(list(num), list(den), family.dt)
    try:
        cplt = control.bode_plot(centre, 2 * np.pi * GRID)
        axes = cplt.axes[:, 0]
        artists = plot_envelope(envelope, axes=axes, frequency_unit="rad/s")
        assert all(a.axes in set(axes) for a in artists)
        band = next(a for a in artists if a.get_label() == "interval family")
        assert band.axes is axes[0]
        np.testing.assert_allclose(artists[1].get_xdata(), 2 * np.pi * GRID)
        # The phase band starts where python-control starts the phase: on the centre's curve.
        bode_phase = axes[1].get_lines()[0].get_ydata()
        lower, upper = (a.get_ydata() for a in axes[1].get_lines()[1:] if a in artists)
        defined = np.isfinite(lower)
        assert defined.sum() >= 4
        assert np.all(lower[defined] <= bode_phase[defined] + 1e-9)
        assert np.all(bode_phase[defined] <= upper[defined] + 1e-9)
    finally:
        plt.close("all")


def test_plots_draw_into_given_axes(envelope):
    fam = mimo_example()
    envs = channel_envelopes(fam, [0.1, 1.0])
    grid = Figure().subplots(3, 2)
    drawn = plot_channel_envelopes(envs, fam.outputs, fam.inputs, axes=grid)
    assert isinstance(drawn, list) and {a.axes for a in drawn} == set(grid.ravel())
    ax = Figure().subplots()
    lines = plot_singular_value_envelope(
        singular_value_envelope(fam, [0.1, 1.0]), ax=ax, frequency_unit="rad/s"
    )
    np.testing.assert_allclose(lines[0].get_xdata(), 2 * np.pi * np.array([0.1, 1.0]))
    rc = family_root_clusters(minimast_standin())
    panels = Figure().subplots(1, 3)
    artists = plot_root_clusters(rc, axes=panels)
    assert {a.axes for a in artists} == set(panels)
    assert [a.get_label() for a in artists].count("root cluster (outer approximation)") == 1
    with pytest.raises(InputError, match="draws 3 panel"):
        plot_root_clusters(rc, axes=panels[:1])
    with pytest.raises(InputError, match="frequency_unit"):
        plot_envelope(envelope, frequency_unit="rpm")
    assert isinstance(plot_envelope(envelope, phase=False), Figure)  # no axes: a figure


# ---------------------------------------------------------------------------- notebooks
def test_results_show_short_reprs_and_escaped_tables(family):
    named = AffineFamily(
        family.domain, family.dt, family.numerator, family.denominator, "<b>mast & co</b>"
    )
    res = analyze_family(named, NATIVE, frequency_hz=GRID[:2])
    shown = [named, res, res.envelope, res.root_clusters, res.stability, NATIVE]
    for obj in shown:
        text = repr(obj)
        assert text.startswith("<") and "\n" not in text and "array(" not in text
        assert len(text) < 200
        html = obj._repr_html_()
        assert html.startswith("<table") and "<b>mast" not in html
        assert obj.summary() if hasattr(obj, "summary") else True
    assert "&lt;b&gt;mast &amp; co&lt;/b&gt;" in named._repr_html_()
    assert "&lt;b&gt;mast" in res._repr_html_() and "&lt;b&gt;mast" in res.envelope._repr_html_()
    assert res.stability.summary().splitlines()[1] == "verdict: robustly stable"
    mimo = mimo_example()
    for obj in (mimo, mimo_example_controller()):
        assert obj._repr_html_().startswith("<table") and "\n" not in repr(obj)
