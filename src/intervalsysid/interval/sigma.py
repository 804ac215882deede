"""The largest singular value of an affine matrix family over a box: exact or bounded.

For ``A(t) = A_0 + sum_i t_i A_i``, ``t in [-1, 1]^k`` (complex ``q x r`` matrices, one
family per point), ``sigma_max(A(t))`` is a norm of an affine function of ``t``, hence convex
in ``t``: its maximum over the box is attained at a vertex.  :func:`affine_sigma_max` returns,
per point,

* ``upper``: a guaranteed upper bound of ``max_t sigma_max(A(t))``;
* ``attained``: ``sigma_max(A(t*))`` at a vertex ``t*`` it returns (a lower bound, attained);
* ``exact``: whether the two agree (to rounding).

With ``2**k <= max_vertices`` (4096 by default) every vertex is evaluated and both are the
exact maximum.  Otherwise ``upper`` is the smaller of

* the triangle inequality ``sigma_max(A_0) + sum_i sigma_max(A_i)``, and
* the Frobenius bound ``sqrt(sum_jl max_t |A(t)_jl|^2)``, each entry's largest modulus over
  the box exact (the entry's values form a zonotope; its largest modulus is at a vertex,
  :mod:`~intervalsysid.interval.valueset`),

and ``attained`` comes from a cheap ascent: from the top singular vectors ``u, v`` of the
current ``A(t)``, ``t_i = sign(Re(u^H A_i v))`` maximises the linear lower bound
``Re(u^H A(t) v)``, so every step does not decrease ``sigma_max``; it is started from the
centre's singular vectors and from a few seeded vertices and stops when no sign changes.
The gap between the two is stated in ``docs/interval.md`` ("The singular-value bound").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval.valueset import zonotope_vertices

__all__ = ["SigmaMaxBounds", "affine_sigma_max", "sigma_max", "sigma_max_upper_bound"]

MAX_EXACT_VERTICES = 4096
"""Largest number of box vertices enumerated for the exact maximum."""

_CHUNK_MATRICES = 1 << 16
"""Matrices per batched singular-value call (bounded memory)."""


def sigma_max(matrices: ArrayLike) -> NDArray[np.float64]:
    """Largest singular value of each matrix of a stack ``(..., q, r)``.

    Examples
    --------
    >>> sigma_max([[[3.0, 0.0], [0.0, 4.0]], [[1.0, 1.0], [1.0, 1.0]]]).tolist()
    [4.0, 2.0]
    """
    m = np.asarray(matrices)
    if m.shape[-1] == 1 or m.shape[-2] == 1:
        return np.asarray(np.sqrt(np.sum(np.abs(m) ** 2, axis=(-2, -1))))
    flat = m.reshape(-1, *m.shape[-2:])
    out = np.empty(flat.shape[0])
    for start in range(0, flat.shape[0], _CHUNK_MATRICES):
        block = flat[start : start + _CHUNK_MATRICES]
        out[start : start + _CHUNK_MATRICES] = np.linalg.svd(block, compute_uv=False)[:, 0]
    return out.reshape(m.shape[:-2])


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


def _frobenius_bound(
    center: NDArray[np.complex128], gens: NDArray[np.complex128]
) -> NDArray[np.float64]:
    """``sqrt(sum_jl max_t |A(t)_jl|^2)``: exact per-entry maxima (zonotope vertices)."""
    p, k, q, r = gens.shape
    c = center.reshape(p * q * r)
    g = np.moveaxis(gens, 1, -1).reshape(p * q * r, k)
    out = np.empty(p * q * r)
    step = max(1, _CHUNK_MATRICES * 4 // max(k, 1))
    for s in range(0, c.size, step):
        v, _, _ = zonotope_vertices(c[s : s + step], g[s : s + step])
        out[s : s + step] = np.max(np.abs(v), axis=1)
    return np.asarray(np.sqrt(np.sum(out.reshape(p, q * r) ** 2, axis=1)))


def sigma_max_upper_bound(center: ArrayLike, generators: ArrayLike) -> NDArray[np.float64]:
    """The cheap guaranteed upper bound of :func:`affine_sigma_max` (no vertex, no ascent).

    The smaller of the triangle-inequality and the Frobenius bounds (module docstring).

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
    return np.minimum(tri, _frobenius_bound(c, g))


def _enumerate(
    center: NDArray[np.complex128], gens: NDArray[np.complex128]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact maximum over all ``2**k`` vertices: values ``(P,)`` and vertices ``(P, k)``."""
    p, k = gens.shape[:2]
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
        mats = center[s : s + per, None] + np.einsum("vk,pkqr->pvqr", signs, g)
        vals = sigma_max(mats)  # (Pc, V)
        i = np.argmax(vals, axis=1)
        best[s : s + per] = np.take_along_axis(vals, i[:, None], axis=1)[:, 0]
        arg[s : s + per] = i
    return best, signs[arg]


def _ascent(
    center: NDArray[np.complex128],
    gens: NDArray[np.complex128],
    t: NDArray[np.float64],
    iterations: int = 30,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Sign iterations ``t_i = sign(Re(u^H A_i v))`` from the vertices ``t`` ``(P, k)``."""
    for _ in range(iterations):
        mats = center + np.einsum("pk,pkqr->pqr", t, gens)
        u, _, vh = np.linalg.svd(mats)
        uu, vv = u[:, :, 0], np.conj(vh[:, 0, :])
        proj = np.einsum("pq,pkqr,pr->pk", np.conj(uu), gens, vv).real
        new = np.where(proj >= 0.0, 1.0, -1.0)
        if np.array_equal(new, t):
            break
        t = new
    mats = center + np.einsum("pk,pkqr->pqr", t, gens)
    return sigma_max(mats), t


def _partial_bound(
    center: NDArray[np.complex128], gens: NDArray[np.complex128], vertices: int
) -> NDArray[np.float64]:
    """Exact maximum over the largest generators, plus a bound of the rest.

    With ``E`` the ``log2(vertices)`` generators of largest norm (per point) and ``R`` the
    rest, ``max sigma(A_0 + A_E + A_R) <= max sigma(A_0 + A_E) + max sigma(A_R)``; the first
    term is enumerated, the second bounded (triangle / Frobenius).
    """
    p, k = gens.shape[:2]
    m = min(k, int(np.log2(max(vertices, 1))))
    if m <= 0:
        return np.full(p, np.inf)
    order = np.argsort(-sigma_max(gens), axis=1, kind="stable")
    big = np.take_along_axis(gens, order[:, :m, None, None], axis=1)
    rest = np.take_along_axis(gens, order[:, m:, None, None], axis=1)
    head, _ = _enumerate(center, big)
    tail = sigma_max_upper_bound(np.zeros_like(center), rest) if k > m else np.zeros(p)
    return head + tail


def _flips(
    center: NDArray[np.complex128],
    gens: NDArray[np.complex128],
    t: NDArray[np.float64],
    val: NDArray[np.float64],
    rounds: int = 3,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Greedy single-sign flips after the ascent: take the best improving flip, repeat."""
    for _ in range(rounds):
        base = center + np.einsum("pk,pkqr->pqr", t, gens)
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


def affine_sigma_max(
    center: ArrayLike,
    generators: ArrayLike,
    *,
    max_vertices: int = MAX_EXACT_VERTICES,
    partial_vertices: int = 256,
    starts: int = 4,
    seed: int = 0,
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
    upper = np.minimum(sigma_max_upper_bound(c, g), _partial_bound(c, g, partial_vertices))
    # Ascent from the centre's top singular direction (the largest generator's when A_0 = 0).
    u, _, vh = np.linalg.svd(np.where(np.any(c != 0, axis=(1, 2))[:, None, None], c, g[:, 0]))
    proj = np.einsum("pq,pkqr,pr->pk", np.conj(u[:, :, 0]), g, np.conj(vh[:, 0, :])).real
    best, vert = _ascent(c, g, np.where(proj >= 0.0, 1.0, -1.0))
    rng = np.random.default_rng(seed)
    for _ in range(int(starts)):
        val, t = _ascent(c, g, np.where(rng.random((p, k)) < 0.5, -1.0, 1.0))
        better = val > best
        best = np.where(better, val, best)
        vert = np.where(better[:, None], t, vert)
    best, vert = _flips(c, g, vert, best)
    upper = np.maximum(upper, best)  # the bound holds exactly; rounding may not
    exact = upper <= best * (1.0 + 1e-12)
    return SigmaMaxBounds(upper, best, vert, exact)
