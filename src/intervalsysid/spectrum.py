"""The model-error spectrum ``g_e`` and the estimated spectrum ``ghat`` (Eq. 8-10).

``y_e = y - yhat`` with ``yhat`` the nominal model's response to ``u`` from zero initial
state (Eq. 8); ``g_e(z_k) = DFT(y_e)_k / DFT(u)_k`` on the DFT grid
``f_k = k / (N T)``, ``k = 0 .. floor(N/2)`` (Eq. 9); ``ghat = g(z, p0) + g_e`` (Eq. 10).

A frequency whose input DFT is negligible carries no information about the system: it is
*flagged*, ``g_e`` there is not computed (stored as 0 and marked invalid) and it is never
chosen for the parametric uncertainty.  Negligible means below ``input_floor`` times the
RMS of ``|DFT(u)|`` (default 1e-6: exact zeros of a multisine or a band-limited input,
not the occasional small value of a random input).

The averaged ``"h1"`` estimator (Welch cross- over auto-spectrum, Hann window, half
overlap) is an option and a departure from the paper: it trades frequency resolution (its
grid has ``nperseg/2 + 1`` points) for variance.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import signal

from .data import IOData
from .errors import InputError
from .identify.nominal import NominalModel
from .simulate import simulate

__all__ = ["DEFAULT_INPUT_FLOOR", "ErrorSpectrum", "error_spectrum"]

DEFAULT_INPUT_FLOOR = 1e-6
"""Input DFT magnitudes below this fraction of their RMS are flagged as carrying nothing."""

# A nominal pole this close to the unit circle makes g(z, p0) unbounded on the DFT grid.
_UNIT_CIRCLE_MARGIN = 1e-9


@dataclass(frozen=True, repr=False)
class ErrorSpectrum:
    """The estimated spectra on a frequency grid (SISO).

    Attributes
    ----------
    frequency_hz : ndarray, shape (N_s,)
    z : ndarray, shape (N_s,)
        ``exp(j 2 pi f T)``.
    g0 : ndarray
        Nominal frequency response ``g(z_k, p0)``.
    g_e : ndarray
        Model-error spectrum (0 where flagged).
    valid : ndarray of bool
        False where the input carries no energy (flagged).
    input_magnitude : ndarray
        ``|DFT(u)|`` (or ``sqrt(P_uu)`` for H1), for reports.
    y_e : ndarray
        Output error in time, shape (N,).
    estimator : str
        ``"dft"`` (the paper's Eq. 9) or ``"h1"``.
    dt : float
    """

    frequency_hz: NDArray[np.float64]
    z: NDArray[np.complex128]
    g0: NDArray[np.complex128]
    g_e: NDArray[np.complex128]
    valid: NDArray[np.bool_]
    input_magnitude: NDArray[np.float64]
    y_e: NDArray[np.float64]
    estimator: str
    dt: float

    @property
    def g_hat(self) -> NDArray[np.complex128]:
        """``ghat = g0 + g_e`` (Eq. 10)."""
        return self.g0 + self.g_e

    @property
    def flagged(self) -> NDArray[np.int64]:
        """Indices of the frequencies with no input energy."""
        return np.flatnonzero(~self.valid)

    @property
    def nyquist_hz(self) -> float:
        return 0.5 / self.dt

    @property
    def resolution_hz(self) -> float:
        return float(self.frequency_hz[1] - self.frequency_hz[0])

    @property
    def warnings(self) -> list[str]:
        """What a user must know about the spectrum."""
        if self.flagged.size:
            return [
                f"{self.flagged.size} frequencies carry no input energy and were left out of g_e"
            ]
        return []

    def summary(self) -> str:
        """A few lines for a terminal or a notebook."""
        ge = np.abs(self.g_e[self.valid])
        return (
            f"model-error spectrum ({self.estimator}) on {self.frequency_hz.size} frequencies "
            f"to {self.nyquist_hz:g} Hz, resolution {self.resolution_hz:.3g} Hz\n"
            f"median |g_e| {np.median(ge) if ge.size else float('nan'):.3g}, "
            f"{self.flagged.size} frequencies without input energy"
        )

    def __repr__(self) -> str:
        return f"<ErrorSpectrum: {self.summary().splitlines()[0]}>"


def error_spectrum(
    data: IOData,
    nominal: NominalModel,
    estimator: str = "dft",
    input_floor: float = DEFAULT_INPUT_FLOOR,
    segment_length: int | None = None,
) -> ErrorSpectrum:
    """Model-error spectrum of a SISO record against its nominal model (Eq. 8-10).

    Parameters
    ----------
    data : IOData
        One input, one output.
    nominal : NominalModel
        The nominal model: its state space gives ``yhat``, its transfer function ``g0``.
    estimator : {"dft", "h1"}
        The paper's raw DFT ratio, or the averaged H1 estimate (departure; see module).
    input_floor : float
        Relative level below which an input DFT magnitude is flagged.
    segment_length : int, optional
        Welch segment length for ``"h1"`` (default ``N // 4``).

    Returns
    -------
    ErrorSpectrum

    Raises
    ------
    InputError
        MIMO data, a nominal pole on the unit circle, an unknown estimator.

    Examples
    --------
    >>> from intervalsysid.examples import minimast
    >>> from intervalsysid.identify.nominal import identify_nominal
    >>> rec = minimast.generate(seed=0)
    >>> nom = identify_nominal(rec.data, 6, num_degree=5)
    >>> spec = error_spectrum(rec.data, nom)
    >>> spec.frequency_hz.size, float(spec.frequency_hz[-1])
    (1001, 25.0)
    """
    if data.inputs != 1 or data.outputs != 1:
        raise InputError(
            f"the model-error spectrum is defined for one input and one output, the record "
            f"has {data.inputs} x {data.outputs}: choose one pair with --input and --output"
        )
    num0 = nominal.num[0, 0]
    den0 = nominal.den
    radius = np.abs(nominal.poles)
    if radius.size and np.any(np.abs(radius - 1.0) < _UNIT_CIRCLE_MARGIN):
        raise InputError(
            "the nominal model has a pole on the unit circle (|z| = "
            f"{radius[np.argmin(np.abs(radius - 1))]:.12g}): its frequency response is "
            "unbounded there; lower --order or use a longer record"
        )
    if not np.isfinite(input_floor) or input_floor < 0:
        raise InputError(f"input floor {input_floor!r} must be >= 0")
    u = data.u[:, 0]
    y = data.y[:, 0]
    # An unstable nominal model may diverge: that is reported below, not as a RuntimeWarning.
    with np.errstate(over="ignore", invalid="ignore"):
        yhat = simulate(nominal.A, nominal.B, nominal.C, nominal.D, data.u)[:, 0]
    with np.errstate(invalid="ignore"):
        y_e = y - yhat  # Eq. 8
    if not np.all(np.isfinite(y_e)):
        raise InputError(
            f"the nominal model is unstable (pole modulus up to {radius.max():.6g}) and its "
            "simulated response diverges over the record: the model-error spectrum is "
            "meaningless; lower --order or use a longer record"
        )
    N = u.size
    if estimator == "dft":
        U = np.fft.rfft(u)
        Ye = np.fft.rfft(y_e)
        f = np.fft.rfftfreq(N, data.dt)
        mag = np.abs(U)
        valid = mag > input_floor * np.sqrt(np.mean(mag**2))
        g_e = np.zeros_like(U)
        g_e[valid] = Ye[valid] / U[valid]  # Eq. 9
    elif estimator == "h1":
        nper = int(segment_length) if segment_length else max(N // 4, 16)
        if nper < 8 or nper > N:
            raise InputError(f"segment length {nper} must be between 8 and the record length {N}")
        f, Puu = signal.welch(u, fs=1.0 / data.dt, nperseg=nper)
        _, Puy = signal.csd(u, y_e, fs=1.0 / data.dt, nperseg=nper)
        mag = np.sqrt(Puu)
        valid = Puu > (input_floor**2) * np.mean(Puu)
        g_e = np.zeros(f.size, dtype=complex)
        # scipy's csd(x, y) is conj(X) Y, so Puy / Puu is the H1 estimate of y_e / u.
        g_e[valid] = Puy[valid] / Puu[valid]
    else:
        raise InputError(f"unknown estimator '{estimator}': use 'dft' or 'h1'")
    z = np.exp(2j * np.pi * f * data.dt)
    g0 = np.polyval(num0, z) / np.polyval(den0, z)
    return ErrorSpectrum(
        frequency_hz=np.asarray(f, dtype=float),
        z=z,
        g0=g0,
        g_e=g_e,
        valid=valid,
        input_magnitude=mag,
        y_e=y_e,
        estimator=estimator,
        dt=data.dt,
    )
