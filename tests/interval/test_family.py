"""The family format: validation, JSON round trips, members, vertices, closed loop, interop."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from intervalsysid.errors import InputError
from intervalsysid.interval import (
    AffineFamily,
    AffinePolynomial,
    Controller,
    closed_loop_polynomial,
    load_controller,
    load_family,
    minimast_standin,
    to_control,
)

from .helpers import PROPERTY

BASE = {
    "domain": "z",
    "dt": 0.02,
    "numerator": {
        "nominal": [0.0, 1.0, 0.5],
        "basis": [[0.0, 1.0, 0.0]],
        "lower": [-0.1],
        "upper": [0.2],
    },
    "denominator": {
        "nominal": [1.0, -1.2, 0.5],
        "basis": [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "lower": [-0.05, -0.02],
        "upper": [0.05, 0.03],
    },
    "name": "example",
}


def mutated(path: tuple, value: object) -> dict:
    data = copy.deepcopy(BASE)
    target = data
    for key in path[:-1]:
        target = target[key]
    if value is KeyError:
        del target[path[-1]]
    else:
        target[path[-1]] = value
    return data


def test_round_trip_dict_and_file(tmp_path):
    fam = AffineFamily.from_dict(BASE)
    again = AffineFamily.from_dict(json.loads(json.dumps(fam.to_dict())))
    for a, b in ((fam.numerator, again.numerator), (fam.denominator, again.denominator)):
        np.testing.assert_array_equal(a.nominal, b.nominal)
        np.testing.assert_array_equal(a.basis, b.basis)
        np.testing.assert_array_equal(a.lower, b.lower)
        np.testing.assert_array_equal(a.upper, b.upper)
    assert again.name == "example" and again.dt == 0.02
    path = tmp_path / "family.json"
    path.write_text(json.dumps(BASE))
    loaded = load_family(path)
    np.testing.assert_array_equal(loaded.denominator.basis, fam.denominator.basis)


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        (("domain",), "x", 'domain must be "z"'),
        (("dt",), KeyError, "dt is missing"),
        (("dt",), None, "dt is missing"),
        (("dt",), -0.1, "must be positive"),
        (("dt",), "0.1", "must be a number, got str"),
        (("numerator",), KeyError, "has no 'numerator'"),
        (("numerator",), 3, "must be an object"),
        (("numerator", "nominal"), KeyError, "has no 'nominal'"),
        (("numerator", "nominal"), [], "is empty"),
        (("numerator", "nominal"), [1.0, float("nan")], "is nan"),
        (("numerator", "nominal"), [1.0, float("inf")], "is inf"),
        (("numerator", "nominal"), [True, 1.0], "must be a number, got bool"),
        (("numerator", "nominal"), [10**400], "too large"),
        (("numerator", "nominal"), "1, 2", "must be a list of numbers"),
        (("denominator", "basis"), [[0.0, 1.0], [0.0, 0.0, 1.0]], "has 2 coefficients but"),
        (("denominator", "lower"), [-0.05], "lower has 1 entries but there are 2"),
        (("denominator", "upper"), [0.05, -0.03], "exceeds family.denominator.upper[1]"),
        (("denominator", "lower"), KeyError, "but not lower"),
        (("denominator", "basis"), "none", "must be a list of coefficient lists"),
        (("denominator", "nominal"), [0.0, -1.2, 0.5], "leading coefficient is zero for every"),
        (("name",), 5, "name must be a string"),
    ],
)
def test_validation_messages(path, value, message):
    with pytest.raises(InputError) as info:
        AffineFamily.from_dict(mutated(path, value))
    text = str(info.value)
    assert message in text
    assert "\n" not in text


def test_leading_coefficient_checks():
    data = mutated(("denominator", "basis"), [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    data["denominator"]["lower"] = [-2.0, 0.0]
    data["denominator"]["upper"] = [0.5, 0.0]
    with pytest.raises(InputError, match="contains 0, so the degree can drop"):
        AffineFamily.from_dict(data)
    data = mutated(("denominator",), {"nominal": [0.0, 0.0], "basis": [], "lower": [], "upper": []})
    with pytest.raises(InputError, match="zero for every member"):
        AffineFamily.from_dict(data)
    # A box that does not contain 0 may fix a nominal with a zero leading coefficient.
    data = mutated(
        ("denominator",),
        {"nominal": [0.0, 1.0], "basis": [[1.0, 0.0]], "lower": [1.0], "upper": [2.0]},
    )
    assert AffineFamily.from_dict(data).denominator.leading_range() == (1.0, 2.0)


def test_domain_rules():
    s_data = mutated(("domain",), "s")
    with pytest.raises(InputError, match="no sampling period"):
        AffineFamily.from_dict(s_data)
    s_data["dt"] = None
    assert AffineFamily.from_dict(s_data).dt is None
    improper = mutated(("numerator",), {"nominal": [1.0, 0.0, 0.0, 0.0]})
    with pytest.raises(InputError, match="must be proper"):
        AffineFamily.from_dict(improper)
    # Leading zeros do not count towards the numerator degree.
    ok = mutated(("numerator",), {"nominal": [0.0, 0.0, 1.0, 0.0]})
    AffineFamily.from_dict(ok)
    with pytest.raises(InputError, match="must be a JSON object"):
        AffineFamily.from_dict([1, 2])


def test_fixed_polynomials_and_bare_lists():
    fam = AffineFamily.from_dict(
        {"domain": "s", "numerator": [1.0], "denominator": {"nominal": [1.0, 2.0]}}
    )
    assert fam.n_params == (0, 0)
    num, den = fam.member([], [])
    assert num.tolist() == [1.0] and den.tolist() == [1.0, 2.0]


def test_load_errors(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_family(tmp_path / "missing.json")
    with pytest.raises(InputError, match="is a directory"):
        load_family(tmp_path)
    bad = tmp_path / "bad.json"
    bad.write_text('{"domain": "z",\n "dt": }')
    with pytest.raises(InputError, match=r"as JSON \(line 2, column 8"):
        load_family(bad)
    bad.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(InputError, match="cannot read"):
        load_family(bad)
    with pytest.raises(InputError, match="controller file"):
        load_controller(tmp_path / "c.json")


def test_members_vertices_samples():
    fam = AffineFamily.from_dict(BASE)
    a, b = fam.vertex_members()
    assert a.shape == (8, 1) and b.shape == (8, 2)
    assert len({(tuple(x), tuple(y)) for x, y in zip(a, b, strict=True)}) == 8
    num, den = fam.member(a, b)
    assert num.shape == (8, 3) and den.shape == (8, 3)
    np.testing.assert_allclose(den[:, 1] - BASE["denominator"]["nominal"][1], b[:, 0])
    sa, sb = fam.sample_members(100, seed=3)
    assert fam.numerator.contains(sa) and fam.denominator.contains(sb)
    sa2, _ = fam.sample_members(100, seed=3)
    np.testing.assert_array_equal(sa, sa2)
    with pytest.raises(InputError, match="vertex members"):
        minimast_standin().vertex_members(max_members=100)
    f = np.array([0.5, 3.0, 25.0])
    g = fam.frequency_response(a[2], b[2], f)
    z = np.exp(2j * np.pi * f * 0.02)
    np.testing.assert_allclose(g, np.polyval(num[2], z) / np.polyval(den[2], z), rtol=1e-13)


def test_points_snap_nyquist_to_real_axis():
    fam = AffineFamily.from_dict(BASE)
    z = fam.points([0.0, 25.0, 10.0])
    assert z[0] == 1.0 and z[1] == -1.0 and z[1].imag == 0.0
    assert abs(abs(z[2]) - 1.0) < 1e-15


def test_polynomial_helpers():
    p = AffinePolynomial(
        [2.0, -3.0, 1.0, 5.0], [[0.0, 1.0, 2.0, 0.0], [1.0, 0.0, 0.0, 1.0]], [-1.0, 0.0], [1.0, 0.5]
    )
    rng = np.random.default_rng(0)
    for a in p.sample_coordinates(5, rng):
        for order in (1, 2):
            np.testing.assert_allclose(
                p.derivative(order).coefficients(a), np.polyder(p.coefficients(a), order)
            )
    lo, hi = p.coefficient_bounds()
    members = p.coefficients(p.vertex_coordinates())
    np.testing.assert_allclose(lo, members.min(axis=0))
    np.testing.assert_allclose(hi, members.max(axis=0))
    assert not p.is_interval()
    assert AffinePolynomial([1.0, 2.0], [[0.0, 3.0]], [0.0], [1.0]).is_interval()
    np.testing.assert_array_equal(p.nearest_in_box(), [0.0, 0.0])
    np.testing.assert_array_equal(p.scaled(2.0).upper, [2.0, 1.0])
    assert p.derivative(9).nominal.tolist() == [0.0]
    with pytest.raises(InputError, match="expected"):
        p.coefficients([1.0, 2.0, 3.0])


def test_controller_validation_and_domain_checks():
    c = Controller.from_dict(
        {"domain": "z", "dt": 0.02, "numerator": [1.0, 0.5], "denominator": [1.0, -0.3]}
    )
    assert Controller.from_dict(c.to_dict()).to_dict() == c.to_dict()
    with pytest.raises(InputError, match="zero leading coefficient"):
        Controller.from_dict({"domain": "s", "numerator": [1.0], "denominator": [0.0, 1.0]})
    with pytest.raises(InputError, match="controller has no 'denominator'"):
        Controller.from_dict({"domain": "s", "numerator": [1.0]})
    with pytest.raises(InputError, match="controller.dt is missing"):
        Controller.from_dict({"domain": "z", "numerator": [1.0], "denominator": [1.0]})
    fam = AffineFamily.from_dict(BASE)
    fam.check_controller(c)
    with pytest.raises(InputError, match="differs from the family's dt"):
        fam.check_controller(Controller("z", 0.01, [1.0], [1.0]))
    with pytest.raises(InputError, match="controller is in domain 's'"):
        fam.check_controller(Controller("s", None, [1.0], [1.0]))
    with pytest.raises(InputError, match="differs"):
        closed_loop_polynomial(fam, Controller("z", 0.03, [1.0], [1.0]))


def test_closed_loop_polynomial_matches_direct_products():
    fam = AffineFamily.from_dict(BASE)
    ctrl = Controller("z", 0.02, [2.0, -1.0, 0.3], [1.0, 0.2])
    cl = closed_loop_polynomial(fam, ctrl)
    assert cl.n_params == 3
    a, b = fam.sample_members(20, seed=1)
    coords = np.hstack([a, b])
    for i in range(20):
        num, den = fam.member(a[i], b[i])
        direct = np.polyadd(np.polymul(den, ctrl.denominator), np.polymul(num, ctrl.numerator))
        direct = np.trim_zeros(direct, "f")
        got = cl.coefficients(coords[i])
        np.testing.assert_allclose(got[-direct.size :], direct, rtol=1e-13, atol=1e-15)
        assert np.all(got[: -direct.size] == 0)
    np.testing.assert_array_equal(
        cl.lower, np.concatenate([fam.numerator.lower, fam.denominator.lower])
    )


def test_to_control_members_match_family():
    control = pytest.importorskip("control")
    fam = AffineFamily.from_dict(BASE)
    tfs = to_control(fam)
    assert len(tfs) == 8 and all(tf.dt == 0.02 for tf in tfs)
    a, b = fam.vertex_members()
    f = 3.0
    z = np.exp(2j * np.pi * f * 0.02)
    for i in (0, 5):
        expected = fam.frequency_response(a[i], b[i], [f])[0]
        assert complex(tfs[i](z)) == pytest.approx(expected, rel=1e-12)
    sample = to_control(minimast_standin(), members="sample", n=3, seed=4)
    assert len(sample) == 3 and isinstance(sample[0], control.TransferFunction)
    s_fam = AffineFamily.from_dict(
        {"domain": "s", "numerator": [1.0], "denominator": {"nominal": [1.0, 1.0]}}
    )
    (tf,) = to_control(s_fam)
    assert tf.dt == 0 and complex(tf(1j)) == pytest.approx(1 / (1 + 1j))
    with pytest.raises(InputError, match="members must be"):
        to_control(fam, members="all")  # type: ignore[arg-type]


json_values = st.recursive(
    st.none()
    | st.booleans()
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.integers(-(10**400), 10**400)
    | st.text(max_size=5),
    lambda children: (
        st.lists(children, max_size=4)
        | st.dictionaries(
            st.sampled_from(
                [
                    "domain",
                    "dt",
                    "nominal",
                    "basis",
                    "lower",
                    "upper",
                    "numerator",
                    "denominator",
                    "name",
                    "x",
                ]
            ),
            children,
            max_size=5,
        )
    ),
    max_leaves=20,
)


@PROPERTY
@given(
    st.one_of(
        json_values,
        st.builds(
            lambda d, n, den: {"domain": d, "dt": 0.1, "numerator": n, "denominator": den},
            st.sampled_from(["z", "s", "q"]),
            json_values,
            json_values,
        ),
    )
)
def test_fuzzed_documents_only_raise_input_error(doc):
    for builder in (AffineFamily.from_dict, Controller.from_dict):
        try:
            builder(doc)
        except InputError as exc:
            assert "\n" not in str(exc)


def test_minimast_standin_is_a_valid_family_document():
    fam = minimast_standin()
    text = json.dumps(fam.to_dict(), allow_nan=False)
    again = AffineFamily.from_dict(json.loads(text))
    assert again.n_params == (6, 6) and math.isclose(again.dt or 0.0, 0.02)


def test_numbers_beyond_double_precision_are_refused():
    base = {"domain": "z", "dt": 0.1, "denominator": [1.0, -0.5]}
    with pytest.raises(InputError, match="subnormal"):
        AffineFamily.from_dict({**base, "numerator": [2.2e-313]})
    with pytest.raises(InputError, match="beyond 1e\\+100"):
        AffineFamily.from_dict({**base, "numerator": [1e101]})
    assert AffineFamily.from_dict({**base, "numerator": [1e-300, 0.0]}).numerator.degree == 1


def test_a_family_file_that_is_a_device_or_fifo_is_refused(tmp_path):
    import os

    os.mkfifo(tmp_path / "f.json")
    with pytest.raises(InputError, match="is a FIFO"):
        load_family(tmp_path / "f.json")
    with pytest.raises(InputError, match="is a character device"):
        load_controller("/dev/zero")
