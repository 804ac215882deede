"""Order selection: the stabilisation diagram of OKID/ERA and a suggested order.

The identification is run once for the largest order asked for (one OKID fit, one set of
Markov parameters, one Hankel matrix and one SVD, :func:`~intervalsysid.identify.era.era_orders`)
and realised at every order of the range.  A pole of order ``m`` is **stable** when the
nearest pole of the previous order in the range has the same natural frequency (within
``freq_tol``, relative), the same damping (within ``damping_tol``, relative) and, with
several outputs, the same mode shape (MAC at least ``mac_tol``): the field's usual 1 %,
5 % and 0.98.  Poles outside the unit circle (or with negative damping) are **unstable**;
the rest are **new** or stable in **frequency** only.

A **stable column** is a frequency at which stable poles line up over the orders: the stable
poles grouped by frequency (within ``2 freq_tol`` of each other), kept when they are stable
in at least ``min_stable`` orders and in at least half of the orders of the range: a
physical mode, once found, stays; noise modes come and go, and the few that line up do so
only at high orders, over a few of them (on the Mini-Mast, orders 2 to 30: the three modes
are stable in 12 to 14 of the 15 orders, the best noise columns in 4 and 3).  The
**suggested order** is the smallest order of the range whose model has a pole in every
stable column; the result records which columns and why.

Examples
--------
>>> from intervalsysid.examples import minimast
>>> diagram = stabilization_diagram(minimast.generate(seed=0).data, range(2, 17, 2))
>>> diagram.suggested_order, len(diagram.columns)
(6, 3)
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..data import IOData
from ..errors import InputError
from ..units import frequency_unit
from .era import default_hankel_shape, era_orders, modal_table
from .okid import default_observer_order, okid

__all__ = [
    "DEFAULT_ORDERS",
    "StabilizationDiagram",
    "default_orders",
    "parse_orders",
    "stabilization_diagram",
]

DEFAULT_ORDERS = (2, 30)
"""The default range of ``orders`` (every even order; capped by what the record supports)."""

STATUSES = ("stable", "frequency", "new", "unstable")
"""The status of a pole in the diagram, from best to worst."""


@dataclass(frozen=True)
class StabilizationDiagram:
    """The poles of every order, their status, the stable columns and the suggested order.

    Attributes
    ----------
    orders : tuple of int
        The model orders realised, ascending.
    poles : list of list of dict
        Per order, its modes (upper pole of each pair, and the real poles):
        ``frequency_hz``, ``damping_ratio``, ``radius`` (``|z|``), ``status`` (one of
        :data:`STATUSES`), ``mac`` (with the matched pole of the previous order; None with one
        output or no previous order), ``emac``.
    columns : list of dict
        The stable columns: ``frequency_hz`` and ``damping_ratio`` (medians), ``stable_in``
        (the orders where the column has a stable pole), ``first_order``.
    suggested_order : int
    reason : str
        Why that order, in a sentence.
    hankel_singular_values : ndarray
        Of the Hankel matrix behind every order (the first ``2 max(orders) + 2``).
    dt : float
    tolerances : dict
        ``freq_tol``, ``damping_tol``, ``mac_tol``, ``min_stable``.
    settings : dict
        ``observer_order``, ``hankel_rows``, ``hankel_cols``, ``inputs``, ``outputs``.
    """

    orders: tuple[int, ...]
    poles: list[list[dict[str, Any]]]
    columns: list[dict[str, Any]]
    suggested_order: int
    reason: str
    hankel_singular_values: NDArray[np.float64]
    dt: float
    tolerances: dict[str, float]
    settings: dict[str, int]

    @property
    def frequency_unit(self) -> str:
        """``"Hz"``, or ``"cycles/sample"`` when the record had no time base (``dt = 1``)."""
        return frequency_unit(self.dt)

    def summary(self) -> str:
        cols = ", ".join(f"{c['frequency_hz']:.4g}" for c in self.columns) or "none"
        return (
            f"stabilisation diagram, orders {self.orders[0]}..{self.orders[-1]}: "
            f"{len(self.columns)} stable column(s) at {cols} {self.frequency_unit}; "
            f"suggested order {self.suggested_order}"
        )

    def __repr__(self) -> str:
        return f"<StabilizationDiagram: {self.summary()}>"

    def brief(self) -> dict[str, Any]:
        """What a run with ``--order auto`` records (``order_selection``): :meth:`to_dict`
        without the poles of every order and the singular values."""
        out = self.to_dict()
        out.pop("poles")
        out.pop("hankel_singular_values")
        return out

    def to_dict(self) -> dict[str, Any]:
        """The JSON record (``orders.json``; ``order_selection`` of a run with ``--order auto``)."""
        from ..jsonutil import jsonable

        return {
            "orders": list(self.orders),
            "suggested_order": int(self.suggested_order),
            "reason": self.reason,
            "frequency_unit": self.frequency_unit,
            "columns": jsonable(self.columns),
            "tolerances": dict(self.tolerances),
            "settings": dict(self.settings),
            "hankel_singular_values": jsonable(self.hankel_singular_values),
            "poles": {str(m): jsonable(p) for m, p in zip(self.orders, self.poles, strict=True)},
        }


def default_orders(data: IOData, top: int = DEFAULT_ORDERS[1]) -> list[int]:
    """Every even order from 2 to ``top``, capped so that OKID stays overdetermined.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> default_orders(minimast.generate(seed=0).data)[-1]
    30
    """
    q, r, n = data.outputs, data.inputs, data.samples
    # The unknowns per output of the OKID fit, (r + q) p + r, at most a tenth of the samples.
    p_max = max((n // 10 - r) // (r + q), 1)
    top = max(2, min(int(top), p_max * q))
    return list(range(2, top + 1, 2))


def parse_orders(text: str) -> list[int]:
    """``"LO:HI"`` (every even order; odd ``LO`` keeps odd ones too: step 1), or
    ``"LO:HI:STEP"``, or a comma list.

    Examples
    --------
    >>> parse_orders("2:10"), parse_orders("1:4"), parse_orders("4,6,9")
    ([2, 4, 6, 8, 10], [1, 2, 3, 4], [4, 6, 9])
    """
    t = text.strip()
    try:
        if ":" in t:
            parts = [int(x) for x in t.split(":")]
            if len(parts) not in (2, 3):
                raise ValueError
            lo, hi = parts[0], parts[1]
            step = parts[2] if len(parts) == 3 else (2 if lo % 2 == 0 else 1)
            orders = list(range(lo, hi + 1, step)) if step > 0 else []
        else:
            orders = sorted({int(x) for x in t.split(",") if x.strip()})
    except ValueError:
        raise InputError(
            f"--orders {text!r} is not LO:HI, LO:HI:STEP or a list: give e.g. --orders 2:30"
        ) from None
    if not orders or orders[0] < 1:
        raise InputError(f"--orders {text!r} gives no order >= 1: give e.g. --orders 2:30")
    return orders


def _mac(a: NDArray[np.complex128], b: NDArray[np.complex128]) -> float:
    den = float(np.vdot(a, a).real * np.vdot(b, b).real)
    return float(abs(np.vdot(a, b)) ** 2 / den) if den > 0 else 0.0


def _poles_of(result: Any, dt: float) -> list[dict[str, Any]]:
    lam, Psi = np.linalg.eig(result.A)
    shapes = result.C @ Psi
    out = []
    for mode in modal_table(result, dt):
        i = int(np.argmin(np.abs(lam - mode.pole)))
        out.append(
            {
                "frequency_hz": float(mode.frequency_hz),
                "damping_ratio": float(mode.damping_ratio),
                "radius": float(abs(mode.pole)),
                "emac": float(mode.emac),
                "shape": shapes[:, i],
            }
        )
    return out


def _status(
    poles: list[dict[str, Any]],
    previous: list[dict[str, Any]] | None,
    freq_tol: float,
    damping_tol: float,
    mac_tol: float,
    several_outputs: bool,
) -> None:
    for p in poles:
        p["mac"] = None
        if p["radius"] >= 1.0 or p["damping_ratio"] <= 0.0:
            p["status"] = "unstable"
            continue
        if not previous:
            p["status"] = "new"
            continue
        f = p["frequency_hz"]
        near = min(previous, key=lambda o: abs(o["frequency_hz"] - f))
        same_f = abs(near["frequency_hz"] - f) <= freq_tol * max(f, 1e-300)
        zeta = p["damping_ratio"]
        same_z = abs(near["damping_ratio"] - zeta) <= damping_tol * max(abs(zeta), 1e-300)
        mac = _mac(p["shape"], near["shape"]) if several_outputs else None
        p["mac"] = mac
        same_shape = mac is None or mac >= mac_tol
        if same_f and same_z and same_shape and near["radius"] < 1.0:
            p["status"] = "stable"
        else:
            p["status"] = "frequency" if same_f else "new"


def _columns(
    orders: Sequence[int], poles: list[list[dict[str, Any]]], freq_tol: float, min_stable: int
) -> list[dict[str, Any]]:
    stable = sorted(
        (p["frequency_hz"], p["damping_ratio"], m)
        for m, ps in zip(orders, poles, strict=True)
        for p in ps
        if p["status"] == "stable"
    )
    groups: list[list[tuple[float, float, int]]] = []
    for item in stable:
        if groups and item[0] - groups[-1][-1][0] <= 2 * freq_tol * item[0]:
            groups[-1].append(item)
        else:
            groups.append([item])
    out = []
    for g in groups:
        in_orders = sorted({m for _, _, m in g})
        first = in_orders[0]
        if len(in_orders) >= max(min_stable, 0.5 * len(orders)):
            out.append(
                {
                    "frequency_hz": float(np.median([f for f, _, _ in g])),
                    "damping_ratio": float(np.median([z for _, z, _ in g])),
                    "stable_in": in_orders,
                    "first_order": int(first),
                }
            )
    return out


def _suggest(
    orders: Sequence[int],
    poles: list[list[dict[str, Any]]],
    columns: list[dict[str, Any]],
    freq_tol: float,
    unit: str,
    hsv: NDArray[np.float64],
) -> tuple[int, str]:
    if not columns:
        ratio = hsv[:-1] / np.maximum(hsv[1:], np.finfo(float).tiny)
        allowed = [m for m in orders if m < hsv.size]
        m = max(allowed, key=lambda k: ratio[k - 1]) if allowed else orders[-1]
        return m, (
            f"no stable column in orders {orders[0]}..{orders[-1]}: order {m} is at the largest "
            f"drop of the Hankel singular values (s_{m}/s_{m + 1} = {ratio[m - 1]:.3g}) among "
            "them; widen --orders, or check the record (input energy, noise, length)"
        )
    for m, ps in zip(orders, poles, strict=True):
        found = [
            any(
                p["status"] != "unstable"
                and abs(p["frequency_hz"] - c["frequency_hz"]) <= 2 * freq_tol * c["frequency_hz"]
                for p in ps
            )
            for c in columns
        ]
        if all(found):
            freqs = ", ".join(f"{c['frequency_hz']:.4g}" for c in columns)
            return m, (
                f"order {m} is the smallest of {orders[0]}..{orders[-1]} whose model has a pole "
                f"in each of the {len(columns)} stable column(s) ({freqs} {unit})"
            )
    m = orders[-1]
    return m, f"no order holds every stable column at once: the largest order, {m}, is suggested"


def stabilization_diagram(
    data: IOData,
    orders: Iterable[int] | None = None,
    observer_order: int | None = None,
    hankel_rows: int | None = None,
    hankel_cols: int | None = None,
    freq_tol: float = 0.01,
    damping_tol: float = 0.05,
    mac_tol: float = 0.98,
    min_stable: int = 3,
) -> StabilizationDiagram:
    """The stabilisation diagram of ``data`` over ``orders`` and the order it suggests.

    Parameters
    ----------
    data : IOData
        One input and one output, or several.
    orders : iterable of int, optional
        Default :func:`default_orders` (every even order from 2 to 30, as the record allows).
    observer_order, hankel_rows, hankel_cols : int, optional
        As for :func:`~intervalsysid.identify.nominal.identify_nominal`, the defaults those
        of the largest order.
    freq_tol, damping_tol, mac_tol : float
        Relative frequency and damping changes, and the least MAC, of a stable pole.
    min_stable : int
        Least number of orders with a stable pole for a stable column (besides half of the
        orders of the range).

    Raises
    ------
    InputError
        Orders that are not positive, or above what the record supports.

    Examples
    --------
    >>> from intervalsysid.examples import modal
    >>> dg = stabilization_diagram(modal.generate(seed=0, samples=4096).data, range(2, 21, 2))
    >>> dg.suggested_order, [round(c["frequency_hz"], 1) for c in dg.columns]
    (10, [0.8, 2.9, 3.2, 5.6, 8.7])
    """
    ms = sorted({int(m) for m in (default_orders(data) if orders is None else orders)})
    if not ms or ms[0] < 1:
        raise InputError("the orders of a stabilisation diagram must be positive integers")
    top = ms[-1]
    q, r = data.outputs, data.inputs
    p = observer_order or default_observer_order(top, q, data.samples, r)
    if p * q < top:
        raise InputError(
            f"order {top} needs an OKID observer order of at least {-(-top // q)} "
            f"(p q >= m), but {p} is what {data.samples} samples allow: lower --orders"
        )
    d_rows, d_cols = default_hankel_shape(top, q, r, p)
    rows = hankel_rows or d_rows
    cols = hankel_cols or d_cols
    fit = okid(data.u, data.y, p)
    results = era_orders(fit.markov(rows + cols + 1), ms, rows, cols, clip=True)
    dropped = [m for m in ms if m > results[-1].order]
    ms = [r.order for r in results]
    poles: list[list[dict[str, Any]]] = []
    previous = None
    for res in results:
        ps = _poles_of(res, data.dt)
        _status(ps, previous, freq_tol, damping_tol, mac_tol, q > 1)
        poles.append(ps)
        previous = ps
    unit = frequency_unit(data.dt)
    if dropped:
        # The data hold exactly ms[-1] states (noise-free): that model's modes are the answer.
        columns = [
            {
                "frequency_hz": p_["frequency_hz"],
                "damping_ratio": p_["damping_ratio"],
                "stable_in": [m for m in ms if m >= ms[-1]],
                "first_order": ms[-1],
            }
            for p_ in poles[-1]
            if p_["status"] != "unstable"
        ]
        suggested = ms[-1]
        reason = (
            f"only {ms[-1]} Hankel singular values exceed rounding level (noise-free data): "
            f"order {ms[-1]} is exact, orders {dropped[0]}..{dropped[-1]} are left out"
        )
    else:
        columns = _columns(ms, poles, freq_tol, min_stable)
        hsv = results[0].hankel_singular_values
        suggested, reason = _suggest(ms, poles, columns, freq_tol, unit, hsv[: ms[-1] + 2])
    for ps in poles:
        for pole in ps:
            pole.pop("shape")
    return StabilizationDiagram(
        orders=tuple(ms),
        poles=poles,
        columns=columns,
        suggested_order=int(suggested),
        reason=reason,
        hankel_singular_values=results[0].hankel_singular_values[: 2 * top + 2].copy(),
        dt=float(data.dt),
        tolerances={
            "freq_tol": float(freq_tol),
            "damping_tol": float(damping_tol),
            "mac_tol": float(mac_tol),
            "min_stable": int(min_stable),
        },
        settings={
            "observer_order": int(p),
            "hankel_rows": int(rows),
            "hankel_cols": int(cols),
            "inputs": int(r),
            "outputs": int(q),
        },
    )
