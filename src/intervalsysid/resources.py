"""Memory a run may take: refuse up front what would not fit, with the figure in the message.

The estimates are measured peaks (``docs/reliability.md``), not guesses: a ``run`` on a
million samples peaks at 0.78 GB, ``identify`` at 0.15 GB.  What is available is the
kernel's ``MemAvailable`` (Linux), else the free physical memory, capped by the environment
variable ``INTERVALSYSID_MAX_MEMORY`` (bytes, or with a suffix ``K``, ``M``, ``G``) when
it is set.
"""

from __future__ import annotations

import os
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING

from .errors import InputError

if TYPE_CHECKING:
    import numpy as np

    from .interval import AffineFamily

__all__ = [
    "ANALYSIS_BYTES_PER_FREQUENCY",
    "IDENTIFY_BYTES_PER_SAMPLE",
    "RUN_BYTES_PER_SAMPLE",
    "available_memory",
    "check_analysis_memory",
    "check_memory",
    "check_run_memory",
    "format_bytes",
]

RUN_BYTES_PER_SAMPLE = 900
"""Peak memory of ``run`` per sample of the record (0.78 GB measured at 1e6 samples)."""

IDENTIFY_BYTES_PER_SAMPLE = 200
"""Peak memory of ``identify`` per sample (0.15 GB measured at 1e6 samples)."""

BASE_BYTES = 200 * 2**20
"""What the interpreter and the libraries take before any data."""

_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}


def _limit_from_environment() -> int | None:
    text = os.environ.get("INTERVALSYSID_MAX_MEMORY", "").strip().upper().removesuffix("B")
    if not text:
        return None
    m = re.fullmatch(r"(\d+(?:\.\d+)?)\s*([KMGT]?)", text)
    if not m:
        raise InputError(
            f"INTERVALSYSID_MAX_MEMORY={os.environ['INTERVALSYSID_MAX_MEMORY']!r} is not a "
            "size: give bytes, or a number with K, M or G (e.g. 4G)"
        )
    return int(float(m.group(1)) * _UNITS[m.group(2)])


def available_memory() -> int | None:
    """Bytes of memory this process may still take (None when the platform does not say).

    Examples
    --------
    >>> available_memory() is None or available_memory() > 0
    True
    """
    avail: int | None = None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except (OSError, ValueError):
        avail = None
    if avail is None:
        try:
            avail = os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
        except (ValueError, OSError, AttributeError):
            avail = None
    cap = _limit_from_environment()
    if cap is not None:
        avail = cap if avail is None else min(avail, cap)
    return avail


def format_bytes(n: float) -> str:
    """``1.5 GB``-style text.

    Examples
    --------
    >>> format_bytes(1.5e9), format_bytes(2.4e6)
    ('1.5 GB', '2.4 MB')
    """
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{int(n)} B"


def check_memory(needed: float, what: str, fix: str) -> None:
    """Refuse when ``needed`` bytes exceed what is available.

    Examples
    --------
    >>> check_memory(1, "a tiny run", "nothing to do")  # fits anywhere
    """
    avail = available_memory()
    if avail is not None and needed > avail:
        raise InputError(
            f"{what} needs about {format_bytes(needed)} of memory, more than the "
            f"{format_bytes(avail)} available: {fix}"
        )


ANALYSIS_BYTES_PER_FREQUENCY = 1000
"""Peak memory of an analysis per frequency of its grid (1.1 GB measured at 1e6)."""


def check_run_memory(samples: int, per_sample: int = RUN_BYTES_PER_SAMPLE) -> None:
    """Refuse a record whose run would need more memory than this machine has free.

    Examples
    --------
    >>> check_run_memory(2000)  # the Mini-Mast benchmark fits anywhere
    """
    check_memory(
        BASE_BYTES + per_sample * samples,
        f"a run on {samples} samples",
        "shorten the record (e.g. decimate it, or analyse a segment), or use a machine with "
        "more memory",
    )


def check_analysis_memory(
    families: Mapping[str, AffineFamily], grids: Mapping[str, np.ndarray | None]
) -> None:
    """Refuse analyses whose envelopes would not fit in the memory available.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> check_analysis_memory({"a": minimast_standin()}, {"a": None})  # a default grid fits
    """
    from .interval import default_frequency_grid

    points = sum(
        (default_frequency_grid(fam).size if grids.get(name) is None else grids[name].size)
        for name, fam in families.items()
    )
    check_memory(
        BASE_BYTES + ANALYSIS_BYTES_PER_FREQUENCY * points,
        f"analysing {len(families)} famil{'y' if len(families) == 1 else 'ies'} on {points} "
        "frequencies in all",
        "give fewer frequencies (--freq-hz LO:HI:N) or one family (--family)",
    )
