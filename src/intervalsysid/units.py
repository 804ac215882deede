"""Units of a record's frequencies: Hz, or cycles per sample when it has no time base.

A record without a sampling period is read with ``dt = 1`` (``load_data``: the DaISy sets,
for example); its frequencies are then fractions of the sampling rate, and calling them
"Hz" would be wrong.

Examples
--------
>>> frequency_unit(0.02), frequency_unit(1.0)
('Hz', 'cycles/sample')
"""

from __future__ import annotations

__all__ = ["frequency_unit"]


def frequency_unit(dt: float | None) -> str:
    """``"cycles/sample"`` for ``dt = 1`` (no time base given), else ``"Hz"``.

    Examples
    --------
    >>> frequency_unit(1), frequency_unit(1 / 1024), frequency_unit(None)
    ('cycles/sample', 'Hz', 'Hz')
    """
    return "cycles/sample" if dt is not None and float(dt) == 1.0 else "Hz"
