import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from intervalsysid.families.structures import (
    box_family,
    parameter_contains,
    parameter_coordinates,
    structure1_family,
    structure2_family,
    structure3_modes,
)


@pytest.fixture(scope="module")
def run(minimast_run):
    return minimast_run


def test_structure1_bounds_are_eq_21(run):
    dp = run.realizations.delta_p
    s1 = run.families["discrete_structure1"]
    np.testing.assert_array_equal(s1.denominator.lower, np.minimum(dp[:, :6].min(0), 0))
    np.testing.assert_array_equal(s1.denominator.upper, np.maximum(dp[:, :6].max(0), 0))
    np.testing.assert_array_equal(s1.numerator.lower, np.minimum(dp[:, 6:].min(0), 0))
    np.testing.assert_array_equal(s1.numerator.upper, np.maximum(dp[:, 6:].max(0), 0))
    # Eq. 22: every realised model is a member, and so is the nominal
    p0 = run.nominal.parameters()
    assert parameter_contains(s1, p0)
    assert all(parameter_contains(s1, p0 + row) for row in dp)


def test_structure2_bases_orthonormal_and_bounds_hold_every_coordinate(run):
    s2 = run.families["discrete_structure2"]
    Ud = s2.denominator.basis[:, 1:]
    np.testing.assert_allclose(Ud @ Ud.T, np.eye(6), atol=1e-12)
    np.testing.assert_allclose(s2.numerator.basis @ s2.numerator.basis.T, np.eye(6), atol=1e-12)
    assert np.all(s2.denominator.basis[:, 0] == 0)  # members stay monic
    dp = run.realizations.delta_p
    q = dp[:, :6] @ Ud.T  # Delta q_i = U^T Delta d_i (Eq. 26)
    r = dp[:, 6:] @ s2.numerator.basis.T
    assert np.all((q >= s2.denominator.lower) & (q <= s2.denominator.upper))
    assert np.all((r >= s2.numerator.lower) & (r <= s2.numerator.upper))
    p0 = run.nominal.parameters()
    located = np.array([parameter_coordinates(s2, p0 + row)[1] for row in dp])
    np.testing.assert_allclose(located, q, rtol=1e-9, atol=1e-15)
    sv = np.linalg.svd(dp[:, :6].T, compute_uv=False)
    den_sv = run.structures.singular_values["discrete_structure2"][1]
    np.testing.assert_allclose(den_sv, sv, rtol=1e-12)
    assert all(parameter_contains(s2, run.nominal.parameters() + row) for row in dp)


def test_structure1_is_structure2_with_the_identity_basis(run):
    dp = run.realizations.delta_p
    s1 = run.families["discrete_structure1"]
    boxed = box_family(
        "structure1",
        dp,
        s1.numerator.nominal,
        s1.denominator.nominal,
        np.eye(6),
        np.eye(6),
        "z",
        0.02,
    )
    assert boxed.to_dict() == s1.to_dict()


def test_family_format(run):
    for name, fam in run.families.items():
        d = fam.to_dict()
        assert d["domain"] == ("z" if name.startswith("discrete") else "s")
        assert (d["dt"] == 0.02) == name.startswith("discrete")
        for part in ("numerator", "denominator"):
            poly = d[part]
            n = len(poly["nominal"])
            assert all(len(b) == n for b in poly["basis"])
            assert len(poly["lower"]) == len(poly["upper"]) == len(poly["basis"])
            assert all(lo <= hi for lo, hi in zip(poly["lower"], poly["upper"], strict=True))
        assert d["denominator"]["nominal"][0] == 1.0


@settings(max_examples=50, deadline=None)
@given(st.integers(1, 40), st.integers(0, 2**31))
def test_structure2_box_contains_every_point_random(n_points, seed):
    rng = np.random.default_rng(seed)
    dp = rng.standard_normal((n_points, 5)) * np.array([1e-2, 1e-3, 1e-4, 1e-8, 1e-9])
    s2 = structure2_family(dp, [1.0, 2.0], [1.0, 0.5, 0.2, 0.1], "z", 0.1)
    s1 = structure1_family(dp, [1.0, 2.0], [1.0, 0.5, 0.2, 0.1], "z", 0.1)
    p0 = np.array([0.5, 0.2, 0.1, 1.0, 2.0])
    for row in dp:
        assert parameter_contains(s2, p0 + row, rtol=1e-9)
        assert parameter_contains(s1, p0 + row)


def test_structure3_intervals_hold_the_nominal_and_every_realised_mode(run):
    s3 = run.structure3["discrete"]
    assert [m["kind"] for m in s3["modes"]] == ["pair"] * 3
    assert s3["models"] == run.realizations.n_points + 1 and s3["unmatched"] == 0
    for mode, nominal in zip(s3["modes"], run.nominal.modes, strict=True):
        lo, hi = mode["frequency_hz"]
        assert lo <= nominal.frequency_hz <= hi
        zlo, zhi = mode["damping_ratio"]
        assert zlo <= nominal.damping_ratio <= zhi
        assert len(mode["a"]) == 2 and len(mode["b"]) == 2
    # every realised model's poles fall into the matched mode's frequency range
    p0 = run.nominal.parameters()
    for row in run.realizations.delta_p:
        p = p0 + row
        poles = np.roots(np.r_[1.0, p[:6]])
        f = np.abs(np.log(poles[poles.imag > 0])) / (2 * np.pi * 0.02)
        for fk in f:
            assert any(
                m["frequency_hz"][0] - 1e-12 <= fk <= m["frequency_hz"][1] + 1e-12
                for m in s3["modes"]
            )
    assert run.structure3["continuous"]["modes"][0]["frequency_hz"][0] > 0


def test_structure3_of_a_hand_example():
    # one pair at 0.9 exp(+-0.5j) with residue 0.1 - 0.2j, and a real pole 0.5 with residue 1
    zp = 0.9 * np.exp(0.5j)
    den = np.real(np.poly([zp, np.conj(zp), 0.5]))
    num = np.real(
        np.polyadd(
            np.polymul([0.1 - 0.2j], [1, -np.conj(zp)]) + np.polymul([0.1 + 0.2j], [1, -zp]), [0.0]
        )
    )
    num = np.real(np.polyadd(np.polymul(num, [1, -0.5]), np.real(np.poly([zp, np.conj(zp)]))))
    p0 = np.concatenate([den[1:], num])
    out = structure3_modes(p0[None, :], p0, 3, "z", 1.0)
    pair = next(m for m in out["modes"] if m["kind"] == "pair")
    real = next(m for m in out["modes"] if m["kind"] == "real")
    assert pair["a"][0][0] == pytest.approx(-2 * zp.real) and pair["a"][1][0] == pytest.approx(0.81)
    assert pair["b"][0][0] == pytest.approx(0.2)  # 2 Re(r)
    assert pair["b"][1][0] == pytest.approx(-2 * ((0.1 - 0.2j) * np.conj(zp)).real)
    assert real["a"][0][0] == pytest.approx(-0.5) and real["b"][0][0] == pytest.approx(1.0)
    assert pair["frequency_hz"][0] == pytest.approx(abs(np.log(zp)) / (2 * np.pi))
