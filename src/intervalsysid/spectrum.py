"""The model-error spectrum ``g_e`` and the estimated spectrum ``ghat`` (Eq. 8-10).

``y_e = y - yhat`` with ``yhat`` the nominal model's response to ``u`` from zero initial
state (Eq. 8); ``g_e(z_k) = DFT(y_e)_k / DFT(u)_k`` on the DFT grid
``f_k = k / (N T)``, ``k = 0 .. floor(N/2)`` (Eq. 9); ``ghat = g(z, p0) + g_e`` (Eq. 10).

A frequency whose input DFT is negligible carries no information about the system: it is
*flagged*, ``g_e`` there is not computed (stored as 0 and marked invalid) and it is never
chosen for the parametric uncertainty, the bound or the envelope checks.  Negligible means
below ``input_floor`` times the RMS of ``|DFT(u)|`` (default 1e-6: exact zeros of a
multisine or a band-limited input, not the occasional small value of a random input), or
outside the input's **excited band**: its power averaged over 1 % of the band below
``DEFAULT_BAND_FLOOR`` (1e-4, -40 dB) of that average's peak, the stop band of a swept sine
(:func:`excited_band`).

The averaged ``"h1"`` estimator (Welch cross- over auto-spectrum, Hann window, half
overlap) is an option and a departure from the paper: it trades frequency resolution (its
grid has ``nperseg/2 + 1`` points) for variance.

Several inputs: :func:`matrix_error_spectrum` gives the ``q x r`` matrix ``G_e(z_k)`` (and
``ghat = G(z, p0) + G_e``) from one or more records with the same channels, each record's
``y_e`` again its output minus the nominal response from zero initial state:

- ``"h1"`` (the default for one record with ``r > 1`` inputs): the Welch-averaged
  ``G_e = S_{y_e u} S_uu^-1`` (Hann window, half overlap, pooled over the records), with
  the multiple coherence of each measured output with the inputs.  It needs inputs that
  are not linearly related (e.g. independent white noises on the shakers).
- ``"dft"`` (the default for ``R >= r`` records): per DFT bin ``G_e = [Y_e1 ... Y_eR]
  [U_1 ... U_R]^-1``, a least-squares fit when ``R > r``: one record per shaker, or
  several independent runs.  With one one-input record it is the paper's Eq. 9, and a
  single SISO record gives exactly the numbers of :func:`error_spectrum` (both
  estimators).

A frequency is flagged (``g_e`` left 0, ``valid`` False) where an input has no energy
(``input_floor`` as above, on each input) or lies outside its excited band
(:func:`excited_band`), or where the input cross-power matrix (``S_uu``,
or ``U U^H`` for ``"dft"``: the normal matrix of the least squares) has a condition number
above ``condition_limit`` (default 1e8, i.e. 1e4 on the amplitudes): the inputs there are
too close to linearly dependent for ``G_e`` to be resolved.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import signal

from .data import IOData
from .errors import InputError
from .identify.nominal import NominalModel
from .interval._display import Display, number
from .simulate import simulate
from .units import frequency_unit

__all__ = [
    "DEFAULT_BAND_FLOOR",
    "DEFAULT_COHERENCE_FLOOR",
    "DEFAULT_CONDITION_LIMIT",
    "DEFAULT_INPUT_FLOOR",
    "ErrorSpectrum",
    "MatrixErrorSpectrum",
    "error_spectrum",
    "excited_band",
    "matrix_error_spectrum",
]

DEFAULT_INPUT_FLOOR = 1e-6
"""Input DFT magnitudes below this fraction of their RMS are flagged as carrying nothing."""

DEFAULT_BAND_FLOOR = 1e-4
"""A frequency lies outside the input's excited band when the input's power there, averaged
over 1 % of the band (at least 3 bins), is below this fraction of that average's peak
(-40 dB): what a swept sine or a band-limited noise leaves above its band is leakage, and
the ratio of the output error to it is noise, not the system."""

DEFAULT_COHERENCE_FLOOR = 0.1
"""H1 only: a frequency where the (median over the outputs of the multiple) coherence of the
measured outputs with the inputs is below this is flagged: there the output is mostly not
the inputs' response but noise, and the H1 estimate's random error is above
``sqrt(1 - c) / sqrt(2 c n_d)``, about 80 % with the default 7 Welch segments.  Not higher:
process noise lowers the coherence *at the resonances* too (0.27 at the Mini-Mast's first
mode, median 0.55 within 0.1 Hz of it), and a floor of 0.5 would remove the very points the
parametric families are built from; 0.1 removes the noise floor above the modes (the
Mini-Mast above 15 Hz, coherence down to 0.01)."""

DEFAULT_CONDITION_LIMIT = 1e8
"""Largest condition number of the input cross-power matrix at a frequency kept in ``G_e``."""

# An input whose standard deviation is below this fraction of its peak is constant up to
# rounding (IOData refuses exactly constant inputs).
_CONSTANT_INPUT = 1e-9

# A nominal pole this close to the unit circle makes g(z, p0) unbounded on the DFT grid.
_UNIT_CIRCLE_MARGIN = 1e-9


def excited_band(power: ArrayLike, floor: float = DEFAULT_BAND_FLOOR) -> NDArray[np.bool_]:
    """Where the input excites the system: its smoothed power above ``floor`` times the peak.

    ``power`` is the input's power per frequency (``|DFT(u)|^2``, or ``P_uu``), or one
    column per input (then every input must be in its band).  The moving average over
    ``max(3, n // 100)`` bins keeps the occasional small value of a random input (whose
    smoothed power is flat) and drops the stop band of a sweep.

    Examples
    --------
    >>> p = np.r_[np.ones(50), np.full(50, 1e-9)]  # a band-limited input
    >>> band = excited_band(p)
    >>> bool(band[:48].all()), bool(band[52:].any())
    (True, False)
    """
    P = np.asarray(power, dtype=float)
    cols = P.reshape(P.shape[0], -1)
    width = max(3, cols.shape[0] // 100)
    kernel = np.ones(width) / width
    smooth = np.column_stack([np.convolve(c, kernel, mode="same") for c in cols.T])
    peak = smooth.max(axis=0)
    inside = smooth >= floor * np.where(peak > 0, peak, np.inf)
    return np.all(inside, axis=1)


def _to_frd(spectrum: Any, which: str, valid_only: bool, **names: Any) -> Any:
    """One of ``g0``, ``g_e``, ``g_hat`` as a ``control.FrequencyResponseData``."""
    from .interval.interop import frequency_response_data

    if which not in ("g0", "g_e", "g_hat"):
        raise InputError(f"which = {which!r} is not a spectrum: use 'g_hat', 'g0' or 'g_e'")
    keep = spectrum.valid if valid_only else np.ones(spectrum.valid.shape, dtype=bool)
    return frequency_response_data(
        getattr(spectrum, which)[keep],
        spectrum.frequency_hz[keep],
        spectrum.dt,
        name=which,
        **names,
    )


@dataclass(frozen=True, repr=False)
class ErrorSpectrum(Display):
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
        False where the input carries no energy or lies outside its excited band
        (:func:`excited_band`): flagged.
    input_magnitude : ndarray
        ``|DFT(u)|`` (or ``sqrt(P_uu)`` for H1), for reports.
    y_e : ndarray
        Output error in time, shape (N,).
    estimator : str
        ``"dft"`` (the paper's Eq. 9) or ``"h1"``.
    dt : float
    low_coherence : ndarray of bool, optional
        ``"h1"``: where the coherence of ``u`` and ``y`` is below the floor (flagged).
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
    low_coherence: NDArray[np.bool_] | None = None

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
        if not self.flagged.size:
            return []
        out_of_band = ~excited_band(self.input_magnitude**2)
        low = np.zeros_like(self.valid) if self.low_coherence is None else self.low_coherence
        n_band = int(np.sum(out_of_band))
        n_low = int(np.sum(low & ~out_of_band))
        n_zero = int(self.flagged.size - np.sum((out_of_band | low) & ~self.valid))
        out = []
        if n_low:
            out.append(
                f"{n_low} frequencies have a coherence of input and output below "
                f"{DEFAULT_COHERENCE_FLOOR:g} and were left out of g_e (the H1 estimate is "
                "mostly noise there)"
            )
        if n_zero:
            out.append(f"{n_zero} frequencies carry no input energy and were left out of g_e")
        if n_band:
            unit = frequency_unit(self.dt)
            f = self.frequency_hz[out_of_band]
            out.append(
                f"{n_band} frequencies ({f.min():.4g} to {f.max():.4g} {unit}) lie outside the "
                f"input's excited band (its power there below {DEFAULT_BAND_FLOOR:g} of the "
                "peak) and were left out of g_e, the ranges, the bound and the envelope checks"
            )
        return out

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

    def _display_rows(self) -> list[tuple[str, str]]:
        ge = np.abs(self.g_e[self.valid])
        return [
            ("estimator", self.estimator),
            (
                "grid",
                f"{self.frequency_hz.size} frequencies to {number(self.nyquist_hz)} Hz, "
                f"resolution {number(self.resolution_hz, 3)} Hz",
            ),
            ("median |g_e|", number(float(np.median(ge)) if ge.size else float("nan"), 3)),
            ("flagged", f"{self.flagged.size} frequencies (no input energy or out of band)"),
        ]

    @property
    def omega(self) -> NDArray[np.float64]:
        """The grid in rad/s, ``2 pi frequency_hz`` (python-control's unit)."""
        return 2 * np.pi * self.frequency_hz

    def to_frd(self, which: str = "g_hat", valid_only: bool = True) -> Any:
        """A spectrum as a ``control.FrequencyResponseData`` (omega in rad/s).

        Parameters
        ----------
        which : {"g_hat", "g0", "g_e"}
            The estimated spectrum ``ghat = g0 + g_e`` (Eq. 10), the nominal model's
            response ``g0`` or the model-error spectrum ``g_e``.
        valid_only : bool
            Keep only the frequencies where ``g_e`` was estimated (``valid``): elsewhere
            ``g_e`` is stored as 0 and ``g_hat`` would be ``g0`` (not a measurement).  False
            keeps the whole DFT grid.

        Returns
        -------
        control.FrequencyResponseData
            Discrete with the record's ``dt``; ``omega = 2 pi frequency_hz`` (rad/s).

        Examples
        --------
        >>> from intervalsysid.examples.demo import example_run
        >>> spec = example_run().spectrum
        >>> frd = spec.to_frd("g_hat")
        >>> frd.dt, bool(np.allclose(frd.omega, spec.omega[spec.valid]))
        (0.02, True)
        """
        return _to_frd(self, which, valid_only)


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
        valid = (mag > input_floor * np.sqrt(np.mean(mag**2))) & excited_band(mag**2)
        g_e = np.zeros_like(U)
        g_e[valid] = Ye[valid] / U[valid]  # Eq. 9
    elif estimator == "h1":
        nper = int(segment_length) if segment_length else max(N // 4, 16)
        if nper < 8 or nper > N:
            raise InputError(f"segment length {nper} must be between 8 and the record length {N}")
        f, Puu = signal.welch(u, fs=1.0 / data.dt, nperseg=nper)
        _, Puy = signal.csd(u, y_e, fs=1.0 / data.dt, nperseg=nper)
        mag = np.sqrt(Puu)
        valid = (Puu > (input_floor**2) * np.mean(Puu)) & excited_band(Puu)
        coh = _coherence_1x1(data, nper, valid)[:, 0]
        low_coherence = valid & ~(coh >= DEFAULT_COHERENCE_FLOOR)
        valid &= ~low_coherence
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
        low_coherence=low_coherence if estimator == "h1" else None,
    )


@dataclass(frozen=True, repr=False)
class MatrixErrorSpectrum(Display):
    """The estimated spectra of a ``q x r`` system on a frequency grid.

    Attributes
    ----------
    frequency_hz : ndarray, shape (N_s,)
    z : ndarray, shape (N_s,)
        ``exp(j 2 pi f T)``.
    g0 : ndarray, shape (N_s, q, r)
        Nominal frequency response ``G(z_k, p0)``.
    g_e : ndarray, shape (N_s, q, r)
        Model-error spectrum (0 where flagged).
    valid : ndarray of bool, shape (N_s,)
        False where ``G_e`` was not computed: no input energy, or an ill-conditioned
        input matrix.
    ill_conditioned : ndarray of bool, shape (N_s,)
        The frequencies with input energy that were flagged for their condition number.
    condition : ndarray, shape (N_s,)
        Condition number of the input cross-power matrix: ``S_uu`` (``"h1"``) or
        ``U U^H`` (``"dft"``, the square of the condition of ``U``); ``inf`` if singular.
    input_magnitude : ndarray, shape (N_s, r)
        ``sqrt`` of the diagonal of that matrix: ``|DFT(u_j)|`` (root-sum-square over the
        records) or ``sqrt(P_uu)``.
    coherence : ndarray, shape (N_s, q), or None
        Multiple coherence of each measured output with the inputs (``"h1"``; NaN where
        flagged for lack of energy or ill-conditioning, kept where flagged for low
        coherence); None for ``"dft"``, where it does not apply.
    y_e : tuple of ndarray, shape (N, q) each
        Output error in time of each record.
    estimator : str
        ``"dft"`` or ``"h1"``.
    dt : float
    condition_limit : float
        The limit the condition numbers were held to.
    input_names, output_names : tuple of str
    low_coherence : ndarray of bool, optional
        ``"h1"``: where the median multiple coherence over the outputs is below
        :data:`DEFAULT_COHERENCE_FLOOR` (flagged).
    """

    frequency_hz: NDArray[np.float64]
    z: NDArray[np.complex128]
    g0: NDArray[np.complex128]
    g_e: NDArray[np.complex128]
    valid: NDArray[np.bool_]
    ill_conditioned: NDArray[np.bool_]
    condition: NDArray[np.float64]
    input_magnitude: NDArray[np.float64]
    coherence: NDArray[np.float64] | None
    y_e: tuple[NDArray[np.float64], ...]
    estimator: str
    dt: float
    condition_limit: float
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    low_coherence: NDArray[np.bool_] | None = None

    @property
    def g_hat(self) -> NDArray[np.complex128]:
        """``ghat = g0 + g_e`` (Eq. 10), shape ``(N_s, q, r)``."""
        return self.g0 + self.g_e

    @property
    def shape(self) -> tuple[int, int]:
        """``(q, r)``: outputs and inputs."""
        return int(self.g0.shape[1]), int(self.g0.shape[2])

    @property
    def records(self) -> int:
        return len(self.y_e)

    @property
    def flagged(self) -> NDArray[np.int64]:
        """Indices of the frequencies left out of ``g_e``."""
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
        out = []
        low = np.zeros_like(self.valid) if self.low_coherence is None else self.low_coherence
        silent = int(np.count_nonzero(~self.valid & ~self.ill_conditioned & ~low))
        if np.any(low):
            out.append(
                f"{int(np.count_nonzero(low))} frequencies have a median multiple coherence "
                f"below {DEFAULT_COHERENCE_FLOOR:g} and were left out of g_e (the H1 estimate "
                "is mostly noise there)"
            )
        if silent:
            out.append(
                f"{silent} frequencies carry no energy on some input, or lie outside its "
                "excited band, and were left out of g_e"
            )
        bad = int(np.count_nonzero(self.ill_conditioned))
        if bad:
            out.append(
                f"{bad} frequencies have an ill-conditioned input matrix (condition above "
                f"{self.condition_limit:g}) and were left out of g_e"
            )
        return out

    def summary(self) -> str:
        """A few lines for a terminal or a notebook."""
        q, r = self.shape
        ge = np.abs(self.g_e[self.valid])
        cond = self.condition[self.valid]
        lines = [
            f"model-error spectrum ({self.estimator}) of {q} output(s) x {r} input(s) from "
            f"{self.records} record(s) on {self.frequency_hz.size} frequencies to "
            f"{self.nyquist_hz:g} Hz, resolution {self.resolution_hz:.3g} Hz",
            f"median |g_e| {np.median(ge) if ge.size else float('nan'):.3g}, median condition "
            f"{np.median(cond) if cond.size else float('nan'):.3g}, {self.flagged.size} "
            f"frequencies flagged ({int(np.count_nonzero(self.ill_conditioned))} "
            "ill-conditioned)",
        ]
        if self.coherence is not None and self.valid.any():
            med = np.median(self.coherence[self.valid], axis=0)
            lines.append(
                "median multiple coherence per output: "
                + ", ".join(f"{n} {c:.3f}" for n, c in zip(self.output_names, med, strict=True))
            )
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"<MatrixErrorSpectrum: {self.summary().splitlines()[0]}>"

    def _display_rows(self) -> list[tuple[str, str]]:
        q, r = self.shape
        ge = np.abs(self.g_e[self.valid])
        return [
            ("estimator", f"{self.estimator}, {self.records} record(s)"),
            ("channels", f"{q} output(s) x {r} input(s)"),
            ("outputs", ", ".join(self.output_names)),
            ("inputs", ", ".join(self.input_names)),
            (
                "grid",
                f"{self.frequency_hz.size} frequencies to {number(self.nyquist_hz)} Hz, "
                f"resolution {number(self.resolution_hz, 3)} Hz",
            ),
            ("median |g_e|", number(float(np.median(ge)) if ge.size else float("nan"), 3)),
            (
                "flagged",
                f"{self.flagged.size} frequencies "
                f"({int(np.count_nonzero(self.ill_conditioned))} ill-conditioned)",
            ),
        ]

    @property
    def omega(self) -> NDArray[np.float64]:
        """The grid in rad/s, ``2 pi frequency_hz`` (python-control's unit)."""
        return 2 * np.pi * self.frequency_hz

    def to_frd(self, which: str = "g_hat", valid_only: bool = True) -> Any:
        """A ``q x r`` spectrum as a ``control.FrequencyResponseData`` (omega in rad/s).

        As :meth:`ErrorSpectrum.to_frd`; the FRD's signals are named after the record's
        channels.

        Examples
        --------
        >>> from intervalsysid.examples.demo import example_mimo_run
        >>> frd = example_mimo_run().spectrum.to_frd("g0")
        >>> frd.noutputs, frd.ninputs, frd.input_labels
        (6, 2, ['f1', 'f2'])
        """
        return _to_frd(self, which, valid_only, inputs=self.input_names, outputs=self.output_names)


def _as_records(records: IOData | Sequence[IOData]) -> list[IOData]:
    recs = [records] if isinstance(records, IOData) else list(records)
    if not recs:
        raise InputError("no records given: pass one IOData record or a list of them")
    for k, rec in enumerate(recs, 1):
        if not isinstance(rec, IOData):
            raise InputError(
                f"record {k} is a {type(rec).__name__}, not an IOData: load it with load_data"
            )
    first = recs[0]
    for k, rec in enumerate(recs[1:], 2):
        if rec.input_names != first.input_names or rec.output_names != first.output_names:
            raise InputError(
                f"record {k} has channels {list(rec.input_names)} -> {list(rec.output_names)}, "
                f"record 1 {list(first.input_names)} -> {list(first.output_names)}: give "
                "every record the same inputs and outputs, in the same order"
            )
        if rec.samples != first.samples:
            raise InputError(
                f"record {k} has {rec.samples} samples, record 1 {first.samples}: cut the "
                "records to a common length"
            )
        if rec.dt != first.dt:
            raise InputError(
                f"record {k} is sampled at dt = {rec.dt:g} s, record 1 at {first.dt:g} s: "
                "resample the records to a common sampling period"
            )
    return recs


def _check_inputs(recs: list[IOData]) -> None:
    for k, rec in enumerate(recs, 1):
        where = f" of record {k}" if len(recs) > 1 else ""
        names = rec.input_names
        for c in range(rec.inputs):
            col = rec.u[:, c]
            if np.std(col) <= _CONSTANT_INPUT * np.max(np.abs(col)):
                raise InputError(
                    f"input '{names[c]}'{where} is constant up to rounding: it excites no "
                    "dynamics; drop it or record a varying (e.g. random) input"
                )
        for a in range(rec.inputs):
            for b in range(a + 1, rec.inputs):
                if np.array_equal(rec.u[:, a], rec.u[:, b]):
                    raise InputError(
                        f"inputs '{names[a]}' and '{names[b]}'{where} are identical (a "
                        "repeated channel): their effects cannot be told apart; drop one"
                    )


def _check_nominal(nominal: NominalModel, q: int, r: int) -> None:
    if nominal.num.shape[:2] != (q, r):
        q0, r0 = nominal.num.shape[:2]
        raise InputError(
            f"the nominal model has {q0} output(s) x {r0} input(s), the records {q} x {r}: "
            "identify the nominal model from records with the same channels"
        )
    radius = np.abs(nominal.poles)
    if radius.size and np.any(np.abs(radius - 1.0) < _UNIT_CIRCLE_MARGIN):
        raise InputError(
            "the nominal model has a pole on the unit circle (|z| = "
            f"{radius[np.argmin(np.abs(radius - 1))]:.12g}): its frequency response is "
            "unbounded there; lower --order or use a longer record"
        )


def _output_error(rec: IOData, nominal: NominalModel) -> NDArray[np.float64]:
    # An unstable nominal model may diverge: that is reported below, not as a RuntimeWarning.
    with np.errstate(over="ignore", invalid="ignore"):
        yhat = simulate(nominal.A, nominal.B, nominal.C, nominal.D, rec.u)
        y_e = rec.y - yhat  # Eq. 8
    if not np.all(np.isfinite(y_e)):
        radius = np.abs(nominal.poles)
        raise InputError(
            f"the nominal model is unstable (pole modulus up to {radius.max():.6g}) and its "
            "simulated response diverges over the record: the model-error spectrum is "
            "meaningless; lower --order or use a longer record"
        )
    return y_e


def _condition(gram: NDArray[np.complex128]) -> NDArray[np.float64]:
    """Condition numbers of a stack of Hermitian positive semi-definite matrices."""
    ev = np.linalg.eigvalsh(gram)  # ascending
    top, low = ev[:, -1], ev[:, 0]
    out = np.full(ev.shape[0], np.inf)
    ok = low > 0
    out[ok] = top[ok] / low[ok]
    return out


def _singular_everywhere(r: int, limit: float, how: str) -> InputError:
    return InputError(
        f"the {r} inputs are not independently excited: {how} is singular (condition above "
        f"{limit:g}) at every frequency with input energy, so there are more inputs than "
        "independent excitations; record one experiment per shaker (estimator 'dft' with "
        "one record per input) or drive the inputs with independent signals"
    )


def matrix_error_spectrum(
    records: IOData | Sequence[IOData],
    nominal: NominalModel,
    estimator: str | None = None,
    input_floor: float = DEFAULT_INPUT_FLOOR,
    segment_length: int | None = None,
    condition_limit: float = DEFAULT_CONDITION_LIMIT,
) -> MatrixErrorSpectrum:
    """Model-error spectrum ``G_e`` of ``q x r`` records against their nominal model.

    Parameters
    ----------
    records : IOData or sequence of IOData
        One record, or several (one per experiment) with the same inputs and outputs,
        sampling period and length.
    nominal : NominalModel
        The nominal model: its state space gives each record's ``yhat``, its transfer
        function ``g0``; it must have the records' ``q x r`` channels.
    estimator : {"dft", "h1"}, optional
        ``"dft"`` (per-bin ratio or least squares over ``R >= r`` records) or ``"h1"``
        (Welch cross-spectra, one or more records).  Default ``"dft"`` when there are at
        least as many records as inputs, ``"h1"`` otherwise.
    input_floor : float
        Relative level below which an input's DFT magnitude (or ``sqrt(P_uu)``) is
        flagged, per input (as :func:`error_spectrum`).
    segment_length : int, optional
        Welch segment length for ``"h1"`` (default ``N // 4``).
    condition_limit : float
        Largest condition number of ``S_uu`` (``"h1"``) or ``U U^H`` (``"dft"``) at a kept
        frequency, ``> 1``.

    Returns
    -------
    MatrixErrorSpectrum

    Raises
    ------
    InputError
        Records that differ in channels, length or sampling period; a constant or repeated
        input; inputs that are linearly dependent at every frequency; fewer records than
        inputs for ``"dft"``; too few Welch segments for ``"h1"``; a nominal model with
        other channels, a pole on the unit circle or a diverging response.

    Examples
    --------
    >>> from intervalsysid.examples import modal
    >>> from intervalsysid.identify.nominal import identify_nominal
    >>> rec = modal.generate(seed=0, samples=4096)
    >>> nom = identify_nominal(rec.data, 10)
    >>> spec = matrix_error_spectrum(rec.data, nom, segment_length=1024)
    >>> spec.estimator, spec.g_e.shape, spec.coherence.shape
    ('h1', (513, 6, 2), (513, 6))
    >>> runs = modal.generate_per_shaker(seed=0, samples=4096)
    >>> both = matrix_error_spectrum([r.data for r in runs], nom)
    >>> both.estimator, both.g_e.shape, both.coherence is None
    ('dft', (2049, 6, 2), True)
    """
    recs = _as_records(records)
    first = recs[0]
    q, r, R = first.outputs, first.inputs, len(recs)
    if estimator is None:
        estimator = "dft" if R >= r else "h1"
    if estimator not in ("dft", "h1"):
        raise InputError(f"unknown estimator '{estimator}': use 'dft' or 'h1'")
    if not np.isfinite(input_floor) or input_floor < 0:
        raise InputError(f"input floor {input_floor!r} must be >= 0")
    if not (np.isfinite(condition_limit) and condition_limit > 1):
        raise InputError(
            f"condition limit {condition_limit!r} must be a finite number above 1: e.g. 1e8"
        )
    _check_nominal(nominal, q, r)
    _check_inputs(recs)
    N, dt = first.samples, first.dt

    if R == 1 and q == 1 and r == 1:
        # The SISO record: exactly the paper's estimate (and the SISO H1).
        siso = error_spectrum(first, nominal, estimator, input_floor, segment_length)
        Ns = siso.frequency_hz.size
        coherence = None
        if estimator == "h1":
            nper = int(segment_length) if segment_length else max(N // 4, 16)
            coherence = _coherence_1x1(first, nper, siso.valid)
        return MatrixErrorSpectrum(
            frequency_hz=siso.frequency_hz,
            z=siso.z,
            g0=siso.g0.reshape(Ns, 1, 1),
            g_e=siso.g_e.reshape(Ns, 1, 1),
            valid=siso.valid,
            ill_conditioned=np.zeros(Ns, dtype=bool),
            condition=np.where(siso.input_magnitude > 0, 1.0, np.inf),
            input_magnitude=siso.input_magnitude.reshape(Ns, 1),
            coherence=coherence,
            y_e=(siso.y_e.reshape(N, 1),),
            estimator=estimator,
            dt=dt,
            condition_limit=float(condition_limit),
            input_names=first.input_names,
            output_names=first.output_names,
            low_coherence=siso.low_coherence,
        )

    y_e = tuple(_output_error(rec, nominal) for rec in recs)
    coherence = None
    low_coherence = None
    if estimator == "dft":
        if R < r:
            raise InputError(
                f"estimator 'dft' needs at least as many records as inputs ({R} record(s), "
                f"{r} inputs): give one record per shaker, or use estimator 'h1' for a "
                "record with independently driven inputs"
            )
        f = np.fft.rfftfreq(N, dt)
        U = np.stack([np.fft.rfft(rec.u, axis=0) for rec in recs], axis=-1)  # (Ns, r, R)
        Ye = np.stack([np.fft.rfft(ye, axis=0) for ye in y_e], axis=-1)  # (Ns, q, R)
        gram = U @ np.conj(np.swapaxes(U, 1, 2))  # (Ns, r, r)
        how = "the matrix of the records' input DFTs"
    else:
        nper = int(segment_length) if segment_length else max(N // 4, 16)
        if nper < 8 or nper > N:
            raise InputError(f"segment length {nper} must be between 8 and the record length {N}")
        segments = R * ((N - nper) // (nper - nper // 2) + 1)
        if segments < r:
            raise InputError(
                f"segment length {nper} gives {segments} Welch segment(s), fewer than the {r} "
                "inputs: S_uu cannot be inverted; use a shorter segment length"
            )
        f, gram, Syu = _cross_spectra(
            [(rec.u, ye) for rec, ye in zip(recs, y_e, strict=True)], nper, dt
        )
        how = "the input cross-spectral matrix S_uu"
    energy = np.real(np.einsum("kjj->kj", gram))  # (Ns, r)
    mag = np.sqrt(np.maximum(energy, 0.0))
    has_energy = np.all(energy > (input_floor**2) * np.mean(energy, axis=0), axis=1)
    has_energy &= excited_band(energy)
    condition = _condition(gram)
    ill = has_energy & ~(condition <= condition_limit)
    valid = has_energy & ~ill
    if r > 1 and has_energy.any() and not valid.any():
        raise _singular_everywhere(r, condition_limit, how)
    g_e = np.zeros((f.size, q, r), dtype=complex)
    if estimator == "dft":
        Uv, Yv = U[valid], Ye[valid]
        if R == r:
            # G U = Y_e, i.e. U^T G^T = Y_e^T.
            g_e[valid] = np.swapaxes(
                np.linalg.solve(np.swapaxes(Uv, 1, 2), np.swapaxes(Yv, 1, 2)), 1, 2
            )
        else:
            g_e[valid] = Yv @ np.linalg.pinv(Uv)  # least squares over the records
    else:
        # G S_uu = S_{y_e u}, i.e. S_uu^T G^T = S_{y_e u}^T.
        Sv = gram[valid]
        g_e[valid] = np.swapaxes(
            np.linalg.solve(np.swapaxes(Sv, 1, 2), np.swapaxes(Syu[valid], 1, 2)), 1, 2
        )
        coherence = _multiple_coherence(recs, nper, gram, valid)
        with np.errstate(invalid="ignore"):
            typical = np.median(coherence, axis=1)
        low_coherence = valid & ~(typical >= DEFAULT_COHERENCE_FLOOR)
        valid = valid & ~low_coherence
        g_e[low_coherence] = 0.0
    z = np.exp(2j * np.pi * f * dt)
    g0 = nominal.frequency_response(f)
    return MatrixErrorSpectrum(
        frequency_hz=np.asarray(f, dtype=float),
        z=z,
        g0=g0,
        g_e=g_e,
        valid=valid,
        ill_conditioned=ill,
        condition=condition,
        input_magnitude=mag,
        coherence=coherence,
        y_e=y_e,
        estimator=estimator,
        dt=dt,
        condition_limit=float(condition_limit),
        input_names=first.input_names,
        output_names=first.output_names,
        low_coherence=low_coherence,
    )


def _cross_spectra(
    pairs: list[tuple[NDArray[np.float64], NDArray[np.float64]]], nper: int, dt: float
) -> tuple[NDArray[np.float64], NDArray[np.complex128], NDArray[np.complex128]]:
    """Welch ``S_uu`` (Ns, r, r) and ``S_yu`` (Ns, q, r), averaged over the records.

    scipy's ``csd(x, y)`` is ``conj(X) Y``: ``S_uu[j, l] = E[U_j conj(U_l)]`` is
    ``csd(u_l, u_j)`` and ``S_yu[i, j] = E[Y_i conj(U_j)]`` is ``csd(u_j, y_i)``, so that
    ``G S_uu = S_yu`` for ``y = G u``.
    """
    fs = 1.0 / dt
    Suu: NDArray[np.complex128] | None = None
    Syu: NDArray[np.complex128] | None = None
    f = np.zeros(0)
    for u, y in pairs:
        r, q = u.shape[1], y.shape[1]
        for j in range(r):
            for ll in range(r):
                f, P = signal.csd(u[:, ll], u[:, j], fs=fs, nperseg=nper)
                if Suu is None:
                    Suu = np.zeros((f.size, r, r), dtype=complex)
                Suu[:, j, ll] += P / len(pairs)
            for i in range(q):
                _, P = signal.csd(u[:, j], y[:, i], fs=fs, nperseg=nper)
                if Syu is None:
                    Syu = np.zeros((f.size, q, r), dtype=complex)
                Syu[:, i, j] += P / len(pairs)
    assert Suu is not None and Syu is not None
    return f, Suu, Syu


def _multiple_coherence(
    recs: list[IOData], nper: int, Suu: NDArray[np.complex128], valid: NDArray[np.bool_]
) -> NDArray[np.float64]:
    """``gamma_i^2 = S_{y_i u} S_uu^-1 S_{u y_i} / S_{y_i y_i}`` of each measured output."""
    _, _, Syu = _cross_spectra([(rec.u, rec.y) for rec in recs], nper, recs[0].dt)
    Syy = np.zeros(Syu.shape[:2])
    for rec in recs:
        for i in range(rec.outputs):
            _, P = signal.welch(rec.y[:, i], fs=1.0 / rec.dt, nperseg=nper)
            Syy[:, i] += P / len(recs)
    out = np.full(Syy.shape, np.nan)
    Sv, Pv = Suu[valid], Syu[valid]
    # H = S_yu S_uu^-1; the explained power of output i is H_i S_uu H_i^H = H_i S_{u y_i}.
    H = np.swapaxes(np.linalg.solve(np.swapaxes(Sv, 1, 2), np.swapaxes(Pv, 1, 2)), 1, 2)
    explained = np.real(np.einsum("kij,kij->ki", H, np.conj(Pv)))
    power = Syy[valid]
    with np.errstate(divide="ignore", invalid="ignore"):
        out[valid] = np.where(power > 0, explained / power, 0.0)
    return out


def _coherence_1x1(rec: IOData, nper: int, valid: NDArray[np.bool_]) -> NDArray[np.float64]:
    fs = 1.0 / rec.dt
    _, Puu = signal.welch(rec.u[:, 0], fs=fs, nperseg=nper)
    _, Pyy = signal.welch(rec.y[:, 0], fs=fs, nperseg=nper)
    _, Puy = signal.csd(rec.u[:, 0], rec.y[:, 0], fs=fs, nperseg=nper)
    out = np.full((Puu.size, 1), np.nan)
    with np.errstate(divide="ignore", invalid="ignore"):
        out[valid, 0] = np.where(
            Pyy[valid] > 0, np.abs(Puy[valid]) ** 2 / (Puu[valid] * Pyy[valid]), 0.0
        )
    return out
