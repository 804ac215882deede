"""Root clusters of an affine polynomial family (Fig. 8 of the paper), in the z- or s-plane.

The root set ``R = { x : p(x, a) = 0 for some a in the box }`` is exactly the set of points
whose value set contains 0 (zero inclusion), and its boundary lies on the root loci of the
box's exposed edges (the edge theorem: Bartlett, Hollot and Lin, 1988).  We compute:

* **filled regions**, one polygon per connected cluster, from the field
  ``F(x) = sd(x) - eps M(x)``: ``sd`` the signed distance from 0 to the value set at ``x``
  (negative inside), ``M(x) = M_1(x) + eps M_2(x)`` with ``M_1``, ``M_2`` the largest moduli
  of the first and second derivative families at ``x`` (so that ``sd / M`` is, to first order,
  at most the distance from ``x`` to ``R``).  ``F <= 0`` on ``R`` and on its
  ``eps``-neighbourhood, ``eps`` = the grid spacing ``h``; the level set ``F = 0`` is traced
  by marching squares on a local grid around each cluster (grown until the cluster is inside,
  zoomed until it spans the grid), and every polygon vertex is refined onto ``F = 0`` by
  safeguarded false position along its grid edge.  So each polygon is an outer approximation
  of the cluster: it contains the cluster's ``h``-neighbourhood up to the chord error of the
  polygon (far below ``h``), and it is at most about ``2 h`` too large.  ``h`` is reported
  per cluster (``resolution``).  One-dimensional root sets (a single edge, say) come out as
  thin regions of width about ``2 h``.
* **edge loci**: the roots along the box edges that are exposed at the polygon's vertices
  (the nearest point of the value set lies on the image of one box edge), traced over the
  edge parameter; by the edge theorem the cluster boundary lies on such loci.
* for each cluster the **natural-frequency and damping ranges** it implies, through
  ``s = log(z) / dt`` for z: ``f_n = |s| / (2 pi)``, ``zeta = -Re(s) / |s|``.  Both are
  extremal on the boundary of a region (``|log z|`` by the maximum-modulus principle,
  ``arg log z`` being harmonic), except at ``z = 1`` / ``s = 0`` (``f_n = 0``, every damping)
  and on the real axis (``zeta = +-1``), which are checked separately.

Every cluster contains at least one root of the box-centre member (roots move continuously
over the connected box), so those roots seed the search and no cluster is missed.

Continuous families are traced in ``s / w0`` (:mod:`._scaling`) and mapped back (polygons,
loci, roots, resolutions and frequencies times ``w0``; damping unchanged); a root region
whose terms exceed the numerical limit even then raises InputError.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from intervalsysid.errors import InputError
from intervalsysid.interval._display import Display, given_axes
from intervalsysid.interval._poly import roots_batch
from intervalsysid.interval._scaling import (
    check_terms,
    polynomial_scale,
    root_bound,
    scale_polynomial,
)
from intervalsysid.interval.family import AffineFamily, AffinePolynomial, Domain
from intervalsysid.interval.valueset import (
    _segment_distance,
    _VertexCoords,
    affine_values,
    zonotope,
    zonotope_vertices,
)
from intervalsysid.jsonutil import complex_list, float_or_none

__all__ = [
    "RootCluster",
    "RootClusters",
    "family_root_clusters",
    "plot_root_clusters",
    "points_in_polygon",
    "root_clusters",
]


# ---------------------------------------------------------------------------- geometry
def points_in_polygon(points: ArrayLike, polygon: ArrayLike) -> NDArray[np.bool_]:
    """Even-odd test of complex ``points`` against a polygon (``(M, 2)`` or complex vertices).

    Examples
    --------
    >>> points_in_polygon([0.5 + 0.5j, 2.0], [[0, 0], [1, 0], [1, 1], [0, 1]]).tolist()
    [True, False]
    """
    pts = np.atleast_1d(np.asarray(points, dtype=complex))
    poly = np.asarray(polygon)
    if poly.ndim == 2 and poly.shape[1] == 2 and not np.iscomplexobj(poly):
        poly = poly[:, 0] + 1j * poly[:, 1]
    poly = np.asarray(poly, dtype=complex).ravel()
    if poly.size < 3:
        return np.zeros(pts.shape, dtype=bool)
    x, y = pts.real[:, None], pts.imag[:, None]
    ax, ay = poly.real[None, :], poly.imag[None, :]
    bx, by = np.roll(poly.real, -1)[None, :], np.roll(poly.imag, -1)[None, :]
    straddle = (ay > y) != (by > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        xint = ax + (y - ay) * (bx - ax) / (by - ay)
    hits = straddle & (x < xint)
    return np.asarray(np.count_nonzero(hits, axis=1) % 2 == 1)


def _polygon_distance(
    points: NDArray[np.complex128], poly: NDArray[np.complex128]
) -> NDArray[np.float64]:
    """Distance from each point to the polygon's boundary."""
    a = poly[None, :]
    e = np.roll(poly, -1)[None, :] - a
    d = points[:, None] - a
    ee = np.abs(e) ** 2
    t = np.divide(
        (np.conj(e) * d).real, ee, out=np.zeros(np.broadcast_shapes(d.shape, e.shape)), where=ee > 0
    )
    t = np.clip(t, 0.0, 1.0)
    return np.asarray(np.min(np.abs(d - t * e), axis=1))


def _signed_area(poly: NDArray[np.complex128]) -> float:
    w = np.roll(poly, -1)
    return 0.5 * float(np.sum(poly.real * w.imag - poly.imag * w.real))


# ---------------------------------------------------------------------------- results
@dataclass(frozen=True, eq=False, repr=False)
class RootCluster:
    """One connected root cluster.

    Attributes
    ----------
    polygon : ndarray of complex
        Counter-clockwise outer boundary (not closed: the last vertex is not repeated).
    holes : tuple of ndarray
        Inner boundaries (points inside them are not roots), usually empty.
    frequency_hz : tuple of float
        Range of the natural frequency ``|s| / (2 pi)`` over the cluster (Hz).
    damping_ratio : tuple of float
        Range of ``-Re(s) / |s|``.
    resolution : float
        Grid spacing ``h`` (plane units); see the module docstring for what it bounds.
    seeds : ndarray of complex
        Roots of the box-centre member inside the cluster.
    """

    polygon: NDArray[np.complex128]
    holes: tuple[NDArray[np.complex128], ...]
    frequency_hz: tuple[float, float]
    damping_ratio: tuple[float, float]
    resolution: float
    seeds: NDArray[np.complex128]

    def contains(self, points: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether points lie in the cluster (or within ``tol`` of its boundary)."""
        pts = np.atleast_1d(np.asarray(points, dtype=complex))
        if self.polygon.size < 3:  # a single root (fixed polynomial), up to rounding
            tol = max(tol, 1e-9 * max(1.0, float(np.max(np.abs(self.polygon)))))
            return np.asarray(np.min(np.abs(pts[:, None] - self.polygon[None, :]), axis=1) <= tol)
        poly = self.polygon
        # Bounding-box prefilter: most points of a large set are far from a small cluster.
        box = (
            (pts.real >= poly.real.min() - tol)
            & (pts.real <= poly.real.max() + tol)
            & (pts.imag >= poly.imag.min() - tol)
            & (pts.imag <= poly.imag.max() + tol)
        )
        inside = np.zeros(pts.shape, dtype=bool)
        idx = np.flatnonzero(box)
        if idx.size == 0:
            return inside
        sub = pts[idx]
        hit = points_in_polygon(sub, poly)
        for hole in self.holes:
            hit &= ~points_in_polygon(sub, hole)
        if tol > 0 and not hit.all():
            rest = np.flatnonzero(~hit)
            near = _polygon_distance(sub[rest], poly) <= tol
            for hole in self.holes:
                near |= _polygon_distance(sub[rest], hole) <= tol
            hit[rest] = near
        inside[idx] = hit
        return inside

    def __repr__(self) -> str:
        return (
            f"<RootCluster: f {_range_words(*self.frequency_hz, 4)} Hz, damping ratio "
            f"{_range_words(*self.damping_ratio, 3)}, {self.polygon.size} vertices>"
        )

    @property
    def area(self) -> float:
        """Area enclosed by the outer polygon minus the holes."""
        return _signed_area(self.polygon) - sum(abs(_signed_area(h)) for h in self.holes)

    def to_dict(self) -> dict[str, Any]:
        """``{"polygon": [[re, im], ...], "frequency_hz": [lo, hi], "damping_ratio": [lo, hi]}``."""
        return {
            "polygon": [[float(z.real), float(z.imag)] for z in self.polygon],
            "frequency_hz": [float_or_none(v) for v in self.frequency_hz],
            "damping_ratio": [float_or_none(v) for v in self.damping_ratio],
        }


@dataclass(frozen=True, eq=False, repr=False)
class RootClusters(Display):
    """All root clusters of a family, with the edge-theorem loci and the centre roots.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> rc = family_root_clusters(minimast_standin())
    >>> rc  # doctest: +ELLIPSIS
    <RootClusters: 6 clusters in z (dt = 0.02 s), 0.8002 to 6.163 Hz>
    >>> print(rc.summary().splitlines()[1])  # doctest: +ELLIPSIS
    cluster 1: f 0.8... to 0.8... Hz, damping ratio 0.0... to 0.0...
    """

    domain: Domain
    dt: float | None
    clusters: tuple[RootCluster, ...]
    edge_loci: tuple[NDArray[np.complex128], ...]
    exposed_edges: int
    center_roots: NDArray[np.complex128]

    def contains(self, points: ArrayLike, tol: float = 0.0) -> NDArray[np.bool_]:
        """Whether each point lies in some cluster (within ``tol``)."""
        pts = np.atleast_1d(np.asarray(points, dtype=complex))
        out = np.zeros(pts.shape, dtype=bool)
        for c in self.clusters:
            out |= c.contains(pts, tol)
        return out

    def _where(self) -> str:
        return f"z (dt = {self.dt:g} s)" if self.domain == "z" else "s"

    def _display_rows(self) -> list[tuple[str, str]]:
        rows = [("domain", self._where()), ("clusters", str(len(self.clusters)))]
        shown = sorted(self.clusters, key=_frequency_order)
        for k, c in enumerate(shown, 1):
            rows.append(
                (
                    f"cluster {k}",
                    f"f {_range_words(*c.frequency_hz, 4)} Hz, damping ratio "
                    f"{_range_words(*c.damping_ratio, 3)}",
                )
            )
        return rows

    def summary(self) -> str:
        """One line per cluster (by frequency): natural-frequency and damping ranges."""
        rows = self._display_rows()
        head = f"{len(self.clusters)} root clusters in {self._where()}"
        return "\n".join([head, *(f"{key}: {value}" for key, value in rows[2:])])

    def __repr__(self) -> str:
        f = [v for c in self.clusters for v in c.frequency_hz if np.isfinite(v)]
        reach = f", {min(f):.4g} to {max(f):.4g} Hz" if f else ""
        return f"<RootClusters: {len(self.clusters)} clusters in {self._where()}{reach}>"

    def to_list(self) -> list[dict[str, Any]]:
        """The ``root_clusters`` entry of ``analysis.json``."""
        return [c.to_dict() for c in self.clusters]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary: the clusters plus the centre roots and the loci (as pairs)."""
        return {
            "clusters": self.to_list(),
            "resolution": [float(c.resolution) for c in self.clusters],
            "center_roots": complex_list(self.center_roots),
            "exposed_edges": int(self.exposed_edges),
            "edge_loci": [complex_list(lc[np.isfinite(lc)]) for lc in self.edge_loci],
        }


# ---------------------------------------------------------------------------- the field
class _Field:
    """``F(x) = sd(x) - eps (M_1(x) + eps M_2(x))`` for one family and one ``eps``."""

    def __init__(self, poly: AffinePolynomial) -> None:
        self.poly = poly
        self.d1 = poly.derivative(1)
        self.d2 = poly.derivative(2)

    def __call__(self, x: NDArray[np.complex128], eps: float) -> NDArray[np.float64]:
        flat = np.asarray(x, dtype=complex).ravel()
        c, g = affine_values(self.poly, flat)
        v, e, _, _ = zonotope(c, g)
        dist, _, _, inside = _segment_distance(v, e)
        sd = np.where(inside, -dist, dist)
        m1 = _max_mod(self.d1, flat)
        m2 = _max_mod(self.d2, flat)
        return np.asarray(sd - eps * (m1 + eps * m2)).reshape(np.shape(x))


def _max_mod(poly: AffinePolynomial, x: NDArray[np.complex128]) -> NDArray[np.float64]:
    c, g = affine_values(poly, x)
    v, _, _ = zonotope_vertices(c, g)
    return np.asarray(np.max(np.abs(v), axis=1))


# ---------------------------------------------------------------------------- marching squares
# Corners c0 = (i, j), c1 = (i, j+1), c2 = (i+1, j+1), c3 = (i+1, j) (row i = y, column j = x);
# edges e0 = c0-c1 (bottom), e1 = c1-c2 (right), e2 = c3-c2 (top), e3 = c0-c3 (left).
_CORNER_EDGES = {0: (0, 3), 1: (0, 1), 2: (1, 2), 3: (2, 3)}


def _edge_id(i: int, j: int, e: int, n: int) -> int:
    """Global id of edge ``e`` of cell ``(i, j)`` on an ``n x n`` node grid."""
    if e == 0:
        return i * (n - 1) + j  # horizontal edge at row i
    if e == 2:
        return (i + 1) * (n - 1) + j
    base = n * (n - 1)
    return base + i * n + (j if e == 3 else j + 1)  # vertical edge at column j / j+1


def _marching_squares(
    inside: NDArray[np.bool_],
) -> tuple[list[list[int]], dict[int, tuple[tuple[int, int], tuple[int, int]]]]:
    """Closed loops of edge ids around the ``inside`` nodes (the grid border must be outside).

    Saddle cells (diagonal corners inside) are resolved as connected, consistently with the
    8-connected components used to select a cluster; this errs on the outside.  Returns the
    loops and, for every edge id used, its two end nodes ``(inside, outside)``.
    """
    n = inside.shape[0]
    b = inside.astype(np.int8)
    case = b[:-1, :-1] + 2 * b[:-1, 1:] + 4 * b[1:, 1:] + 8 * b[1:, :-1]
    cells = np.argwhere((case != 0) & (case != 15))
    adjacency: dict[int, list[int]] = {}
    ends: dict[int, tuple[tuple[int, int], tuple[int, int]]] = {}
    corner_node = [(0, 0), (0, 1), (1, 1), (1, 0)]
    edge_corners = {0: (0, 1), 1: (1, 2), 2: (3, 2), 3: (0, 3)}
    for i, j in cells:
        i, j = int(i), int(j)
        c = int(case[i, j])
        bits = [(c >> q) & 1 for q in range(4)]
        crossing = [e for e in range(4) if bits[edge_corners[e][0]] != bits[edge_corners[e][1]]]
        pairs: list[tuple[int, int]]
        if len(crossing) == 2:
            pairs = [(crossing[0], crossing[1])]
        else:  # saddle: c = 5 (c0, c2 inside) or 10 (c1, c3 inside): cut off the outside corners
            pairs = [_CORNER_EDGES[q] for q in range(4) if not bits[q]]
        for e in crossing:
            eid = _edge_id(i, j, e, n)
            if eid not in ends:
                qa, qb = edge_corners[e]
                na = (i + corner_node[qa][0], j + corner_node[qa][1])
                nb = (i + corner_node[qb][0], j + corner_node[qb][1])
                ends[eid] = (na, nb) if bits[qa] else (nb, na)
        for e1, e2 in pairs:
            a, bb = _edge_id(i, j, e1, n), _edge_id(i, j, e2, n)
            adjacency.setdefault(a, []).append(bb)
            adjacency.setdefault(bb, []).append(a)
    loops: list[list[int]] = []
    seen: set[int] = set()
    # Every crossing edge is shared by exactly two cells (the grid border is outside), so
    # every edge id has two neighbours and the segments form disjoint cycles.
    for start in adjacency:
        if start in seen:
            continue
        loop = [start]
        seen.add(start)
        prev, cur = -1, start
        while True:
            neighbours = adjacency[cur]
            nxt = neighbours[0] if neighbours[0] != prev else neighbours[-1]
            if nxt == start or nxt in seen:
                break
            loop.append(nxt)
            seen.add(nxt)
            prev, cur = cur, nxt
        if len(loop) >= 3:
            loops.append(loop)
    return loops, ends


def _refine_crossings(
    field: _Field,
    eps: float,
    a: NDArray[np.complex128],
    b: NDArray[np.complex128],
    fa: NDArray[np.float64],
    fb: NDArray[np.float64],
    iterations: int = 10,
) -> NDArray[np.complex128]:
    """Points on segments ``a`` (F <= 0) -> ``b`` (F > 0) where ``F`` changes sign.

    Safeguarded false position (Illinois); returns the outer end of the final bracket, so
    the polygon errs on the outside.
    """
    lo = np.zeros(a.size)
    hi = np.ones(a.size)
    flo, fhi = fa.copy(), fb.copy()
    for _ in range(iterations):
        with np.errstate(divide="ignore", invalid="ignore"):
            t = lo + (hi - lo) * flo / (flo - fhi)
        t = np.where(np.isfinite(t) & (t > lo) & (t < hi), t, 0.5 * (lo + hi))
        ft = field(a + t * (b - a), eps)
        go_in = ft <= 0
        lo = np.where(go_in, t, lo)
        flo = np.where(go_in, ft, 0.5 * flo)  # Illinois: halve the stale end
        hi = np.where(go_in, hi, t)
        fhi = np.where(go_in, 0.5 * fhi, ft)
    return a + hi * (b - a)


def _cluster_on_grid(
    field: _Field, center: complex, half: float, n: int, inflate: float, seed: complex
) -> tuple[str, NDArray[np.complex128] | None, list[NDArray[np.complex128]], float, complex, float]:
    """Trace the seed's cluster on one square grid.

    Returns ``(status, outer, holes, h, centre, extent)`` with status ``"ok"``, ``"grow"``
    (the seed's component reaches the grid border; centre and extent of its nodes returned)
    or ``"missed"`` (no inside node near the seed).
    """
    from scipy import ndimage

    xs = center.real + np.linspace(-half, half, n)
    ys = center.imag + np.linspace(-half, half, n)
    h = float(xs[1] - xs[0])
    eps = inflate * h
    grid = xs[None, :] + 1j * ys[:, None]
    f = field(grid, eps)
    inside = f <= 0
    labels, _ = ndimage.label(inside, structure=np.ones((3, 3), dtype=int))
    # The seed's component: the label of the inside node nearest to the seed (within 2 h).
    dist = np.abs(grid - seed)
    cand = np.where(inside, dist, np.inf)
    pos = np.unravel_index(int(np.argmin(cand)), cand.shape)
    if not cand[pos] <= 2.0 * h:
        return "missed", None, [], h, center, 0.0
    mine = labels == labels[pos]
    border = np.concatenate([mine[0], mine[-1], mine[:, 0], mine[:, -1]])
    pts = grid[mine]
    if np.any(border):
        return (
            "grow",
            None,
            [],
            h,
            complex(
                0.5 * (pts.real.min() + pts.real.max()) + 0.5j * (pts.imag.min() + pts.imag.max())
            ),
            float(max(np.ptp(pts.real), np.ptp(pts.imag))),
        )
    loops, ends = _marching_squares(mine)
    eids = np.array(sorted(ends))
    na = np.array([ends[e][0] for e in eids])
    nb = np.array([ends[e][1] for e in eids])
    pa, pb = grid[na[:, 0], na[:, 1]], grid[nb[:, 0], nb[:, 1]]
    fa, fb = f[na[:, 0], na[:, 1]], f[nb[:, 0], nb[:, 1]]
    pts_e = _refine_crossings(field, eps, pa, pb, fa, fb)
    where = {int(e): k for k, e in enumerate(eids)}
    polys = []
    for loop in loops:
        poly = pts_e[[where[e] for e in loop]]
        if _signed_area(poly) < 0:
            poly = poly[::-1]
        polys.append(poly)
    # One 8-connected component has one outer boundary (the largest loop); the loops inside
    # it are holes.
    outer = max(polys, key=lambda p: abs(_signed_area(p)))
    holes = [p[::-1] for p in polys if p is not outer]
    ext = float(max(np.ptp(outer.real), np.ptp(outer.imag)))
    mid = complex(
        0.5 * (outer.real.min() + outer.real.max()) + 0.5j * (outer.imag.min() + outer.imag.max())
    )
    return "ok", outer, holes, h, mid, ext


def _to_s(x: NDArray[np.complex128], domain: Domain, dt: float | None) -> NDArray[np.complex128]:
    if domain == "s":
        return x
    assert dt is not None
    # Not poles.continuous_pole: that is numpy's complex division (each part times 1 / dt),
    # this divides each part by dt; the two differ in the last bit for about 40 % of the
    # points (and _ranges takes np.abs, not hypot).  Kept so that the ranges stay bit-for-bit.
    with np.errstate(divide="ignore"):
        ln = np.log(np.asarray(x, dtype=complex))
    # Real and imaginary parts apart: a complex division would turn log(0) = -inf into nan.
    out = np.empty(ln.shape, dtype=complex)
    out.real = ln.real / dt
    out.imag = ln.imag / dt
    return out


def _ranges(
    poly: NDArray[np.complex128],
    holes: list[NDArray[np.complex128]],
    domain: Domain,
    dt: float | None,
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Natural-frequency (Hz) and damping ranges over a polygonal region."""
    pts = [poly, *holes]
    # Real-axis crossings of the boundary: points of the region on the real axis.
    ring = np.concatenate([poly, poly[:1]])
    a, b = ring[:-1], ring[1:]
    cross = (a.imag > 0) != (b.imag > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        xr = a.real - a.imag * (b.real - a.real) / (b.imag - a.imag)
    xr = np.sort(xr[cross])
    pts.append(xr + 0j)
    s = _to_s(np.concatenate(pts), domain, dt)
    s = s[np.isfinite(s)]
    if s.size == 0:  # only z = 0 (s -> -inf): a delay, of infinite frequency, damping 1
        f_lo, f_hi, z_lo, z_hi = np.inf, np.inf, 1.0, 1.0
    else:
        mod = np.abs(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            zeta = np.where(mod > 0, -s.real / mod, np.nan)
        f_lo, f_hi = float(np.min(mod) / (2 * np.pi)), float(np.max(mod) / (2 * np.pi))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all nan: only s = 0, set below
            z_lo, z_hi = float(np.nanmin(zeta)), float(np.nanmax(zeta))
    one = 1.0 if domain == "z" else 0.0  # the point mapping to s = 0
    inside_one = bool(points_in_polygon([one + 0j], poly)[0])
    if domain == "z" and bool(points_in_polygon([0j], poly)[0]):
        f_hi, z_hi = float("inf"), 1.0  # z -> 0 is s -> -inf
    if inside_one:
        f_lo, z_lo, z_hi = 0.0, -1.0, 1.0
    # Real-axis segments inside: zeta = 1 on s < 0 (z in (0, 1)), -1 on s > 0 (z > 1).
    if xr.size >= 2:
        mids = 0.5 * (xr[:-1] + xr[1:])
        inner = points_in_polygon(mids + 0j, poly)
        for lo_x, hi_x, ok in zip(xr[:-1], xr[1:], inner, strict=True):
            if not ok:
                continue
            neg = (0.0, 1.0) if domain == "z" else (-np.inf, 0.0)
            if hi_x > neg[0] and lo_x < neg[1]:
                z_hi = 1.0
            if hi_x > neg[1]:
                z_lo = -1.0
    return (f_lo, f_hi), (z_lo, z_hi)


# ---------------------------------------------------------------------------- edge loci
def _exposed_edge_loci(
    poly: AffinePolynomial, points: NDArray[np.complex128], n_t: int, max_edges: int
) -> tuple[list[NDArray[np.complex128]], int]:
    """Root loci of the box edges whose images carry the value sets' nearest points."""
    k = poly.n_params
    if k == 0 or points.size == 0:
        return [], 0
    c, g = affine_values(poly, points)
    v, e, order, flip = zonotope(c, g)
    _, m, _, _ = _segment_distance(v, e)
    coords = _VertexCoords(order, flip, poly.lower, poly.upper)
    ca, cb = coords(m), coords(m + 1)
    keys = {}
    for row_a, row_b in zip(ca, cb, strict=True):
        diff = np.flatnonzero(row_a != row_b)
        if diff.size != 1:
            continue
        i = int(diff[0])
        fixed = np.delete(row_a, i)
        key = (i, tuple(fixed.tolist()))
        if key not in keys:
            lo_end = row_a.copy()
            hi_end = row_a.copy()
            lo_end[i], hi_end[i] = poly.lower[i], poly.upper[i]
            keys[key] = (lo_end, hi_end)
        if len(keys) >= max_edges:
            break
    t = np.linspace(0.0, 1.0, n_t)[:, None]
    loci = []
    for lo_end, hi_end in keys.values():
        coeffs = poly.coefficients((1 - t) * lo_end + t * hi_end)
        loci.append(roots_batch(coeffs))
    return loci, len(keys)


# ---------------------------------------------------------------------------- main entry
def root_clusters(
    poly: AffinePolynomial,
    domain: Domain,
    dt: float | None = None,
    *,
    grid: int = 101,
    inflate: float = 1.0,
    edge_points: int = 64,
    max_edges: int = 64,
    samples: int = 256,
    seed: int = 0,
) -> RootClusters:
    """Root clusters of ``poly`` over its box (filled polygons, ranges, edge loci).

    Parameters
    ----------
    poly : AffinePolynomial
        Family of constant degree (leading coefficient never 0 over the box).
    domain : {"z", "s"}
    dt : float, optional
        Sampling period (required for z: frequencies and damping go through
        ``s = log(z) / dt``).
    grid : int
        Nodes per side of each cluster's grid (resolution ``h`` about the cluster size / 75).
    inflate : float
        ``eps = inflate * h``; ``1`` (default) makes the polygon an outer approximation that
        no part of the cluster escapes between grid nodes (``h / sqrt 2 < eps``).  ``0``
        puts the polygon vertices on the exact cluster boundary instead (chords in between,
        so a root may lie outside by the chord error); a seed whose cluster is thinner than
        the grid (a segment of real roots) then falls back to ``inflate = 1``.
    edge_points : int
        Points per traced edge locus; ``max_edges`` caps the number of loci per cluster.
    samples : int
        Seeded vertex sample used to size the grids (every vertex if ``2**k`` is smaller).

    Examples
    --------
    >>> # z^2 - 1.6 z + (0.8 + b): roots 0.8 +- j sqrt(0.16 + b), b in [-0.01, 0.01]
    >>> p = AffinePolynomial([1.0, -1.6, 0.8], [[0.0, 0.0, 1.0]], [-0.01], [0.01])
    >>> rc = root_clusters(p, "z", dt=0.1)
    >>> len(rc.clusters)
    2
    >>> bool(rc.contains([0.8 + 0.4j, 0.8 + 0.387j, 0.8 - 0.41j]).all())
    True
    >>> rc.clusters[0].to_dict()["damping_ratio"][0] > 0
    True
    """
    if domain == "z" and (dt is None or not dt > 0):
        raise InputError("root clusters in the z-plane need the sampling period dt > 0")
    lo, hi = poly.leading_range()
    if lo <= 0.0 <= hi:
        raise InputError("the leading coefficient can vanish over the box: the roots are unbounded")
    if poly.degree == 0:
        return RootClusters(domain, dt, (), (), 0, np.zeros(0, complex))
    # s: frequency scaling, the clusters of p(w0 sigma) / w0^n are those of p divided by w0.
    w0 = polynomial_scale(poly) if domain == "s" else 1.0
    rc = _root_clusters(
        scale_polynomial(poly, w0),
        domain,
        dt,
        grid=grid,
        inflate=inflate,
        edge_points=edge_points,
        max_edges=max_edges,
        samples=samples,
        seed=seed,
        w0=w0,
    )
    if w0 == 1.0:
        return rc
    clusters = tuple(
        RootCluster(
            c.polygon * w0,
            tuple(h * w0 for h in c.holes),
            (c.frequency_hz[0] * w0, c.frequency_hz[1] * w0),
            c.damping_ratio,
            c.resolution * w0,
            c.seeds * w0,
        )
        for c in rc.clusters
    )
    loci = tuple(lc * w0 for lc in rc.edge_loci)
    return RootClusters(domain, dt, clusters, loci, rc.exposed_edges, rc.center_roots * w0)


def _root_clusters(
    poly: AffinePolynomial,
    domain: Domain,
    dt: float | None,
    *,
    grid: int,
    inflate: float,
    edge_points: int,
    max_edges: int,
    samples: int,
    seed: int,
    w0: float = 1.0,
) -> RootClusters:
    """:func:`root_clusters` on an (already frequency-scaled) family of degree >= 1."""
    # The grids stay within about twice the root bound of the box (clusters lie inside it).
    check_terms(
        [poly],
        2.0 * root_bound(poly),
        "root clusters",
        domain,
        w0,
        " (twice the Fujiwara bound on the roots of the box's members)",
    )
    field = _Field(poly)
    center_roots = roots_batch(poly.coefficients(poly.center)[None, :])[0]
    k = poly.n_params
    if k == 0 or not np.any(poly.basis * poly.half_width[:, None]):
        # A fixed polynomial: every cluster is a single root (a one-vertex "polygon").
        point_clusters = []
        for r in center_roots:
            (f_lo, f_hi), (z_lo, z_hi) = _ranges(np.array([r]), [], domain, dt)
            point_clusters.append(
                RootCluster(np.array([r]), (), (f_lo, f_hi), (z_lo, z_hi), 0.0, np.array([r]))
            )
        return RootClusters(domain, dt, tuple(point_clusters), (), 0, center_roots)
    if k and 2**k <= samples:
        coords = poly.vertex_coordinates(2**k)
    elif k:
        rng = np.random.default_rng(seed)
        coords = np.where(rng.integers(0, 2, (samples, k)) == 1, poly.upper, poly.lower)
    else:
        coords = np.zeros((0, 0))
    if k:
        axis = np.repeat(poly.center[None, :], 2 * k, axis=0)
        axis[np.arange(k), np.arange(k)] = poly.lower
        axis[k + np.arange(k), np.arange(k)] = poly.upper
        coords = np.vstack([coords, axis])
        sample_roots = roots_batch(poly.coefficients(coords)).ravel()
    else:
        sample_roots = np.zeros(0, complex)
    # Size each seed's grid from the sample roots nearest to it (a guess; grids then grow).
    near = (
        np.argmin(np.abs(sample_roots[:, None] - center_roots[None, :]), axis=1)
        if sample_roots.size
        else np.zeros(0, int)
    )
    scale = max(1.0, float(np.max(np.abs(center_roots))))
    # Seeds in the upper half plane first: conjugate clusters are mirrored, not recomputed.
    order = np.argsort(-center_roots.imag, kind="stable")
    found: list[RootCluster] = []
    all_points: list[NDArray[np.complex128]] = []
    for idx in order:
        s0 = complex(center_roots[idx])
        if any(c.contains([s0])[0] for c in found):
            continue
        mine = np.concatenate([[s0], sample_roots[near == idx]])
        center = complex(
            0.5 * (mine.real.min() + mine.real.max()) + 0.5j * (mine.imag.min() + mine.imag.max())
        )
        ext = float(max(np.ptp(mine.real), np.ptp(mine.imag)))
        half = max(0.65 * ext, 1e-7 * scale, 1e-3 * abs(s0.imag) if ext == 0 else 0.0)
        half = max(half, abs(center - s0) * 1.1)
        result = None
        zooms = 0
        local_inflate = inflate
        for _ in range(40):
            status, loop, holes, h, c_new, ext_new = _cluster_on_grid(
                field, center, half, grid, local_inflate, s0
            )
            if status == "grow":
                center, half = c_new, max(half * 2.0, 0.75 * ext_new)
                half = max(half, abs(center - s0) * 1.1)
                continue
            if status == "missed":
                # A part thinner than the grid (e.g. a real-root segment): inflate.
                local_inflate = max(2.0 * local_inflate, 1.0)
                continue
            result = (loop, holes, h)
            if zooms < 3 and ext_new < 0.5 * half:
                # Zoom so that the cluster spans the grid (resolution relative to its size).
                center, half = c_new, 0.6 * ext_new
                half = max(half, abs(center - s0) * 1.1, 1e-12 * scale)
                zooms += 1
                continue
            break
        if result is None:
            continue
        loop, holes, h = result
        assert loop is not None
        members = center_roots[points_in_polygon(center_roots, loop)]
        (f_lo, f_hi), (z_lo, z_hi) = _ranges(loop, holes, domain, dt)
        cl = RootCluster(loop, tuple(holes), (f_lo, f_hi), (z_lo, z_hi), float(h), members)
        found.append(cl)
        all_points.append(loop)
        if loop.imag.min() > 0:
            mirror = np.conj(loop)[::-1]
            mholes = tuple(np.conj(hh)[::-1] for hh in holes)
            found.append(
                RootCluster(mirror, mholes, (f_lo, f_hi), (z_lo, z_hi), float(h), np.conj(members))
            )
    # A coarse grid (a large cluster's) can swallow a small cluster traced earlier at a finer
    # resolution: keep only clusters not contained in another one.
    keep = []
    for i, c in enumerate(found):
        inside_other = any(
            j != i
            and o.polygon.size >= 3
            and abs(o.area) > abs(c.area)
            and bool(np.all(points_in_polygon(c.polygon, o.polygon)))
            for j, o in enumerate(found)
        )
        if not inside_other:
            keep.append(c)
    found = keep
    all_points = [c.polygon for c in found if c.polygon.imag.max() >= 0]
    loci: list[NDArray[np.complex128]] = []
    n_edges = 0
    for loop in all_points:
        lc, ne = _exposed_edge_loci(poly, loop, edge_points, max_edges)
        loci.extend(lc)
        n_edges += ne
    return RootClusters(domain, dt, tuple(found), tuple(loci), n_edges, center_roots)


def family_root_clusters(family: AffineFamily, **kwargs: Any) -> RootClusters:
    """Root clusters of the family's denominator (its poles).

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> rc = family_root_clusters(minimast_standin())
    >>> len(rc.clusters), [round(c.frequency_hz[0], 2) for c in rc.clusters][:2]
    (6, [6.15, 6.15])
    """
    return root_clusters(family.denominator, family.domain, family.dt, **kwargs)


def _frequency_unit(time_unit: str) -> str:
    """``Hz`` for seconds, ``cycles/<unit>`` otherwise (dt = 1: cycles per sample)."""
    return "Hz" if time_unit == "s" else f"cycles/{time_unit}"


def _range_words(lo: float, hi: float, digits: int) -> str:
    """``lo to hi`` with an unbounded end written as a word (never ``inf``)."""

    def one(x: float) -> str:
        if np.isnan(x):
            return "undefined"
        if np.isinf(x):
            return "unbounded" if x > 0 else "-unbounded"
        return f"{x:.{digits}g}"

    return f"{one(lo)} to {one(hi)}"


def _cluster_title(k: int, c: RootCluster, domain: Domain, funit: str) -> str:
    """Panel title: the cluster's number, frequency and damping ranges, and what they mean."""
    f_lo, f_hi = c.frequency_hz
    z_lo, z_hi = c.damping_ratio
    if np.isinf(f_hi) and np.isfinite(f_lo):
        f_text = f"f ≥ {f_lo:.4g} {funit} (unbounded)"
    else:
        f_text = f"f {_range_words(f_lo, f_hi, 4)} {funit}"
    lines = [f"cluster {k}: {f_text}", f"ζ {_range_words(z_lo, z_hi, 3)}"]
    why = []
    one = 1.0 if domain == "z" else 0.0
    if bool(c.contains([one + 0j])[0]):
        why.append(f"{'z = 1' if domain == 'z' else 's = 0'} (on the stability boundary)")
    if domain == "z" and np.isinf(f_hi):
        why.append("z = 0 (where f is unbounded)")
    if why:
        lines.append("contains " + " and ".join(why))
    return "\n".join(lines)


def _frequency_order(c: RootCluster) -> tuple[float, float]:
    """Sort key: the cluster's lowest, then highest natural frequency (NaN last)."""
    lo, hi = c.frequency_hz
    return (np.inf if np.isnan(lo) else lo, np.inf if np.isnan(hi) else hi)


def _text_inches(text: str, size: str | float) -> float:
    """Width in inches of ``text`` (its longest line) at font ``size``, as Agg draws it."""
    from matplotlib.backends.backend_agg import RendererAgg
    from matplotlib.font_manager import FontProperties

    renderer = RendererAgg(1, 1, 72)
    prop = FontProperties(size=size)
    return max(
        renderer.get_text_width_height_descent(line, prop, ismath=False)[0] / 72.0
        for line in text.split("\n")
    )


def _wrap(text: str, width_in: float, size: str | float) -> str:
    """Wrap ``text`` at spaces into lines at most ``width_in`` wide (a longer word stays)."""
    out: list[str] = []
    for part in text.split("\n"):
        line = ""
        for word in part.split(" "):
            trial = f"{line} {word}" if line else word
            if line and _text_inches(trial, size) > width_in:
                out.append(line)
                line = word
            else:
                line = trial
        out.append(line)
    return "\n".join(out)


def _legend_columns(labels: list[str], width_in: float, size: str | float) -> int:
    """The most legend columns (matplotlib's split into consecutive runs) that fit."""
    from matplotlib.font_manager import FontProperties

    em = FontProperties(size=size).get_size_in_points() / 72.0
    widths = [_text_inches(label, size) for label in labels]
    for ncols in range(len(labels), 1, -1):
        chunks = np.array_split(np.array(widths), ncols)
        # handle 2 em + pad 0.8 em per column, 2 em between columns, 0.4 em border each side
        total = sum(float(c.max()) + 2.8 * em for c in chunks if c.size)
        total += 2.0 * em * (ncols - 1) + 0.8 * em
        if total <= width_in:
            return ncols
    return 1


def _boundary_note(
    domain: Domain,
    xl: tuple[float, float],
    yl: tuple[float, float],
) -> str | None:
    """Where the stability boundary is when it is not visible in a panel, else None."""
    if domain == "z":
        corners = np.array(
            [xl[0] + 1j * yl[0], xl[0] + 1j * yl[1], xl[1] + 1j * yl[0], xl[1] + 1j * yl[1]]
        )
        near = complex(np.clip(0.0, *xl), np.clip(0.0, *yl))  # view point closest to 0
        r_min, r_max = abs(near), float(np.max(np.abs(corners)))
        span = max(xl[1] - xl[0], yl[1] - yl[0])
        if r_max < 1.0:
            return "unit circle out of view (|z| < 1 everywhere here)"
        if r_min > 1.0:
            return "unit circle out of view (|z| > 1 everywhere here)"
        if span > 50.0:
            return "unit circle too small to see at this scale"
        return None
    if xl[1] < 0.0:
        return "imaginary axis out of view (to the right: Re s < 0 here)"
    if xl[0] > 0.0:
        return "imaginary axis out of view (to the left: Re s > 0 here)"
    return None


_VECTOR_MARKERS = 2000
"""Above this many extra roots in a panel, their markers are rasterised in vector formats."""


def plot_root_clusters(
    clusters: RootClusters,
    *,
    extra_roots: ArrayLike | None = None,
    extra_label: str = "given roots",
    nominal_roots: ArrayLike | None = None,
    upper_half: bool = True,
    separate: bool = True,
    show_loci: bool = True,
    figsize: tuple[float, float] | None = None,
    title: str | None = None,
    time_unit: str | None = None,
    outside_note: str | None = None,
    axes: Any = None,
) -> Any:
    """Plot the clusters like the paper's Fig. 8, in a new figure or into given axes.

    Each panel is titled with its cluster's number (in order of increasing frequency, the
    order of the report's tables) and its natural-frequency and damping ranges, an unbounded
    end written as a word.  A legend below the panels names every marker; the stability
    boundary (the unit circle for z, the imaginary axis for s) is drawn where it is in view
    and a panel says where it is otherwise.  When some of the marked roots lie outside every
    cluster, the legend says how many.

    Parameters
    ----------
    clusters : RootClusters
    extra_roots : array_like of complex, optional
        Roots to mark (e.g. the poles of the realised models ``p^gamma``), drawn as ``*``.
    extra_label : str
        Their legend entry.
    nominal_roots : array_like of complex, optional
        The nominal model's poles, drawn as ``x`` (the ``+`` are the box-centre member's,
        which is not the nominal where the box is not centred on it).
    upper_half : bool
        Only clusters reaching the upper half plane (their conjugates are mirror images).
    separate : bool
        One zoomed panel per cluster (as in Fig. 8) instead of one overview.
    show_loci : bool
        Draw the exposed edges' root loci as dots.
    figsize : (float, float), optional
        Inches; default 4 x 3.6 per panel (at least 7.2 wide) plus room for the legend.
    title : str, optional
        Figure title, wrapped to the figure's width and shown as written (no mathtext).
    time_unit : str, optional
        The unit of time: ``"s"`` (frequencies in Hz, s in rad/s) or ``"sample"``
        (cycles/sample, rad/sample).  Default ``"sample"`` when ``clusters.dt == 1`` (a
        record without a time base), else ``"s"``.
    outside_note : str, optional
        Added to the legend's count of marked roots outside every cluster (say why they may
        be there), shown only when there are such roots.
    axes : matplotlib Axes or sequence of Axes, optional
        Draw into these instead of a new figure: one Axes per panel (one with
        ``separate=False``), e.g. a python-control ``pole_zero_plot``'s or ``root_locus_plot``'s
        (the same plane: ``z``, or ``s`` in rad/s).  Limits, labels and panel titles are set
        as in the figure; the figure's legend and title are not (the artists carry labels).

    Returns
    -------
    matplotlib.figure.Figure or list of matplotlib artists
        A new figure (no pyplot state), or, with ``axes``, the artists drawn into them.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> fig = plot_root_clusters(family_root_clusters(minimast_standin()))
    >>> len(fig.axes), fig.axes[0].get_xlabel()
    (3, 'Re z')
    >>> from matplotlib.figure import Figure
    >>> ax = Figure().subplots()
    >>> artists = plot_root_clusters(family_root_clusters(minimast_standin()), axes=ax,
    ...                              separate=False)
    >>> artists[0].get_label()
    'root cluster (outer approximation)'
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from matplotlib.ticker import MaxNLocator

    domain = clusters.domain
    unit = time_unit or ("sample" if clusters.dt == 1.0 else "s")
    funit = _frequency_unit(unit)
    sel = [c for c in clusters.clusters if not upper_half or c.polygon.imag.max() >= 0]
    sel.sort(key=_frequency_order)  # stable: equal keys keep the clusters' order
    extra = None if extra_roots is None else np.asarray(extra_roots, dtype=complex).ravel()
    nominal = None if nominal_roots is None else np.asarray(nominal_roots, dtype=complex).ravel()
    panels = len(sel) if separate else 1
    cols = min(panels, 3) if panels else 1
    rows = max(1, -(-panels // cols))
    width = figsize[0] if figsize else max(4.0 * cols, 7.2)

    # Legend entries (proxies, so that a marker missing from one panel is still named).
    boundary = (
        "unit circle |z| = 1 (stability boundary)"
        if domain == "z"
        else "imaginary axis Re s = 0 (stability boundary)"
    )
    handles: list[Any] = [
        Patch(
            facecolor="C0", alpha=0.25, edgecolor="C0", label="root cluster (outer approximation)"
        )
    ]
    loci = (
        np.concatenate([lc.ravel() for lc in clusters.edge_loci])
        if clusters.edge_loci
        else (np.zeros(0, complex))
    )
    loci = loci[np.isfinite(loci)]
    if show_loci and loci.size:
        handles.append(
            Line2D([], [], ls="", marker=".", color="C0", label="root loci of exposed box edges")
        )
    handles.append(
        Line2D(
            [], [], ls="", marker="+", color="k", markersize=8, label="box-centre member's roots"
        )
    )
    if nominal is not None:
        handles.append(
            Line2D(
                [], [], ls="", marker="x", color="C1", markersize=6, label="nominal model's poles"
            )
        )
    if extra is not None:
        handles.append(
            Line2D([], [], ls="", marker="*", color="C3", markersize=7, label=extra_label)
        )
    handles.append(Line2D([], [], color="k", linewidth=0.6, label=boundary))
    notes = []
    if extra is not None and extra.size:
        out = int(np.count_nonzero(~clusters.contains(extra)))
        if out:
            notes.append(
                f"{out} of {extra.size} {extra_label} (*) lie outside every cluster"
                + (f": {outside_note}" if outside_note else ".")
            )
    widest = _legend_columns([h.get_label() for h in handles], width - 0.3, "small")
    legend_rows = -(-len(handles) // widest)
    ncols = -(-len(handles) // legend_rows)  # as many rows, filled evenly
    note_text = _wrap("\n".join(notes), width - 0.3, "small") if notes else None
    note_lines = 0 if note_text is None else note_text.count("\n") + 1
    title_text = None if title is None else _wrap(title, width - 0.3, "large")
    title_lines = 0 if title_text is None else title_text.count("\n") + 1
    height = (
        figsize[1]
        if figsize
        else 3.6 * rows + 0.25 * title_lines + 0.2 * (legend_rows + note_lines) + 0.3
    )
    given = given_axes(axes, panels, "plot_root_clusters")
    fig = None
    if given is None:
        fig = Figure(figsize=(width, height), layout="constrained")
        panel_axes = list(np.atleast_1d(fig.subplots(rows, cols, squeeze=False).ravel()))
        for ax in panel_axes[panels:]:
            fig.delaxes(ax)
    else:
        panel_axes = given[:panels]
    groups = [[c] for c in sel] if separate else [sel]
    artists: list[Any] = []

    def label(text: str, k: int) -> str:
        # Each marker named once (first panel), as the figure's legend does.
        return text if k == 0 else "_nolegend_"

    for k, (ax, group) in enumerate(zip(panel_axes, groups, strict=False)):
        for n, c in enumerate(group):
            ring = np.concatenate([c.polygon, c.polygon[:1]])
            artists += ax.fill(
                ring.real,
                ring.imag,
                color="C0",
                alpha=0.25,
                linewidth=0,
                label=label("root cluster (outer approximation)", k + n),
            )
            artists += ax.plot(ring.real, ring.imag, color="C0", linewidth=0.8)
        if group:
            allp = np.concatenate([c.polygon for c in group])
            pad = 0.15 * max(np.ptp(allp.real), np.ptp(allp.imag), 1e-12)
            xl = (allp.real.min() - pad, allp.real.max() + pad)
            yl = (allp.imag.min() - pad, allp.imag.max() + pad)
        else:
            xl, yl = (-1.1, 1.1), (-1.1, 1.1)

        def in_view(
            z: NDArray[np.complex128], xl: tuple[float, float] = xl, yl: tuple[float, float] = yl
        ) -> NDArray[np.bool_]:
            return (z.real >= xl[0]) & (z.real <= xl[1]) & (z.imag >= yl[0]) & (z.imag <= yl[1])

        if show_loci and loci.size:
            lv = loci[in_view(loci)]
            # Thousands of dots: one raster layer in an SVG (about 0.8 MB as vectors).
            artists += ax.plot(
                lv.real,
                lv.imag,
                ".",
                color="C0",
                markersize=1.5,
                rasterized=True,
                label=label("root loci of exposed box edges", k),
            )
        cr = clusters.center_roots[in_view(clusters.center_roots)]
        artists += ax.plot(
            cr.real,
            cr.imag,
            "k+",
            markersize=8,
            zorder=4,
            label=label("box-centre member's roots", k),
        )
        if extra is not None:
            ev = extra[in_view(extra)]
            # Thousands of markers (a long record's realised models): one raster layer in
            # an SVG, which would otherwise hold an element per marker (5 MB).
            artists += ax.plot(
                ev.real,
                ev.imag,
                "*",
                color="C3",
                markersize=5,
                label=label(extra_label, k),
                rasterized=ev.size > _VECTOR_MARKERS,
            )
        if nominal is not None:
            nv = nominal[in_view(nominal)]
            artists += ax.plot(
                nv.real,
                nv.imag,
                "x",
                color="C1",
                markersize=6,
                zorder=4,
                label=label("nominal model's poles", k),
            )
        if domain == "z":
            th = np.linspace(0, 2 * np.pi, 20001)
            circle = np.exp(1j * th)
            # Points out of view become gaps (not chords across the panel) and leave the file.
            cv = np.where(in_view(circle), circle, np.nan)
            if np.isfinite(cv).any():
                artists += ax.plot(cv.real, cv.imag, "k-", linewidth=0.6, label=label(boundary, k))
        elif xl[0] <= 0.0 <= xl[1]:
            artists.append(ax.axvline(0.0, color="k", linewidth=0.6, label=label(boundary, k)))
        note = _boundary_note(domain, xl, yl)
        if note:
            artists.append(
                ax.text(
                    0.02,
                    0.02,
                    note,
                    transform=ax.transAxes,
                    fontsize="x-small",
                    color="0.3",
                    ha="left",
                    va="bottom",
                )
            )
        ax.set_xlim(*xl)
        ax.set_ylim(*yl)
        if domain == "z":
            ax.set_xlabel("Re z")
            ax.set_ylabel("Im z")
        else:
            ax.set_xlabel(f"Re s (rad/{unit})")
            ax.set_ylabel(f"Im s (rad/{unit})")
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4))
        ax.yaxis.set_major_locator(MaxNLocator(nbins=5))
        ax.grid(True, alpha=0.3)
        if separate and group:
            ax.set_title(
                _cluster_title(k + 1, group[0], domain, funit), fontsize="small", parse_math=False
            )
    if fig is None:
        return artists
    legend = fig.legend(
        handles=handles,
        loc="outside lower center",
        ncols=ncols,
        fontsize="small",
        title=note_text,
        title_fontsize="small",
        alignment="left",
        frameon=False,
    )
    if note_text:
        legend.get_title().set_color("C3")
    if title_text:
        fig.suptitle(title_text, parse_math=False)
    return fig
