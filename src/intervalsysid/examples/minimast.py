"""The paper's benchmark: NASA's Mini-Mast truss, three modes, rebuilt from the paper.

The "actual" model of the paper (Lew, Keel and Juang, Table 1, column ``p``) is known to
all printed digits: its denominator is the product of ``(z - exp(lambda T))`` over the six
continuous eigenvalues given in the text, and its numerator is printed.  This module
realises that transfer function as a real modal state-space model and drives it with a
seeded white input, process noise on the states and measurement noise on the output
(the paper's Eq. 31).

The realisation: one 2x2 block per mode in rotation form ``[[s, w], [-w, s]]`` (the
discrete pole ``s + jw``), input column ``[0, b]``, and the block's state scaled so that
its input column and output row have the same norm (each mode balanced on its own).  The
process noise ``w(k)`` is white with the same standard deviation on every state of this
realisation; the paper's noise levels are in a report we do not have, so the defaults
(``PROCESS_NOISE_STD``, ``MEASUREMENT_NOISE_STD``) were chosen to give errors of the
paper's size: see ``docs/minimast.md`` for how.

Examples
--------
>>> sysm = actual_system()
>>> sysm.den.round(4).tolist()
[1.0, -5.1015, 11.5629, -14.872, 11.4338, -4.9897, 0.9683]
>>> data = generate(seed=1, samples=500)
>>> data.u.shape, data.y.shape
((500, 1), (500, 1))
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from importlib import resources
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..data import IOData
from ..errors import InputError
from ..resources import RUN_BYTES_PER_SAMPLE
from ..simulate import simulate

__all__ = [
    "CONTINUOUS_EIGENVALUES",
    "MAX_SAMPLES",
    "MEASUREMENT_NOISE_STD",
    "PROCESS_NOISE_STD",
    "SAMPLES",
    "SAMPLING_PERIOD",
    "ActualSystem",
    "MiniMastData",
    "actual_system",
    "calibration_curve_study",
    "check_request",
    "coverage_study",
    "generate",
    "paper_tables",
]

SAMPLING_PERIOD = 0.02
"""Sampling period ``T`` of the paper's example, in seconds (50 Hz)."""

SAMPLES = 2000

MAX_SAMPLES = 10_000_000
"""Longest benchmark record (``demo --samples``): a run on it takes about 9 GB."""
"""Number of samples the paper identifies from."""

CONTINUOUS_EIGENVALUES = np.array([-0.09059 + 5.0318j, -0.3868 + 38.682j, -0.3291 + 27.420j])
"""The three modes' continuous eigenvalues in rad/s (upper half plane), as printed."""

PROCESS_NOISE_STD = 1.0e-5
"""Default standard deviation of the process noise on each state (see module docstring)."""

MEASUREMENT_NOISE_STD = 1.0e-8
"""Default standard deviation of the measurement noise on the output (output units)."""


@cache
def paper_tables() -> dict[str, Any]:
    """The paper's Tables 1-3 and claims, as transcribed in ``paper_tables.json``.

    Examples
    --------
    >>> paper_tables()["chosen_frequency_points"]
    35
    """
    text = resources.files("intervalsysid.examples").joinpath("data/paper_tables.json")
    return json.loads(text.read_text(encoding="utf-8"))


@cache
def coverage_study() -> dict[str, Any] | None:
    """The published coverage study of this benchmark (``docs/coverage.md``), if shipped.

    ``{"seeds": int, "configurations": {label: {"families": {name: {"inside",
    "response_all", "width"}}}}}``, written by ``studies/coverage.py --publish``.
    """
    path = resources.files("intervalsysid.examples").joinpath("data/coverage_study.json")
    if not path.is_file():
        return None
    return json.loads(path.read_text(encoding="utf-8"))


def calibration_curve_study() -> dict[str, Any] | None:
    """The calibration curve of the published coverage study (``docs/calibration.md``).

    ``{setting: {family: {"levels", "coverage", "standard_error", "promised",
    "median_factor", "needed_factor", "runs"}}}`` (a
    :class:`~intervalsysid.families.calibration_curve.CalibrationCurve` each), or None when
    the published study has none.

    Examples
    --------
    >>> curves = calibration_curve_study()
    >>> sorted(curves), curves["noise x3"]["continuous_calibrated"]["levels"]
    (['noise x1 (the default)', 'noise x3'], [0.8, 0.9, 0.95, 0.99])
    """
    curve = (coverage_study() or {}).get("calibration_curve") or {}
    return curve.get("configurations") or None


@dataclass(frozen=True)
class ActualSystem:
    """The rebuilt "actual" Mini-Mast model: transfer function and modal realisation.

    Attributes
    ----------
    num, den : ndarray
        ``g(z, p)`` in descending powers of ``z``; ``den`` is monic, ``num`` has degree 5.
    A, B, C, D : ndarray
        The real modal realisation described in the module docstring.
    dt : float
        Sampling period, seconds.
    poles : ndarray
        The six discrete poles ``exp(lambda T)``.
    """

    num: NDArray[np.float64]
    den: NDArray[np.float64]
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    dt: float
    poles: NDArray[np.complex128]

    @property
    def parameters(self) -> NDArray[np.float64]:
        """``p = [d_5, ..., d_0, n_5, ..., n_0]`` in the paper's order (Eq. 16)."""
        return np.concatenate([self.den[1:], self.num])

    def frequency_response(self, frequency_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        """``g(exp(j 2 pi f T), p)`` at the given frequencies."""
        z = np.exp(2j * np.pi * np.asarray(frequency_hz, dtype=float) * self.dt)
        return np.polyval(self.num, z) / np.polyval(self.den, z)


@cache
def actual_system() -> ActualSystem:
    """The paper's actual model ``p``: eigenvalues from the text, numerator from Table 1.

    Returns
    -------
    ActualSystem

    Examples
    --------
    >>> s = actual_system()
    >>> float(np.abs(s.poles).max()) < 1
    True
    """
    T = SAMPLING_PERIOD
    upper = np.exp(CONTINUOUS_EIGENVALUES * T)
    poles = np.concatenate([upper, upper.conj()])
    den = np.real(np.poly(poles))
    table = paper_tables()["table1_structure1"]["numerator_descending_z5_to_z0"]
    num = np.array([row[0] for row in table], dtype=float)

    # Residues at the upper poles give one real second-order section per mode.
    dden = np.polyder(den)
    blocks_A, blocks_B, blocks_C = [], [], []
    for zp in upper:
        r = np.polyval(num, zp) / np.polyval(dden, zp)
        s, w = zp.real, zp.imag
        # r/(z-zp) + conj = (b1 z + b0) / ((z-s)^2 + w^2) with b1 = 2 Re r, b0 = -2 Re(r conj zp).
        b1 = 2.0 * r.real
        b0 = -2.0 * (r * np.conj(zp)).real
        # With A = [[s, w], [-w, s]] and B = [0, 1]: C (zI - A)^-1 B = (c2 z + c1 w - c2 s) / ...
        c2 = b1
        c1 = (b0 + b1 * s) / w
        # Rotations commute with the block, so only the scale is free: equalise |B| and |C|.
        scale = np.sqrt(np.hypot(c1, c2))
        blocks_A.append(np.array([[s, w], [-w, s]]))
        blocks_B.append(np.array([[0.0], [scale]]))
        blocks_C.append(np.array([[c1, c2]]) / scale)
    from scipy.linalg import block_diag

    A = block_diag(*blocks_A)
    B = np.vstack(blocks_B)
    C = np.hstack(blocks_C)
    D = np.zeros((1, 1))
    return ActualSystem(num=num, den=den, A=A, B=B, C=C, D=D, dt=T, poles=poles)


@dataclass(frozen=True)
class MiniMastData:
    """One seeded data record of the benchmark and its parts.

    Attributes
    ----------
    data : IOData
        What the identification sees: input ``u`` and measured output ``y``.
    noise_free_output : ndarray
        Response of the actual model to ``u`` alone.
    process_noise_output : ndarray
        Output contribution of the process noise (Fig. 5 of the paper).
    measurement_noise : ndarray
        The measurement noise ``v`` (Fig. 5).
    seed, process_noise_std, measurement_noise_std : int, float, float
        How the record was made.
    """

    data: IOData
    noise_free_output: NDArray[np.float64]
    process_noise_output: NDArray[np.float64]
    measurement_noise: NDArray[np.float64]
    seed: int
    process_noise_std: float
    measurement_noise_std: float

    @property
    def u(self) -> NDArray[np.float64]:
        return self.data.u

    @property
    def y(self) -> NDArray[np.float64]:
        return self.data.y


def check_request(seed: int, samples: int) -> None:
    """Refuse a seed or a length :func:`generate` cannot honour, before any work.

    Examples
    --------
    >>> check_request(-1, 2000)
    Traceback (most recent call last):
    ...
    intervalsysid.errors.InputError: seed -1 must be an integer >= 0: pass --seed 0 or above
    """
    if samples > MAX_SAMPLES:
        raise InputError(
            f"--samples {samples} is above the limit of {MAX_SAMPLES} samples of the benchmark "
            f"(a run takes about {RUN_BYTES_PER_SAMPLE} bytes per sample): give fewer samples"
        )
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed {seed!r} must be an integer >= 0: pass --seed 0 or above")


def generate(
    seed: int = 0,
    samples: int = SAMPLES,
    process_noise_std: float = PROCESS_NOISE_STD,
    measurement_noise_std: float = MEASUREMENT_NOISE_STD,
    input_std: float = 1.0,
    warm_up: int = 0,
) -> MiniMastData:
    """Simulate the benchmark (Eq. 31) with a seeded white input and noises.

    Parameters
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``; the input, process noise and measurement noise
        are drawn from it in that order, so a seed fixes the whole record.
    samples : int
        Number of samples ``N``.
    process_noise_std, measurement_noise_std : float
        Standard deviations of ``w(k)`` (each state) and ``v(k)``; zero gives noise-free data.
    input_std : float
        Standard deviation of the white Gaussian input.
    warm_up : int
        Samples simulated before the record and dropped, so that the record starts in the
        steady state of the noise and the input instead of at rest (the paper's record
        starts at rest; real records usually do not).  The warm-up draws come after the
        record's in the generator, so a seed gives the same record for every ``warm_up`` up
        to the start.

    Returns
    -------
    MiniMastData

    Examples
    --------
    >>> rec = generate(seed=1, samples=500)
    >>> rec.data.samples, rec.data.dt, rec.noise_free_output.shape
    (500, 0.02, (500, 1))
    """
    if samples < 2:
        raise ValueError("samples must be at least 2")
    check_request(seed, samples)
    system = actual_system()
    rng = np.random.default_rng(seed)
    n = system.A.shape[0]
    u = input_std * rng.standard_normal((samples, 1))
    w = process_noise_std * rng.standard_normal((samples, n))
    v = measurement_noise_std * rng.standard_normal((samples, 1))
    W = int(warm_up)
    if W < 0:
        raise ValueError("warm_up must be >= 0")
    if W:
        u = np.vstack([input_std * rng.standard_normal((W, 1)), u])
        w = np.vstack([process_noise_std * rng.standard_normal((W, n)), w])
    zero_u = np.zeros_like(u)
    clean = simulate(system.A, system.B, system.C, system.D, u)[W:]
    from_process = simulate(system.A, system.B, system.C, system.D, zero_u, process_noise=w)[W:]
    u = u[W:]
    y = clean + from_process + v
    data = IOData(
        u=u,
        y=y,
        dt=system.dt,
        input_names=("u",),
        output_names=("y",),
        source=f"minimast(seed={seed})",
    )
    return MiniMastData(
        data=data,
        noise_free_output=clean,
        process_noise_output=from_process,
        measurement_noise=v,
        seed=seed,
        process_noise_std=process_noise_std,
        measurement_noise_std=measurement_noise_std,
    )
