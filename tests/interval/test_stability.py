"""Robust stability: textbook interval polynomials, Kharitonov vs polytope tests, margins,
destabilising members, closed loop.

References for the textbook cases:

* [K78] V. L. Kharitonov, Asymptotic stability of an equilibrium position of a family of
  systems of linear differential equations, Differential Equations 14 (1978).
* [AJM87] B. D. O. Anderson, E. I. Jury, M. Mansour, On robust Hurwitz polynomials, IEEE
  TAC 32 (1987): for degree 3 one Kharitonov polynomial decides; monic
  ``s^3 + a2 s^2 + a1 s + a0`` is Hurwitz iff all ``a > 0`` and ``a2 a1 > a0``.
* [J64] E. I. Jury, Theory and Application of the z-Transform Method (1964): ``z^2 + a1 z +
  a0`` is Schur iff ``|a0| < 1`` and ``|a1| < 1 + a0`` (the stability triangle).
* [BHL88] A. C. Bartlett, C. V. Hollot, H. Lin, Root locations of an entire polytope of
  polynomials: it suffices to check the edges, Math. Control Signals Systems 1 (1988).
* [B94] B. R. Barmish, New Tools for Robustness of Linear Systems (1994), and the examples of
  the Polynomial Toolbox 2.5 demo ``poldemorobpar`` (PolyX, 2000) built on it.
* [BCK95] S. P. Bhattacharyya, H. Chapellat, L. H. Keel, Robust Control: The Parametric
  Approach (1995): zero exclusion, segment lemma, edge theorem.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from intervalsysid.errors import InputError
from intervalsysid.interval import (
    AffineFamily,
    AffinePolynomial,
    Controller,
    closed_loop_polynomial,
    edge_theorem_test,
    family_stability,
    kharitonov_polynomials,
    kharitonov_test,
    robust_stability,
    segment_crosses_boundary,
    stability_margin,
    zero_exclusion_sweep,
)
from intervalsysid.interval._poly import instability, is_stable
from intervalsysid.interval.stability import root_bound

from .helpers import (
    PROPERTY,
    brute_force_unstable,
    interval_polynomial,
    random_affine,
    random_stable_polynomial,
)


def all_methods_stable(poly: AffinePolynomial, domain: str) -> bool:
    """Zero exclusion, edge theorem (and Kharitonov where it applies) must agree."""
    zx = robust_stability(poly, domain, method="zero-exclusion")
    et, _ = edge_theorem_test(poly, domain)
    assert zx.robustly_stable == et
    if domain == "s" and poly.is_interval():
        assert kharitonov_test(poly)[0] == et
    return et


# ---------------------------------------------------------------------------- textbook cases
@pytest.mark.parametrize(("a0_hi", "stable"), [(5.9, True), (6.1, False)])
def test_cubic_interval_polynomial_one_kharitonov_polynomial(a0_hi, stable):
    """[AJM87]: s^3 + [2,3] s^2 + [3,4] s + [5, a0_hi] is Hurwitz iff 2 * 3 > a0_hi."""
    p = interval_polynomial([5.0, 3.0, 2.0, 1.0], [a0_hi, 4.0, 3.0, 1.0])
    res = robust_stability(p, "s")
    assert res.method == "kharitonov" and res.robustly_stable is stable
    assert all_methods_stable(p, "s") is stable
    polys = kharitonov_polynomials(p)
    # The decisive polynomial has a0+, a1-, a2- (Kharitonov's third polynomial).
    assert any(np.allclose(k, [1.0, 2.0, 3.0, a0_hi]) for k in polys)
    if not stable:
        assert res.destabilizing_instability > 0
        assert p.contains(res.destabilizing_coords)
        coeffs = res.destabilizing_coefficients
        assert coeffs[1] * coeffs[2] < coeffs[3]  # violates a2 a1 > a0


def test_cubic_margin_closed_form():
    """Scaling the box of [AJM87]'s cubic: (2.5 - rho/2)(3.5 - rho/2) = 5.45 + 0.45 rho."""
    p = interval_polynomial([5.0, 3.0, 2.0, 1.0], [5.9, 4.0, 3.0, 1.0])
    exact = 6.9 - 2.0 * np.sqrt(8.6025)
    m = stability_margin(p, "s")
    assert m.lower <= exact <= m.upper * (1 + 1e-12)
    assert m.margin == pytest.approx(exact, rel=1e-6) and m.reason == "boundary"
    # A family exactly at the boundary: margin 1.
    at = p.scaled(exact)
    m1 = stability_margin(at, "s")
    assert m1.margin == pytest.approx(1.0, rel=1e-6) and m1.lower <= 1.0 + 1e-12


def test_schur_triangle_margin():
    """[J64]: z^2 + a1 z + a0, a1 = 0.5 +- 0.4 rho, a0 = 0.3 +- 0.2 rho: margin 4/3."""
    p = AffinePolynomial([1.0, 0.5, 0.3], np.eye(3)[1:], [-0.4, -0.2], [0.4, 0.2])
    exact = min(0.7 / 0.2, 1.3 / 0.2, (1.3 - 0.5) / 0.6)
    res = robust_stability(p, "z")
    assert res.robustly_stable and res.method == "zero-exclusion"
    assert res.margin.lower <= exact <= res.margin.upper * (1 + 1e-12)
    assert res.margin.margin == pytest.approx(exact, rel=1e-6)
    assert all_methods_stable(p.scaled(exact * 0.999), "z")
    assert not all_methods_stable(p.scaled(exact * 1.001), "z")
    unstable = robust_stability(p.scaled(1.5), "z")
    assert unstable.robustly_stable is False
    r = np.roots(unstable.destabilizing_coefficients)
    assert np.max(np.abs(r)) > 1.0


def test_barmish_degree6_interval_polynomial():
    """[B94] / Polynomial Toolbox demo, example 2: [0.45,0.55] + [1.95,2.05] s + [2.95,3.05] s^2
    + [5.95,6.05] s^3 + [3.95,4.05] s^4 + [3.95,4.05] s^5 + s^6 is robustly Hurwitz."""
    p = interval_polynomial(
        [0.45, 1.95, 2.95, 5.95, 3.95, 3.95, 1.0], [0.55, 2.05, 3.05, 6.05, 4.05, 4.05, 1.0]
    )
    stable, polys, meas = kharitonov_test(p)
    assert stable and polys.shape == (4, 7) and np.all(meas < 0)
    assert all_methods_stable(p, "s")
    m = stability_margin(p, "s")
    assert 1.09 < m.lower <= m.upper < 1.10
    assert all_methods_stable(p.scaled(m.lower * 0.999), "s")
    assert not all_methods_stable(p.scaled(m.upper * 1.001), "s")


def test_polynomial_toolbox_discrete_interval_polynomial():
    """Polynomial Toolbox demo, example 4: [10,20] + [20,30] z + [128,138] z^2 + [260,270] z^3
    + [168,178] z^4 is robustly Schur.  At z = -1 the value set is the interval
    31 +- 25 rho (alternating sum), so the margin is exactly 31 / 25."""
    p = interval_polynomial([10, 20, 128, 260, 168], [20, 30, 138, 270, 178])
    res = robust_stability(p, "z")
    assert res.robustly_stable and all_methods_stable(p, "z")
    assert res.margin.margin == pytest.approx(31 / 25, rel=1e-9)
    assert res.margin.boundary_point == pytest.approx(-1.0)
    over = robust_stability(p.scaled(1.25), "z")
    assert over.robustly_stable is False and over.destabilizing_instability > 0


def test_polynomial_toolbox_polytope_has_a_degree_drop():
    """Polynomial Toolbox demo, example 5 (polytope, |q_i| <= 0.245):
    (3 + q1 - q2 + 2 q3) + (3 + 3 q1 + q2 + q3) s + (3 + 3 q1 - 3 q2 + q3) s^2
    + (1 + 2 q1 - q2 + 2 q3) s^3.  The demo checks zero exclusion on 0 <= w <= 1.5 only; the
    leading coefficient reaches 1 - 5 (0.245) < 0 inside the box, so the family is NOT
    robustly Hurwitz; its exact margin is the degree drop at |q_i| <= 1/5."""
    nominal = np.array([1.0, 3.0, 3.0, 3.0])
    basis = np.array([[2.0, 3.0, 3.0, 1.0], [-1.0, -3.0, 1.0, -1.0], [2.0, 1.0, 1.0, 2.0]])
    p = AffinePolynomial(nominal, basis, [-0.245] * 3, [0.245] * 3)
    res = robust_stability(p, "s")
    assert res.robustly_stable is False and res.method == "degree-drop"
    assert res.margin.margin == pytest.approx(1 / (5 * 0.245), rel=1e-9)
    assert res.margin.reason == "degree"
    coeffs = res.destabilizing_coefficients
    assert np.max(np.roots(coeffs).real) > 0 and p.contains(res.destabilizing_coords)
    inner = p.scaled(0.2 / 0.245 * 0.999)  # |q_i| < 0.2: robustly Hurwitz
    assert all_methods_stable(inner, "s")


def test_polynomial_toolbox_stability_interval():
    """Polynomial Toolbox demo, example 1: s^4 + (6 + q) s^3 + 12 s^2 + (10 + q) s + 3 is
    Hurwitz for q > (-17 + sqrt(33)) / 2 (Routh-Hurwitz: q^2 + 17 q + 64 > 0), any q >= 0."""
    p0 = np.array([1.0, 6.0, 12.0, 10.0, 3.0])
    p1 = np.array([0.0, 1.0, 0.0, 1.0, 0.0])
    q_min = (-17 + np.sqrt(33)) / 2
    down = stability_margin(AffinePolynomial(p0, [p1], [-1.0], [0.0]), "s")
    assert down.lower <= -q_min <= down.upper * (1 + 1e-12)
    assert down.margin == pytest.approx(-q_min, rel=1e-6)
    boundary = stability_margin(AffinePolynomial(p0, [p1], [q_min], [0.0]), "s")
    assert boundary.margin == pytest.approx(1.0, rel=1e-6)
    up = stability_margin(AffinePolynomial(p0, [p1], [0.0], [1.0]), "s")
    assert up.margin == np.inf and up.lower >= 1e6


@pytest.mark.parametrize(
    ("domain", "p1", "p2"),
    [
        # s^3 + a s^2 + a s + c is Hurwitz iff a^2 > c: both ends are, t in (0.0026, 0.975) not.
        ("s", [1.0, 1.0, 1.0, 0.99], [1.0, 3.0, 3.0, 8.9]),
        # Schur cubics (found by search, checked by roots): both ends stable, the middle not.
        ("z", [1.0, -1.5, 1.4, -0.7], [1.0, 1.1, 0.9, 0.5]),
    ],
)
def test_vertices_stable_but_segment_unstable(domain, p1, p2):
    """[BHL88]: vertices do not decide a polytope; the edges do."""
    p1, p2 = np.array(p1), np.array(p2)
    assert is_stable(p1, domain) and is_stable(p2, domain)
    t = np.linspace(0, 1, 2001)[:, None]
    assert np.max(instability((1 - t) * p1 + t * p2, domain)) > 0
    seg = AffinePolynomial(p1, [p2 - p1], [0.0], [1.0])
    assert np.all(instability(seg.coefficients(seg.vertex_coordinates()), domain) < 0)
    assert segment_crosses_boundary(p1, p2, domain)
    res = robust_stability(seg, domain)
    assert res.robustly_stable is False and edge_theorem_test(seg, domain)[0] is False
    assert 0.0 < res.destabilizing_coords[0] < 1.0  # an interior point of the edge
    assert res.destabilizing_instability > 0


def test_segment_lemma_known_crossing_interval():
    # The s-domain segment above crosses for t in (t1, t2), 4 t^2 - 3.91 t + 0.01 < 0.
    p1, p2 = np.array([1.0, 1.0, 1.0, 0.99]), np.array([1.0, 3.0, 3.0, 8.9])
    t1, t2 = (3.91 - np.sqrt(3.91**2 - 0.16)) / 8, (3.91 + np.sqrt(3.91**2 - 0.16)) / 8
    mid = (1 - 0.5 * (t1 + t2)) * p1 + 0.5 * (t1 + t2) * p2
    assert not is_stable(mid, "s")
    inner_a = (1 - t1 * 0.9) * p1 + t1 * 0.9 * p2
    inner_b = (1 - (t2 + (1 - t2) * 0.1)) * p1 + (t2 + (1 - t2) * 0.1) * p2
    assert not segment_crosses_boundary(p1, inner_a, "s")
    assert not segment_crosses_boundary(inner_b, p2, "s")
    assert segment_crosses_boundary(inner_a, inner_b, "s")
    assert segment_crosses_boundary([1.0, 1.0], [-1.0, 1.0], "s")  # leading sign change


# ---------------------------------------------------------------------------- properties
@PROPERTY
@given(st.integers(1, 6), st.floats(0.01, 0.6), st.integers(0, 2**31 - 1))
def test_kharitonov_agrees_with_polytope_test(n, scale, seed):
    rng = np.random.default_rng(seed)
    nominal = random_stable_polynomial(rng, n, "s")
    free = np.flatnonzero(rng.random(n + 1) < 0.8)
    free = free[free > 0]
    if free.size == 0:
        free = np.array([n])
    width = scale * np.abs(nominal[free]) * rng.uniform(0.2, 1.5, free.size)
    p = AffinePolynomial(
        nominal, np.eye(n + 1)[free], -width * rng.random(free.size), width * rng.random(free.size)
    )
    assume(is_stable(p.nominal, "s"))
    kh, _, _ = kharitonov_test(p)
    zx = robust_stability(p, "s", method="zero-exclusion")
    margin = zx.margin
    # Exactly at the boundary (margin within 1e-6 of 1) either verdict is rounding.
    if abs(margin.margin - 1.0) > 1e-6 and abs(margin.lower - 1.0) > 1e-6:
        assert kh == zx.robustly_stable
        assert kh == (margin.margin > 1.0)


@PROPERTY
@given(
    st.sampled_from(["z", "s"]),
    st.integers(1, 5),
    st.integers(1, 4),
    st.floats(0.01, 1.0),
    st.integers(0, 2**31 - 1),
    st.booleans(),
)
def test_polytope_verdict_agrees_with_edges_and_sampling(domain, n, k, scale, seed, monic):
    rng = np.random.default_rng(seed)
    p = random_affine(rng, n, k, domain, scale, monic=monic)
    lo, hi = p.leading_range()
    assume(lo > 0 or hi < 0)
    res = robust_stability(p, domain, method="zero-exclusion")
    et, _ = edge_theorem_test(p, domain)
    assert res.robustly_stable == et
    assert robust_stability(p, domain).robustly_stable == et  # "auto" (maybe Kharitonov)
    worst = brute_force_unstable(p, domain, n=500, seed=seed % 1000)
    if res.robustly_stable:
        assert worst < 0
        assert res.certificate is not None and res.certificate.excluded
        assert res.margin.lower > 1.0 - 1e-6
    else:
        assert res.destabilizing_instability > 0 and p.contains(res.destabilizing_coords)
        np.testing.assert_allclose(
            p.coefficients(res.destabilizing_coords), res.destabilizing_coefficients
        )
        assert res.margin.margin < 1.0 + 1e-6


@PROPERTY
@given(st.sampled_from(["z", "s"]), st.integers(1, 4), st.integers(1, 3), st.integers(0, 2**31 - 1))
def test_margin_brackets_the_stability_boundary(domain, n, k, seed):
    rng = np.random.default_rng(seed)
    p = random_affine(rng, n, k, domain, 1.0, monic=bool(seed % 2))
    m = stability_margin(p, domain)
    assume(np.isfinite(m.margin) and m.margin > 1e-3)
    assert m.lower <= m.upper and m.lower >= m.upper * (1 - 1e-5)
    below, above = p.scaled(m.lower * (1 - 1e-4)), p.scaled(m.upper * (1 + 1e-4))
    lo, hi = below.leading_range()
    assert (lo > 0 or hi < 0) and edge_theorem_test(below, domain)[0]
    lo, hi = above.leading_range()
    assert (lo <= 0 <= hi) or not edge_theorem_test(above, domain)[0]


# ---------------------------------------------------------------------------- sweep details
def test_sweep_certificate_and_tangency():
    p = AffinePolynomial([1.0, 3.0, 2.0], [[0.0, 1.0, 0.0]], [-1.0], [1.0])
    ok = zero_exclusion_sweep(p, "s")
    assert ok.excluded is True and ok.n_evaluations >= 512 and ok.min_distance > 0
    assert ok.sweep_limit >= root_bound(p)
    # s^2 + (3 + a) s + 2 with a in [-4, 4]: the flat value set touches 0 only at w = sqrt 2.
    bad = zero_exclusion_sweep(p, "s", rho=4.0)
    assert bad.excluded is False and bad.crossing_point == pytest.approx(1j * np.sqrt(2), abs=1e-6)
    with pytest.raises(InputError, match="degree is not constant"):
        zero_exclusion_sweep(AffinePolynomial([1.0, 1.0], [[1.0, 0.0]], [-2.0], [0.0]), "s")


def test_root_bound_holds():
    rng = np.random.default_rng(1)
    p = random_affine(rng, 5, 3, "s", 1.0)
    bound = root_bound(p)
    roots = np.roots(p.coefficients(p.sample_coordinates(1, 2)[0]))
    assert np.max(np.abs(roots)) <= bound
    assert root_bound(AffinePolynomial([1.0, 0.0], [[1.0, 0.0]], [-1.0], [0.0])) == np.inf


def test_kharitonov_requires_interval_and_s():
    p = AffinePolynomial([1.0, 1.0, 1.0], [[0.0, 1.0, 1.0]], [-0.1], [0.1])
    with pytest.raises(InputError, match="interval polynomial"):
        kharitonov_polynomials(p)
    q = interval_polynomial([1.0, 1.0, 1.0], [1.5, 1.5, 1.0])
    with pytest.raises(InputError, match="Hurwitz"):
        robust_stability(q, "z", method="kharitonov")
    with pytest.raises(InputError, match="unknown stability method"):
        robust_stability(q, "s", method="magic")  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- closed loop
@pytest.mark.parametrize(("gain", "stable"), [(0.2, True), (4.2, False)])
def test_closed_loop_interval_plant_constant_gain(gain, stable):
    """G = [0.5, 1] / (s^3 + [2,3] s^2 + [3,4] s + [1, 2]), C = k: the characteristic
    s^3 + a2 s^2 + a1 s + (a0 + k b) is an interval polynomial, Hurwitz iff 2 * 3 > 2 + k
    ([AJM87]); k = 4 is exactly the boundary."""
    fam = AffineFamily(
        "s",
        None,
        AffinePolynomial([0.75], [[1.0]], [-0.25], [0.25]),
        interval_polynomial([1.0, 3.0, 2.0, 1.0], [2.0, 4.0, 3.0, 1.0]),
    )
    res = family_stability(fam, Controller("s", None, [gain], [1.0]))
    assert res.closed_loop and res.method == "kharitonov"
    assert res.robustly_stable is stable
    # Closed form: the worst member has a2 = 2, a1 = 3, a0 + k b = 2 + k: margin where
    # (2.5 - rho/2)(3.5 - rho/2) = 1.5 + 0.75 k + rho (0.5 + 0.25 k).
    a, b, c = 0.25, -(3.0 + 0.5 + 0.25 * gain), 8.75 - 1.5 - 0.75 * gain
    exact = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
    assert res.margin == pytest.approx(exact, rel=1e-6)
    if not stable:
        m = res.destabilizing_member
        assert m is not None and m.instability > 0 and np.max(m.roots.real) > 0
        num, den = fam.member(m.numerator, m.denominator)
        expected = np.polyadd(den, gain * num)
        np.testing.assert_allclose(m.characteristic, expected)
        assert set(res.to_dict()["destabilizing_member"]) == {
            "numerator",
            "denominator",
            "characteristic",
        }


def test_closed_loop_discrete_dynamic_controller_against_edges():
    rng = np.random.default_rng(11)
    fam = AffineFamily(
        "z",
        0.1,
        AffinePolynomial(
            [0.0, 0.5, 0.2],
            rng.standard_normal((2, 3)) * [0.0, 1.0, 1.0],
            [-0.05, -0.05],
            [0.05, 0.05],
        ),
        AffinePolynomial(
            [1.0, -1.2, 0.72], [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [-0.05, -0.03], [0.05, 0.03]
        ),
    )
    for gain in (0.3, 2.0):
        ctrl = Controller("z", 0.1, [gain, -0.5 * gain], [1.0, -0.2])
        res = family_stability(fam, ctrl)
        cl = closed_loop_polynomial(fam, ctrl)
        et, _ = edge_theorem_test(cl, "z")
        assert res.robustly_stable == et and res.method == "zero-exclusion"
        worst = brute_force_unstable(cl, "z", n=2000)
        assert (worst < 0) == et
        if not et:
            m = res.destabilizing_member
            num, den = fam.member(m.numerator, m.denominator)
            expected = np.polyadd(
                np.polymul(den, ctrl.denominator), np.polymul(num, ctrl.numerator)
            )
            np.testing.assert_allclose(m.characteristic, np.trim_zeros(expected, "f"), atol=1e-14)
            assert np.max(np.abs(m.roots)) > 1
    with pytest.raises(InputError, match="domain 's'"):
        family_stability(fam, Controller("s", None, [1.0], [1.0]))


def test_open_loop_result_layout():
    fam = AffineFamily(
        "z",
        0.5,
        AffinePolynomial([1.0], [[1.0]], [0.5], [1.0]),
        AffinePolynomial([1.0, -0.9], [[0.0, 1.0]], [-0.2], [0.2]),
    )
    res = family_stability(fam)
    d = res.to_dict()
    assert set(d) == {"robustly_stable", "method", "margin", "destabilizing_member", "explanation"}
    assert d["robustly_stable"] is False and d["margin"] == pytest.approx(0.5)
    member = d["destabilizing_member"]
    assert member["numerator"] == [0.5]  # nearest to 0 in the numerator box
    assert member["denominator"][0] < -0.1 and abs(np.roots(member["characteristic"])[0]) > 1


def test_results_are_json_ready():
    import json

    p = interval_polynomial([10, 20, 128, 260, 168], [20, 30, 138, 270, 178])
    for poly, domain in (
        (p, "z"),
        (p.scaled(1.3), "z"),
        (interval_polynomial([5.0, 3.0, 2.0, 1.0], [6.1, 4.0, 3.0, 1.0]), "s"),
    ):
        data = json.loads(json.dumps(robust_stability(poly, domain).to_dict(), allow_nan=False))
        assert set(data) >= {"robustly_stable", "method", "margin", "certificate"}
    up = stability_margin(AffinePolynomial([1.0, 1.0], [[0.0, 1.0]], [0.0], [1.0]), "s")
    assert up.to_dict()["margin"] is None and up.to_dict()["reason"] == "none"


# ---------------------------------------------------------------------------- explanation
def _z_family(nominal, basis, lower, upper, dt=0.1):
    from intervalsysid.interval import AffineFamily

    return AffineFamily.from_dict(
        {
            "domain": "z",
            "dt": dt,
            "numerator": [1.0],
            "denominator": {"nominal": nominal, "basis": basis, "lower": lower, "upper": upper},
        }
    )


def test_explanation_names_the_mode_and_the_coordinate_that_reach_the_circle():
    from intervalsysid.interval import family_stability
    from intervalsysid.interval.poles import natural_frequency

    # z^2 - 1.2 z + b0, b0 = 0.81 + x: the pair reaches |z| = 1 at b0 = 1, x = 0.19;
    # a second coordinate (z-coefficient) is nearly fixed.
    fam = _z_family([1.0, -1.2, 0.81], [[0, 0, 1], [0, 1, 0]], [-0.5, -1e-4], [0.5, 1e-4])
    st_ = family_stability(fam)
    assert st_.robustly_stable is False
    ex = st_.explanation
    assert ex["reason"] == "boundary" and ex["margin"] == pytest.approx(0.19 / 0.5, rel=1e-3)
    pole = np.roots([1.0, -1.2, 0.81])
    pole = pole[pole.imag > 0][0]
    assert ex["mode"]["frequency_hz"] == pytest.approx(float(natural_frequency(pole, "z", 0.1)))
    assert ex["directions"][0]["coordinate"] == 0 and ex["directions"][0]["share"] > 0.99
    assert abs(np.hypot(*ex["boundary_point"]) - 1.0) < 1e-6
    assert st_.to_dict()["explanation"] == ex


def test_no_explanation_for_a_robustly_stable_family_and_the_nominal_named_when_unstable():
    from intervalsysid.interval import family_stability

    stable = _z_family([1.0, -1.2, 0.81], [[0, 0, 1]], [-0.01], [0.01])
    assert family_stability(stable).explanation is None
    unstable = _z_family([1.0, -2.2, 1.21], [[0, 0, 1]], [-0.01], [0.01])  # double pole 1.1
    assert family_stability(unstable).explanation["reason"] == "nominal"
