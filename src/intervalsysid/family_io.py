"""Families to analyse, read from files, and the frequency grids to analyse them on.

A family file (``docs/interval.md``) holds one family; a ``result.json`` of ``run`` or
``demo`` holds several under ``families``.  A family naming ``inputs`` and ``outputs`` is a
MIMO family (:class:`~intervalsysid.interval.mimo.MIMOFamily`), any other a SISO
:class:`~intervalsysid.interval.family.AffineFamily`.  The family format is monic: every
member's denominator has a leading 1.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import InputError
from .interval import AffineFamily, MIMOFamily
from .interval.mimo import is_mimo_family_data

__all__ = ["MAX_FAMILIES", "MAX_GRID_POINTS", "load_families", "parse_frequency_grid"]

MAX_FAMILIES = 64
"""Most families one ``analyze`` takes from a file (each is analysed and drawn)."""

MAX_GRID_POINTS = 1_000_000
"""Most frequencies of a ``--freq-hz`` grid (about 1 GB and 20 s per family at the limit)."""


def _family_from_dict(data: Any) -> AffineFamily | MIMOFamily:
    """A MIMO family if ``data`` names inputs or outputs, else a SISO family."""
    if is_mimo_family_data(data):
        return MIMOFamily.from_dict(data)
    return AffineFamily.from_dict(data)


def load_families(path: Any, name: str | None = None) -> dict[str, AffineFamily | MIMOFamily]:
    """Families from a family JSON file, or from a ``result.json`` (its ``families``).

    Raises
    ------
    InputError
        Missing or unreadable file, malformed family, unknown ``name``.

    Examples
    --------
    >>> import json, tempfile, pathlib
    >>> fam = {"domain": "z", "dt": 0.1, "numerator": [1.0], "denominator": [1.0, -0.5]}
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "r.json"
    >>> _ = f.write_text(json.dumps({"families": {"a": fam, "b": fam}}))
    >>> sorted(load_families(f)), list(load_families(f, "b"))
    (['a', 'b'], ['b'])
    """
    from pathlib import Path

    from .jsonutil import read_json_file

    p = Path(path)
    data = read_json_file(p, "family file")

    def monic(family: AffineFamily | MIMOFamily, name: str) -> AffineFamily | MIMOFamily:
        # The family format is monic: the leading denominator coefficient is 1 everywhere.
        den = family.denominator
        lead = float(den.nominal[0])
        varies = bool(den.basis.size and np.any(den.basis[:, 0] != 0))
        if lead != 1.0 or varies:
            what = "varies over the box" if varies else f"is {lead:g}"
            raise InputError(
                f"the denominator of family '{name}' is not monic (its leading coefficient "
                f"{what}): divide numerator and denominator by it, so that the nominal starts "
                "with 1 and every denominator basis polynomial with 0"
            )
        return family

    if isinstance(data, dict) and isinstance(data.get("families"), dict):
        fams = data["families"]
        if name is not None:
            if name not in fams:
                raise InputError(
                    f"no family '{name}' in '{p.name}' (families: {', '.join(fams)}): "
                    "choose one with --family"
                )
            fams = {name: fams[name]}
        if not fams:
            raise InputError(f"'{p.name}' holds no families: run 'intervalsysid run' first")
        if len(fams) > MAX_FAMILIES:
            raise InputError(
                f"'{p.name}' holds {len(fams)} families, above the limit of {MAX_FAMILIES} per "
                "analysis: choose one with --family, or split the file"
            )
        return {k: monic(_family_from_dict(v), k) for k, v in fams.items()}
    if name is not None:
        raise InputError(f"'{p.name}' is a single family: drop --family")
    family = _family_from_dict(data)
    label = family.name or p.stem
    return {label: monic(family, label)}


def parse_frequency_grid(
    text: str | None, log: bool, family: AffineFamily | MIMOFamily
) -> np.ndarray | None:
    """``"LO:HI:N"`` -> N frequencies in Hz, evenly or (``log``) logarithmically spaced.

    None when ``text`` is None (the analysis then uses the family's default grid).

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> parse_frequency_grid("0.1:10:3", True, minimast_standin()).tolist()
    [0.1, 1.0, 10.0]
    """
    if text is None:
        if log:
            raise InputError("--log needs --freq-hz LO:HI:N")
        return None
    parts = text.split(":")
    try:
        if len(parts) != 3:
            raise ValueError
        lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise InputError(
            f"cannot read --freq-hz '{text}': write LO:HI:N, e.g. 0.1:25:1000"
        ) from None
    if not (np.isfinite(lo) and np.isfinite(hi)) or lo < 0 or hi <= lo or n < 2:
        raise InputError(
            f"--freq-hz {text}: need 0 <= LO < HI and N >= 2 (N frequencies from LO to HI Hz)"
        )
    if n > MAX_GRID_POINTS:
        raise InputError(
            f"--freq-hz {text}: {n} frequencies are above the limit of {MAX_GRID_POINTS} "
            "(each takes about 1 kB and 20 us to analyse, per family): give N <= "
            f"{MAX_GRID_POINTS}, or analyse a narrower band"
        )
    if log and lo <= 0:
        raise InputError(f"--freq-hz {text} with --log: LO must be above 0")
    if family.domain == "z" and family.dt is not None and hi > 0.5 / family.dt * (1 + 1e-12):
        raise InputError(
            f"--freq-hz {text}: HI is above the Nyquist frequency {0.5 / family.dt:g} Hz of "
            f"dt = {family.dt:g} s"
        )
    return np.geomspace(lo, hi, n) if log else np.linspace(lo, hi, n)
