"""The singular-value bound's fast paths: entry-sparse families, Gram forms, channel envelopes.

Every fast path is checked against the slow one it replaces or against exact enumeration:
it must bound the exact maximum from above (``upper``), be attained by the member it
reports (``attained``), and, where it claims exactness, equal it.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from intervalsysid.interval import (
    AffineMatrixPolynomial,
    AffinePolynomial,
    MIMOFamily,
    analyze_family,
    channel_envelopes,
    frequency_envelope,
    singular_value_envelope,
)
from intervalsysid.interval.mimo_analysis import ChannelEnvelope, channel_envelope
from intervalsysid.interval.sigma import (
    _entry_maxima,
    _enumerate,
    _enumerate_two,
    _top_vectors,
    affine_sigma_max,
    entrywise_sigma_max,
    sigma_max,
    sigma_max_upper_bound,
)

PROPERTY = settings(
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=40,
    suppress_health_check=[HealthCheck.too_slow],
)


def _complex(rng: np.random.Generator, *shape: int) -> np.ndarray:
    return rng.normal(size=shape) + 1j * rng.normal(size=shape)


def _dense(values: np.ndarray, entries: np.ndarray, q: int, r: int) -> np.ndarray:
    p, k = values.shape
    dense = np.zeros((p, k, q * r), dtype=complex)
    dense[:, np.arange(k), entries] = values
    return dense.reshape(p, k, q, r)


def _at(center: np.ndarray, gens: np.ndarray, t: np.ndarray) -> np.ndarray:
    return center + np.einsum("pk,pkqr->pqr", t, gens)


# ---------------------------------------------------------------------------- entry-sparse
@PROPERTY
@given(
    seed=st.integers(0, 10_000),
    q=st.integers(1, 4),
    r=st.integers(1, 3),
    k=st.integers(1, 11),
    spread=st.sampled_from([0.05, 0.5, 3.0]),
    zero_center=st.booleans(),
)
def test_entrywise_bounds_bracket_the_exact_maximum(seed, q, r, k, spread, zero_center):
    """Against every vertex: upper above, attained below and attained, exact when claimed."""
    rng = np.random.default_rng(seed)
    p = 5
    center = np.zeros((p, q, r), complex) if zero_center else _complex(rng, p, q, r)
    entries = rng.integers(0, q * r, size=k)
    values = spread * _complex(rng, p, k)
    gens = _dense(values, entries, q, r)
    exact = affine_sigma_max(center, gens).upper  # 2**k <= 4096: every vertex
    fast = entrywise_sigma_max(center, values, entries, max_vertices=1)
    general = affine_sigma_max(center, gens, max_vertices=1, structured=False)
    assert np.all(fast.upper >= exact * (1 - 1e-12))
    assert np.all(fast.attained <= exact * (1 + 1e-12))
    assert np.all(np.abs(fast.vertex) == 1.0)
    assert np.allclose(sigma_max(_at(center, gens, fast.vertex)), fast.attained, rtol=1e-12)
    # never looser than the cheap general bound (triangle / entrywise), itself below Frobenius
    cheap = sigma_max_upper_bound(center, gens)
    frobenius = np.sqrt(np.sum(_entry_maxima(center, gens) ** 2, axis=(1, 2)))
    assert np.all(fast.upper <= cheap * (1 + 1e-12))
    assert np.all(cheap <= frobenius * (1 + 1e-12))
    # the general path brackets it too
    assert np.all(general.upper >= exact * (1 - 1e-12))
    assert np.all(general.attained <= exact * (1 + 1e-12))
    if min(q, r) == 1:  # one row or column: the Gram bound is the maximum, and attained
        assert np.all(fast.exact)
        assert np.allclose(fast.upper, exact, rtol=1e-12)
    # through affine_sigma_max, the sparse structure is detected
    auto = affine_sigma_max(center, gens, max_vertices=1)
    assert np.array_equal(auto.upper, fast.upper) and np.array_equal(auto.attained, fast.attained)


def test_entrywise_many_coordinates_against_samples():
    """56 channels x 21 coordinates (the 28 x 2 structure-1 layout): a sample stays below."""
    rng = np.random.default_rng(3)
    q, r, per, p = 28, 2, 21, 3
    entries = np.repeat(np.arange(q * r), per)
    center = _complex(rng, p, q, r)
    values = 0.05 * _complex(rng, p, entries.size)
    got = entrywise_sigma_max(center, values, entries)
    t = np.where(rng.random((400, entries.size)) < 0.5, -1.0, 1.0)
    gens = _dense(values, entries, q, r)
    for i in range(p):
        mats = center[i] + np.einsum("nk,kqr->nqr", t, gens[i])
        assert np.max(sigma_max(mats)) <= got.attained[i] * (1 + 1e-12)
    assert np.all(got.upper >= got.attained) and np.all(got.upper <= got.attained * 1.2)
    member = _at(center, gens, got.vertex)
    assert np.allclose(sigma_max(member), got.attained, rtol=1e-12)


def test_entrywise_validation():
    from intervalsysid.errors import InputError

    with pytest.raises(InputError, match="must have shapes"):
        entrywise_sigma_max(np.zeros((2, 2, 2)), np.zeros((3, 1)), [0])
    with pytest.raises(InputError, match="flat indices"):
        entrywise_sigma_max(np.zeros((1, 2, 2)), np.zeros((1, 1)), [4])
    none = entrywise_sigma_max(np.ones((1, 2, 2)), np.zeros((1, 0)), [])
    assert none.upper[0] == pytest.approx(2.0) and none.exact.all()


# ---------------------------------------------------------------------------- small kernels
@pytest.mark.parametrize("shape", [(7, 5, 2), (7, 2, 5), (7, 2, 2), (7, 3, 3), (7, 1, 4)])
@pytest.mark.parametrize("scale", [1.0, 1e150, 1e-150])
def test_sigma_max_closed_form_is_the_svd(shape, scale):
    rng = np.random.default_rng(0)
    a = scale * _complex(rng, *shape)
    want = np.linalg.svd(a, compute_uv=False)[:, 0]
    assert np.allclose(sigma_max(a), want, rtol=1e-13)
    assert np.allclose(sigma_max(a.real), np.linalg.svd(a.real, compute_uv=False)[:, 0])
    u, v = _top_vectors(a)
    got = np.abs(np.einsum("pq,pqr,pr->p", np.conj(u), a, v))
    assert np.allclose(got, want, rtol=1e-12)
    assert sigma_max(np.zeros((2, 2, 3))).tolist() == [0.0, 0.0]


@pytest.mark.parametrize("shape", [(9, 6, 2), (9, 2, 4), (9, 2, 2)])
@pytest.mark.parametrize("zero_center", [False, True])
def test_gram_enumeration_bounds_the_vertex_maximum(shape, zero_center):
    """The partial bound's Gram forms: never below the exact vertex maximum, and close."""
    rng = np.random.default_rng(1)
    c = np.zeros(shape, complex) if zero_center else _complex(rng, *shape)
    g = 0.4 * _complex(rng, shape[0], 8, *shape[1:])
    exact, _ = _enumerate(c, g)
    bound = _enumerate_two(c, g)
    assert np.all(bound >= exact) and np.all(bound <= exact * (1 + 1e-11))


# ---------------------------------------------------------------------------- MIMO families
def channel_family(
    seed: int, q: int, r: int, per: int, domain: str = "z", zeros: int = 0, mixed: bool = False
) -> MIMOFamily:
    """Every basis element in one channel (structure 1 if not ``mixed``: unit coefficients;
    ``mixed``: a random polynomial per element, like the calibrated families), ``zeros``
    basis elements that are zero everywhere, a shared stable denominator of degree 2."""
    rng = np.random.default_rng(seed)
    if domain == "z":
        den0 = np.real(np.poly([0.6 + 0.5j, 0.6 - 0.5j]))
    else:
        den0 = np.real(np.poly([-0.3 + 2j, -0.3 - 2j]))
    n = 2
    num = np.concatenate([np.zeros((q, r, 1)), rng.normal(size=(q, r, n))], axis=2)
    basis = []
    for e in range(q * r):
        for c in range(per):
            b = np.zeros((q, r, n + 1))
            if mixed:
                b[e // r, e % r, 1:] = rng.normal(size=n)
            else:
                b[e // r, e % r, 1 + c % n] = 1.0
            basis.append(b)
    basis += [np.zeros((q, r, n + 1))] * zeros
    k = len(basis)
    hw = 0.05 + 0.1 * rng.random(k)
    dbasis = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    return MIMOFamily(
        domain,
        0.1 if domain == "z" else None,
        [f"u{j}" for j in range(r)],
        [f"y{i}" for i in range(q)],
        AffineMatrixPolynomial(num, np.array(basis), -hw, hw),
        AffinePolynomial(den0, dbasis, [-0.01, -0.01], [0.01, 0.01]),
    )


def _grid(fam: MIMOFamily, n: int) -> np.ndarray:
    return np.linspace(0.0, 0.5 / fam.dt, n) if fam.domain == "z" else np.geomspace(0.01, 3, n)


@PROPERTY
@given(
    seed=st.integers(0, 10_000),
    q=st.integers(1, 3),
    r=st.integers(1, 3),
    domain=st.sampled_from(["z", "s"]),
    mixed=st.booleans(),
)
def test_structured_envelope_against_the_general_path(seed, q, r, domain, mixed):
    """Structured and general paths both bracket the exact maximum (all vertices)."""
    per = max(1, 12 // (q * r))  # at most 12 coordinates: exactly enumerable
    fam = channel_family(seed, q, r, per, domain, zeros=1, mixed=mixed)
    f = _grid(fam, 15)
    kn = fam.n_params[0]
    exact = singular_value_envelope(fam, f, max_vertices=2**kn)
    fast = singular_value_envelope(fam, f, max_vertices=1)
    slow = singular_value_envelope(fam, f, max_vertices=1, structured=False)
    ok = ~exact.unbounded
    assert np.all(exact.exact)
    for sv in (fast, slow):
        assert np.all(sv.upper[ok] >= exact.upper[ok] * (1 - 1e-12))
        assert np.all(sv.attained[ok] <= exact.upper[ok] * (1 + 1e-12))
        for i in (0, 7, 14):
            if ok[i]:
                a, b = sv.member(i)
                assert fam.numerator.contains(a) and fam.denominator.contains(b)
                got = sigma_max(fam.frequency_response(a, b, f[[i]]))[0]
                assert got == pytest.approx(sv.attained[i], rel=1e-9)
    assert np.all(fast.upper[ok] <= slow.upper[ok] * 1.2)
    if min(q, r) == 1:
        assert np.all(fast.exact[ok])


def test_structured_envelope_with_many_coordinates():
    """A 4 x 2 structure-1 family with 48 coordinates: no member above, gap small."""
    fam = channel_family(5, 4, 2, 6)
    f = _grid(fam, 20)
    sv = singular_value_envelope(fam, f)
    slow = singular_value_envelope(fam, f, structured=False)
    a, b = fam.sample_members(1000, seed=2)
    va = np.where(np.random.default_rng(0).random((1000, a.shape[1])) < 0.5, -1, 1)
    a = np.vstack([a, fam.numerator.center + va * fam.numerator.half_width])
    b = np.vstack([b, np.broadcast_to(fam.denominator.center, (1000, 2))])
    members = sigma_max(fam.frequency_response(a, b, f))
    ok = ~sv.unbounded
    for s in (sv, slow):
        assert np.all(members[:, ok] <= s.upper[ok] * (1 + 1e-9))
        assert np.all(members[:, ok].max(axis=0) <= s.attained[ok] * (1 + 1e-9))
    assert sv.relative_gap < 0.05
    assert np.all(sv.upper[ok] <= slow.upper[ok] * (1 + 1e-12))


def test_channel_envelopes_drop_zero_polynomials_exactly():
    """Bit for bit the envelope of the channel's own family; members in full coordinates."""
    fam = channel_family(2, 3, 2, 3, zeros=2)
    f = _grid(fam, 30)
    env = channel_envelopes(fam, f)
    attrs = (
        "magnitude_lower",
        "magnitude_upper",
        "phase_lower_deg",
        "phase_upper_deg",
        "unbounded",
        "center_response",
        "numerator_max",
        "numerator_min",
        "denominator_max",
        "denominator_min",
    )
    for i in range(3):
        for j in range(2):
            e = env[i][j]
            assert isinstance(e, ChannelEnvelope) and e.reduced is not None
            assert e.reduced.numerator.n_params == 3  # its own three coordinates
            one = channel_envelope(fam, f"y{i}", f"u{j}", f)
            own = frequency_envelope(e.reduced, f)
            full = frequency_envelope(fam.entry(i, j), f)
            for attr in attrs:
                assert np.array_equal(getattr(e, attr), getattr(one, attr), equal_nan=True)
                assert np.array_equal(getattr(e, attr), getattr(own, attr), equal_nan=True)
            assert np.allclose(e.magnitude_upper, full.magnitude_upper, rtol=1e-12)
            assert np.allclose(e.magnitude_lower, full.magnitude_lower, rtol=1e-12)
            ua, _ = e.upper_coords
            assert ua.shape == (f.size, fam.n_params[0])
            for k in (0, 11, 29):
                for which, value in (("upper", e.magnitude_upper), ("lower", e.magnitude_lower)):
                    a, b = e.member(k, which)
                    assert fam.numerator.contains(a)
                    got = abs(fam.frequency_response(a, b, f[[k]])[0, i, j])
                    assert got == pytest.approx(value[k], rel=1e-9, abs=1e-15)
                assert np.array_equal(e.member(k)[0], ua[k])


def test_continuous_structure1_analysis_round_trip():
    """The whole analysis of a continuous structure-1 family: JSON-ready, members attain."""
    import json

    fam = channel_family(9, 3, 2, 4, "s", zeros=1, mixed=True)
    f = _grid(fam, 25)
    res = analyze_family(fam, frequency_hz=f)
    json.dumps(res.to_dict(), allow_nan=False)
    sv = res.singular_values
    assert np.all(sv.upper >= sv.attained) and sv.relative_gap < 0.1
    a, b = sv.member(12)
    assert sigma_max(fam.frequency_response(a, b, f[[12]]))[0] == pytest.approx(
        sv.attained[12], rel=1e-9
    )
