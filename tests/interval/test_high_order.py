"""Order-20 families: frequency scaling of continuous families, the numerical limit, and the
exact stability test of 20-parameter discrete families.

Warnings are errors in this suite (``filterwarnings = error``): every test below also checks
that no RuntimeWarning (overflow, invalid value) escapes.  Brute-force checks use roots and
responses computed by hand in ``s / 100`` (:mod:`.high_order`), not the library's scaling.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.interval import (
    AffineFamily,
    AffinePolynomial,
    Controller,
    RootClusters,
    StabilityResult,
    analyze_family,
    default_frequency_grid,
    edge_theorem_test,
    family_root_clusters,
    family_stability,
    find_destabilizing,
    frequency_envelope,
    kharitonov_polynomials,
    robust_stability,
    root_clusters,
    stability_margin,
    value_set,
    zero_exclusion_sweep,
)
from intervalsysid.interval._poly import instability

from .high_order import (
    MODE_ZETA,
    max_real_root,
    modal_basis,
    modal_family,
    o20_data,
    response_w,
    roots_w,
    time_scaled,
)

T = 1e3  # time scaling of the invariance tests


FAMILIES = {
    "cs1": lambda: o20_data("continuous_structure1"),
    "modal": modal_family,
    "modal_unstable": lambda: modal_family(negative_damping=1.5),
}


@cache
def analysed(which: str) -> tuple[AffineFamily, RootClusters, StabilityResult]:
    """Family, root clusters and stability, computed once per module (clusters take ~2 s)."""
    fam = FAMILIES[which]()
    return fam, family_root_clusters(fam), family_stability(fam)


@pytest.fixture(scope="module")
def cs1() -> AffineFamily:
    return analysed("cs1")[0]


@pytest.fixture(scope="module")
def modal() -> AffineFamily:
    return analysed("modal")[0]


def sample(fam: AffineFamily, n: int = 400, seed: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """Uniform members plus random vertices of the joint box."""
    a, b = fam.sample_members(n, seed=seed)
    rng = np.random.default_rng(seed + 1)
    num, den = fam.numerator, fam.denominator
    va = np.where(rng.integers(0, 2, (n, a.shape[1])) == 1, num.upper, num.lower)
    vb = np.where(rng.integers(0, 2, (n, b.shape[1])) == 1, den.upper, den.lower)
    return np.vstack([a, va]), np.vstack([b, vb])


# ---------------------------------------------------------------------------- verdicts
def test_o20_interval_family_verdict_agrees_with_kharitonov_and_members(cs1):
    """continuous_structure1 (coefficients 1 to 6e38): not robustly Hurwitz (Kharitonov),
    zero exclusion agrees, and so do the hand-computed Kharitonov polynomials' roots; half the
    box is robustly Hurwitz (margin 2 x 0.672)."""
    den = cs1.denominator
    res = analysed("cs1")[2]
    assert res.robustly_stable is False and res.method == "kharitonov"
    assert 0.6 < res.margin < 0.75 and res.margin_lower <= res.margin <= res.margin_upper
    hand = max_real_root(kharitonov_polynomials(den))
    assert np.max(hand) > 0  # an unstable Kharitonov polynomial, by np.roots in s / 100
    assert robust_stability(den, "s", method="zero-exclusion").robustly_stable is False
    m = res.destabilizing_member
    assert m is not None and den.contains(m.denominator)
    np.testing.assert_allclose(m.characteristic, den.coefficients(m.denominator), rtol=1e-14)
    assert np.max(max_real_root(m.characteristic)) > 0 and m.instability > 0
    # Members found by sampling are unstable too (a few in a thousand).
    _, b = cs1.sample_members(3000, seed=1)
    assert np.any(max_real_root(den.coefficients(b)) > 0)
    # Half the box: below the margin, robustly Hurwitz by every test.
    half = den.scaled(0.5)
    assert np.all(max_real_root(kharitonov_polynomials(half)) < 0)
    kh = robust_stability(half, "s")
    zx = robust_stability(half, "s", method="zero-exclusion")
    assert kh.robustly_stable is True and kh.method == "kharitonov"
    assert zx.robustly_stable is True and zx.certificate.excluded
    assert kh.margin.margin == pytest.approx(2.0 * res.margin, rel=1e-6)


@pytest.mark.parametrize(("which", "stable"), [("modal", True), ("modal_unstable", False)])
def test_o20_polytope_verdict_agrees_with_members(which, stable):
    """A well-posed 20-parameter continuous polytope (modal basis): stable for small mode
    perturbations, not when the lightest mode's damping can go negative."""
    fam, _, res = analysed(which)
    assert res.robustly_stable is stable and res.method == "zero-exclusion"
    _, b = sample(fam)
    worst = max_real_root(fam.denominator.coefficients(b))
    if stable:
        assert np.all(worst < 0) and res.details.certificate.excluded
        assert res.margin_lower > 1.0
    else:
        assert np.any(worst > 0) and res.margin_upper < 1.0
        m = res.destabilizing_member
        assert fam.denominator.contains(m.denominator)
        np.testing.assert_allclose(
            m.characteristic, fam.denominator.coefficients(m.denominator), rtol=1e-14
        )
        assert np.max(max_real_root(m.characteristic)) > 0
    # The margin's bracket: stable just below it, a verified unstable member just above.
    d = fam.denominator
    assert zero_exclusion_sweep(d, "s", rho=res.margin_lower * (1 - 1e-6)).excluded
    above = find_destabilizing(
        d, "s", rho=res.margin_upper * 1.001, hints=[res.details.margin.boundary_point]
    )
    assert above is not None and np.max(max_real_root(above[1])) > 0


@pytest.mark.parametrize(("low", "stable"), [(-0.5, True), (-1.5, False)])
def test_o20_edge_theorem_agrees(low, stable):
    """Four parameters (frequency and damping of the two lightest modes) of the order-20
    denominator: the edge theorem's segment tests give the same verdict."""
    den, basis, w = modal_basis()
    half = np.array([2e-3 * w[0], 0.1 * MODE_ZETA[0], 2e-3 * w[1], 0.1 * MODE_ZETA[1]])
    lower = -half.copy()
    lower[1] = low * MODE_ZETA[0]
    p = AffinePolynomial(den, basis[:4], lower, half)
    res = robust_stability(p, "s")
    assert res.robustly_stable is stable
    assert edge_theorem_test(p, "s")[0] is stable
    worst = max_real_root(p.coefficients(p.vertex_coordinates()))
    assert bool(np.all(worst < 0)) is stable


@pytest.mark.parametrize(("gain", "stable"), [(0.1, True), (0.2, False)])
def test_o20_closed_loop_with_a_gain(modal, gain, stable):
    ctrl = Controller("s", None, [gain], [1.0])
    res = family_stability(modal, ctrl)
    assert res.robustly_stable is stable and res.closed_loop
    a, b = sample(modal, 500, seed=2)
    chars = modal.denominator.coefficients(b) + gain * modal.numerator.coefficients(a)
    if stable:
        assert np.all(max_real_root(chars) < 0)
    else:
        m = res.destabilizing_member
        num, den = modal.member(m.numerator, m.denominator)
        np.testing.assert_allclose(m.characteristic, den + gain * num, rtol=1e-13)
        assert np.max(max_real_root(m.characteristic)) > 0


# ---------------------------------------------------------------------------- clusters, envelope
@pytest.mark.parametrize("which", ["cs1", "modal", "modal_unstable"])
def test_o20_root_clusters_contain_member_roots(which):
    fam, rc, _ = analysed(which)
    assert len(rc.clusters) == 20  # ten modes, each a cluster and its mirror image
    _, b = sample(fam, 300, seed=3)
    roots = roots_w(fam.denominator.coefficients(b)).ravel()
    ok = np.zeros(roots.size, dtype=bool)
    for c in rc.clusters:
        ok |= c.contains(roots, tol=1e-3 * c.resolution)
    assert ok.all(), roots[~ok][:4]
    # Frequency and damping ranges (mapped back from s / w0) hold those of the roots inside.
    fn, zeta = np.abs(roots) / (2 * np.pi), -roots.real / np.abs(roots)
    for c in rc.clusters:
        extent = np.ptp(c.polygon.real) + np.ptp(c.polygon.imag)
        assert 0 < c.resolution < extent / 20  # about cluster size / 75, in rad/s
        mine = c.contains(roots)
        assert mine.any()
        assert np.all((fn[mine] >= c.frequency_hz[0]) & (fn[mine] <= c.frequency_hz[1]))
        assert np.all((zeta[mine] >= c.damping_ratio[0]) & (zeta[mine] <= c.damping_ratio[1]))


@pytest.mark.parametrize("which", ["cs1", "modal"])
def test_o20_envelope_bounds_members_and_is_attained(which, request):
    fam = request.getfixturevalue(which)
    f = default_frequency_grid(fam)
    assert f[0] < 1.3 / 5 and f[-1] > 41 * 2  # a decade around the modes
    env = frequency_envelope(fam, f)
    a, b = sample(fam, 200, seed=4)
    g = np.abs(response_w(fam, a, b, f))
    top = np.where(env.unbounded, np.inf, env.magnitude_upper)
    assert np.all(g <= top * (1 + 1e-9)) and np.all(g >= env.magnitude_lower * (1 - 1e-9))
    au, bu = env.upper_coords
    al, bl = env.lower_coords
    for i in range(f.size):
        lo_hit = abs(response_w(fam, al[i], bl[i], f[i : i + 1])[0, 0])
        assert lo_hit == pytest.approx(env.magnitude_lower[i], rel=1e-9)
        if not env.unbounded[i]:
            up_hit = abs(response_w(fam, au[i], bu[i], f[i : i + 1])[0, 0])
            assert up_hit == pytest.approx(env.magnitude_upper[i], rel=1e-9)
    # The extreme moduli are those of the original (unscaled) N and D.
    i = int(np.argmax(f > 10.0))
    num, den = fam.member(au[i], bu[i])
    s = 2j * np.pi * f[i]
    assert env.numerator_max[i] == pytest.approx(abs(np.polyval(num, s)), rel=1e-9)
    assert env.denominator_min[i] == pytest.approx(abs(np.polyval(den, s)), rel=1e-6)


# ---------------------------------------------------------------------------- invariance
@pytest.mark.parametrize("which", ["modal", "cs1"])
def test_o20_analysis_is_invariant_under_time_scaling(which):
    """``G(s)`` and ``G(s / T)`` written out by hand (coefficients times ``T^(n - p)``):
    the same verdict and margin, clusters and frequencies scaled by exactly ``T``."""
    fam, r1, s1 = analysed(which)
    fam_t = time_scaled(fam, T)
    s2 = family_stability(fam_t)
    assert s1.robustly_stable == s2.robustly_stable and s1.method == s2.method
    assert s2.margin == pytest.approx(s1.margin, rel=1e-9)
    assert s2.margin_lower == pytest.approx(s1.margin_lower, rel=1e-9)
    p1, p2 = s1.details.margin.boundary_point, s2.details.margin.boundary_point
    assert p2 == pytest.approx(T * p1, rel=1e-9)
    if s1.destabilizing_member is not None:
        m1, m2 = s1.destabilizing_member, s2.destabilizing_member
        np.testing.assert_array_equal(m1.denominator, m2.denominator)
        n = fam.denominator.degree
        scale = T ** (n - np.arange(n, -1, -1, dtype=float))
        np.testing.assert_allclose(m2.characteristic, m1.characteristic * scale, rtol=1e-12)
        assert m2.instability == pytest.approx(T * m1.instability, rel=1e-9)
    r2 = family_root_clusters(fam_t)
    assert len(r1.clusters) == len(r2.clusters)
    for c1, c2 in zip(r1.clusters, r2.clusters, strict=True):
        assert c2.frequency_hz == pytest.approx(tuple(T * v for v in c1.frequency_hz), rel=1e-9)
        assert c2.damping_ratio == pytest.approx(c1.damping_ratio, rel=1e-9, abs=1e-12)
        assert c2.resolution == pytest.approx(T * c1.resolution, rel=1e-9)
        assert c2.polygon.size == c1.polygon.size
        assert np.max(np.abs(c2.polygon - T * c1.polygon)) <= 1e-4 * c2.resolution
    np.testing.assert_allclose(r2.center_roots, T * r1.center_roots, rtol=1e-9)
    f = default_frequency_grid(fam)
    np.testing.assert_allclose(default_frequency_grid(fam_t), T * f, rtol=1e-9)
    e1, e2 = frequency_envelope(fam, f), frequency_envelope(fam_t, T * f)
    np.testing.assert_array_equal(e1.unbounded, e2.unbounded)
    fin = ~e1.unbounded
    np.testing.assert_allclose(e2.magnitude_upper[fin], e1.magnitude_upper[fin], rtol=1e-9)
    np.testing.assert_allclose(e2.magnitude_lower, e1.magnitude_lower, rtol=1e-9)


def test_closed_loop_is_invariant_under_time_scaling(modal):
    """The controller is written for the time-scaled variable too: C(s / T)."""
    ctrl = Controller("s", None, [0.05, 0.1 * 200.0], [1.0, 200.0])  # 0.05 (s + 400)/(s + 200)
    ctrl_t = Controller("s", None, [0.05, 0.1 * 200.0 * T], [1.0, 200.0 * T])
    s1, s2 = family_stability(modal, ctrl), family_stability(time_scaled(modal, T), ctrl_t)
    assert s1.robustly_stable is True and s2.robustly_stable is True
    assert s2.margin == pytest.approx(s1.margin, rel=1e-9)


# ---------------------------------------------------------------------------- badly posed box
def test_badly_posed_continuous_family_is_decided_or_refused():
    """continuous_structure2: its box lets the s^19 and s^18 coefficients reach +-1e19 (the
    orthonormal basis mixes coefficients 1e38 apart), so members, the box centre included,
    have poles up to 1e19 rad/s.  The verdict is exact and quick (a member with a negative
    coefficient); clusters and the default-grid envelope are beyond the numerical limit and
    refused with InputError; an envelope on the modes' band is still exact."""
    fam = o20_data("continuous_structure2")
    res = family_stability(fam)
    assert res.robustly_stable is False and res.method == "coefficient-sign"
    assert 0 < res.margin < 1e-15 and res.margin_lower <= res.margin
    m = res.destabilizing_member
    np.testing.assert_allclose(m.characteristic, fam.denominator.coefficients(m.denominator))
    assert np.max(max_real_root(m.characteristic)) > 0
    _, b = fam.sample_members(50, seed=0)
    assert np.all(max_real_root(fam.denominator.coefficients(b)) > 0)
    for call in (
        lambda: family_root_clusters(fam),
        lambda: frequency_envelope(fam, default_frequency_grid(fam)),
        lambda: analyze_family(fam),
    ):
        with pytest.raises(InputError, match=r"beyond the limit 1e\+100 .*lower the order"):
            call()
    f = np.geomspace(0.1, 200.0, 300)
    env = frequency_envelope(fam, f)
    a, b = fam.sample_members(100, seed=1)
    g = np.abs(response_w(fam, a, b, f))
    top = np.where(env.unbounded, np.inf, env.magnitude_upper)
    assert np.all(g <= top * (1 + 1e-9)) and np.all(g >= env.magnitude_lower * (1 - 1e-9))


def test_family_beyond_the_numerical_limit_raises_input_error():
    """Order 100, modes from 0.01 to 100 Hz: even in s / w0 the terms reach 1e200 on the root
    region, so every analysis refuses with a one-line InputError naming the fix."""
    hz = np.geomspace(0.01, 100.0, 50)
    den, basis, _ = modal_basis(hz, np.full(50, 0.05))
    p = AffinePolynomial(den, basis[1::2][:3], [-1e-3] * 3, [1e-3] * 3)
    fam = AffineFamily("s", None, AffinePolynomial([den[-1]]), p)
    message = r"beyond the limit 1e\+100 of double-precision analysis: .*analyse the discrete"
    for call in (
        lambda: root_clusters(p, "s"),
        lambda: family_root_clusters(fam),
        lambda: frequency_envelope(fam, default_frequency_grid(fam)),
        lambda: family_stability(fam),
        lambda: zero_exclusion_sweep(p, "s"),
        lambda: stability_margin(p, "s"),
        lambda: analyze_family(fam),
    ):
        with pytest.raises(InputError, match=message) as info:
            call()
        assert "\n" not in str(info.value) and "lower the order" in str(info.value)
    with pytest.raises(InputError, match="use points of smaller modulus"):
        value_set(p, [1e4j])
    # Within the limit the same family is analysed: an envelope on a band of the grid.
    env = frequency_envelope(fam, np.geomspace(0.1, 1.0, 20))
    assert np.all(np.isfinite(env.magnitude_upper))


def test_frequency_scaling_keeps_small_cases_exact():
    """The textbook cubic [AJM87] in rad/s and in krad/s: the same exact margin."""
    base = AffinePolynomial(
        [1.0, 2.5, 3.5, 5.45], np.eye(4)[1:], [-0.5, -0.5, -0.45], [0.5, 0.5, 0.45]
    )
    exact = 6.9 - 2.0 * np.sqrt(8.6025)
    scale = T ** np.arange(4, dtype=float)
    fast = AffinePolynomial(base.nominal * scale, base.basis * scale, base.lower, base.upper)
    m, mf = stability_margin(base, "s"), stability_margin(fast, "s")
    assert m.margin == pytest.approx(exact, rel=1e-6) and m.lower <= exact <= m.upper
    assert mf.margin == pytest.approx(m.margin, rel=1e-12) and mf.reason == m.reason == "boundary"
    assert mf.boundary_point == pytest.approx(T * m.boundary_point, rel=1e-9)


# ---------------------------------------------------------------------------- discrete, 20 params
def test_o20_discrete_structure2_exact_stability():
    """discrete_structure2 (20 + 20 parameters): robustly Schur with margin 88.89; the
    bracket is certified below and a verified unstable member exists just above."""
    fam = o20_data("discrete_structure2")
    res = family_stability(fam)
    assert res.robustly_stable is True and res.method == "zero-exclusion"
    assert 88.88 < res.margin_lower <= res.margin < 88.92
    assert res.margin - res.margin_lower <= 2e-6 * res.margin
    d = fam.denominator
    _, b = fam.sample_members(500, seed=0)
    assert np.all(instability(d.coefficients(b), "z") < 0)
    point = res.details.margin.boundary_point
    above = find_destabilizing(d, "z", rho=res.margin * 1.001, hints=[point])
    assert above is not None and np.max(np.abs(np.roots(above[1]))) > 1.0


def test_margin_certified_up_to_the_numerical_limit(monkeypatch):
    """With the limit lowered so that the box cannot be swept beyond about 0.8 (the terms of
    [B94]'s degree-6 family reach 5.9e5 there), the margin 1.0952 is reported as a bracket
    [largest certifiable scaling, smallest destabilising one], reason "numeric-limit"."""
    import math

    import intervalsysid.interval._scaling as scaling
    import intervalsysid.interval.stability.margin as margin

    from .helpers import interval_polynomial

    p = interval_polynomial(
        [0.45, 1.95, 2.95, 5.95, 3.95, 3.95, 1.0], [0.55, 2.05, 3.05, 6.05, 4.05, 4.05, 1.0]
    )
    full = stability_margin(p, "s")
    monkeypatch.setattr(margin, "TERM_LIMIT", 5.9e5)
    monkeypatch.setattr(scaling, "_LOG_LIMIT", math.log(5.9e5))
    m = stability_margin(p, "s")
    assert m.reason == "numeric-limit"
    assert 0.5 < m.lower < 1.0 < m.upper
    assert m.upper == pytest.approx(full.upper, rel=1e-6)
    with pytest.raises(InputError, match="zero-exclusion sweep"):
        zero_exclusion_sweep(p, "s", rho=1.05)
