"""Value sets of affine polynomial families: zonotopes in the complex plane.

At a point ``x`` of the complex plane the value set of ``p(x, a) = p_0(x) + sum_i a_i q_i(x)``,
``a`` in the box ``[l, u]``, is

``V(x) = c(x) + { sum_i t_i g_i(x) : t in [-1, 1]^k }``,
``c(x) = p(x, (l + u) / 2)``,  ``g_i(x) = (u_i - l_i) / 2 * q_i(x)``,

a zonotope (a centrally symmetric convex polygon with at most ``2k`` vertices): the image of
the box under an affine map to ``R^2``.  Its vertices are the images of box vertices; each edge
is the image of a box edge (the edge theorem's picture: Bartlett, Hollot and Lin, 1988).
Sorting the generators by angle gives the vertices in counter-clockwise order in
``O(k log k)`` per point (the classical construction of a 2-D zonotope), so everything below
is exact up to rounding and vectorised over many points at once:

* the distance from the origin (0 when the origin is inside: zero inclusion),
* the largest modulus (attained at a vertex) and the box vertex attaining it,
* the box point attaining the smallest modulus (on an edge, or a preimage of 0 when inside),
* the argument range (exact for a convex set not containing the origin),
* the crossing scale: the smallest ``rho`` for which 0 is in the value set of the family with
  the box ``rho [l, u]`` (scaled about coordinate 0), in closed form from the polygon's
  supporting half-planes.

References: Barmish, *New Tools for Robustness of Linear Systems* (1994) (value sets, zero
exclusion); Bhattacharyya, Chapellat and Keel, *Robust Control: The Parametric Approach*
(1995) (polytopic families, the edge theorem).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._poly import polyval
from intervalsysid.interval._scaling import check_terms
from intervalsysid.interval.family import AffinePolynomial

__all__ = [
    "ValueSet",
    "affine_values",
    "crossing_scale",
    "max_modulus",
    "nearest_point",
    "origin_distance",
    "value_set",
    "zonotope",
    "zonotope_vertices",
]


def affine_values(
    poly: AffinePolynomial, points: ArrayLike, rho: float = 1.0
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """Centre ``c(x)`` (shape ``(P,)``) and half-width generators ``g_i(x)`` (``(P, k)``).

    The box is ``rho * [lower, upper]``.

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 0.0], [[0.0, 1.0]], [0.0], [2.0])
    >>> c, g = affine_values(p, [1j])
    >>> complex(c[0]), complex(g[0, 0])
    ((1+1j), (1+0j))
    """
    x = np.atleast_1d(np.asarray(points, dtype=complex))
    center_coeffs = poly.nominal + (rho * poly.center) @ poly.basis
    rows = np.vstack([center_coeffs[None, :], (rho * poly.half_width)[:, None] * poly.basis])
    values = polyval(rows, x)
    return values[0], values[1:].T


def zonotope_vertices(
    center: ArrayLike, generators: ArrayLike
) -> tuple[NDArray[np.complex128], NDArray[np.intp], NDArray[np.bool_]]:
    """Counter-clockwise vertices of ``center + sum_i t_i g_i``, ``t in [-1, 1]^k``.

    Returns ``(vertices, order, flip)``: ``vertices`` has shape ``(P, 2k)`` (``(P, 1)`` for
    ``k = 0``); ``order`` sorts the generators (after flipping those in the lower half plane,
    recorded in ``flip``) by angle in ``[0, pi)``.  Vertex 0 is ``t = -1`` for all flipped
    generators; vertex ``m <= k`` switches the first ``m`` sorted generators to ``+1``;
    vertex ``k + j`` switches the first ``j`` back to ``-1``.

    Examples
    --------
    >>> v, _, _ = zonotope_vertices([0j], [[1 + 0j, 1j]])
    >>> v[0].tolist()
    [(-1-1j), (1-1j), (1+1j), (-1+1j)]
    """
    v, _, order, flip = zonotope(center, generators)
    return v, order, flip


def zonotope(
    center: ArrayLike, generators: ArrayLike
) -> tuple[NDArray[np.complex128], NDArray[np.complex128], NDArray[np.intp], NDArray[np.bool_]]:
    """:func:`zonotope_vertices` plus the edges: ``(vertices, edges, order, flip)``.

    Edge ``m`` goes from vertex ``m`` to vertex ``m + 1`` (cyclically) and is exactly
    ``+-2`` times a sorted generator.  Taking edges from the generators rather than as
    differences of vertices keeps the direction of a generator far smaller than the value
    set's distance from 0 (a high-order coefficient with a narrow interval): a difference
    of two large vertices would be rounding noise and could flip the inside test.

    Examples
    --------
    >>> verts = zonotope(0j, np.array([1.0 + 0j, 1j]))
    >>> len(verts)
    4
    """
    c = np.atleast_1d(np.asarray(center, dtype=complex))
    g = np.asarray(generators, dtype=complex).reshape(c.shape[0], -1)
    k = g.shape[1]
    if k == 0:
        return (
            c[:, None],
            np.zeros((c.shape[0], 1), dtype=complex),
            np.zeros((c.shape[0], 0), dtype=np.intp),
            np.zeros((c.shape[0], 0), bool),
        )
    # Flip each generator into the half plane of angles [0, pi): +-g span the same segment.
    flip = (g.imag < 0) | ((g.imag == 0) & (g.real < 0))
    gf = np.where(flip, -g, g)
    angle = np.arctan2(gf.imag, gf.real)
    order = np.argsort(angle, axis=1, kind="stable")
    gs = np.take_along_axis(gf, order, axis=1)
    v0 = c - gf.sum(axis=1)
    steps = np.cumsum(2.0 * gs, axis=1)
    first = v0[:, None] + steps  # vertices 1..k: edges along g_(1), ..., g_(k)
    second = first[:, -1:] - steps[:, :-1]  # vertices k+1..2k-1: edges along -g_(j)
    vertices = np.concatenate([v0[:, None], first, second], axis=1)
    edges = np.concatenate([2.0 * gs, -2.0 * gs], axis=1)
    return vertices, edges, order, flip


def _segment_distance(
    vertices: NDArray[np.complex128],
    edges: NDArray[np.complex128] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.intp], NDArray[np.float64], NDArray[np.bool_]]:
    """Distance from 0 to the polygon boundary, the nearest edge and parameter, and insideness.

    ``edges`` (edge ``m`` from vertex ``m`` to ``m + 1``), when known exactly (zonotopes:
    :func:`zonotope`), replace the differences of consecutive vertices.
    """
    vr = np.ascontiguousarray(vertices.real)
    vi = np.ascontiguousarray(vertices.imag)
    wr = np.concatenate([vr[:, 1:], vr[:, :1]], axis=1)  # next vertex (cyclic)
    wi = np.concatenate([vi[:, 1:], vi[:, :1]], axis=1)
    if edges is None or edges.shape != vertices.shape:
        er, ei = wr - vr, wi - vi
    else:
        er, ei = np.ascontiguousarray(edges.real), np.ascontiguousarray(edges.imag)
    ee = er * er + ei * ei
    # Nearest point of edge v -> w to the origin: v + t e, t = clip(-<e, v> / |e|^2, 0, 1).
    t = np.divide(-(er * vr + ei * vi), ee, out=np.zeros_like(ee), where=ee > 0)
    np.clip(t, 0.0, 1.0, out=t)
    cx, cy = vr + t * er, vi + t * ei
    d2 = cx * cx + cy * cy
    m = np.argmin(d2, axis=1)
    rows = np.arange(m.size)
    dist = np.sqrt(d2[rows, m])
    # 0 is inside a counter-clockwise polygon iff it is on the left of every edge:
    # cross(e, 0 - v) = -(e_r v_i - e_i v_r) >= 0, and the polygon has positive area.
    inside = np.all(er * vi - ei * vr <= 0.0, axis=1)
    inside &= np.sum(vr * wi - vi * wr, axis=1) > 0.0
    inside |= dist == 0.0
    tm = t[rows, m]
    # On the real axis (x = +-1 for z, x = 0 for s) a real family's values are exactly real:
    # the value set is an interval, decided exactly (no rounding in the projection above).
    flat = np.all(vi == 0.0, axis=1)
    if np.any(flat):
        fr = vr[flat]
        lo, hi = fr.min(axis=1), fr.max(axis=1)
        f_in = (lo <= 0.0) & (hi >= 0.0)
        near_v = np.argmin(np.abs(fr), axis=1)
        # Inside: an edge whose ends straddle 0, at the exact parameter; outside: a vertex.
        fw = wr[flat]
        straddle = (np.minimum(fr, fw) <= 0.0) & (np.maximum(fr, fw) >= 0.0) & (fr != fw)
        m_in = np.argmax(straddle, axis=1)
        r = np.arange(fr.shape[0])
        a_, b_ = fr[r, m_in], fw[r, m_in]
        t_in = np.divide(-a_, b_ - a_, out=np.zeros_like(a_), where=b_ != a_)
        has = straddle.any(axis=1)
        use_edge = f_in & has
        m[flat] = np.where(use_edge, m_in, near_v)
        tm[flat] = np.where(use_edge, t_in, 0.0)
        dist[flat] = np.where(f_in, 0.0, np.abs(fr[r, near_v]))
        inside[flat] = f_in
    return dist, m, tm, inside


def nearest_point(
    vertices: ArrayLike,
    edges: ArrayLike | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.complex128], NDArray[np.bool_]]:
    """Distance from 0 to convex polygons (CCW vertices), their nearest points, insideness.

    ``edges``: the exact edge vectors, if known (see :func:`zonotope`).

    Examples
    --------
    >>> d, y, inside = nearest_point([[1 + 1j, 2 + 1j, 2 + 2j, 1 + 2j]])
    >>> round(float(d[0]), 12), complex(y[0]), bool(inside[0])
    (1.414213562373, (1+1j), False)
    """
    v = np.atleast_2d(np.asarray(vertices, dtype=complex))
    e = None if edges is None else np.atleast_2d(np.asarray(edges, dtype=complex))
    dist, m, t, inside = _segment_distance(v, e)
    vm = np.take_along_axis(v, m[:, None], axis=1)[:, 0]
    if e is not None and e.shape == v.shape:
        em = np.take_along_axis(e, m[:, None], axis=1)[:, 0]
    else:
        em = np.take_along_axis(np.roll(v, -1, axis=1), m[:, None], axis=1)[:, 0] - vm
    nearest = vm + t * em
    return np.where(inside, 0.0, dist), np.where(inside, 0.0, nearest), inside


def origin_distance(
    poly: AffinePolynomial, points: ArrayLike, rho: float = 1.0
) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """Distance from the origin to the value set (0 inside) and whether 0 is in it.

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 0.0], [[0.0, 1.0]], [-2.0], [-0.5])
    >>> d, inside = origin_distance(p, [1.0, 1.5])
    >>> d.tolist(), inside.tolist()
    ([0.0, 0.0], [True, True])
    >>> origin_distance(p, [3.0])[0].tolist()  # 3 + a, a in [-2, -0.5]
    [1.0]
    """
    c, g = affine_values(poly, points, rho)
    v, e, _, _ = zonotope(c, g)
    dist, _, _, inside = _segment_distance(v, e)
    return np.where(inside, 0.0, dist), inside


def max_modulus(poly: AffinePolynomial, points: ArrayLike, rho: float = 1.0) -> NDArray[np.float64]:
    """Largest ``|p(x, a)|`` over the box at each point.

    The modulus is convex, so its maximum over the polygon is attained at a vertex:
    ``max_m |v_m|`` over the ``2k`` vertices.

    Examples
    --------
    >>> p = AffinePolynomial([1.0], [[1.0]], [-3.0], [1.0])
    >>> max_modulus(p, [0.0]).tolist()
    [2.0]
    """
    c, g = affine_values(poly, points, rho)
    v, _, _ = zonotope_vertices(c, g)
    return np.max(np.abs(v), axis=1)


@dataclass(frozen=True, eq=False)
class ValueSet:
    """The value sets of an affine polynomial family at ``P`` points (all arrays length ``P``).

    Attributes
    ----------
    points : ndarray of complex
    center : ndarray of complex
        Value of the box-centre member.
    generators : ndarray of complex, shape (P, k)
    vertices : ndarray of complex, shape (P, 2k)
        Counter-clockwise.
    distance : ndarray
        Distance from 0 to the value set (0 when inside).
    contains_origin : ndarray of bool
        Zero inclusion: some member vanishes at the point.
    signed_distance : ndarray
        ``distance`` outside, minus the distance from 0 to the boundary inside.
    max_modulus : ndarray
    argmax_coords : ndarray, shape (P, k)
        Box vertex whose member attains ``max_modulus``.
    argmin_coords : ndarray, shape (P, k)
        Box point whose member attains the smallest modulus (a preimage of 0 when inside).
    arg_center : ndarray
        ``angle(center)`` in radians.
    arg_offset_lower, arg_offset_upper : ndarray
        Argument range relative to ``arg_center`` (radians, in ``(-pi, pi)``); NaN where the
        value set contains 0 (every argument occurs).

    Examples
    --------
    >>> # p(x) = (1 + a_0) x + a_1 at x = j: the rectangle a_1 + j (1 + a_0)
    >>> p = AffinePolynomial([1.0, 0.0], [[1.0, 0.0], [0.0, 1.0]], [-1.5, -1.0], [0.1, 0.8])
    >>> vs = value_set(p, [1j])
    >>> round(float(vs.max_modulus[0]), 12), bool(vs.contains_origin[0])
    (1.486606874732, True)
    >>> vs.argmax_coords[0].tolist()
    [0.1, -1.0]
    >>> abs(complex(p.coefficients(vs.argmin_coords[0]) @ [1j, 1.0])) < 1e-15
    True
    """

    points: NDArray[np.complex128]
    center: NDArray[np.complex128]
    generators: NDArray[np.complex128]
    vertices: NDArray[np.complex128]
    distance: NDArray[np.float64]
    contains_origin: NDArray[np.bool_]
    signed_distance: NDArray[np.float64]
    max_modulus: NDArray[np.float64]
    argmax_coords: NDArray[np.float64]
    argmin_coords: NDArray[np.float64]
    arg_center: NDArray[np.float64]
    arg_offset_lower: NDArray[np.float64]
    arg_offset_upper: NDArray[np.float64]

    def to_dict(self) -> dict[str, object]:
        """JSON-ready summary (complex numbers as ``[re, im]``, non-finite as None)."""
        from intervalsysid.jsonutil import complex_list, float_list

        return {
            "points": complex_list(self.points),
            "distance": float_list(self.distance),
            "contains_origin": [bool(b) for b in self.contains_origin],
            "max_modulus": float_list(self.max_modulus),
            "vertices": [complex_list(row) for row in self.vertices],
        }


class _VertexCoords:
    """Maps vertex indices of the sorted zonotope back to box coordinates."""

    def __init__(
        self,
        order: NDArray[np.intp],
        flip: NDArray[np.bool_],
        lower: NDArray[np.float64],
        upper: NDArray[np.float64],
    ) -> None:
        p, k = order.shape
        self.k = k
        self.rank = np.empty_like(order)
        np.put_along_axis(self.rank, order, np.broadcast_to(np.arange(k), (p, k)), axis=1)
        self.sign = np.where(flip, -1.0, 1.0)
        self.lower = lower
        self.upper = upper

    def subset(self, idx: NDArray[np.intp]) -> _VertexCoords:
        sub = object.__new__(_VertexCoords)
        sub.k, sub.rank, sub.sign = self.k, self.rank[idx], self.sign[idx]
        sub.lower, sub.upper = self.lower, self.upper
        return sub

    def __call__(self, m: NDArray[np.intp]) -> NDArray[np.float64]:
        k = self.k
        mm = (np.asarray(m) % max(2 * k, 1))[:, None]
        t_sorted = np.where(
            mm <= k, np.where(self.rank < mm, 1.0, -1.0), np.where(self.rank < mm - k, -1.0, 1.0)
        )
        # Exact bounds (not mid +- half) so that vertex members are exactly box vertices.
        return np.where(self.sign * t_sorted > 0, self.upper, self.lower)


def _fan_preimage(
    vertices: NDArray[np.complex128], target: NDArray[np.complex128]
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Triangle ``(v_0, v_m, v_{m+1})`` of the fan from vertex 0 holding ``target``, barycentrics.

    Exact for a convex polygon: the triangles of the fan cover it, and since the family is
    affine in the coordinates the same convex combination of the three box vertices is a box
    point whose value is ``target``.
    """
    p, nv = vertices.shape
    if nv < 3:
        # Degenerate (segment or point): parametrise along the segment v_0 -> v_1.
        a = vertices[:, 0]
        b = vertices[:, 1] if nv > 1 else vertices[:, 0]
        e = b - a
        ee = np.abs(e) ** 2
        t = np.divide(((target - a) * np.conj(e)).real, ee, out=np.zeros(p), where=ee > 0)
        t = np.clip(t, 0.0, 1.0)
        # Weights of (vertex 0, vertex j = 0, vertex j + 1 = 1): the segment v_0 -> v_1.
        lam = np.stack([1.0 - t, np.zeros(p), t], axis=1)
        return np.zeros(p, dtype=np.intp), lam
    a = vertices[:, :1]
    b = vertices[:, 1:-1]
    c = vertices[:, 2:]
    x = target[:, None]

    def cross(u: NDArray[np.complex128], w: NDArray[np.complex128]) -> NDArray[np.float64]:
        return u.real * w.imag - u.imag * w.real

    det = cross(b - a, c - a)
    with np.errstate(divide="ignore", invalid="ignore"):
        l1 = np.where(det != 0, cross(x - a, c - a) / det, -np.inf)
        l2 = np.where(det != 0, cross(b - a, x - a) / det, -np.inf)
    l0 = 1.0 - l1 - l2
    worst = np.minimum(np.minimum(l0, l1), l2)
    j = np.argmax(worst, axis=1)
    pick = j[:, None]
    lam = np.stack([np.take_along_axis(arr, pick, axis=1)[:, 0] for arr in (l0, l1, l2)], axis=1)
    # A flat polygon (all triangles degenerate) has no valid triangle: flag it with NaN.
    valid = np.take_along_axis(worst, pick, axis=1)[:, 0] >= -1e-9
    lam = np.clip(np.nan_to_num(lam, nan=0.0, neginf=0.0), 0.0, 1.0)
    lam /= np.maximum(lam.sum(axis=1, keepdims=True), 1e-300)
    lam[~valid] = np.nan
    return j + 1, lam


def value_set(poly: AffinePolynomial, points: ArrayLike, rho: float = 1.0) -> ValueSet:
    """Exact value sets of ``poly`` over the box ``rho [lower, upper]`` at every point.

    Parameters
    ----------
    poly : AffinePolynomial
    points : array_like of complex, shape (P,)
    rho : float
        Box scaling about coordinate 0.

    Returns
    -------
    ValueSet

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 2.0], [[0.0, 1.0]], [-1.0], [1.0])  # x + 2 + a
    >>> vs = value_set(p, [0.0])
    >>> vs.distance.tolist(), vs.max_modulus.tolist(), vs.argmin_coords.tolist()
    ([1.0], [3.0], [[-1.0]])
    """
    x = np.atleast_1d(np.asarray(points, dtype=complex))
    _check_points(poly.scaled(rho), x, "value sets")
    c, g = affine_values(poly, x, rho)
    v, e, order, flip = zonotope(c, g)
    k = poly.n_params
    dist, m_edge, t_edge, inside = _segment_distance(v, e)
    coords = _VertexCoords(order, flip, rho * poly.lower, rho * poly.upper)
    mod = np.abs(v)
    m_max = np.argmax(mod, axis=1)
    max_mod = np.take_along_axis(mod, m_max[:, None], axis=1)[:, 0]
    if k == 0:
        argmax = np.zeros((x.size, 0))
        argmin = np.zeros((x.size, 0))
    else:
        argmax = coords(m_max)
        # Nearest point on edge m (from vertex m to m+1): the same convex combination of the
        # two box vertices (they differ in one coordinate) has exactly that value.
        argmin = (1.0 - t_edge)[:, None] * coords(m_edge) + t_edge[:, None] * coords(m_edge + 1)
        if np.any(inside):
            idx = np.flatnonzero(inside)
            j, lam = _fan_preimage(v[idx], np.zeros(idx.size, dtype=complex))
            ok = ~np.isnan(lam[:, 0])  # flat value sets keep the nearest-edge point (0 on it)
            idx, j, lam = idx[ok], j[ok], lam[ok]
            sub = coords.subset(idx)
            zero = np.zeros(idx.size, dtype=np.intp)
            argmin[idx] = lam[:, :1] * sub(zero) + lam[:, 1:2] * sub(j) + lam[:, 2:] * sub(j + 1)
    arg_c = np.angle(c)
    with np.errstate(invalid="ignore", divide="ignore"):
        # arg(v / c) as arg(v conj(c) / |c|): no quotient that overflows for a tiny centre.
        unit = np.where(c != 0, np.conj(c) / np.abs(c), np.nan)
        rel = np.angle(v * unit[:, None]) if v.shape[1] else np.zeros_like(v.real)
    lo = np.where(inside, np.nan, np.min(rel, axis=1))
    hi = np.where(inside, np.nan, np.max(rel, axis=1))
    return ValueSet(
        points=x,
        center=c,
        generators=g,
        vertices=v,
        distance=np.where(inside, 0.0, dist),
        contains_origin=inside,
        signed_distance=np.where(inside, -dist, dist),
        max_modulus=max_mod,
        argmax_coords=argmax,
        argmin_coords=argmin,
        arg_center=arg_c,
        arg_offset_lower=lo,
        arg_offset_upper=hi,
    )


def crossing_scale(poly: AffinePolynomial, points: ArrayLike) -> NDArray[np.float64]:
    """Smallest ``rho >= 0`` with 0 in the value set over ``rho [lower, upper]``, per point.

    With ``Z(x) = { sum_i a_i q_i(x) : a in [l, u] }`` (a zonotope) the question is the
    smallest ``rho`` with ``-p_0(x) in rho Z(x)``.  A convex polygon is the intersection of
    its supporting half-planes ``<n, y> <= h_Z(n)`` over its edge normals (for a 2-D zonotope,
    the normals of the generators), so ``-p_0 in rho Z`` iff ``<n, -p_0> <= rho h_Z(n)`` for
    every such ``n``: a one-dimensional linear program solved in closed form.  Normals along
    the generators and the axes are added so that degenerate (flat) zonotopes are described
    exactly too.  ``inf`` where no scaling reaches 0.

    Examples
    --------
    >>> p = AffinePolynomial([1.0, 2.0], [[0.0, 1.0]], [-0.5], [0.5])  # x + 2 + a
    >>> crossing_scale(p, [0.0, 1.0]).tolist()  # at x = 0 the constant 2 + a needs a = -2
    [4.0, 6.0]
    """
    x = np.atleast_1d(np.asarray(points, dtype=complex))
    basis_terms = AffinePolynomial(np.abs(poly.nominal) + np.abs(poly.basis).sum(axis=0))
    _check_points(basis_terms, x, "crossing scales")
    return _crossing_scale(poly, x)


def _check_points(poly: AffinePolynomial, x: NDArray[np.complex128], what: str) -> None:
    """InputError if the terms at the points exceed the numerical limit (see ._scaling)."""
    if x.size == 0:
        return
    if not np.all(np.isfinite(x)):
        raise InputError(f"{what} need finite points: remove infinite or NaN points")
    check_terms([poly], float(np.max(np.abs(x))), what, None)


def _crossing_scale(poly: AffinePolynomial, points: ArrayLike) -> NDArray[np.float64]:
    """:func:`crossing_scale` without the check of the points (internal callers check)."""
    x = np.atleast_1d(np.asarray(points, dtype=complex))
    target = -polyval(poly.nominal, x)  # -p_0(x)
    q = polyval(poly.basis, x).T if poly.n_params else np.zeros((x.size, 0), complex)
    zc = q @ poly.center  # centre of Z (not of the family)
    zg = q * poly.half_width  # generators of Z
    with np.errstate(invalid="ignore", divide="ignore"):
        mod = np.abs(zg)
        unit = np.where(mod > 0, zg / np.where(mod > 0, mod, 1.0), 0.0)
    axes = np.broadcast_to(np.array([1.0, 1j]), (x.size, 2))
    half = np.concatenate([1j * unit, unit, axes], axis=1)  # (P, 2k + 2); -n is added below
    # Support function of Z: h(n) = <n, zc> + sum_i |<n, g_i>| with <u, w> = Re(conj(u) w);
    # the sum is the same for n and -n, so it is formed once (a batched real product).
    nn = np.stack([half.real, half.imag], axis=2)  # (P, 2k + 2, 2)
    gg = np.stack([zg.real, zg.imag], axis=1)  # (P, 2, k)
    abs_sum = np.abs(np.matmul(nn, gg)).sum(axis=2)
    lin = half.real * zc.real[:, None] + half.imag * zc.imag[:, None]
    tgt = half.real * target.real[:, None] + half.imag * target.imag[:, None]
    normals = np.concatenate([half, -half], axis=1)  # (P, 2(2k + 2))
    support = np.concatenate([lin + abs_sum, -lin + abs_sum], axis=1)
    alpha = np.concatenate([tgt, -tgt], axis=1)
    valid = np.abs(normals) > 0
    tol = 1e-14 * (np.abs(target) + np.abs(zc) + np.abs(zg).sum(axis=1))[:, None]
    pos = valid & (support > tol)
    neg = valid & (support < -tol)
    flat = valid & ~pos & ~neg
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = alpha / support
    rho_lo = np.max(np.where(pos, ratio, 0.0), axis=1, initial=0.0)
    rho_hi = np.min(np.where(neg, ratio, np.inf), axis=1, initial=np.inf)
    # Along a flat direction the target must lie on the line of Z: up to the rounding of
    # -p_0(x) itself (not up to the size of Z, which may be decades larger).
    tol_target = 1e-14 * polyval(np.abs(poly.nominal), np.abs(x)).real[:, None]
    flat_ok = np.all(~flat | (alpha <= tol_target), axis=1)
    feasible = flat_ok & (rho_lo <= rho_hi)
    rho = np.where(feasible, rho_lo, np.inf)
    return np.where(np.abs(target) == 0.0, 0.0, rho)
