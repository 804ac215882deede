"""Exports for design tools: python-control objects and a MATLAB ``.mat`` file.

- :func:`nominal_to_control`, :func:`family_members_to_control`,
  :func:`weight_to_control`: the nominal model, vertex (or sampled) members of a family and
  the weight as python-control objects, for users who design in Python;
- :func:`export_mat`: ``model.mat`` with the nominal model, every family's nominal
  polynomials, bases and bounds, and the nonparametric bound, as MATLAB structs, for
  users of MATLAB's robust control tools (e.g. to build ``ureal``/``ucomplex`` models).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import InputError

if TYPE_CHECKING:
    from ..families.bound import NonparametricBound
    from ..results import QuantifyResult

__all__ = [
    "box_fields",
    "export_mat",
    "family_members_to_control",
    "mat_contents",
    "nominal_to_control",
    "weight_to_control",
]


def nominal_to_control(result: QuantifyResult) -> Any:
    """The nominal model as a ``control.StateSpace`` with its sampling period.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> nominal_to_control(example_run()).nstates
    6
    """
    return result.nominal.to_statespace()


def family_members_to_control(
    result: QuantifyResult, name: str, members: str = "vertices", n: int = 64, seed: int = 0
) -> list[Any]:
    """Members of family ``name`` as ``control.TransferFunction`` objects.

    ``members="vertices"`` gives every vertex of the joint box (refused when there are too
    many: a 12-parameter box has 4096); ``"sample"`` gives ``n`` seeded uniform members.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> tfs = family_members_to_control(example_run(), "discrete_structure2", "sample", n=3)
    >>> len(tfs), tfs[0].dt
    (3, 0.02)
    """
    from ..interval import to_control

    if name not in result.families:
        raise InputError(f"no family '{name}': choose one of {', '.join(result.families)}")
    family = result.families[name]
    return to_control(family, members=members, n=n, seed=seed)  # type: ignore[arg-type]


def weight_to_control(bound: NonparametricBound, continuous: bool = False) -> Any:
    """The nonparametric bound as a ``control.TransferFunction`` (a constant is static).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> weight_to_control(example_run().nonparametric).num[0][0].tolist()
    [5e-08]
    """
    import control

    if bound.kind == "constant":
        assert bound.value is not None
        return control.tf([bound.value], [1.0], 0 if continuous else bound.dt)
    if continuous:
        return control.tf(list(bound.num_s), list(bound.den_s))
    return control.tf(list(bound.num), list(bound.den), bound.dt)


def box_fields(family: Any) -> dict[str, Any]:
    """A family's numerator and denominator boxes as MAT-file struct fields (``num_nominal``,
    ``num_basis``, ``num_lower``, ``num_upper``, the same for ``den``); one channel or several.

    Examples
    --------
    >>> from intervalsysid.interval.examples import minimast_standin
    >>> list(box_fields(minimast_standin()))[:2]
    ['num_nominal', 'num_basis']
    """
    out: dict[str, Any] = {}
    for prefix, poly in (("num", family.numerator), ("den", family.denominator)):
        for part in ("nominal", "basis", "lower", "upper"):
            out[f"{prefix}_{part}"] = getattr(poly, part)
    return out


def mat_contents(result: QuantifyResult) -> dict[str, Any]:
    """The variables of ``model.mat`` (see :func:`export_mat`).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> mat_contents(example_run())["discrete_structure2"]["den_basis"].shape
    (6, 7)
    """
    nom = result.nominal
    out: dict[str, Any] = {
        "dt": nom.dt,
        "nominal": {
            "A": nom.A,
            "B": nom.B,
            "C": nom.C,
            "D": nom.D,
            "num": nom.num[0, 0],
            "den": nom.den,
            "num_s": result.structures.continuous_nominal[0],
            "den_s": result.structures.continuous_nominal[1],
        },
    }
    for name, fam in result.families.items():
        out[name] = {"domain": fam.domain, **box_fields(fam)}
    b = result.nonparametric
    if b is not None:
        out["nonparametric"] = {
            "kind": b.kind,
            "value": np.nan if b.value is None else b.value,
            "num": np.zeros(0) if b.num is None else b.num,
            "den": np.zeros(0) if b.den is None else b.den,
            "num_s": np.zeros(0) if b.num_s is None else b.num_s,
            "den_s": np.zeros(0) if b.den_s is None else b.den_s,
            "covered_fraction": b.covered_fraction,
        }
    return out


def export_mat(path: str | Path, result: QuantifyResult) -> Path:
    """Write ``model.mat`` (MATLAB v5) with the nominal model, the families and the bound.

    Structs: ``nominal`` (``A, B, C, D, num, den, num_s, den_s``), one per family
    (``num_nominal, num_basis, num_lower, num_upper, den_nominal, den_basis, den_lower,
    den_upper``; basis polynomials are rows, descending powers; a member is
    ``num_nominal + num_basis' * a`` over ``den_nominal + den_basis' * b``), ``nonparametric``
    (``kind, value, num, den, num_s, den_s, covered_fraction``) and the scalar ``dt``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from scipy.io import loadmat
    >>> from intervalsysid.examples.demo import example_run
    >>> f = export_mat(pathlib.Path(tempfile.mkdtemp()) / "model.mat", example_run())
    >>> sorted(k for k in loadmat(f) if not k.startswith("__"))[:3]
    ['continuous_structure1', 'continuous_structure2', 'discrete_structure1']
    """
    import io

    from scipy.io import savemat

    p = Path(path)
    buf = io.BytesIO()
    savemat(buf, mat_contents(result), do_compression=True, oned_as="row")
    data = bytearray(buf.getvalue())
    # The 116-byte text of a MAT-file header holds a creation date: a fixed text instead, so
    # that identical runs give identical files.
    data[:MAT_HEADER_TEXT_BYTES] = MAT_HEADER_TEXT.ljust(MAT_HEADER_TEXT_BYTES).encode("ascii")
    p.write_bytes(bytes(data))
    return p


MAT_HEADER_TEXT = "MATLAB 5.0 MAT-file, Platform: posix, written by intervalsysid"
MAT_HEADER_TEXT_BYTES = 116
