"""MIMO interval families: the format, its validation, members, and 1 x 1 = SISO."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.family_io import load_families
from intervalsysid.interval import (
    AffineFamily,
    AffineMatrixPolynomial,
    AffinePolynomial,
    Controller,
    MIMOController,
    MIMOFamily,
    analyze_family,
    closed_loop_matrix,
    closed_loop_polynomial,
    frequency_envelope,
    load_controller,
    load_family,
    mimo_example,
    mimo_example_controller,
)
from intervalsysid.interval.mimo import MAX_CHANNELS, MAX_MATRIX_NUMBERS
from intervalsysid.interval.mimo_examples import MIMO_EXAMPLE, MIMO_EXAMPLE_CONTROLLER

DOCS = Path(__file__).resolve().parents[1] / "docs" / "examples"


def example() -> dict:
    return copy.deepcopy(MIMO_EXAMPLE)


# ---------------------------------------------------------------------------- format
def test_docs_example_files_are_the_library_examples():
    assert json.loads((DOCS / "mimo_family.json").read_text()) == MIMO_EXAMPLE
    assert json.loads((DOCS / "mimo_controller.json").read_text()) == MIMO_EXAMPLE_CONTROLLER
    fam = load_family(DOCS / "mimo_family.json")
    assert isinstance(fam, MIMOFamily)
    assert (fam.shape, fam.n_params, fam.bound) == ((3, 2), (4, 2), 0.01)
    ctrl = load_controller(DOCS / "mimo_controller.json")
    assert isinstance(ctrl, MIMOController) and ctrl.shape == (2, 3)


def test_round_trip_is_exact():
    data = example()
    fam = MIMOFamily.from_dict(data)
    assert fam.to_dict() == data  # the canonical layout comes back as written
    again = MIMOFamily.from_dict(json.loads(json.dumps(fam.to_dict())))
    for attr in ("nominal", "basis", "lower", "upper"):
        assert np.array_equal(getattr(again.numerator, attr), getattr(fam.numerator, attr))
        assert np.array_equal(getattr(again.denominator, attr), getattr(fam.denominator, attr))
    # a bound per channel, no name and no description
    data["bound"] = [[0.1, 0.2], [0.3, 0.4], [0.5, 0.6]]
    del data["name"], data["description"]
    fam = MIMOFamily.from_dict(data)
    assert fam.to_dict() == data
    assert fam.bound_matrix.tolist() == data["bound"]
    ctrl = MIMOController.from_dict(MIMO_EXAMPLE_CONTROLLER)
    assert ctrl.to_dict() == MIMO_EXAMPLE_CONTROLLER
    unnamed = {k: v for k, v in MIMO_EXAMPLE_CONTROLLER.items() if k not in ("inputs", "outputs")}
    assert MIMOController.from_dict(unnamed).to_dict() == unnamed


def test_siso_files_keep_their_format(tmp_path):
    siso = {
        "domain": "z",
        "dt": 0.1,
        "numerator": {
            "nominal": [0.0, 1.0],
            "basis": [[0.0, 1.0]],
            "lower": [-0.1],
            "upper": [0.1],
        },
        "denominator": [1.0, -0.5],
    }
    path = tmp_path / "f.json"
    path.write_text(json.dumps(siso))
    fam = load_family(path)
    assert isinstance(fam, AffineFamily)
    assert "inputs" not in fam.to_dict()
    cpath = tmp_path / "c.json"
    cpath.write_text(json.dumps({"domain": "z", "dt": 0.1, "numerator": [2.0], "denominator": [1]}))
    assert isinstance(load_controller(cpath), Controller)


def test_family_io_reads_mimo_files_and_results(tmp_path):
    fams = load_families(DOCS / "mimo_family.json")
    assert list(fams) == ["mimo_example"] and isinstance(fams["mimo_example"], MIMOFamily)
    siso = {"domain": "z", "dt": 0.1, "numerator": [1.0], "denominator": [1.0, -0.5]}
    path = tmp_path / "result.json"
    path.write_text(json.dumps({"families": {"m": MIMO_EXAMPLE, "s": siso}}))
    got = load_families(path)
    assert isinstance(got["m"], MIMOFamily) and isinstance(got["s"], AffineFamily)
    bad = example()
    bad["denominator"]["nominal"] = [2.0, -1.2, 0.45]
    path.write_text(json.dumps(bad))
    with pytest.raises(InputError, match="is not monic"):
        load_families(path)


def test_members_and_frequency_response():
    fam = mimo_example()
    a = fam.numerator.upper
    b = fam.denominator.lower
    num, den = fam.member(a, b)
    assert num.shape == (3, 2, 3) and den.shape == (3,)
    f = np.array([0.0, 1.0, 5.0])
    g = fam.frequency_response(a, b, f)
    assert g.shape == (3, 3, 2)
    z = np.exp(2j * np.pi * f * fam.dt)
    z[-1] = -1.0
    for i in range(3):
        for j in range(2):
            want = np.polyval(num[i, j], z) / np.polyval(den, z)
            assert np.allclose(g[:, i, j], want, rtol=1e-14)
            assert np.array_equal(
                g[:, i, j], fam.entry(i, j).frequency_response(a, b, f)
            )  # the entry's own evaluation, bit for bit
    va, vb = fam.vertex_members()
    assert va.shape == (64, 4) and vb.shape == (64, 2)
    sa, sb = fam.sample_members(50, seed=3)
    assert all(fam.numerator.contains(x) for x in sa)
    assert all(fam.denominator.contains(x) for x in sb)
    stack = fam.frequency_response(sa, sb, f)
    assert stack.shape == (50, 3, 3, 2)
    assert np.array_equal(fam.points(f), fam.entry(0, 0).points(f))
    assert fam.entry("y2", "u1").name == "mimo_example: y2 <- u1"
    assert repr(fam).startswith("<MIMOFamily: MIMO family 'mimo_example' in z")
    assert len(repr(fam)) < 200 and len(repr(mimo_example_controller())) < 100


def test_continuous_frequency_response_is_scaled_like_siso():
    data = example()
    data.update(domain="s", dt=None)
    data["denominator"] = {
        "nominal": [1.0, 110.0, 1000.0],
        "basis": [[0.0, 1.0, 0.0]],
        "lower": [-1.0],
        "upper": [1.0],
    }
    fam = MIMOFamily.from_dict(data)
    f = np.geomspace(0.1, 100.0, 7)
    a, b = fam.sample_members(4, seed=1)
    g = fam.frequency_response(a, b, f)
    for i in range(3):
        for j in range(2):
            assert np.array_equal(g[..., i, j], fam.entry(i, j).frequency_response(a, b, f))


# ---------------------------------------------------------------------------- 1 x 1 = SISO
def test_one_by_one_mimo_is_the_siso_family():
    rng = np.random.default_rng(7)
    num = AffinePolynomial(
        [0.0, 0.3, 0.1], rng.normal(size=(3, 3)) * [0, 1, 1], -rng.random(3), rng.random(3)
    )
    den = AffinePolynomial(
        [1.0, -1.1, 0.4], [[0.0, 1.0, 0.0], [0.0, 0.3, 1.0]], [-0.05, -0.02], [0.04, 0.03]
    )
    siso = AffineFamily("z", 0.05, num, den)
    mimo = MIMOFamily.from_dict(
        {
            "domain": "z",
            "dt": 0.05,
            "inputs": ["u"],
            "outputs": ["y"],
            "numerator": {
                "nominal": [[num.nominal.tolist()]],
                "basis": [[[row.tolist()]] for row in num.basis],
                "lower": num.lower.tolist(),
                "upper": num.upper.tolist(),
            },
            "denominator": den.to_dict(),
        }
    )
    entry = mimo.entry(0, 0)
    for attr in ("nominal", "basis", "lower", "upper"):
        assert np.array_equal(getattr(entry.numerator, attr), getattr(num, attr))
        assert np.array_equal(getattr(entry.denominator, attr), getattr(den, attr))
    f = np.linspace(0.0, 10.0, 301)
    e1, e2 = frequency_envelope(entry, f), frequency_envelope(siso, f)
    for attr in ("magnitude_lower", "magnitude_upper", "phase_lower_deg", "phase_upper_deg"):
        assert np.array_equal(getattr(e1, attr), getattr(e2, attr), equal_nan=True)
    a, b = siso.sample_members(5, seed=2)
    assert np.array_equal(
        mimo.frequency_response(a, b, f)[..., 0, 0], siso.frequency_response(a, b, f)
    )
    # the closed loop with a SISO controller: the SISO characteristic family
    ctrl = Controller("z", 0.05, [0.05, 0.02], [1.0, -0.3])
    phi = closed_loop_matrix(mimo, ctrl)
    cl = closed_loop_polynomial(siso, ctrl)
    assert np.allclose(phi.nominal[0, 0], cl.nominal, rtol=0, atol=1e-15)
    assert np.allclose(phi.basis[:, 0, 0], cl.basis, rtol=0, atol=1e-15)
    res = analyze_family(mimo, ctrl, f[:5])
    siso_res = analyze_family(siso, ctrl, f[:5])
    assert np.array_equal(res.envelopes[0][0].magnitude_upper, siso_res.envelope.magnitude_upper)
    sv = res.singular_values
    assert np.allclose(sv.upper, siso_res.envelope.magnitude_upper, rtol=1e-13)
    assert res.closed_loop.robustly_stable is siso_res.stability.robustly_stable is True


# ---------------------------------------------------------------------------- validation
def _set(path, value):
    def edit(d):
        target = d
        for key in path[:-1]:
            target = target[key]
        if value is _DELETE:
            del target[path[-1]]
        else:
            target[path[-1]] = value
        return d

    return edit


_DELETE = object()
ZEROS = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]

FAMILY_ERRORS = [
    ("not an object", lambda d: [1, 2], "must be a JSON object"),
    ("inputs without outputs", _set(["outputs"], _DELETE), "gives 'inputs' but not 'outputs'"),
    ("outputs without inputs", _set(["inputs"], _DELETE), "gives 'outputs' but not 'inputs'"),
    ("inputs a string", _set(["inputs"], "u1"), "family.inputs must be a list of channel names"),
    ("inputs empty", _set(["inputs"], []), "family.inputs is empty"),
    ("input not a string", _set(["inputs"], ["u1", 3]), r"family.inputs\[1\] must be a non-empty"),
    ("input blank", _set(["outputs"], ["y1", " ", "y3"]), r"family.outputs\[1\] must be a non"),
    ("duplicate input", _set(["inputs"], ["u", "u"]), "names 'u' twice"),
    (
        "too many outputs",
        _set(["outputs"], [f"y{i}" for i in range(MAX_CHANNELS + 1)]),
        f"above the limit of {MAX_CHANNELS} channels",
    ),
    ("name too long", _set(["inputs"], ["u" * 201, "v"]), "above the limit of 200"),
    (
        "fewer output names",
        _set(["outputs"], ["y1", "y2"]),
        "nominal has 3 rows but there are 2 outputs",
    ),
    ("fewer input names", _set(["inputs"], ["u1"]), r"nominal\[0\] has 2 entries but there are 1"),
    ("no numerator", _set(["numerator"], _DELETE), "family has no 'numerator'"),
    ("no denominator", _set(["denominator"], _DELETE), "family has no 'denominator'"),
    ("no nominal", _set(["numerator", "nominal"], _DELETE), "numerator has no 'nominal'"),
    ("nominal a number", _set(["numerator", "nominal"], 3.0), "must be a list of 3 rows"),
    ("row not a list", _set(["numerator", "nominal", 1], 2.0), r"nominal\[1\] must be a list"),
    ("entry too deep", _set(["numerator", "nominal", 0, 0], [[0.0]]), "nested too deeply"),
    (
        "entry lengths differ",
        _set(["numerator", "nominal", 2, 1], [0.0, 0.2]),
        r"nominal\[2\]\[1\] has 2 coefficients but family.numerator.nominal\[0\]\[0\] has 3",
    ),
    ("entry empty", _set(["numerator", "nominal", 0, 1], []), "is empty"),
    (
        "string coefficient",
        _set(["numerator", "nominal", 0, 0], [0.0, "1", 0.0]),
        r"nominal\[0\]\[0\]\[1\] must be a number, got str",
    ),
    (
        "boolean coefficient",
        _set(["numerator", "nominal", 0, 0], [0.0, True, 0.0]),
        "must be a number, got bool",
    ),
    (
        "nan coefficient",
        _set(["numerator", "nominal", 0, 0], [0.0, float("nan"), 0.0]),
        "every coefficient and bound must be finite",
    ),
    ("huge coefficient", _set(["numerator", "nominal", 0, 0], [0.0, 1e300, 0.0]), "beyond 1e"),
    (
        "degree above the limit",
        _set(["numerator", "nominal", 0, 0], [0.0] * 102),
        "above the limit of 101",
    ),
    (
        "basis not a list",
        _set(["numerator", "basis"], 1.0),
        "must be a list of coefficient matrices",
    ),
    (
        "basis element wrong rows",
        _set(["numerator", "basis", 0], [ZEROS, ZEROS]),
        r"basis\[0\] has 2 rows but there are 3 outputs",
    ),
    (
        "basis element wrong length",
        _set(["numerator", "basis", 1], [[[0.0], [0.0]]] * 3),
        r"basis\[1\] has 1 coefficients per entry but the nominal has 3",
    ),
    (
        "basis without bounds",
        _set(["numerator", "lower"], _DELETE),
        "gives basis, upper but not lower",
    ),
    (
        "lower too short",
        _set(["numerator", "lower"], [-0.05]),
        "lower has 1 entries but there are 4",
    ),
    (
        "lower above upper",
        _set(["numerator", "lower"], [-0.05, 0.1, -0.02, -0.1]),
        r"lower\[1\] = 0.1 exceeds",
    ),
    (
        "too many basis elements",
        _set(["numerator", "basis"], [ZEROS] * 5001),
        "above the limit of 5000",
    ),
    ("too many numbers", lambda d: _many_numbers(d), f"above the limit of {MAX_MATRIX_NUMBERS}"),
    (
        "denominator lead can vanish",
        _set(
            ["denominator"],
            {
                "nominal": [1.0, -1.2, 0.45],
                "basis": [[1.0, 0.0, 0.0]],
                "lower": [-1.5],
                "upper": [0.5],
            },
        ),
        "contains 0, so the degree can drop",
    ),
    ("denominator lead zero", _set(["denominator"], [0.0, 1.0, 0.45]), "zero for every member"),
    (
        "improper entry",
        lambda d: _improper(d),
        r"entry \[y2, u1\] \(output 1, input 0\) reaches degree 2 but the denominator has degree 1",
    ),
    ("negative bound", _set(["bound"], -1.0), "family.bound = -1 is negative"),
    ("bound wrong shape", _set(["bound"], [[0.1, 0.2]]), "one number or 3 rows of 2 numbers"),
    ("negative bound entry", _set(["bound"], [[0.1, 0.2], [0.1, -0.2], [0, 0]]), "negative entry"),
    ("bound a string", _set(["bound"], "small"), "family.bound must be a number"),
    ("name not a string", _set(["name"], 3), "family.name must be a string"),
    ("z without dt", _set(["dt"], _DELETE), "family.dt is missing"),
    ("s with dt", _set(["domain"], "s"), 'the domain is "s"'),
    ("bad domain", _set(["domain"], "w"), 'family.domain must be "z"'),
]


def _improper(d):
    d["numerator"]["nominal"][1][0] = [1.0, 0.0, 0.3]
    d["denominator"] = [1.0, -0.5]
    return d


def _many_numbers(d):
    d["inputs"] = [f"u{i}" for i in range(16)]
    d["outputs"] = [f"y{i}" for i in range(16)]
    row = [[0.0] * 101 for _ in range(16)]
    d["numerator"] = {
        "nominal": [row] * 16,
        "basis": [[row] * 16] * 40,
        "lower": [0.0] * 40,
        "upper": [0.0] * 40,
    }
    return d


@pytest.mark.parametrize(
    ("what", "edit", "message"), FAMILY_ERRORS, ids=[row[0] for row in FAMILY_ERRORS]
)
def test_family_validation(what, edit, message):
    data = edit(example())
    with pytest.raises(InputError, match=message) as info:
        MIMOFamily.from_dict(data)
    assert "\n" not in str(info.value)


def test_constructor_validation():
    num = AffineMatrixPolynomial([[[0.0, 1.0]]])
    den = AffinePolynomial([1.0, 0.5])
    with pytest.raises(InputError, match="the numerator is 1 x 1 but the family has 2 outputs"):
        MIMOFamily("z", 1.0, ["u"], ["y1", "y2"], num, den)
    with pytest.raises(InputError, match="shape"):
        AffineMatrixPolynomial([[0.0, 1.0]])
    with pytest.raises(InputError, match="every basis element must have the nominal's shape"):
        AffineMatrixPolynomial([[[0.0, 1.0]]], np.zeros((1, 1, 1, 3)), [0.0], [1.0])
    with pytest.raises(InputError, match="one bound pair per basis element"):
        AffineMatrixPolynomial([[[0.0, 1.0]]], np.zeros((1, 1, 1, 2)), [0.0, 1.0], [1.0])
    with pytest.raises(InputError, match="fix its nesting"):
        AffineMatrixPolynomial([[[0.0, 1.0], [1.0]]])
    with pytest.raises(InputError, match="fix its nesting"):
        MIMOController("z", 1.0, [[[1.0], [0.0, 1.0]]], [1.0])
    with pytest.raises(InputError, match="family.inputs must be a list of channel names"):
        MIMOFamily("z", 1.0, "u", ["y"], num, den)
    with pytest.raises(InputError, match="the numerator must be an AffineMatrixPolynomial"):
        MIMOFamily("z", 1.0, ["u"], ["y"], {"nominal": [[[1.0]]]}, den)
    fam = mimo_example()
    with pytest.raises(InputError, match="no output named 'y9'"):
        fam.entry("y9", 0)
    with pytest.raises(InputError, match="input index 2 is out of range"):
        fam.entry(0, 2)
    with pytest.raises(InputError, match="one coordinate per basis element"):
        fam.numerator.coefficients([0.0, 0.0])


CONTROLLER_ERRORS = [
    ("not nested", {"numerator": [1.0]}, "must be \\[outputs\\]\\[inputs\\]\\[coefficients\\]"),
    ("rows differ", {"numerator": [[[1.0], [0.0]], [[1.0]]]}, r"numerator\[1\] has 1 entries"),
    ("lengths differ", {"numerator": [[[1.0], [0.0, 1.0]]]}, "every entry needs the same length"),
    ("zero leading denominator", {"denominator": [0.0, 1.0]}, "zero leading coefficient"),
    ("input names count", {"inputs": ["y1"]}, "controller.inputs names 1 channels but"),
    ("duplicate names", {"outputs": ["u", "u"]}, "names 'u' twice"),
    ("z without dt", {"dt": None}, "controller.dt is missing"),
    (
        "too small gain",
        {"numerator": [[[1e-120], [0.0], [0.0]], [[0.0], [0.0], [0.0]]]},
        "below 1e-100",
    ),
]


@pytest.mark.parametrize(
    ("what", "change", "message"), CONTROLLER_ERRORS, ids=[row[0] for row in CONTROLLER_ERRORS]
)
def test_controller_validation(what, change, message):
    data = {**copy.deepcopy(MIMO_EXAMPLE_CONTROLLER), **change}
    if what in ("not nested", "rows differ", "lengths differ", "too small gain"):
        data.pop("inputs")
        data.pop("outputs")
    with pytest.raises(InputError, match=message) as info:
        MIMOController.from_dict(data)
    assert "\n" not in str(info.value)


def test_controller_must_fit_the_family():
    fam = mimo_example()
    base = copy.deepcopy(MIMO_EXAMPLE_CONTROLLER)
    cases = [
        ({"domain": "s", "dt": None}, "the controller is in domain 's'"),
        ({"dt": 0.2}, "differs from the family's dt = 0.1 s"),
        ({"inputs": ["y1", "y3", "y2"]}, r"differ from the plant's outputs"),
        ({"outputs": ["u2", "u1"]}, r"differ from the plant's inputs"),
    ]
    for change, message in cases:
        ctrl = MIMOController.from_dict({**base, **change})
        with pytest.raises(InputError, match=message):
            analyze_family(fam, ctrl, [0.1])
    transposed = MIMOController("z", 0.1, np.zeros((3, 2, 2)), [1.0])
    with pytest.raises(InputError, match="the controller must be 2 x 3"):
        analyze_family(fam, transposed, [0.1])
    with pytest.raises(InputError, match="a SISO controller cannot close the loop around a 3 x 2"):
        analyze_family(fam, Controller("z", 0.1, [1.0], [1.0]), [0.1])
    siso = fam.entry(0, 0)
    with pytest.raises(InputError, match="a MIMO controller needs a MIMO family"):
        analyze_family(siso, mimo_example_controller(), [0.1])
