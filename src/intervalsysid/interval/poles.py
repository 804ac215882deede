"""Poles and modes: a discrete pole's continuous pole, and the natural frequency and damping.

A pole ``z`` of a discrete model with sampling period ``dt`` corresponds to the continuous
pole ``s = log(z) / dt`` (principal logarithm); ``z = 0`` (a pure delay) is ``s = -inf``.  A
mode's natural frequency is ``|s| / (2 pi)`` in Hz and its damping ratio ``-Re(s) / |s|``
(negative for an unstable pole).  In the z domain both are computed from ``log z`` directly:
``f_n = |log z| / (2 pi dt)`` and ``zeta = -Re(log z) / |log z|`` (``dt`` cancels).

The moduli are ``hypot(re, im)``, as Python's ``abs`` of a complex number computes them, and
``log(z) / dt`` is numpy's complex division, so that scalar code written with ``abs`` and
``np.log(z) / dt`` gives the same numbers to the last bit.  Every function takes scalars or
arrays and returns an array of the input's shape (0-d for a scalar); none warns at ``z = 0``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["continuous_pole", "damping_ratio", "natural_frequency"]


def _sampling_period(dt: float | None) -> float:
    # Required for "z": None raises TypeError here, as the callers' own float(dt) always did.
    return float(dt)  # type: ignore[arg-type]


def _log(z: NDArray[np.complex128]) -> NDArray[np.complex128]:
    """Principal ``log z``; ``log 0 = -inf + 0j`` without a warning."""
    with np.errstate(divide="ignore"):
        return np.asarray(np.log(z))


def continuous_pole(
    pole: ArrayLike, domain: str = "z", dt: float | None = None
) -> NDArray[np.complex128]:
    """The continuous pole ``s = log(z) / dt`` of discrete poles (``"s"``: the poles as given).

    ``z = 0`` gives ``-inf + 0j`` (not ``nan``, which ``np.log(0) / dt`` would give), without
    a warning.

    Parameters
    ----------
    pole : complex or array_like of complex
    domain : {"z", "s"}
    dt : float
        Sampling period in seconds (``"z"`` only).

    Examples
    --------
    >>> continuous_pole([np.exp(-0.1 + 0.5j), 0.0], "z", 0.1).round(12).tolist()
    [(-1+5j), (-inf+0j)]
    >>> complex(continuous_pole(-2.0 + 1.0j, "s"))
    (-2+1j)
    """
    x = np.asarray(pole, dtype=complex)
    if domain == "s":
        return x.copy()
    step = _sampling_period(dt)
    zero = x == 0
    with np.errstate(invalid="ignore"):
        s = _log(x) / step
    return np.asarray(np.where(zero, complex(-np.inf, 0.0), s))


def natural_frequency(
    pole: ArrayLike, domain: str = "s", dt: float | None = None
) -> NDArray[np.float64]:
    """Natural frequency in Hz: ``|s| / (2 pi)``, or ``|log z| / (2 pi dt)`` for ``"z"``.

    ``z = 0`` (``s = -inf``) gives ``inf``.

    Examples
    --------
    >>> natural_frequency([3.0 + 4.0j, 0.0], "s").round(6).tolist()
    [0.795775, 0.0]
    >>> natural_frequency([np.exp(-0.3 + 0.4j), 0.0], "z", 0.1).round(6).tolist()
    [0.795775, inf]
    """
    x = np.asarray(pole, dtype=complex)
    if domain == "s":
        return np.asarray(np.hypot(x.real, x.imag) / (2 * np.pi))
    step = _sampling_period(dt)
    ln = _log(x)
    return np.asarray(np.hypot(ln.real, ln.imag) / (2 * np.pi * step))


def damping_ratio(
    pole: ArrayLike, domain: str = "s", *, at_origin: float = np.nan
) -> NDArray[np.float64]:
    """Damping ratio ``-Re(s) / |s|``, or ``-Re(log z) / |log z|`` for ``"z"`` (no ``dt``).

    At ``s = 0`` (``z = 1``) the ratio is undefined and ``at_origin`` is returned (callers
    choose their convention).  For ``"z"``, ``z = 0`` (a pure delay, ``s -> -inf`` along the
    negative real axis) gives 1; for ``"s"`` an infinite pole gives nan.

    Examples
    --------
    >>> damping_ratio([-3.0 + 4.0j, 1.0, 0.0], "s").tolist()
    [0.6, -1.0, nan]
    >>> damping_ratio([np.exp(-0.3 + 0.4j), 0.0, 1.0], "z", at_origin=-1.0).round(6).tolist()
    [0.6, 1.0, -1.0]
    """
    x = np.asarray(pole, dtype=complex)
    v = x if domain == "s" else _log(x)
    mod = np.hypot(v.real, v.imag)
    with np.errstate(divide="ignore", invalid="ignore"):
        zeta = np.where(mod > 0, -v.real / mod, at_origin)
    if domain != "s":
        zeta = np.where(x == 0, 1.0, zeta)
    return np.asarray(zeta)
