"""intervalsysid: interval models of linear systems from input/output data.

The flat API follows the paper's data flow (``docs/method.md``)::

    import intervalsysid as isd

    data = isd.load_data("data.csv", inputs="u", outputs="y", dt=0.02)
    result = isd.quantify(data, isd.IdentifySettings(order=6), isd.UncertaintySettings())
    isd.write_run("run1", result, isd.RunSettings(isd.IdentifySettings(order=6)))

or stage by stage: :func:`identify_nominal` -> :func:`error_spectrum` ->
:func:`choose_frequencies` -> :func:`realize_points` -> :func:`build_families` ->
:func:`calibrate` -> :func:`design_bound` -> :func:`analyze`.  The names load on first
use, so that ``import intervalsysid`` (and the command line's ``--help``) stays quick.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

# name -> module that defines it
_API = {
    # data and settings
    "IOData": "data",
    "load_data": "data",
    "DataSettings": "settings",
    "IdentifySettings": "settings",
    "UncertaintySettings": "settings",
    "BenchmarkSettings": "settings",
    "InputError": "errors",
    # the stages, in the order of the method
    "identify_nominal": "identify.nominal",
    "NominalModel": "identify.nominal",
    "error_spectrum": "spectrum",
    "ErrorSpectrum": "spectrum",
    "choose_frequencies": "selection",
    "Selection": "selection",
    "realize_points": "realize.points",
    "PointRealizations": "realize.points",
    "build_families": "families.build",
    "StructureFamilies": "families.build",
    "calibrate": "families.calibrated",
    "CalibratedFamilies": "families.calibrated",
    "design_bound": "families.bound",
    "NonparametricBound": "families.bound",
    "analyze": "analysis",
    "RunAnalysis": "analysis",
    "quantify": "pipeline",
    "StageTimer": "pipeline",
    "IdentifyResult": "results",
    "QuantifyResult": "results",
    # interval families and their analysis
    "AffineFamily": "interval.family",
    "AffinePolynomial": "interval.family",
    "Controller": "interval.family",
    "load_family": "interval.family",
    "load_controller": "interval.family",
    "to_control": "interval.family",
    "analyze_family": "interval.analysis",
    "FamilyAnalysis": "interval.analysis",
    "frequency_envelope": "interval.envelope",
    "load_families": "family_io",
    # run folders and the benchmark
    "RunSettings": "run_folder",
    "write_run": "run_folder",
    "write_analysis": "run_folder",
    "minimast_demo": "examples.demo",
}

__all__ = ["__version__", *sorted(_API)]


def __getattr__(name: str) -> Any:
    module = _API.get(name)
    if module is None:
        raise AttributeError(f"module 'intervalsysid' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value  # once loaded, a plain attribute
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_API})
