"""How results show in a notebook: a short ``repr``, a plain-text summary, an HTML table;
and what every figure shares (given axes, the frequency unit).

Every main result (data, nominal model, families, envelopes, clusters, stability, the run)
follows one pattern: ``repr`` is one line ``<Class: what it is>``, :meth:`summary` a few
lines of plain text, and ``_repr_html_`` (which Jupyter calls) a two-column table of the
same facts.  The table is built from ``_display_rows()``; every cell is escaped, because
names (channels, families, sources) come from files a user did not write.

Examples
--------
>>> table = html_table("IOData", [("inputs", "<u>")])
>>> table.startswith("<table"), "&lt;u&gt;" in table, "<u>" in table
(True, True, False)
"""

from __future__ import annotations

import html
from collections.abc import Sequence
from typing import Any

import numpy as np

from intervalsysid.errors import InputError

__all__ = [
    "FREQUENCY_UNITS",
    "Display",
    "frequency_factor",
    "given_axes",
    "html_table",
    "number",
    "text_rows",
]

_TABLE = 'style="border-collapse: collapse; text-align: left"'
_HEAD = 'style="text-align: left; padding: 2px 8px"'
_KEY = 'style="text-align: left; padding: 2px 8px; font-weight: bold; vertical-align: top"'
_VALUE = 'style="text-align: left; padding: 2px 8px; white-space: pre-wrap"'


def html_table(title: str, rows: Sequence[tuple[str, Any]]) -> str:
    """A titled two-column table, every cell escaped (names may come from files).

    Examples
    --------
    >>> "&lt;b&gt;" in html_table("<b>", [])
    True
    """
    body = "".join(
        f"<tr><td {_KEY}>{html.escape(str(key))}</td><td {_VALUE}>{html.escape(str(value))}</td>"
        "</tr>"
        for key, value in rows
    )
    return (
        f'<table {_TABLE}><thead><tr><th colspan="2" {_HEAD}>{html.escape(str(title))}</th>'
        f"</tr></thead><tbody>{body}</tbody></table>"
    )


def text_rows(rows: Sequence[tuple[str, Any]]) -> str:
    """The rows as ``key: value`` lines (the plain-text form of the table).

    Examples
    --------
    >>> print(text_rows([("order", 6), ("dt", "0.02 s")]))
    order: 6
    dt: 0.02 s
    """
    return "\n".join(f"{key}: {value}" for key, value in rows)


def number(value: float, digits: int = 4) -> str:
    """A float for a table: ``digits`` significant digits, ``inf`` and ``nan`` as words.

    Examples
    --------
    >>> number(0.123456), number(float("inf")), number(float("nan"))
    ('0.1235', 'unbounded', 'undefined')
    """
    v = float(value)
    if np.isnan(v):
        return "undefined"
    if np.isinf(v):
        return "unbounded" if v > 0 else "-unbounded"
    return f"{v:.{digits}g}"


class Display:
    """Mixin: ``_repr_html_`` from the class's ``_display_rows()`` (title: the class name).

    Without ``_display_rows`` the rows are the lines of ``summary()``, each split at its
    first ``": "`` (a line without one spans the row).

    Examples
    --------
    >>> class Thing(Display):
    ...     def _display_rows(self):
    ...         return [("name", "<x>")]
    >>> "&lt;x&gt;" in Thing()._repr_html_()
    True
    >>> class Told(Display):
    ...     def summary(self):
    ...         return "3 families\\nwarning: none"
    >>> Told()._display_rows()
    [('', '3 families'), ('warning', 'none')]
    """

    def _display_rows(self) -> list[tuple[str, Any]]:
        rows: list[tuple[str, Any]] = []
        for line in self.summary().splitlines():  # type: ignore[attr-defined]
            key, sep, value = line.strip().partition(": ")
            rows.append((key, value) if sep and len(key) <= 40 else ("", line.strip()))
        return rows

    def _display_title(self) -> str:
        return type(self).__name__

    def _repr_html_(self) -> str:
        return html_table(self._display_title(), self._display_rows())


# ---------------------------------------------------------------------------- figures
FREQUENCY_UNITS = {"Hz": 1.0, "rad/s": 2 * np.pi}
"""The frequency axes a figure can have, and their factor from Hz (python-control's
``bode_plot`` draws rad/s unless given ``Hz=True``)."""


def frequency_factor(frequency_unit: str) -> float:
    """The factor from Hz to ``frequency_unit`` (``"Hz"`` or ``"rad/s"``).

    Examples
    --------
    >>> frequency_factor("Hz"), round(frequency_factor("rad/s"), 4)
    (1.0, 6.2832)
    """
    if frequency_unit not in FREQUENCY_UNITS:
        raise InputError(
            f"frequency_unit = {frequency_unit!r} is not one of {', '.join(FREQUENCY_UNITS)}: "
            'use "rad/s" to overlay on a python-control bode_plot, "Hz" otherwise'
        )
    return FREQUENCY_UNITS[frequency_unit]


def given_axes(axes: Any, panels: int, what: str) -> list[Any] | None:
    """``axes`` as a flat list (one Axes, a sequence or an array of them), or None.

    Raises InputError when fewer than ``panels`` are given (``what`` names the figure).

    Examples
    --------
    >>> given_axes(None, 2, "the envelope") is None
    True
    """
    if axes is None:
        return None
    flat = list(np.ravel(np.asarray(axes, dtype=object)))
    if len(flat) < panels or not all(hasattr(a, "plot") for a in flat):
        raise InputError(
            f"{what} draws {panels} panel(s) but got {len(flat)} matplotlib Axes: give "
            f"{panels} Axes (e.g. the array control.bode_plot(...).axes), or none for a new figure"
        )
    return flat
