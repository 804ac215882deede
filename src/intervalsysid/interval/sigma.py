"""The largest singular value of an affine matrix family over a box: exact or bounded.

For ``A(t) = A_0 + sum_i t_i A_i``, ``t in [-1, 1]^k`` (complex ``q x r`` matrices, one
family per point), ``sigma_max(A(t))`` is a norm of an affine function of ``t``, hence convex
in ``t``: its maximum over the box is attained at a vertex.  :func:`affine_sigma_max` returns,
per point,

* ``upper``: a guaranteed upper bound of ``max_t sigma_max(A(t))``;
* ``attained``: ``sigma_max(A(t*))`` at a vertex ``t*`` it returns (a lower bound, attained);
* ``exact``: whether the two agree (to rounding).

With ``2**k <= max_vertices`` (4096 by default) every vertex is evaluated and both are the
exact maximum.  Otherwise ``upper`` is the least of

* the triangle inequality ``sigma_max(A_0) + sum_i sigma_max(A_i)``,
* the entrywise bound ``sigma_max(M)``, ``M_jl = max_t |A(t)_jl|``, each entry's largest
  modulus over the box exact (the entry's values form a zonotope; its largest modulus is at
  a vertex, :mod:`~intervalsysid.interval.valueset`); ``sigma_max(A) <= sigma_max(|A|) <=
  sigma_max(M)``, and it is never above the Frobenius bound ``sqrt(sum_jl M_jl^2)``,
* a partial enumeration: the 10 generators of largest norm enumerated (1024 vertices; with
  two columns or rows from the ``2 x 2`` Gram forms, with a rounding allowance) plus the
  bound of the rest,

and ``attained`` comes from a cheap ascent: from the top singular vectors ``u, v`` of the
current ``A(t)``, ``t_i = sign(Re(u^H A_i v))`` maximises the linear lower bound
``Re(u^H A(t) v)``, so every step does not decrease ``sigma_max``; it is started from the
centre's singular vectors, from a few seeded vertices and from the neighbouring points'
best vertices (the points are usually a frequency grid), then greedy single-sign flips.

When every generator has one nonzero entry (the numerator of a structure-1 or calibrated
MIMO family: each coordinate belongs to one channel), :func:`entrywise_sigma_max` works on
the entries instead: the box is a product of the entries' boxes, every entry ranges over its
own polygon independently, the bound is the smaller of a Gram bound (exact per-entry
maxima on the diagonal of ``A^H A``, the centre plus per-entry radii off it) and
``sigma_max(A_0) + sigma_max(R)``, and the ascent moves entries between their polygons'
vertices (``O(q r)`` per step, not ``O(k q r)``).  The gap between ``upper`` and
``attained`` is stated in ``docs/interval.md`` ("The singular-value bound") and printed by
``benchmarks/bench_mimo_analysis.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval.valueset import _VertexCoords, zonotope_vertices

__all__ = [
    "SigmaMaxBounds",
    "affine_sigma_max",
    "entrywise_sigma_max",
    "sigma_max",
    "sigma_max_upper_bound",
]

MAX_EXACT_VERTICES = 4096
"""Largest number of box vertices enumerated for the exact maximum."""

_CHUNK_MATRICES = 1 << 16
"""Matrices per batched singular-value call (bounded memory)."""


def sigma_max(matrices: ArrayLike) -> NDArray[np.float64]:
    """Largest singular value of each matrix of a stack ``(..., q, r)``.

    A row or column is its 2-norm; with ``min(q, r) == 2`` the largest eigenvalue of the
    ``2 x 2`` Gram matrix in closed form (each matrix scaled by its largest modulus first, so
    nothing overflows; the largest singular value is well conditioned, relative error a few
    ``eps``); otherwise batched singular values.

    Examples
    --------
    >>> sigma_max([[[3.0, 0.0], [0.0, 4.0]], [[1.0, 1.0], [1.0, 1.0]]]).tolist()
    [4.0, 2.0]
    """
    m = np.asarray(matrices)
    if m.shape[-1] == 1 or m.shape[-2] == 1:
        return np.asarray(np.sqrt(np.sum(np.abs(m) ** 2, axis=(-2, -1))))
    if min(m.shape[-2:]) == 2:
        return _sigma_max_two(m)
    flat = m.reshape(-1, *m.shape[-2:])
    out = np.empty(flat.shape[0])
    for start in range(0, flat.shape[0], _CHUNK_MATRICES):
        block = flat[start : start + _CHUNK_MATRICES]
        out[start : start + _CHUNK_MATRICES] = np.linalg.svd(block, compute_uv=False)[:, 0]
    return out.reshape(m.shape[:-2])


def _sigma_max_two(m: NDArray[Any]) -> NDArray[np.float64]:
    """``sigma_max`` of ``(..., q, 2)`` or ``(..., 2, r)`` stacks: the 2 x 2 Gram matrix."""
    if m.shape[-2] == 2 and m.shape[-1] != 2:
        m = np.swapaxes(m, -1, -2)
    flat = m.reshape(-1, *m.shape[-2:])
    out = np.empty(flat.shape[0])
    step = max(1, _CHUNK_MATRICES * 8 // max(flat.shape[1], 1))
    for start in range(0, flat.shape[0], step):
        block = flat[start : start + step]
        scale = np.max(np.abs(block), axis=(1, 2))
        scale = np.where(scale > 0, scale, 1.0)
        b = block / scale[:, None, None]
        x, y = b[:, :, 0], b[:, :, 1]
        a = np.einsum("pi,pi->p", x.real, x.real) + np.einsum("pi,pi->p", x.imag, x.imag)
        d = np.einsum("pi,pi->p", y.real, y.real) + np.einsum("pi,pi->p", y.imag, y.imag)
        off = np.abs(np.einsum("pi,pi->p", np.conj(x), y)) if np.iscomplexobj(b) else None
        if off is None:
            off = np.abs(np.einsum("pi,pi->p", x, y))
        lam = 0.5 * (a + d) + np.hypot(0.5 * (a - d), off)
        out[start : start + step] = scale * np.sqrt(lam)
    return out.reshape(m.shape[:-2])


def _top_vectors(
    mats: NDArray[np.complex128],
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Top singular vectors ``u`` ``(P, q)`` and ``v`` ``(P, r)``: ``u^H A v ~ sigma_max``.

    For the ascent's directions only (the values are always evaluated afresh): with two
    columns (or rows) the top eigenvector of the ``2 x 2`` Gram matrix in closed form,
    otherwise a batched SVD.
    """
    _, q, r = mats.shape
    if r != 2 and q == 2:
        v, u = _top_vectors(np.conj(np.swapaxes(mats, 1, 2)))
        return u, v
    if r != 2:
        uu, _, vh = np.linalg.svd(mats, full_matrices=False)
        return uu[:, :, 0], np.conj(vh[:, 0, :])
    scale = np.max(np.abs(mats), axis=(1, 2))
    m = mats / np.where(scale > 0, scale, 1.0)[:, None, None]
    x, y = m[:, :, 0], m[:, :, 1]
    a = np.sum(x.real**2 + x.imag**2, axis=1)
    d = np.sum(y.real**2 + y.imag**2, axis=1)
    b = np.sum(np.conj(x) * y, axis=1)
    lam = 0.5 * (a + d) + np.hypot(0.5 * (a - d), np.abs(b))
    # Two expressions of the eigenvector of [[a, b], [conj b, d]]: the better conditioned.
    first = np.stack([b, (lam - a) + 0j], axis=1)
    second = np.stack([(lam - d) + 0j, np.conj(b)], axis=1)
    n1, n2 = np.linalg.norm(first, axis=1), np.linalg.norm(second, axis=1)
    v = np.where((n1 >= n2)[:, None], first, second)
    nv = np.maximum(n1, n2)
    v = np.where((nv > 0)[:, None], v / np.where(nv > 0, nv, 1.0)[:, None], [1.0 + 0j, 0j])
    u = np.einsum("pqr,pr->pq", m, v)
    nu = np.linalg.norm(u, axis=1)
    e1 = np.zeros(q, dtype=complex)
    e1[0] = 1.0
    u = np.where((nu > 0)[:, None], u / np.where(nu > 0, nu, 1.0)[:, None], e1)
    return u, v


@dataclass(frozen=True, eq=False)
class SigmaMaxBounds:
    """Bounds of ``max_t sigma_max(A_0 + sum_i t_i A_i)`` over ``t in [-1, 1]^k``, per point.

    Attributes
    ----------
    upper : ndarray, shape (P,)
        Guaranteed upper bound.
    attained : ndarray, shape (P,)
        ``sigma_max(A(t*))`` at the returned vertex (a lower bound that is attained).
    vertex : ndarray, shape (P, k)
        ``t*``, entries +-1.
    exact : ndarray of bool, shape (P,)
        Every vertex was evaluated (or the bounds met): ``upper`` is the maximum.

    Examples
    --------
    >>> b = affine_sigma_max(np.eye(2)[None], np.array([[[[0.5, 0.0], [0.0, 0.0]]]]))
    >>> b.upper.round(12).tolist(), b.attained.round(12).tolist(), b.exact.tolist()
    ([1.5], [1.5], [True])
    """

    upper: NDArray[np.float64]
    attained: NDArray[np.float64]
    vertex: NDArray[np.float64]
    exact: NDArray[np.bool_]


def _entry_maxima(
    center: NDArray[np.complex128], gens: NDArray[np.complex128]
) -> NDArray[np.float64]:
    """``max_t |A(t)_jl|`` per point and entry ``(P, q, r)``: exact (zonotope vertices)."""
    p, k, q, r = gens.shape
    c = center.reshape(p * q * r)
    g = np.moveaxis(gens, 1, -1).reshape(p * q * r, k)
    out = np.empty(p * q * r)
    step = max(1, _CHUNK_MATRICES * 4 // max(k, 1))
    for s in range(0, c.size, step):
        v, _, _ = zonotope_vertices(c[s : s + step], g[s : s + step])
        out[s : s + step] = np.max(np.abs(v), axis=1)
    return out.reshape(p, q, r)


def sigma_max_upper_bound(center: ArrayLike, generators: ArrayLike) -> NDArray[np.float64]:
    """The cheap guaranteed upper bound of :func:`affine_sigma_max` (no vertex, no ascent).

    The smaller of the triangle inequality ``sigma_max(A_0) + sum_i sigma_max(A_i)`` and the
    entrywise bound ``sigma_max(M)``, ``M_jl = max_t |A(t)_jl|`` (exact per entry: zonotope
    vertices).  The entrywise bound holds because ``sigma_max(A) <= sigma_max(|A|)`` and
    ``sigma_max`` of a nonnegative matrix does not decrease when its entries grow; it is never
    above the Frobenius bound ``sqrt(sum_jl M_jl^2)``.

    Examples
    --------
    >>> a0 = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    >>> gens = np.array([[[[0.0, 1.0], [1.0, 0.0]], [[1.0, 0.0], [0.0, -1.0]]]])
    >>> float(sigma_max_upper_bound(a0, gens)[0])  # triangle 1 + 1 + 1; exact 1 + sqrt(2)
    3.0
    """
    c = np.asarray(center, dtype=complex)
    g = np.asarray(generators, dtype=complex)
    if g.shape[1] == 0:
        return sigma_max(c)
    tri = sigma_max(c) + sigma_max(g).sum(axis=1)
    return np.minimum(tri, sigma_max(_entry_maxima(c, g)))


def _enumerate(
    center: NDArray[np.complex128], gens: NDArray[np.complex128]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact maximum over all ``2**k`` vertices: values ``(P,)`` and vertices ``(P, k)``."""
    p, k, q, r = gens.shape
    linear = not np.any(center)
    # A linear family (A_0 = 0) is symmetric in t: half the vertices suffice.
    n = 2 ** (k - 1) if linear and k > 0 else 2**k
    bits = (np.arange(n)[:, None] >> np.arange(k)[None, :]) & 1
    signs = np.where(bits == 1, 1.0, -1.0)  # (V, k)
    best = np.full(p, -np.inf)
    arg = np.zeros(p, dtype=np.intp)
    per = max(1, _CHUNK_MATRICES // max(n, 1))
    for s in range(0, p, per):
        g = gens[s : s + per]
        pc = g.shape[0]
        # One product for the chunk: (V, k) @ (k, Pc q r); many small batched products are
        # slow (and slower still with several BLAS threads).
        flat = np.moveaxis(g, 1, 0).reshape(k, pc * q * r)
        mats = center[s : s + per, None] + np.moveaxis((signs @ flat).reshape(n, pc, q, r), 0, 1)
        vals = sigma_max(mats)  # (Pc, V)
        i = np.argmax(vals, axis=1)
        best[s : s + per] = np.take_along_axis(vals, i[:, None], axis=1)[:, 0]
        arg[s : s + per] = i
    return best, signs[arg]


def _combine(
    center: NDArray[np.complex128], gens: NDArray[np.complex128], t: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """``A_0 + sum_i t_i A_i`` per point: ``(P, q, r)``."""
    p, k, q, r = gens.shape
    return center + np.einsum("pk,pke->pe", t, gens.reshape(p, k, q * r)).reshape(p, q, r)


def _ascent(
    center: NDArray[np.complex128],
    gens: NDArray[np.complex128],
    t: NDArray[np.float64],
    iterations: int = 30,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sign iterations ``t_i = sign(Re(u^H A_i v))`` from the vertices ``t`` ``(P, k)``.

    Each point iterates until its signs stop changing (at most ``iterations`` steps); the
    points still moving are the only ones evaluated.
    """
    p, k, q, r = gens.shape
    flat = gens.reshape(p, k, q * r)
    t = t.copy()
    active = np.arange(p)
    for _ in range(iterations):
        if active.size == 0:
            break
        g = flat[active]
        u, v = _top_vectors(_combine(center[active], gens[active], t[active]))
        w = (np.conj(u)[:, :, None] * v[:, None, :]).reshape(-1, q * r)
        proj = np.einsum("pke,pe->pk", g, w).real
        new = np.where(proj >= 0.0, 1.0, -1.0)
        moved = np.any(new != t[active], axis=1)
        t[active] = new
        active = active[moved]
    return sigma_max(_combine(center, gens, t)), t


def _partial_bound(
    center: NDArray[np.complex128], gens: NDArray[np.complex128], vertices: int
) -> NDArray[np.float64]:
    """Exact maximum over the largest generators, plus a bound of the rest.

    With ``E`` the ``log2(vertices)`` generators of largest norm (per point) and ``R`` the
    rest, ``max sigma(A_0 + A_E + A_R) <= max sigma(A_0 + A_E) + max sigma(A_R)``; the first
    term is enumerated, the second bounded (triangle / entrywise).
    """
    p, k = gens.shape[:2]
    m = min(k, int(np.log2(max(vertices, 1))))
    if m <= 0:
        return np.full(p, np.inf)
    order = np.argsort(-sigma_max(gens), axis=1, kind="stable")
    big = np.take_along_axis(gens, order[:, :m, None, None], axis=1)
    rest = np.take_along_axis(gens, order[:, m:, None, None], axis=1)
    head = _enumerate_two(center, big) if 2 in center.shape[1:] else _enumerate(center, big)[0]
    tail = sigma_max_upper_bound(np.zeros_like(center), rest) if k > m else np.zeros(p)
    return head + tail


def _enumerate_two(
    center: NDArray[np.complex128], gens: NDArray[np.complex128]
) -> NDArray[np.float64]:
    """An upper bound of the vertex maximum for two columns (or rows), from Gram forms.

    With ``X = [A_0, A_1, ..., A_k]`` and ``s = (1, t)``, column ``j`` of ``A(t)`` is
    ``X_j s``, so the ``2 x 2`` Gram matrix of ``A(t)`` has entries ``s^T (X_j^H X_l) s``:
    ``(k + 1)^2`` products per vertex and entry instead of forming every vertex matrix.
    The forms are evaluated with a rounding allowance (``(n + 2 k + 8) eps`` times the
    squared sum of the columns' norms, which bounds the sum of the terms' moduli; ``n`` the
    columns' length), so this bounds the exact maximum from above; it is not an attained
    value.
    """
    k, r = gens.shape[1], gens.shape[3]
    x = np.concatenate([center[:, None], gens], axis=1)  # (P, k + 1, q, r)
    if r != 2:
        x = np.conj(np.swapaxes(x, 2, 3))  # rows: A A^H has the same largest eigenvalue
    scale = np.max(np.abs(x), axis=(1, 2, 3))
    x = x / np.where(scale > 0, scale, 1.0)[:, None, None, None]
    c0, c1 = x[..., 0], x[..., 1]  # (P, k + 1, n)
    q00 = np.einsum("pin,pjn->pij", np.conj(c0), c0).real
    q11 = np.einsum("pin,pjn->pij", np.conj(c1), c1).real
    q01 = np.einsum("pin,pjn->pij", np.conj(c0), c1)
    bits = (np.arange(2**k)[:, None] >> np.arange(k)[None, :]) & 1
    sv = np.concatenate([np.ones((2**k, 1)), np.where(bits == 1, 1.0, -1.0)], axis=1)
    a = np.einsum("vi,pij,vj->pv", sv, q00, sv, optimize=True)
    d = np.einsum("vi,pij,vj->pv", sv, q11, sv, optimize=True)
    b = np.abs(np.einsum("vi,pij,vj->pv", sv, q01, sv, optimize=True))
    size0 = np.sum(np.linalg.norm(c0, axis=2), axis=1)
    size1 = np.sum(np.linalg.norm(c1, axis=2), axis=1)
    n = c0.shape[2]
    slack = ((n + 2 * k + 8) * np.finfo(float).eps * (size0 + size1) ** 2)[:, None]
    lam = 0.5 * (a + d) + np.hypot(0.5 * (a - d), b) + 2.0 * slack
    return np.sqrt(np.max(lam, axis=1)) * scale


def _flips(
    center: NDArray[np.complex128],
    gens: NDArray[np.complex128],
    t: NDArray[np.float64],
    val: NDArray[np.float64],
    rounds: int = 3,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Greedy single-sign flips after the ascent: take the best improving flip, repeat."""
    for _ in range(rounds):
        base = _combine(center, gens, t)
        # Flipping t_i changes A by -2 t_i A_i.
        cand = base[:, None] - 2.0 * t[:, :, None, None] * gens
        vals = sigma_max(cand)  # (P, k)
        i = np.argmax(vals, axis=1)
        best = np.take_along_axis(vals, i[:, None], axis=1)[:, 0]
        better = best > val * (1.0 + 1e-15)
        if not np.any(better):
            break
        rows = np.flatnonzero(better)
        t = t.copy()
        t[rows, i[rows]] *= -1.0
        val = np.where(better, best, val)
    return val, t


def _entry_sparse(
    generators: NDArray[np.complex128],
) -> tuple[NDArray[np.complex128], NDArray[np.intp]] | None:
    """``(values (P, k), entries (k,))`` if every generator has at most one nonzero entry."""
    p, k, q, r = generators.shape
    nz = np.any(generators != 0, axis=0).reshape(k, q * r)
    if np.any(nz.sum(axis=1) > 1):
        return None
    entries = np.argmax(nz, axis=1)
    values = generators.reshape(p, k, q * r)[:, np.arange(k), entries]
    return values, entries


def affine_sigma_max(
    center: ArrayLike,
    generators: ArrayLike,
    *,
    max_vertices: int = MAX_EXACT_VERTICES,
    partial_vertices: int = 1024,
    starts: int = 4,
    seed: int = 0,
    structured: bool = True,
    sweeps: int = 1,
) -> SigmaMaxBounds:
    """Bounds of the largest singular value of ``A_0 + sum_i t_i A_i`` over ``[-1, 1]^k``.

    Parameters
    ----------
    center : array_like, shape (P, q, r)
        ``A_0`` at each of ``P`` points.
    generators : array_like, shape (P, k, q, r)
        ``A_i`` at each point.
    max_vertices : int
        Enumerate every vertex (exact) when ``2**k`` is at most this.
    partial_vertices : int
        Otherwise the upper bound also enumerates the ``log2(partial_vertices)`` largest
        generators and bounds the rest (0: no partial enumeration).
    starts : int
        Seeded random vertices the ascent starts from, besides the centre's direction.
    sweeps : int
        Rounds of starts from the neighbouring points' best vertices (each way).
    structured : bool
        When every generator has a single nonzero entry (at every point), use
        :func:`entrywise_sigma_max` with its defaults (False: the general path, for
        comparison).

    Returns
    -------
    SigmaMaxBounds

    Examples
    --------
    >>> a0 = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    >>> gens = np.array([[[[0.0, 1.0], [1.0, 0.0]], [[1.0, 0.0], [0.0, -1.0]]]])
    >>> exact = affine_sigma_max(a0, gens)
    >>> round(float(exact.upper[0]), 12), exact.exact.tolist()
    (2.414213562373, [True])
    >>> bound = affine_sigma_max(a0, gens, max_vertices=1)  # no enumeration: bounds
    >>> bool(bound.upper[0] >= exact.upper[0] >= bound.attained[0])
    True
    """
    c = np.asarray(center, dtype=complex)
    g = np.asarray(generators, dtype=complex)
    if c.ndim != 3 or g.ndim != 4 or g.shape[0] != c.shape[0] or g.shape[2:] != c.shape[1:]:
        raise InputError(
            f"centre {c.shape} and generators {g.shape} must have shapes (P, q, r) and (P, k, q, r)"
        )
    p, k = g.shape[:2]
    if k == 0:
        val = sigma_max(c)
        return SigmaMaxBounds(val, val.copy(), np.zeros((p, 0)), np.ones(p, dtype=bool))
    if 2**k <= max_vertices:
        val, vert = _enumerate(c, g)
        return SigmaMaxBounds(val, val.copy(), vert, np.ones(p, dtype=bool))
    sparse = _entry_sparse(g) if structured else None
    if sparse is not None:
        return entrywise_sigma_max(c, sparse[0], sparse[1], max_vertices=max_vertices, seed=seed)
    upper = np.minimum(sigma_max_upper_bound(c, g), _partial_bound(c, g, partial_vertices))
    # Ascent from the centre's top singular direction (the largest generator's when A_0 = 0).
    u, v = _top_vectors(np.where(np.any(c != 0, axis=(1, 2))[:, None, None], c, g[:, 0]))
    w = (np.conj(u)[:, :, None] * v[:, None, :]).reshape(p, -1)
    proj = np.einsum("pke,pe->pk", g.reshape(p, k, -1), w).real
    best, vert = _ascent(c, g, np.where(proj >= 0.0, 1.0, -1.0))
    rng = np.random.default_rng(seed)
    firsts = [np.where(rng.random((p, k)) < 0.5, -1.0, 1.0) for _ in range(int(starts))]
    for t0 in firsts:
        val, t = _ascent(c, g, t0)
        better = val > best
        best = np.where(better, val, best)
        vert = np.where(better[:, None], t, vert)
    # The neighbouring points' best vertices (the coordinates are shared along a grid).
    for _ in range(int(sweeps) if p > 1 else 0):
        for shift in (1, -1):
            val, t = _ascent(c, g, np.roll(vert, shift, axis=0))
            better = val > best
            best = np.where(better, val, best)
            vert = np.where(better[:, None], t, vert)
    best, vert = _flips(c, g, vert, best)
    upper = np.maximum(upper, best)  # the bound holds exactly; rounding may not
    exact = upper <= best * (1.0 + 1e-12)
    return SigmaMaxBounds(upper, best, vert, exact)


# ---------------------------------------------------------------------------- entry-sparse
def _layout(entries: NDArray[np.intp], n_entries: int) -> tuple[NDArray[np.intp], int]:
    """Slot of each generator within its entry, and the most generators of one entry."""
    k = entries.size
    counts = np.bincount(entries, minlength=n_entries)
    width = max(int(counts.max(initial=0)), 1)
    order = np.argsort(entries, kind="stable")
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slot = np.empty(k, dtype=np.intp)
    slot[order] = np.arange(k) - first[entries[order]]
    return slot, width


def _sparse_ascent(
    offset: NDArray[np.float64],
    verts: NDArray[np.complex128],
    normals: NDArray[np.float64],
    m: NDArray[np.intp],
    shape: tuple[int, int],
    iterations: int,
) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
    """The sign ascent on the entries' polygons, by vertex index.

    ``verts`` ``(P, E, V)``: each entry's polygon (counter-clockwise), ``normals`` the angles
    of its edges' outward normals relative to the first (increasing in ``[0, 2 pi)``),
    ``offset`` ``(P, E)`` the first normal's angle, ``m`` ``(P, E)`` the starting vertices.
    Given the top singular vectors ``u, v`` of the current matrix, entry ``e = (i, j)``
    moves to the vertex maximising ``Re(conj(u_i) v_j z)`` (the one whose normal cone holds
    the direction ``conj(conj(u_i) v_j)``), which is what ``t_k = sign(Re(u^H A_k v))`` does
    to the entry's generators; so no step decreases ``sigma_max`` (up to rounding).
    Returns the values and the vertices.
    """
    q, r = shape
    p, n_e, nv = verts.shape
    m = m.copy()
    flat_v = verts.reshape(p * n_e, nv)
    flat_n = normals.reshape(p * n_e, nv)
    cols = np.arange(n_e)[None, :]
    active = np.arange(p)
    for _ in range(iterations):
        if active.size == 0:
            break
        rows = (active[:, None] * n_e + cols).reshape(-1)
        mats = flat_v[rows, m[active].reshape(-1)].reshape(-1, q, r)
        u, v = _top_vectors(mats)
        w = (np.conj(u)[:, :, None] * v[:, None, :]).reshape(-1)
        # Direction conj(w), as an angle relative to the first outward normal; the vertex
        # is the number of normals below it (a binary search on the sorted normals).
        psi = np.mod(-np.angle(w) - offset[active].reshape(-1), 2.0 * np.pi)
        lo = np.zeros(rows.size, dtype=np.intp)
        hi = np.full(rows.size, nv, dtype=np.intp)
        while True:
            open_ = lo < hi
            if not np.any(open_):
                break
            mid = (lo + hi) // 2
            below = flat_n[rows, np.minimum(mid, nv - 1)] < psi
            lo = np.where(open_ & below, mid + 1, lo)
            hi = np.where(open_ & ~below, mid, hi)
        new = (lo % nv).reshape(-1, n_e)
        moved = np.any(new != m[active], axis=1)
        m[active] = new
        active = active[moved]
    mats = np.take_along_axis(verts, m[:, :, None], axis=2).reshape(p, q, r)
    return sigma_max(mats), m


def entrywise_sigma_max(
    center: ArrayLike,
    values: ArrayLike,
    entries: ArrayLike,
    *,
    max_vertices: int = MAX_EXACT_VERTICES,
    starts: int = 0,
    seed: int = 0,
    iterations: int = 30,
    sweeps: int = 2,
) -> SigmaMaxBounds:
    """:func:`affine_sigma_max` for generators that each live in one entry of the matrix.

    ``A(t) = A_0 + sum_i t_i values_i E_(entries_i)``, ``E_e`` the unit matrix of entry ``e``
    (flat index ``row * r + column``): the numerator of a MIMO family whose every basis
    element belongs to one channel (structure 1, the calibrated families).  The box is then
    a product of the entries' boxes, entry ``e`` ranges over its own zonotope ``Z_e`` (a
    polygon, exact: :mod:`~intervalsysid.interval.valueset`), independently of the others,
    and (with ``c_e`` the centre, ``M_e = max |Z_e|``, ``R_e = max |Z_e - c_e|``):

    * ``upper`` is the smaller of ``sigma_max(A_0) + sigma_max(R)`` (``A - A_0`` has entries
      of modulus at most ``R_e``) and the Gram bound ``sqrt(lambda_max(B))``: for ``r <= q``
      (else for the rows), ``B_jj = sum_i M_ij^2`` bounds ``|A^H A|_jj`` and
      ``B_jl = min(sum_i M_ij M_il, |sum_i conj(c_ij) c_il| + sum_i (|c_ij| R_il + R_ij |c_il|
      + R_ij R_il))`` bounds ``|A^H A|_jl`` over the box, and ``lambda_max`` of a Hermitian
      matrix is at most that of any nonnegative matrix bounding its moduli (Perron-Frobenius).
      It is never above the entrywise bound ``sigma_max(M)`` of :func:`sigma_max_upper_bound`,
      and for a single row or column it is the maximum (every entry at its largest vertex);
    * ``attained`` comes from the sign ascent of :func:`affine_sigma_max` run on the entries'
      polygons (each step moves every entry to a vertex: ``O(q r log k)`` instead of
      ``O(k q r)``), started from the centre's singular vectors, from every entry's largest
      vertex, from ``starts`` seeded random vertices and then (``sweeps`` times each way)
      from the direction of the best member of the neighbouring point (the points are
      usually a frequency grid: neighbours have nearby maximisers; measured on the
      ``28 x 2`` structure-1 family this finds more than 16 random starts do, at a sixth of
      the cost).

    Parameters
    ----------
    center : array_like, shape (P, q, r)
    values : array_like, shape (P, k)
        Generator ``i`` at each point (a complex number in entry ``entries[i]``).
    entries : array_like of int, shape (k,)
    max_vertices : int
        Enumerate every vertex (exact) when ``2**k`` is at most this.
    starts, seed : int
        Seeded random starting vertices (none by default).
    iterations : int
        Most ascent steps from one start.
    sweeps : int
        Rounds of starts from the neighbouring points' best directions.

    Returns
    -------
    SigmaMaxBounds

    Examples
    --------
    >>> a0 = np.array([[[1.0, 0.0], [0.0, 1.0]]])
    >>> b = entrywise_sigma_max(a0, [[0.5, 0.5j, 0.25]], [0, 1, 3], max_vertices=1)
    >>> bool(b.upper[0] >= b.attained[0] > 1.5)
    True
    >>> col = entrywise_sigma_max([[[1.0], [1.0]]], [[0.5, 1.0, 1.0]], [0, 1, 1], max_vertices=1)
    >>> round(float(col.upper[0]) ** 2, 12), col.exact.tolist()  # 1.5^2 + 3^2, attained
    (11.25, [True])
    """
    c = np.asarray(center, dtype=complex)
    vals = np.asarray(values, dtype=complex)
    ent = np.asarray(entries, dtype=np.intp).reshape(-1)
    if c.ndim != 3 or vals.ndim != 2 or vals.shape != (c.shape[0], ent.size):
        raise InputError(
            f"centre {c.shape}, values {vals.shape} and entries {ent.shape} must have shapes "
            "(P, q, r), (P, k) and (k,)"
        )
    p, q, r = c.shape
    n_e, k = q * r, ent.size
    if k and (ent.min() < 0 or ent.max() >= n_e):
        raise InputError(f"entries must be flat indices in [0, {n_e}): row * r + column")
    if k == 0 or 2**k <= max_vertices:
        dense = np.zeros((p, k, n_e), dtype=complex)
        dense[:, np.arange(k), ent] = vals
        return affine_sigma_max(c, dense.reshape(p, k, q, r), max_vertices=max(max_vertices, 1))
    slot, width = _layout(ent, n_e)
    pad = np.zeros((p, n_e, width), dtype=complex)
    pad[:, ent, slot] = vals
    cf = c.reshape(p, n_e)
    # Per-entry polygons (2 width vertices, counter-clockwise; zero padding adds repeated
    # vertices only) with their edges' outward normals.
    verts, order, flip = zonotope_vertices(cf.reshape(-1), pad.reshape(-1, width))
    gf = np.take_along_axis(np.where(flip, -1.0, 1.0) * pad.reshape(-1, width), order, axis=1)
    theta = np.arctan2(gf.imag, gf.real)  # sorted, in [0, pi): the edges' directions
    normals = np.concatenate([theta, theta + np.pi], axis=1) - 0.5 * np.pi
    first = normals[:, :1]
    normals = (normals - first).reshape(p, n_e, 2 * width)
    verts = verts.reshape(p, n_e, 2 * width)
    mod = np.abs(verts)
    top = np.argmax(mod, axis=2)
    m_e = np.take_along_axis(mod, top[:, :, None], axis=2)[:, :, 0].reshape(p, q, r)
    r_e = np.max(np.abs(verts - cf[:, :, None]), axis=2).reshape(p, q, r)
    upper = np.minimum(_gram_bound(c, m_e, r_e), sigma_max(c) + sigma_max(r_e))
    offset = first.reshape(p, n_e)
    nv = 2 * width

    def support(w: NDArray[np.complex128]) -> NDArray[np.intp]:
        """Every entry's vertex maximising ``Re(w_e z)``, for ``w`` ``(P, E)``."""
        psi = np.mod(-np.angle(w) - offset, 2.0 * np.pi)
        return np.sum(normals < psi[:, :, None], axis=2) % nv

    def direction(mats: NDArray[np.complex128]) -> NDArray[np.complex128]:
        u, v = _top_vectors(mats)
        return (np.conj(u)[:, :, None] * v[:, None, :]).reshape(-1, n_e)

    # Starts: the centre's singular vectors (the first-order ascent direction, i.e. one step
    # from the centre), every entry's largest vertex, seeded random vertices.
    firsts = [
        support(direction(np.where(np.any(c != 0, axis=(1, 2))[:, None, None], c, m_e + 0j))),
        top,
    ]
    rng = np.random.default_rng(seed)
    firsts += [rng.integers(0, nv, size=(p, n_e)) for _ in range(int(starts))]
    best = np.full(p, -np.inf)
    vert = firsts[0]

    def climb(m0: NDArray[np.intp]) -> None:
        nonlocal best, vert
        val, m = _sparse_ascent(offset, verts, normals, m0, (q, r), iterations)
        better = val > best
        best = np.where(better, val, best)
        vert = np.where(better[:, None], m, vert)

    for m0 in firsts:
        climb(m0)
    # Neighbouring frequencies: start from the direction of the best member of the previous
    # (then the next) frequency of the grid.
    for _ in range(int(sweeps)):
        for shift in (1, -1):
            if p < 2:
                break
            w = direction(np.take_along_axis(verts, vert[:, :, None], axis=2).reshape(p, q, r))
            climb(support(np.roll(w, shift, axis=0)))
    upper = np.maximum(upper, best)  # the bound holds exactly; rounding may not
    exact = upper <= best * (1.0 + 1e-12)
    ones = np.ones(width)
    t = _VertexCoords(order, flip, -ones, ones)(vert.reshape(-1)).reshape(p, n_e, width)
    return SigmaMaxBounds(upper, best, t[:, ent, slot], exact)


def _gram_bound(
    center: NDArray[np.complex128], m_e: NDArray[np.float64], r_e: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``sqrt(lambda_max(B))`` of :func:`entrywise_sigma_max` (entries ``(P, q, r)``)."""
    c, m, rad = center, m_e, r_e
    if c.shape[1] < c.shape[2]:  # the smaller Gram matrix: A A^H
        c, m, rad = (np.swapaxes(a, 1, 2) for a in (c, m, rad))
    ac = np.abs(c)
    bound = np.einsum("pij,pil->pjl", m, m)
    near = (
        np.abs(np.einsum("pij,pil->pjl", np.conj(c), c))
        + np.einsum("pij,pil->pjl", ac, rad)
        + np.einsum("pij,pil->pjl", rad, ac)
        + np.einsum("pij,pil->pjl", rad, rad)
    )
    diag = np.einsum("pjj->pj", bound).copy()
    bound = np.minimum(bound, near)
    idx = np.arange(bound.shape[1])
    bound[:, idx, idx] = diag  # the diagonal is exact: sum_i M_ij^2
    if bound.shape[1] == 1:
        lam = bound[:, 0, 0]
    elif bound.shape[1] == 2:
        a, d, b = bound[:, 0, 0], bound[:, 1, 1], bound[:, 0, 1]
        lam = 0.5 * (a + d) + np.hypot(0.5 * (a - d), b)
    else:
        lam = np.linalg.eigvalsh(bound)[:, -1]
    return np.asarray(np.sqrt(lam))
