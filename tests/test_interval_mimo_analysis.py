"""MIMO analysis: per-channel envelopes, the singular-value bound, closed-loop verdicts, CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from intervalsysid.interval import (
    AffineMatrixPolynomial,
    AffinePolynomial,
    Controller,
    MIMOController,
    MIMOFamily,
    MIMOFamilyAnalysis,
    analyze_family,
    channel_envelopes,
    closed_loop_characteristic,
    closed_loop_polynomial,
    closed_loop_roots,
    family_stability,
    mimo_closed_loop_stability,
    mimo_example,
    mimo_example_controller,
    singular_value_envelope,
)
from intervalsysid.interval.mimo_stability import VERDICTS
from intervalsysid.interval.sigma import affine_sigma_max, sigma_max

PROPERTY = settings(
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow],
)


def _stable_poly(rng: np.random.Generator, n: int, domain: str) -> np.ndarray:
    if domain == "z":
        roots = rng.uniform(0.2, 0.9, n) * np.exp(1j * rng.uniform(-3.0, 3.0, n))
    else:
        roots = -rng.uniform(0.2, 2.0, n) + 1j * rng.uniform(-3.0, 3.0, n)
    roots = np.where(np.arange(n) % 2 == 1, roots.real, roots)  # some real roots
    return np.real(np.poly(np.concatenate([roots, np.conj(roots)])))


def random_family(seed: int, q: int, r: int, kn: int, kd: int, domain: str = "z") -> MIMOFamily:
    """A random MIMO family around a stable shared denominator (degree 2), seeded."""
    rng = np.random.default_rng(seed)
    den0 = _stable_poly(rng, 1, domain)
    n = den0.size - 1
    dbasis = np.hstack([np.zeros((kd, 1)), rng.normal(size=(kd, n))])
    hw = 0.05 * rng.random(kd)
    num = np.concatenate([np.zeros((q, r, 1)), rng.normal(size=(q, r, n))], axis=2)
    nbasis = np.concatenate([np.zeros((kn, q, r, 1)), rng.normal(size=(kn, q, r, n))], axis=3)
    lo = -rng.random(kn) * 0.3
    return MIMOFamily(
        domain,
        0.1 if domain == "z" else None,
        [f"u{j}" for j in range(r)],
        [f"y{i}" for i in range(q)],
        AffineMatrixPolynomial(num, nbasis, lo, lo + 0.5 * rng.random(kn)),
        AffinePolynomial(den0, dbasis, -hw, hw * rng.random(kd)),
    )


def grid(fam: MIMOFamily, n: int = 40) -> np.ndarray:
    if fam.domain == "z":
        return np.linspace(0.0, 0.5 / fam.dt, n)
    return np.geomspace(0.01, 10.0, n)


# ---------------------------------------------------------------------------- envelopes
def test_channel_envelopes_bound_every_member_and_are_attained():
    fam = mimo_example()
    f = grid(fam)
    env = channel_envelopes(fam, f)
    a, b = fam.sample_members(300, seed=0)
    va, vb = fam.vertex_members()
    g = np.abs(fam.frequency_response(np.vstack([a, va]), np.vstack([b, vb]), f))
    for i in range(3):
        for j in range(2):
            e = env[i][j]
            assert np.all(g[..., i, j] <= e.magnitude_upper * (1 + 1e-9))
            assert np.all(g[..., i, j] >= e.magnitude_lower * (1 - 1e-9))
            for k in (3, 17, 39):
                for which, value in (("upper", e.magnitude_upper), ("lower", e.magnitude_lower)):
                    ak, bk = e.member(k, which)
                    got = np.abs(fam.frequency_response(ak, bk, f[[k]]))[0, i, j]
                    assert got == pytest.approx(value[k], rel=1e-9, abs=1e-15)


# ---------------------------------------------------------------------------- singular values
def _brute_sigma(fam: MIMOFamily, f: np.ndarray) -> np.ndarray:
    """max over the numerator's vertices of sigma_max(N), divided by the exact min |d|."""
    va = fam.numerator.vertex_coordinates() if fam.numerator.n_params else np.zeros((1, 0))
    x = fam.points(f)
    num = fam.numerator.coefficients(va)  # (V, q, r, M + 1)
    vals = np.moveaxis(
        np.polynomial.polynomial.polyval(x, np.moveaxis(num[..., ::-1], -1, 0)), -1, 1
    )
    smax = sigma_max(vals).max(axis=0)  # (F,)
    sv = singular_value_envelope(fam, f)
    return smax / sv.denominator_min


@PROPERTY
@given(
    seed=st.integers(0, 10_000),
    q=st.integers(1, 3),
    r=st.integers(1, 3),
    kn=st.integers(0, 5),
    kd=st.integers(0, 2),
    domain=st.sampled_from(["z", "s"]),
)
def test_singular_value_bound_is_never_below_a_member(seed, q, r, kn, kd, domain):
    fam = random_family(seed, q, r, kn, kd, domain)
    f = grid(fam, 25)
    exact = singular_value_envelope(fam, f)  # 2**kn <= 4096: exact
    bound = singular_value_envelope(fam, f, max_vertices=1)  # forced bounds and ascent
    a, b = fam.sample_members(60, seed=seed)
    va, vb = fam.vertex_members()
    g = fam.frequency_response(np.vstack([a, va]), np.vstack([b, vb]), f)
    members = sigma_max(g)  # (M, F)
    ok = ~exact.unbounded
    assert np.all(members[:, ok] <= exact.upper[ok] * (1 + 1e-9))
    assert np.all(exact.exact)
    assert np.array_equal(exact.upper, exact.attained)
    # exact: the vertex maximum (brute force), and attained by the reported member
    assert np.allclose(exact.upper[ok], _brute_sigma(fam, f)[ok], rtol=1e-10)
    for k in (0, 12, 24):
        if ok[k]:
            ak, bk = exact.member(k)
            got = sigma_max(fam.frequency_response(ak, bk, f[[k]]))[0]
            assert got == pytest.approx(exact.attained[k], rel=1e-9)
    # the bounds bracket the exact maximum
    assert np.all(bound.upper[ok] >= exact.upper[ok] * (1 - 1e-12))
    assert np.all(bound.attained[ok] <= exact.upper[ok] * (1 + 1e-12))


def test_singular_value_bound_with_many_coordinates():
    """Beyond 4096 vertices: a guaranteed bound above every seeded member, within a few %."""
    fam = random_family(11, 3, 2, 13, 2)
    f = grid(fam, 30)
    sv = singular_value_envelope(fam, f)
    assert not np.any(sv.exact[~sv.unbounded]) or sv.relative_gap == 0.0
    a, b = fam.sample_members(2000, seed=5)
    members = sigma_max(fam.frequency_response(a, b, f))
    ok = ~sv.unbounded
    assert np.all(members[:, ok] <= sv.upper[ok] * (1 + 1e-9))
    assert np.all(members[:, ok].max(axis=0) <= sv.attained[ok] * (1 + 1e-9))
    exact = singular_value_envelope(fam, f, max_vertices=2**13)
    assert np.all(sv.upper[ok] >= exact.upper[ok] * (1 - 1e-12))
    assert np.all(sv.attained[ok] <= exact.upper[ok] * (1 + 1e-12))
    assert sv.relative_gap < 0.2


def test_affine_sigma_max_small_cases():
    a0 = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    gens = np.array([[[[0.0, 1.0], [1.0, 0.0]], [[1.0, 0.0], [0.0, -1.0]]]])
    exact = affine_sigma_max(a0, gens)
    assert exact.upper[0] == pytest.approx(1 + np.sqrt(2), rel=1e-14)
    t = exact.vertex[0]
    assert sigma_max(a0[0] + np.tensordot(t, gens[0], 1)) == pytest.approx(exact.upper[0])
    linear = affine_sigma_max(np.zeros_like(a0), gens)  # A_0 = 0: symmetric enumeration
    assert linear.upper[0] == pytest.approx(np.sqrt(2), rel=1e-14)


def test_unbounded_singular_values_where_the_denominator_vanishes():
    data = mimo_example().to_dict()
    data["denominator"] = {
        "nominal": [1.0, -1.0],
        "basis": [[0.0, 1.0]],
        "lower": [-0.1],
        "upper": [0.1],
    }
    data["numerator"]["nominal"] = [
        [row[1:] for row in out] for out in data["numerator"]["nominal"]
    ]
    data["numerator"]["basis"] = [
        [[row[1:] for row in out] for out in e] for e in data["numerator"]["basis"]
    ]
    fam = MIMOFamily.from_dict(data)
    sv = singular_value_envelope(fam, [0.0, 1.0])
    assert sv.unbounded.tolist() == [True, False]
    assert sv.to_dict()["upper"][0] is None and sv.to_dict()["unbounded_frequency_hz"] == [0.0]


# ---------------------------------------------------------------------------- closed loop
def diagonal_family(da: float, db: float) -> MIMOFamily:
    num = np.zeros((2, 2, 3))
    num[0, 0] = [0.0, 1.0, 0.5]
    num[1, 1] = [0.0, 0.5, 0.2]
    basis = np.zeros((2, 2, 2, 3))
    basis[0, 0, 0] = [0.0, 1.0, 0.0]
    basis[1, 1, 1] = [0.0, 0.0, 1.0]
    den = AffinePolynomial(
        [1.0, -1.0, 0.5], [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], [-db, -db], [db, db]
    )
    num_p = AffineMatrixPolynomial(num, basis, [-da, -da], [da, da])
    return MIMOFamily("z", 1.0, ["u1", "u2"], ["y1", "y2"], num_p, den)


def diagonal_controller(g1: float, g2: float) -> MIMOController:
    return MIMOController("z", 1.0, [[[0.0, g1], [0.0, 0.0]], [[0.0, 0.0], [0.0, g2]]], [1.0, -0.2])


def test_diagonal_loops_multiply():
    fam, ctrl = diagonal_family(0.3, 0.05), diagonal_controller(0.2, 0.4)
    loops = [
        closed_loop_polynomial(fam.entry(0, 0), Controller("z", 1.0, [0.0, 0.2], [1.0, -0.2])),
        closed_loop_polynomial(fam.entry(1, 1), Controller("z", 1.0, [0.0, 0.4], [1.0, -0.2])),
    ]
    a, b = fam.sample_members(5, seed=4)
    for ai, bi in [fam.center(), *zip(a, b, strict=True)]:
        joint = np.concatenate([ai, bi])
        want = np.convolve(loops[0].coefficients(joint), loops[1].coefficients(joint))
        got = closed_loop_characteristic(fam, ctrl, ai, bi)
        assert np.allclose(got, want, rtol=0, atol=1e-13)
        roots = np.sort_complex(closed_loop_roots(fam, ctrl, ai, bi))
        assert np.allclose(roots, np.sort_complex(np.roots(want)), atol=1e-8)


@pytest.mark.parametrize(
    ("da", "db", "g1", "g2"),
    [(0.05, 0.02, 0.1, 0.1), (0.05, 0.02, 0.2, 0.2), (0.3, 0.05, 0.2, 0.2), (0.3, 0.05, 0.24, 0.1)],
)
def test_diagonal_verdicts_are_the_siso_verdicts(da, db, g1, g2):
    fam, ctrl = diagonal_family(da, db), diagonal_controller(g1, g2)
    siso = [
        family_stability(fam.entry(0, 0), Controller("z", 1.0, [0.0, g1], [1.0, -0.2])),
        family_stability(fam.entry(1, 1), Controller("z", 1.0, [0.0, g2], [1.0, -0.2])),
    ]
    both = all(s.robustly_stable for s in siso)
    res = mimo_closed_loop_stability(fam, ctrl)
    assert res.verdict in VERDICTS
    assert res.robustly_stable is both  # these cases are decided by the MIMO test
    if both:
        assert res.verdict == "robustly stable (proved)" and res.destabilizing_member is None
        assert res.certificate.proved and res.certificate.max_gain < 1
    else:
        m = res.destabilizing_member
        assert res.verdict == "not robustly stable (member found)" and m is not None
        assert fam.numerator.contains(m.numerator) and fam.denominator.contains(m.denominator)
        assert abs(m.unstable_root) > 1 and m.instability > 0
        # the member is unstable in one of the SISO loops
        joint = np.concatenate([m.numerator, m.denominator])
        unstable = [
            np.max(np.abs(np.roots(s.characteristic_family.coefficients(joint)))) > 1 for s in siso
        ]
        assert any(unstable)


def test_robustly_stable_by_construction():
    """A small box and a small gain: every sampled member is stable and the test proves it."""
    fam, ctrl = mimo_example(), mimo_example_controller()
    res = mimo_closed_loop_stability(fam, ctrl)
    assert res.verdict == "robustly stable (proved)"
    assert res.certificate.exact and res.certificate.max_gain < 0.6
    a, b = fam.sample_members(500, seed=1)
    assert np.max(np.abs(closed_loop_roots(fam, ctrl, a, b))) < 1
    assert res.to_dict()["certificate"]["proved"] is True
    json.dumps(res.to_dict(), allow_nan=False)


def test_destabilising_vertex():
    """The centre's loop is stable, but a vertex of the denominator box is not."""
    data = mimo_example().to_dict()
    data["denominator"]["lower"] = [-0.05, -0.2]
    data["denominator"]["upper"] = [0.05, 0.62]  # |poles|^2 = 0.45 + 0.62 > 1 at that vertex
    fam = MIMOFamily.from_dict(data)
    ctrl = mimo_example_controller()
    center = closed_loop_roots(fam, ctrl, *fam.center())
    assert np.max(np.abs(center)) < 1
    res = mimo_closed_loop_stability(fam, ctrl)
    assert res.verdict == "not robustly stable (member found)"
    m = res.destabilizing_member
    assert m.denominator[1] == pytest.approx(0.62)
    roots = closed_loop_roots(fam, ctrl, m.numerator, m.denominator)
    assert np.max(np.abs(roots)) == pytest.approx(abs(m.unstable_root))
    assert np.allclose(
        np.sort_complex(np.roots(m.characteristic)), np.sort_complex(roots), atol=1e-8
    )
    assert "root" in res.summary() and len(repr(res)) < 200


def test_undecided_is_reported_as_such():
    """Jury's triangle, widened: robustly stable (SISO margin 1.11), beyond the small-gain test."""
    den = AffinePolynomial([1.0, 0.5, 0.3], [[0, 1, 0], [0, 0, 1]], [-0.48, -0.24], [0.48, 0.24])
    fam = MIMOFamily("z", 1.0, ["u"], ["y"], AffineMatrixPolynomial([[[0.0, 0.0, 1e-3]]]), den)
    assert family_stability(fam.entry(0, 0), Controller("z", 1.0, [1.0], [1.0])).robustly_stable
    res = mimo_closed_loop_stability(fam, MIMOController("z", 1.0, [[[1.0]]], [1.0]))
    assert res.verdict == "undecided" and res.robustly_stable is None
    assert res.destabilizing_member is None and res.n_candidates > 0
    assert "not provable by this test" in res.certificate.reason


def test_unstable_centre_is_the_member_found():
    fam = mimo_example()
    strong = MIMOController(
        "z", 0.1, np.asarray(mimo_example_controller().numerator) * 20, [1.0, -0.5]
    )
    res = mimo_closed_loop_stability(fam, strong)
    assert res.verdict == "not robustly stable (member found)"
    assert res.certificate.reason == "the centre's closed loop is not stable"
    assert res.destabilizing_member.instability > 0


def test_continuous_closed_loop():
    fam = random_family(3, 2, 2, 2, 2, "s")
    k = MIMOController("s", None, 0.05 * np.eye(2)[:, :, None] * [1.0], [1.0, 2.0])
    res = mimo_closed_loop_stability(fam, k)
    a, b = fam.sample_members(300, seed=2)
    roots = closed_loop_roots(fam, k, a, b)
    if res.robustly_stable:
        assert np.max(roots.real) < 0
        assert res.certificate.sweep_limit > 0
    assert res.verdict == "robustly stable (proved)"
    big = MIMOController("s", None, -3.0 * np.eye(2)[:, :, None], [1.0, 2.0])  # positive feedback
    assert mimo_closed_loop_stability(fam, big).verdict == "not robustly stable (member found)"


# ---------------------------------------------------------------------------- the whole analysis
def test_analyze_family_mimo_result():
    fam, ctrl = mimo_example(), mimo_example_controller()
    res = analyze_family(fam, ctrl, np.linspace(0.0, 5.0, 51))
    assert isinstance(res, MIMOFamilyAnalysis)
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["inputs"] == ["u1", "u2"] and len(d["channels"]) == 6
    assert d["channels"][1]["output"] == "y1" and d["channels"][1]["input"] == "u2"
    assert "frequency_hz" not in d["channels"][0]
    assert d["closed_loop"]["verdict"] == "robustly stable (proved)"
    assert d["stability"]["robustly_stable"] is True
    assert d["singular_values"]["bound_frobenius"] == pytest.approx(0.01 * np.sqrt(6))
    assert repr(res).startswith("<MIMOFamilyAnalysis: 3 x 2 family") and len(repr(res)) < 200
    assert len(res.summary().splitlines()) == 3
    figs = res.figures("title")
    assert sorted(figs) == ["envelope", "root_clusters", "singular_values"]
    assert len(figs["envelope"].axes) == 6


def test_cli_analyze_mimo(tmp_path, run_cli):
    from intervalsysid.interval.mimo_examples import MIMO_EXAMPLE, MIMO_EXAMPLE_CONTROLLER

    family = tmp_path / "mimo.json"
    family.write_text(json.dumps(MIMO_EXAMPLE))
    controller = tmp_path / "k.json"
    controller.write_text(json.dumps(MIMO_EXAMPLE_CONTROLLER))
    out = tmp_path / "out"
    got = run_cli(
        "analyze",
        family,
        "--controller",
        controller,
        "--freq-hz",
        "0.1:5:40",
        "--log",
        "--out",
        out,
    )
    assert got.code == 0, got.err
    assert "closed loop robustly stable (proved)" in got.out
    names = sorted(p.name for p in out.iterdir())
    for stem in ("envelope", "singular_values", "root_clusters"):
        assert f"{stem}.png" in names and f"{stem}.svg" in names
    record = json.loads((out / "analysis.json").read_text())
    assert record["family"] == "mimo_example"
    assert record["controller"]["numerator"] == MIMO_EXAMPLE_CONTROLLER["numerator"]
    assert record["figures"] == ["envelope", "singular_values", "root_clusters"]
    assert record["closed_loop"]["verdict"] == "robustly stable (proved)"
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**MIMO_EXAMPLE, "inputs": ["u1"]}))
    got = run_cli("analyze", bad, "--out", tmp_path / "out2")
    assert got.code != 0 and "there are 1 inputs" in got.err
