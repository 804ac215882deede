"""The ``result.json`` record: the one place that knows its layout.

The layout is documented in ``docs/result-schema.md``, described by the JSON Schema
``intervalsysid/schemas/result.schema.json`` (:mod:`intervalsysid.schemas`) and versioned
by the ``schema`` field.  Conventions: complex numbers are ``[re, im]`` pairs, polynomials
are coefficient lists in descending powers, non-finite numbers are ``null``, and nothing
that changes from one identical run to the next (times, absolute paths, versions) appears
outside the ``provenance`` key.
"""

from __future__ import annotations

import platform
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from . import __version__
from .data import IOData
from .families.structures import parameter_coordinates, parameter_membership
from .identify.era import Mode
from .identify.nominal import NominalModel
from .jsonutil import complex_pair, jsonable
from .jsonutil import float_or_none as _num
from .outputs import safe_stem

if TYPE_CHECKING:
    from .interval import AffineFamily
    from .results import IdentifyResult, QuantifyResult

__all__ = [
    "ARRAYS_FILE",
    "ARRAY_LIMIT",
    "CHANNEL_ARRAYS_FILE",
    "SCHEMA",
    "benchmark_record",
    "complex_pair",
    "data_record",
    "identify_record",
    "jsonable",
    "mode_record",
    "multichannel_record",
    "nominal_record",
    "provenance_record",
    "quantify_record",
]

SCHEMA = "intervalsysid.result/1"
"""Name and major version of the record layout; bumped when a field changes meaning."""

ARRAY_LIMIT = 20001
"""Longest per-frequency array kept inside ``result.json`` (N = 40000 samples)."""

ARRAYS_FILE = "spectra.npz"
"""Where longer arrays go, beside ``result.json``."""


def data_record(data: IOData) -> dict[str, Any]:
    """The ``data`` section: samples, dt, channel names, and where it came from.

    Examples
    --------
    >>> data_record(IOData(u=[1.0, -1.0, 1.0], y=[0.0, 1.0, 0.5], dt=0.1, source="/x/d.csv"))
    {'samples': 3, 'dt': 0.1, 'inputs': ['u'], 'outputs': ['y'], 'source': 'd.csv'}
    """
    import os

    source = data.source
    if source is not None and os.sep in source:
        source = os.path.basename(source)
    return {
        "samples": data.samples,
        "dt": data.dt,
        "inputs": list(data.input_names),
        "outputs": list(data.output_names),
        "source": source,
    }


def mode_record(mode: Mode) -> dict[str, Any]:
    """One row of the modal table.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> sorted(mode_record(example_run().nominal.modes[0]))[:3]
    ['continuous_pole', 'damping_ratio', 'emac']
    """
    return {
        "pole": complex_pair(mode.pole),
        "continuous_pole": complex_pair(mode.continuous_pole),
        "frequency_hz": _num(mode.frequency_hz),
        "damping_ratio": _num(mode.damping_ratio),
        "kind": mode.kind,
        "msv": _num(mode.msv),
        "emac": _num(mode.emac),
        "mpc": None if mode.mpc is None else _num(mode.mpc),
    }


def nominal_record(model: NominalModel) -> dict[str, Any]:
    """The ``nominal`` section (SISO polynomials flat; MIMO numerators nested [q][r]).

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> rec = nominal_record(example_run().nominal)
    >>> rec["order"], len(rec["den"]), rec["stable"]
    (6, 7, True)
    """
    num: Any = model.num[0, 0] if model.is_siso else model.num
    ft = model.feedthrough
    return {
        "origin": model.origin,
        "order": model.order,
        "num_degree": model.num_degree,
        "dt": model.dt,
        "A": jsonable(model.A),
        "B": jsonable(model.B),
        "C": jsonable(model.C),
        "D": jsonable(model.D),
        "num": jsonable(num),
        "den": jsonable(model.den),
        "parameters": jsonable(model.parameters()) if model.is_siso else None,
        "poles": [complex_pair(z) for z in _sorted_poles(model.poles)],
        "stable": model.stable,
        "hankel_singular_values": jsonable(model.hankel_singular_values),
        "hankel_shape": [model.hankel_rows, model.hankel_cols],
        "observer_order": model.observer_order,
        "okid": None
        if model.okid is None
        else {
            "unknowns": model.okid.unknowns,
            "rank": model.okid.rank,
            "condition": _num(model.okid.condition),
            "residual_rms": jsonable(model.okid.residual_rms),
        },
        "feedthrough": {
            "estimated": bool(ft.get("estimated", True)),
            "rule": ft.get("rule", "given"),
            "D_estimate": jsonable(ft.get("D")),
            "D_std": jsonable(ft.get("D_std")),
        },
        "modes": [mode_record(m) for m in model.modes],
        "refinement": jsonable(model.refinement) if model.refinement else None,
    }


def _sorted_poles(poles: np.ndarray) -> np.ndarray:
    # Deterministic order: by angle then modulus, so that identical runs give identical lists.
    p = np.asarray(poles, dtype=complex)
    return p[np.lexsort((p.imag, np.abs(p), np.abs(np.angle(p))))]


def provenance_record(extra: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Versions and anything machine-specific; excluded from determinism comparisons.

    Examples
    --------
    >>> sorted(provenance_record({"data_path": "/x/d.csv"}))[:2]
    ['data_path', 'intervalsysid']
    """
    import scipy

    out: dict[str, Any] = {
        "intervalsysid": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "platform": platform.platform(),
    }
    if extra:
        out.update(jsonable(dict(extra)))
    return out


def identify_record(
    result: IdentifyResult, command: str, extra: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The ``result.json`` record of a nominal identification.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> rec = identify_record(example_run().identified, "identify")
    >>> rec["schema"], rec["nominal"]["order"]
    ('intervalsysid.result/1', 6)
    """
    out: dict[str, Any] = {
        "schema": SCHEMA,
        "command": command,
        "settings": result.settings.to_dict(),
        "data": data_record(result.data),
        "nominal": nominal_record(result.nominal),
        "fit_percent": jsonable(result.fit_percent),
        "fit_percent_cross_validated": jsonable(result.cross_validated_fit),
        "warnings": list(result.warnings),
    }
    if extra:
        out.update(extra)
    return out


def multichannel_record(
    result: Any,
    command: str,
    extra: Mapping[str, Any] | None = None,
    arrays: dict[str, np.ndarray] | None = None,
) -> dict[str, Any]:
    """The ``result.json`` record of a multi-channel run (docs/result-schema.md, "q x r").

    The same top-level keys as a single-channel run where they mean the same thing; the
    spectrum is summarised per channel (its arrays would be ``N_s q r`` complex numbers), the
    families are in the family format of docs/interval.md (``inputs``/``outputs``), the bound
    is one value per channel.  With ``arrays`` given (what ``run`` does) the record names each
    family's file (``families/NAME.json``) instead of holding it, and the per-channel
    envelopes go into ``arrays`` (written as :data:`CHANNEL_ARRAYS_FILE`): at 28 x 2 they are
    tens of megabytes.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_mimo_run
    >>> rec = multichannel_record(example_mimo_run(), "run")
    >>> rec["channels"]["inputs"], len(rec["channels"]["outputs"]), sorted(rec["families"])[0]
    (['f1', 'f2'], 6, 'continuous_structure1')
    """
    ident = result.identified
    spec = result.spectrum
    sel = result.selection
    pts = result.realizations
    mags = np.abs(spec.g_e[spec.valid])
    coherence = None
    if spec.coherence is not None:
        valid_coh = spec.coherence[spec.valid]
        coherence = {
            "median": jsonable(np.median(valid_coh, axis=0)),
            "min": jsonable(np.min(valid_coh, axis=0)),
        }
    out: dict[str, Any] = {
        "schema": SCHEMA,
        "command": command,
        "settings": ident.settings.to_dict(),
        "data": data_record(ident.data),
        "channels": {"inputs": list(spec.input_names), "outputs": list(spec.output_names)},
        "nominal": nominal_record(ident.nominal),
        "fit_percent": jsonable(ident.fit_percent),
        "fit_percent_cross_validated": jsonable(ident.cross_validated_fit),
        "error_spectrum": {
            "estimator": spec.estimator,
            "records": spec.records,
            "frequencies": int(spec.frequency_hz.size),
            "resolution_hz": float(spec.resolution_hz),
            "flagged": int(np.sum(~spec.valid)),
            "ill_conditioned": int(np.sum(spec.ill_conditioned)),
            "condition_limit": float(spec.condition_limit),
            "max_abs_g_e": jsonable(mags.max(axis=0)) if mags.size else None,
            "coherence": coherence,
        },
        "selection": {
            "level": float(sel.level),
            "method": sel.method,
            "ranges": [
                {"lo_hz": float(rg.lo_hz), "hi_hz": float(rg.hi_hz), "points": int(rg.indices.size)}
                for rg in sel.ranges
            ],
            "n_points": int(sel.n_points),
        },
        "realizations": {
            "n_points": pts.n_points,
            "frequency_hz": jsonable(pts.frequency_hz),
            "weighting": pts.weighting,
            "condition": float(pts.condition),
            "max_fit_error": float(np.max(pts.fit_error, initial=0.0)),
            "skipped": pts.skipped,
        },
        "bound": {"kind": "constant per channel", "value": jsonable(result.bound)},
        "calibration": None
        if result.bootstrap is None
        else {
            "bootstrap": result.bootstrap.to_dict(),
            **{name: jsonable(cal) for name, cal in result.calibration.items()},
        },
        "families": {
            name: (
                fam.to_dict()
                if arrays is None
                else {
                    "file": f"families/{safe_stem(name)}.json",
                    "inputs": list(fam.inputs),
                    "outputs": list(fam.outputs),
                    "coordinates": list(fam.n_params),
                }
            )
            for name, fam in result.families.items()
        },
        "structure3": jsonable(result.structure3),
        "analysis": None
        if result.analysis is None
        else {name: _mimo_analysis(name, a, arrays) for name, a in result.analysis.items()},
        "warnings": list(result.warnings),
    }
    if extra:
        out.update(extra)
    return out


CHANNEL_ARRAYS_FILE = "channel_envelopes.npz"
"""Where a multi-channel run's per-channel envelopes go, beside ``result.json``."""


def _mimo_analysis(name: str, analysis: Any, arrays: dict[str, np.ndarray] | None) -> Any:
    out = analysis.to_dict()
    if arrays is None:
        return out
    stem = safe_stem(name)
    keys = ("magnitude_lower", "magnitude_upper", "phase_lower_deg", "phase_upper_deg")
    for ch in out["channels"]:
        prefix = f"{stem}/{ch['output']}/{ch['input']}"
        for key in keys:
            if key in ch:
                values = np.array([np.nan if v is None else v for v in ch.pop(key)], dtype=float)
                arrays[f"{prefix}/{key}"] = values
        ch["stored_in"] = CHANNEL_ARRAYS_FILE
    arrays[f"{stem}/frequency_hz"] = np.asarray(out["frequency_hz"], dtype=float)
    return out


def _complex_or_null(values: np.ndarray, valid: np.ndarray) -> list[list[float | None] | None]:
    return [complex_pair(v) if ok else None for v, ok in zip(values, valid, strict=True)]


def quantify_record(
    result: QuantifyResult,
    command: str,
    extra: Mapping[str, Any] | None = None,
    arrays: dict[str, np.ndarray] | None = None,
) -> dict[str, Any]:
    """The ``result.json`` record of a whole run (nominal model, spectra, families).

    With ``arrays`` given and a frequency grid longer than :data:`ARRAY_LIMIT`, the
    per-frequency arrays (spectra, discrete envelopes) go into ``arrays`` (written beside
    the record as :data:`ARRAYS_FILE`) and the record names them instead: a record of a
    million samples stays a few megabytes.

    Examples
    --------
    >>> from intervalsysid.examples.demo import example_run
    >>> rec = quantify_record(example_run(), "run")
    >>> list(rec)[:3], sorted(rec["families"])[:2]
    (['schema', 'command', 'settings'], ['continuous_structure1', 'continuous_structure2'])
    """
    out = identify_record(result.identified, command)
    out["settings"] = {**out["settings"], **result.settings.to_dict()}
    out["warnings"] = list(result.warnings)
    spec = result.spectrum
    sidecar = arrays is not None and spec.frequency_hz.size > ARRAY_LIMIT
    flagged = {
        "index": jsonable(spec.flagged),
        "frequency_hz": jsonable(spec.frequency_hz[spec.flagged]),
    }
    if sidecar:
        assert arrays is not None
        arrays.update(
            frequency_hz=spec.frequency_hz,
            g_e=spec.g_e,
            g_hat=spec.g_hat,
            g0=spec.g0,
            valid=spec.valid,
        )
        out["error_spectrum"] = {
            "estimator": spec.estimator,
            "points": int(spec.frequency_hz.size),
            "stored_in": ARRAYS_FILE,
            "arrays": ["frequency_hz", "g_e", "g_hat", "g0", "valid"],
            "flagged": flagged,
        }
    else:
        out["error_spectrum"] = {
            "estimator": spec.estimator,
            "frequency_hz": jsonable(spec.frequency_hz),
            "g_e": _complex_or_null(spec.g_e, spec.valid),
            "g_hat": _complex_or_null(spec.g_hat, spec.valid),
            "g0": jsonable(spec.g0),
            "flagged": flagged,
        }
    sel = result.selection
    out["selected"] = {
        "method": sel.method,
        "level": sel.level,
        "ranges": [
            {
                "lo_hz": r.lo_hz,
                "hi_hz": r.hi_hz,
                "source": r.source,
                "mode_frequency_hz": r.mode_frequency_hz,
                "points": int(r.indices.size),
            }
            for r in sel.ranges
        ],
        "n_points": sel.n_points,
        "index": jsonable(sel.indices),
        "frequency_hz": jsonable(sel.frequency_hz),
        "notes": list(sel.notes),
    }
    pts = result.realizations
    out["realizations"] = {
        "weighting": result.settings.weighting,
        "method": pts.method,
        "condition": pts.condition,
        "nominal_refit_error": pts.nominal_refit_error,
        "n_points": pts.n_points,
        # What the report quotes, kept when the per-point arrays go beside the record.
        "median_perp_ratio": float(np.median(pts.perp_ratio)) if pts.n_points else None,
        "max_fit_error": float(np.max(pts.fit_error)) if pts.n_points else None,
    }
    per_point = {
        "index": pts.indices,
        "frequency_hz": pts.frequency_hz,
        "delta_p": pts.delta_p,
        "delta_p1": pts.delta_p1,
        "delta_p2": pts.delta_p2,
        "delta_g": pts.delta_g,
        "delta_g_perp": pts.delta_g_perp,
        "mu": pts.mu,
        "nu": pts.nu,
        "perp_ratio": pts.perp_ratio,
        "fit_error": pts.fit_error,
    }
    if sidecar:
        # A long record realises thousands of points: as JSON they were 14 of its 16 MB
        # (a million samples) and most of the time to write it.
        assert arrays is not None
        for key, values in per_point.items():
            arrays[f"realizations.{key}"] = np.asarray(values)
        out["realizations"]["stored_in"] = ARRAYS_FILE
        out["realizations"]["arrays"] = [f"realizations.{key}" for key in per_point]
    else:
        out["realizations"].update({key: jsonable(v) for key, v in per_point.items()})
    out["realizations"]["skipped"] = jsonable(pts.skipped)
    out["families"] = {name: fam.to_dict() for name, fam in result.families.items()}
    d2n, d2d = result.structures.singular_values["discrete_structure2"]
    c2n, c2d = result.structures.singular_values["continuous_structure2"]
    out["structure2_singular_values"] = {
        "den": jsonable(d2d),
        "num": jsonable(d2n),
        "continuous_den": jsonable(c2d),
        "continuous_num": jsonable(c2n),
    }
    out["structure3"] = jsonable(result.structure3)
    # Beside structure 3: the calibrated family's modal intervals (from its redraws' poles).
    out["calibrated_modes"] = (
        None if result.calibrated is None else jsonable(result.calibrated.modes)
    )
    out["calibration"] = (
        None
        if result.bootstrap is None
        else {
            "bootstrap": result.bootstrap.to_dict(),
            **{name: cal.to_dict() for name, cal in result.calibration.items()},
        }
    )
    out["nonparametric"] = result.nonparametric.to_dict() if result.nonparametric else None
    out["analysis"] = {}
    for name in result.families:
        if name in result.analysis_skipped:
            out["analysis"][name] = {"skipped": result.analysis_skipped[name]}
        elif name in result.analysis:
            an = result.analysis[name]
            env = an.envelope
            beside = sidecar and env.frequency_hz.size > ARRAY_LIMIT
            entry = an.to_dict(envelope=not beside)
            if beside:
                assert arrays is not None
                keys = [
                    "magnitude_lower",
                    "magnitude_upper",
                    "phase_lower_deg",
                    "phase_upper_deg",
                    "unbounded",
                ]
                for key in keys:
                    arrays[f"{name}.{key}"] = getattr(env, key)
                entry["envelope"] = {
                    "points": int(env.frequency_hz.size),
                    "stored_in": ARRAYS_FILE,
                    "arrays": [f"{name}.{key}" for key in keys],
                    "frequency_hz": "frequency_hz",
                    "unbounded_points": int(env.unbounded.sum()),
                }
            out["analysis"][name] = entry
    out["envelope_check"] = jsonable(result.envelope_check)
    from .families.continuous import frequency_scales

    num_s0, den_s0 = result.structures.continuous_nominal
    out["continuous_nominal"] = {
        "frequency_scale_rad_s": frequency_scales(den_s0, den_s0.size)[0],
        "parameters": jsonable(result.p_s0),
        "num": jsonable(num_s0),
        "den": jsonable(den_s0),
    }
    if extra:
        out.update(extra)
    return out


def _membership(fam: AffineFamily, p: np.ndarray) -> dict[str, Any]:
    a, b = parameter_coordinates(fam, p)
    a_in, b_in = parameter_membership(fam, p)
    return {
        "inside": bool(np.all(a_in) and np.all(b_in)),
        "denominator_inside": jsonable(b_in),
        "numerator_inside": jsonable(a_in),
        "denominator_coordinates": jsonable(b),
        "numerator_coordinates": jsonable(a),
    }


def benchmark_record(
    nominal: NominalModel,
    actual_num: np.ndarray,
    actual_den: np.ndarray,
    actual_poles: np.ndarray,
    result: QuantifyResult | None = None,
) -> dict[str, Any]:
    """Comparison with a known actual system (the benchmark only).

    With a full run, also the paper's Tables 1-3 for this run and whether the actual model
    lies inside each family.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.examples.demo import example_run
    >>> res, actual = example_run(), minimast.actual_system()
    >>> rec = benchmark_record(res.nominal, actual.num, actual.den, actual.poles, res)
    >>> rec["membership"]["discrete_structure2"]["inside"], len(rec["pole_error"])
    (True, 6)
    """
    p_true = np.concatenate([actual_den[1:], actual_num])
    rec: dict[str, Any] = {
        "actual": {
            "num": jsonable(actual_num),
            "den": jsonable(actual_den),
            "parameters": jsonable(p_true),
            "poles": jsonable(np.asarray(actual_poles, dtype=complex)),
        }
    }
    comparable = (
        nominal.is_siso
        and nominal.num_degree == actual_num.size - 1
        and nominal.order == actual_den.size - 1
    )
    if not comparable:
        return rec
    p0 = nominal.parameters()
    rec["parameter_error"] = jsonable(p0 - p_true)
    rec["parameter_relative_error"] = jsonable(np.abs(p0 - p_true) / np.abs(p_true))
    dist = np.abs(np.asarray(actual_poles)[:, None] - nominal.poles[None, :])
    rec["pole_error"] = jsonable(dist.min(axis=1))
    if result is None:
        return rec
    from .families.continuous import continuous_parameters

    m = nominal.order
    p_s_true = continuous_parameters(p_true, m, nominal.num_degree, nominal.dt)
    rec["actual"]["continuous_parameters"] = jsonable(p_s_true)
    fams = result.families
    rec["membership"] = {
        name: _membership(fam, p_s_true if fam.domain == "s" else p_true)
        for name, fam in fams.items()
    }
    s1 = fams["discrete_structure1"]
    lo = np.concatenate([s1.denominator.lower, s1.numerator.lower])
    hi = np.concatenate([s1.denominator.upper, s1.numerator.upper])
    err = np.abs(p_true - p0)
    with np.errstate(divide="ignore"):
        ratio = (hi - lo) / err
    rec["table1"] = {
        "columns": ["p (actual)", "p0 (nominal)", "p_minus", "p_plus"],
        "rows": [f"d_{k}" for k in range(m - 1, -1, -1)]
        + [f"n_{k}" for k in range(nominal.num_degree, -1, -1)],
        "values": jsonable(np.column_stack([p_true, p0, p0 + lo, p0 + hi])),
        "interval_length_over_error": jsonable(ratio),
    }
    s2 = fams["discrete_structure2"]
    num_sv, den_sv = result.structures.singular_values["discrete_structure2"]
    rec["table2"] = {
        "svd_of_Delta_d": jsonable(den_sv),
        "structure1_denominator_interval_lengths": jsonable(
            np.sort(s1.denominator.upper - s1.denominator.lower)[::-1]
        ),
    }
    a_true, b_true = parameter_coordinates(s2, p_true)
    den, num = s2.denominator, s2.numerator
    rec["table3"] = {
        "columns": ["lower", "upper", "true coordinate", "singular value"],
        "denominator": jsonable(np.column_stack([den.lower, den.upper, b_true, den_sv])),
        "numerator": jsonable(np.column_stack([num.lower, num.upper, a_true, num_sv])),
    }
    return rec
