"""A MIMO benchmark: a lightly damped five-mode structure, two shakers, six accelerometers.

The structure is a *modal model*: five modes with chosen natural frequencies and damping
ratios (``MODE_FREQUENCIES_HZ``, ``DAMPING_RATIOS``: 0.8 to 8.7 Hz, 0.6 to 4 %, with a
closely spaced pair at 2.9 / 3.2 Hz) and unit modal masses.  The mode shapes at a station
``x`` (a fraction of the span) are ``phi_k(x) = sin(k pi x)``, the mass-normalised bending
shapes of a uniform pinned-pinned span of 2 kg; the frequencies are not that span's
``k^2`` law but the benchmark's choice, to put a close pair between two well separated
modes.  Two force actuators (shakers, newtons) act at ``SHAKER_POSITIONS`` (0.15 and
0.63: neither at a node of any mode, with different weights on every mode, so each shaker
alone sees all five modes but the pair is told apart only by both).  Six accelerometers
(m/s^2) sit at ``SENSOR_POSITIONS`` (1/7 .. 6/7: more sensors than modes, none at a node
of any of them).

Accelerometers, not displacement sensors, because that is what a modal test measures and
because it keeps the modes at comparable levels: the resonance peak of a mode in
acceleration is ``phi_s phi_a / (2 zeta)`` whatever its frequency, where in displacement
the 8.7 Hz mode would be a hundred times weaker than the 0.8 Hz one.  It also makes the
benchmark *biproper*: acceleration feels the force directly (``D = Phi_s Phi_a^T``, no
delay), so the numerators have degree ``m = 10`` (the Mini-Mast's are strictly proper).

Continuous model, per mode ``k``: ``eta_k'' + 2 zeta_k w_k eta_k' + w_k^2 eta_k =
phi_k(x_a)^T f + e_k``; the state is ``[eta_1, eta_1', ..., eta_5, eta_5']`` and the
acceleration ``a(x_s) = sum_k phi_k(x_s) eta_k''``.  Sampled at ``T = 0.02 s`` (50 Hz,
Nyquist 2.9 times the highest mode) with a zero-order hold on the forces, which is exact
for piecewise-constant forces (matrix exponential of the augmented system).  The default
record, 8192 samples (164 s), resolves every mode: the DFT resolution 0.0061 Hz puts at
least five bins inside each mode's half-power band ``2 zeta f``.

Noise (defaults ``PROCESS_NOISE_STD``, ``MEASUREMENT_NOISE_STD``): the process noise is
an unmeasured white force ``e_k`` on every mode (zero-order hold, like the shakers), the
measurement noise white on every accelerometer.  With unit white forces the outputs have
RMS 5 to 9 m/s^2, the process noise gives 0.26 to 0.35 m/s^2 and the measurement noise
0.05 m/s^2: about 26 dB signal to noise.

Two generators: :func:`generate` excites both shakers at once with independent signals
(white Gaussian, or random-phase multisines periodic in the record length), one record;
:func:`generate_per_shaker` is the classical test-lab setup, one record per shaker.  In
that setup the idle shaker stays attached and its force cell still records a small
residual force (amplifier noise, ``IDLE_LEVEL`` = 1 % of the drive by default), which
really acts on the structure: every record then has both inputs (an all-zero input
column is refused by :class:`~intervalsysid.data.IOData`, and a real force cell never reads
exactly zero).  ``idle_level=0`` leaves the idle input out instead: each record then has
the driven input only.

The parameter vector (:attr:`ActualSystem.parameters`) extends the paper's Eq. 16 to
``q x r`` channels over the common monic denominator: ``p = [d_{m-1}, ..., d_0,
n_{11}, n_{12}, ..., n_{qr}]`` where ``n_{ij} = [n_{ij,M}, ..., n_{ij,0}]`` is the
numerator from input ``j`` to output ``i`` in descending powers; outputs vary slowest
(``num.reshape(-1)`` of the ``(q, r, M + 1)`` array).  With ``m = 10``, ``M = 10``,
``q = 6``, ``r = 2`` it has ``10 + 6 * 2 * 11 = 142`` entries.  See ``docs/mimo.md``.

Examples
--------
>>> sysm = actual_system()
>>> sysm.num.shape, sysm.den.shape, sysm.parameters.shape
((6, 2, 11), (11,), (142,))
>>> [round(md.frequency_hz, 3) for md in sysm.modes]
[0.8, 2.9, 3.2, 5.6, 8.7]
>>> rec = generate(seed=1, samples=500)
>>> rec.data.u.shape, rec.data.y.shape
((500, 2), (500, 6))
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from ..data import IOData
from ..errors import InputError
from ..simulate import markov_parameters, simulate

__all__ = [
    "DAMPING_RATIOS",
    "IDLE_LEVEL",
    "MAX_SAMPLES",
    "MEASUREMENT_NOISE_STD",
    "MODE_FREQUENCIES_HZ",
    "PROCESS_NOISE_STD",
    "SAMPLES",
    "SAMPLING_PERIOD",
    "SENSOR_POSITIONS",
    "SHAKER_POSITIONS",
    "ActualSystem",
    "ModalData",
    "TrueMode",
    "actual_system",
    "generate",
    "generate_per_shaker",
]

MODE_FREQUENCIES_HZ = (0.8, 2.9, 3.2, 5.6, 8.7)
"""Undamped natural frequencies of the five modes, Hz."""

DAMPING_RATIOS = (0.020, 0.010, 0.015, 0.006, 0.040)
"""Modal damping ratios (fractions of critical), in the order of the frequencies."""

SENSOR_POSITIONS = (1 / 7, 2 / 7, 3 / 7, 4 / 7, 5 / 7, 6 / 7)
"""Stations of the six accelerometers, fractions of the span."""

SHAKER_POSITIONS = (0.15, 0.63)
"""Stations of the two shakers, fractions of the span."""

SAMPLING_PERIOD = 0.02
"""Sampling period ``T`` in seconds (50 Hz)."""

SAMPLES = 8192
"""Default record length: 164 s, at least five DFT bins in every mode's half-power band."""

MAX_SAMPLES = 2_000_000
"""Longest record the generators make (eight channels of doubles: 128 MB a record)."""

PROCESS_NOISE_STD = 0.05
"""Default standard deviation of the unmeasured white force on each mode, newtons."""

MEASUREMENT_NOISE_STD = 0.05
"""Default standard deviation of the white noise on each accelerometer, m/s^2."""

IDLE_LEVEL = 0.01
"""Default residual force of an idle shaker, as a fraction of the drive's standard deviation."""

_EXCITATIONS = ("white", "multisine")


@dataclass(frozen=True)
class TrueMode:
    """One mode of the benchmark.

    Attributes
    ----------
    frequency_hz : float
        Undamped natural frequency ``|lambda| / (2 pi)`` (the convention of
        :class:`~intervalsysid.identify.era.Mode`).
    damping_ratio : float
        ``-Re(lambda) / |lambda|``.
    continuous_pole : complex
        ``lambda = -zeta w + j w sqrt(1 - zeta^2)`` (upper half plane), rad/s.
    pole : complex
        The discrete pole ``exp(lambda T)`` (upper half plane).
    shape : ndarray, shape (q,)
        Mode shape at the accelerometers, ``phi_k(x_s)``.
    participation : ndarray, shape (r,)
        Mode shape at the shakers, ``phi_k(x_a)``.
    """

    frequency_hz: float
    damping_ratio: float
    continuous_pole: complex
    pole: complex
    shape: NDArray[np.float64]
    participation: NDArray[np.float64]


@dataclass(frozen=True)
class ActualSystem:
    """The benchmark's true discrete model: state space, transfer function and modes.

    Attributes
    ----------
    A, B, C, D : ndarray
        Zero-order-hold model, shapes ``(10, 10)``, ``(10, 2)``, ``(6, 10)``, ``(6, 2)``;
        the state is ``[eta_1, eta_1', ..., eta_5, eta_5']`` (modal displacements and
        velocities).
    num : ndarray, shape (q, r, m + 1)
        Numerators over the common denominator, descending powers of ``z`` (degree ``m``:
        the accelerometers make the model biproper, ``num[..., 0] = D``).
    den : ndarray, shape (m + 1,)
        Monic common denominator ``prod (z - pole)``.
    dt : float
        Sampling period, seconds.
    poles : ndarray, shape (m,)
        The discrete poles: the five upper ones in the order of the modes, then their
        conjugates.
    modes : tuple of TrueMode
        In the order of ``MODE_FREQUENCIES_HZ``.
    continuous_A, continuous_B : ndarray
        The continuous model (``C`` and ``D`` are the same in continuous time).
    process_B, process_D : ndarray
        How the modal process-noise forces enter: shapes ``(10, 5)`` and ``(6, 5)``.
    input_names, output_names : tuple of str
        ``("f1", "f2")`` and ``("a1", ..., "a6")``.

    Examples
    --------
    >>> s = actual_system()
    >>> s.parameter_names()[:2], s.parameter_names()[10:12], s.parameter_names()[-1]
    (['d9', 'd8'], ['n[a1,f1]10', 'n[a1,f1]9'], 'n[a6,f2]0')
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    dt: float
    poles: NDArray[np.complex128]
    modes: tuple[TrueMode, ...]
    continuous_A: NDArray[np.float64]
    continuous_B: NDArray[np.float64]
    process_B: NDArray[np.float64]
    process_D: NDArray[np.float64]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]

    @property
    def order(self) -> int:
        """Model order ``m`` (twice the number of modes)."""
        return int(self.A.shape[0])

    @property
    def parameters(self) -> NDArray[np.float64]:
        """``p = [d_{m-1}, ..., d_0, n_11, n_12, ..., n_qr]`` (module docstring)."""
        return np.concatenate([self.den[1:], self.num.reshape(-1)])

    def parameter_names(self) -> list[str]:
        """Labels of :attr:`parameters`: ``d9 .. d0``, then ``n[a1,f1]10 .. n[a6,f2]0``."""
        m, M = self.order, self.num.shape[-1] - 1
        names = [f"d{k}" for k in range(m - 1, -1, -1)]
        for out in self.output_names:
            for inp in self.input_names:
                names += [f"n[{out},{inp}]{k}" for k in range(M, -1, -1)]
        return names

    def frequency_response(self, frequency_hz: ArrayLike) -> NDArray[np.complex128]:
        """``G(exp(j 2 pi f T))`` at the given frequencies, shape ``(len(f), q, r)``.

        Evaluated from the state space, ``C (zI - A)^-1 B + D``, which keeps full accuracy
        at the lightly damped resonances (the polynomials lose a few digits there).
        """
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        z = np.exp(2j * np.pi * f * self.dt)
        n = self.order
        eye = np.eye(n)
        X = np.linalg.solve(
            z[:, None, None] * eye - self.A, np.broadcast_to(self.B, (z.size, *self.B.shape))
        )
        return self.C @ X + self.D

    def transfer_function(self, z: ArrayLike) -> NDArray[np.complex128]:
        """``num(z) / den(z)`` at complex points ``z`` (1-D), shape ``(len(z), q, r)``."""
        zz = np.atleast_1d(np.asarray(z, dtype=complex))
        d = np.polyval(self.den, zz)
        q, r, _ = self.num.shape
        out = np.empty((zz.size, q, r), dtype=complex)
        for i in range(q):
            for j in range(r):
                out[:, i, j] = np.polyval(self.num[i, j], zz) / d
        return out


def _zoh(Ac: NDArray[np.float64], Bc: NDArray[np.float64], T: float) -> tuple[NDArray, NDArray]:
    n, r = Bc.shape
    M = np.zeros((n + r, n + r))
    M[:n, :n] = Ac
    M[:n, n:] = Bc
    E = expm(M * T)
    return E[:n, :n], E[:n, n:]


@cache
def actual_system() -> ActualSystem:
    """The true model of the benchmark (module docstring), discretised exactly.

    Returns
    -------
    ActualSystem

    Examples
    --------
    >>> s = actual_system()
    >>> s.order, s.dt, bool(np.all(np.abs(s.poles) < 1))
    (10, 0.02, True)
    >>> [round(100 * md.damping_ratio, 2) for md in s.modes]
    [2.0, 1.0, 1.5, 0.6, 4.0]
    """
    T = SAMPLING_PERIOD
    w = 2 * np.pi * np.asarray(MODE_FREQUENCIES_HZ)
    zeta = np.asarray(DAMPING_RATIOS)
    k = np.arange(1, w.size + 1)
    shapes = np.sin(np.pi * np.outer(SENSOR_POSITIONS, k))  # (q, modes)
    parts = np.sin(np.pi * np.outer(SHAKER_POSITIONS, k))  # (r, modes)
    nm, q, r = w.size, shapes.shape[0], parts.shape[0]
    n = 2 * nm
    Ac = np.zeros((n, n))
    Bc = np.zeros((n, r))
    Bw = np.zeros((n, nm))
    C = np.zeros((q, n))
    for i in range(nm):
        s = slice(2 * i, 2 * i + 2)
        Ac[s, s] = [[0.0, 1.0], [-(w[i] ** 2), -2 * zeta[i] * w[i]]]
        Bc[2 * i + 1] = parts[:, i]
        Bw[2 * i + 1, i] = 1.0
        # eta'' = -w^2 eta - 2 zeta w eta' + force: the state part of the acceleration.
        C[:, 2 * i] = -(w[i] ** 2) * shapes[:, i]
        C[:, 2 * i + 1] = -2 * zeta[i] * w[i] * shapes[:, i]
    D = shapes @ parts.T
    A, B = _zoh(Ac, Bc, T)
    _, Bwd = _zoh(Ac, Bw, T)

    lam = -zeta * w + 1j * w * np.sqrt(1 - zeta**2)
    upper = np.exp(lam * T)
    poles = np.concatenate([upper, upper.conj()])
    den = np.real(np.poly(poles))
    # Numerators den(z) G(z) from the pulse response (as transfer.ss_to_tf, exact den).
    Y = markov_parameters(A, B, C, D, n)
    num = np.zeros((n + 1, q, r))
    for j in range(n + 1):
        num[j] = np.tensordot(den[: j + 1], Y[j::-1], axes=(0, 0))
    num = np.moveaxis(num, 0, -1)
    modes = tuple(
        TrueMode(
            frequency_hz=float(MODE_FREQUENCIES_HZ[i]),
            damping_ratio=float(zeta[i]),
            continuous_pole=complex(lam[i]),
            pole=complex(upper[i]),
            shape=shapes[:, i].copy(),
            participation=parts[:, i].copy(),
        )
        for i in range(nm)
    )
    return ActualSystem(
        A=A,
        B=B,
        C=C,
        D=D,
        num=num,
        den=den,
        dt=T,
        poles=poles,
        modes=modes,
        continuous_A=Ac,
        continuous_B=Bc,
        process_B=Bwd,
        process_D=shapes.copy(),
        input_names=tuple(f"f{j + 1}" for j in range(r)),
        output_names=tuple(f"a{i + 1}" for i in range(q)),
    )


@dataclass(frozen=True)
class ModalData:
    """One seeded record of the benchmark and its parts.

    Attributes
    ----------
    data : IOData
        What the identification sees: the recorded forces ``u`` and accelerations ``y``.
    force : ndarray, shape (N, r)
        The forces that act on the structure, both shakers (equal to ``data.u`` unless
        an idle input was left out).
    noise_free_output : ndarray, shape (N, q)
        Response of the actual model to ``force`` alone.
    process_noise_output : ndarray, shape (N, q)
        Output contribution of the unmeasured modal forces.
    measurement_noise : ndarray, shape (N, q)
    seed : int
    process_noise_std, measurement_noise_std : float
    excitation : str
        ``"white"`` or ``"multisine"``.
    driven : int or None
        Index of the driven shaker for :func:`generate_per_shaker`, None when both are.
    """

    data: IOData
    force: NDArray[np.float64]
    noise_free_output: NDArray[np.float64]
    process_noise_output: NDArray[np.float64]
    measurement_noise: NDArray[np.float64]
    seed: int
    process_noise_std: float
    measurement_noise_std: float
    excitation: str
    driven: int | None

    @property
    def u(self) -> NDArray[np.float64]:
        return self.data.u

    @property
    def y(self) -> NDArray[np.float64]:
        return self.data.y


def _check(
    seed: int,
    samples: int,
    process_noise_std: float,
    measurement_noise_std: float,
    input_std: float,
    excitation: str,
    warm_up: int,
) -> None:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InputError(f"seed {seed!r} must be an integer >= 0: pass a seed of 0 or above")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
        raise InputError(f"samples {samples!r} must be an integer: pass e.g. samples=8192")
    if not 16 <= samples <= MAX_SAMPLES:
        raise InputError(
            f"samples {samples} must be between 16 and {MAX_SAMPLES}: pass e.g. samples=8192"
        )
    for name, value in (
        ("process_noise_std", process_noise_std),
        ("measurement_noise_std", measurement_noise_std),
    ):
        if not np.isfinite(value) or value < 0:
            raise InputError(f"{name} {value!r} must be finite and >= 0 (0: no noise)")
    if not np.isfinite(input_std) or input_std <= 0:
        raise InputError(f"input_std {input_std!r} must be positive: pass e.g. input_std=1.0")
    if excitation not in _EXCITATIONS:
        raise InputError(f"unknown excitation '{excitation}': use 'white' or 'multisine'")
    if isinstance(warm_up, bool) or not isinstance(warm_up, (int, np.integer)) or warm_up < 0:
        raise InputError(f"warm_up {warm_up!r} must be an integer >= 0 (samples dropped)")


def _multisine(rng: np.random.Generator, samples: int, channels: int) -> NDArray[np.float64]:
    """Unit-RMS random-phase multisines, flat on bins ``1 .. ceil(N/2) - 1``, one period."""
    bins = (samples + 1) // 2 - 1
    phases = rng.uniform(0.0, 2 * np.pi, size=(bins, channels))
    X = np.zeros((samples // 2 + 1, channels), dtype=complex)
    X[1 : bins + 1] = np.exp(1j * phases)
    x = np.fft.irfft(X, n=samples, axis=0)
    return x / np.sqrt(np.mean(x**2, axis=0))


def _record(
    rng: np.random.Generator,
    amplitude: NDArray[np.float64],
    samples: int,
    process_noise_std: float,
    measurement_noise_std: float,
    excitation: str,
    warm_up: int,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """Forces, noise-free output, process-noise output and measurement noise of a record."""
    s = actual_system()
    r, q, nm = s.B.shape[1], s.C.shape[0], len(s.modes)
    N, W = samples, warm_up
    if excitation == "white":
        force = rng.standard_normal((N, r))
    else:
        force = _multisine(rng, N, r)
    e = rng.standard_normal((N, nm))
    v = measurement_noise_std * rng.standard_normal((N, q))
    if W:
        if excitation == "white":
            before = rng.standard_normal((W, r))
        else:  # the periodic continuation: the record is one period of a longer test
            before = force[np.arange(-W, 0) % N]
        force = np.vstack([before, force])
        e = np.vstack([rng.standard_normal((W, nm)), e])
    force = force * amplitude
    e = process_noise_std * e
    clean = simulate(s.A, s.B, s.C, s.D, force)[W:]
    from_process = simulate(s.A, s.process_B, s.C, s.process_D, e)[W:]
    return force[W:], clean, from_process, v


def generate(
    seed: int = 0,
    samples: int = SAMPLES,
    process_noise_std: float = PROCESS_NOISE_STD,
    measurement_noise_std: float = MEASUREMENT_NOISE_STD,
    input_std: float = 1.0,
    excitation: str = "white",
    warm_up: int = 0,
) -> ModalData:
    """One record with both shakers driven at once by independent signals.

    Parameters
    ----------
    seed : int
        Seed of ``numpy.random.default_rng``.  Drawn in this order: the forces (white
        samples, or the multisines' phases), the modal process-noise forces, the
        measurement noise, then the warm-up's forces and process noise; the draws do not
        depend on the noise levels, so a seed fixes the forces for every level.
    samples : int
        Record length ``N`` (16 .. ``MAX_SAMPLES``).
    process_noise_std, measurement_noise_std : float
        Standard deviations of the modal forces ``e_k`` (N) and of the accelerometer noise
        (m/s^2); zero gives noise-free data.
    input_std : float
        Standard deviation (RMS) of each shaker's force, newtons.
    excitation : {"white", "multisine"}
        White Gaussian forces, or random-phase multisines of period ``N`` with a flat
        amplitude on every DFT bin but DC and Nyquist.
    warm_up : int
        Samples simulated before the record and dropped, so that it starts in steady state
        instead of at rest.  For multisines the warm-up continues the period, so a
        warm-up of 20000 samples (400 s, 40 decay times of the slowest mode) makes the
        noise-free record periodic to rounding: its DFT is then exactly ``G(z_k) U_k``.

    Returns
    -------
    ModalData

    Examples
    --------
    >>> rec = generate(seed=3, samples=1024, excitation="multisine")
    >>> rec.data.input_names, rec.data.output_names[:2], rec.data.dt
    (('f1', 'f2'), ('a1', 'a2'), 0.02)
    >>> float(np.round(rec.u.std(axis=0), 12)[0])
    1.0
    """
    _check(seed, samples, process_noise_std, measurement_noise_std, input_std, excitation, warm_up)
    s = actual_system()
    rng = np.random.default_rng(seed)
    amplitude = np.full(s.B.shape[1], float(input_std))
    force, clean, from_process, v = _record(
        rng, amplitude, samples, process_noise_std, measurement_noise_std, excitation, warm_up
    )
    data = IOData(
        u=force,
        y=clean + from_process + v,
        dt=s.dt,
        input_names=s.input_names,
        output_names=s.output_names,
        source=f"modal(seed={seed})",
    )
    return ModalData(
        data=data,
        force=force,
        noise_free_output=clean,
        process_noise_output=from_process,
        measurement_noise=v,
        seed=seed,
        process_noise_std=process_noise_std,
        measurement_noise_std=measurement_noise_std,
        excitation=excitation,
        driven=None,
    )


def generate_per_shaker(
    seed: int = 0,
    samples: int = SAMPLES,
    process_noise_std: float = PROCESS_NOISE_STD,
    measurement_noise_std: float = MEASUREMENT_NOISE_STD,
    input_std: float = 1.0,
    idle_level: float = IDLE_LEVEL,
    excitation: str = "white",
    warm_up: int = 0,
) -> tuple[ModalData, ...]:
    """The test-lab setup: one record per shaker, the other shaker idle.

    Record ``j`` drives shaker ``j`` at ``input_std``; the idle shaker applies and records
    a residual force of ``idle_level * input_std`` of the same kind (white or multisine,
    independent of the drive).  The records are independent experiments: one generator
    seeded with ``seed`` makes them in turn, each drawing as :func:`generate` does.

    Parameters
    ----------
    seed, samples, process_noise_std, measurement_noise_std, input_std, excitation, warm_up
        As for :func:`generate`.
    idle_level : float
        Residual force of the idle shaker relative to the drive, ``>= 0``.  Zero leaves
        the idle input out of the record (its ``data`` then has the driven input only).

    Returns
    -------
    tuple of ModalData
        One record per shaker, in the order of ``SHAKER_POSITIONS``.

    Examples
    --------
    >>> recs = generate_per_shaker(seed=0, samples=1024)
    >>> [r.driven for r in recs], recs[0].data.u.shape
    ([0, 1], (1024, 2))
    >>> ratio = recs[0].u.std(axis=0)
    >>> bool(0.005 < ratio[1] / ratio[0] < 0.02)
    True
    >>> generate_per_shaker(samples=1024, idle_level=0.0)[1].data.input_names
    ('f2',)
    """
    _check(seed, samples, process_noise_std, measurement_noise_std, input_std, excitation, warm_up)
    if not np.isfinite(idle_level) or idle_level < 0:
        raise InputError(
            f"idle_level {idle_level!r} must be finite and >= 0 (0 leaves the idle input out)"
        )
    s = actual_system()
    r = s.B.shape[1]
    rng = np.random.default_rng(seed)
    out = []
    for j in range(r):
        amplitude = np.full(r, float(idle_level) * input_std)
        amplitude[j] = input_std
        force, clean, from_process, v = _record(
            rng, amplitude, samples, process_noise_std, measurement_noise_std, excitation, warm_up
        )
        keep = [j] if idle_level == 0 else list(range(r))
        data = IOData(
            u=force[:, keep],
            y=clean + from_process + v,
            dt=s.dt,
            input_names=tuple(s.input_names[c] for c in keep),
            output_names=s.output_names,
            source=f"modal.per_shaker(seed={seed}, shaker={j + 1})",
        )
        out.append(
            ModalData(
                data=data,
                force=force,
                noise_free_output=clean,
                process_noise_output=from_process,
                measurement_noise=v,
                seed=seed,
                process_noise_std=process_noise_std,
                measurement_noise_std=measurement_noise_std,
                excitation=excitation,
                driven=j,
            )
        )
    return tuple(out)
