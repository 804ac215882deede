"""Several inputs and outputs: OKID/ERA against three peers on two DaISy records; prints figures.

Run: ``python benchmarks/bench_mimo.py`` (about ten minutes on 2 cores; ``--quick`` skips
the SRIM run on the 2 x 28 set, which alone takes minutes; ``--sets fs-2x4,cd-2x2`` picks
sets; ``--no-orders`` skips the other model orders; ``--blas-threads 0`` leaves the BLAS
thread count at the library's default instead of one, the command line's setting: on a
busy 2-core machine two contending OpenBLAS threads made every method 5 to 30 times slower).

Channel sets (``src/intervalsysid/examples/data``, DaISy, BSD-3 in ``LICENSE-SLICOT``):

- ``fs-2x1``, ``fs-2x4``, ``fs-2x28``: the flexible structure (DaISy 96-013, 8523 samples at
  1024 Hz), shaker forces 1-2 in, accelerometer column 3, columns 3-6 or all 28 out;
  stated order 20;
- ``cd-2x2``: the CD-player arm (DaISy 96-007, 2048 samples, dt = 1), stated order 8.

Each model is identified on the first 70 % of the record and cross-validated on the last
30 %: per output channel, ``fit = 100 (1 - |y - yhat| / |y - mean y|)`` with ``yhat`` the
model's response to the validation input from an initial state estimated by least squares
on the validation part (each channel weighted by the inverse of its RMS, as the fit is), and
also from zero initial state (the ``fit0`` column).  ``time`` is the wall time of the
identification alone (min of 3 runs when one run takes under 2 s).

Methods:

- ``ours``: ``identify_nominal(data, m)`` with its defaults (observer order
  ``default_observer_order``, Hankel 10 m x 10 m blocks, output-error ``B``, ``D`` for several
  channels);
- ``ours-era``: the same with ``input_matrices="era"`` (ERA's ``B``, ``D``);
- ``srim-h300`` / ``srim-h<k>``: mdof's SRIM (``mdof.realize.srim``; ``horizon`` 300 is its
  default ``min(300, N)``, and one larger horizon where it is cheap: not for 2 x 28, where
  the default already takes minutes);
- ``n4sid-i20`` / ``n4sid-i<k>``: nfoursid's N4SID (PO-MOESP) with ``num_block_rows`` 20
  and one larger value;
- ``ct-era``: python-control's ``eigensys_realization`` (``control.era``) on our OKID system
  Markov parameters (same observer order, ``D`` estimated, same Hankel shape as ours; its
  time includes the OKID fit).

The ``target`` line per set: our mean fit minus the best peer's (SRIM, N4SID, control ERA;
target: within 2 points, i.e. >= -2) and our time against SRIM's default-horizon time.
"""

from __future__ import annotations

import argparse
import datetime
import math
import os
import platform
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

TRAIN_FRACTION = 0.7


def _machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return (
        f"{platform.platform()}, {os.cpu_count()} CPU(s), {cpu}, Python {platform.python_version()}"
    )


def _versions() -> str:
    from importlib.metadata import PackageNotFoundError, version

    out = []
    for name in ("intervalsysid", "numpy", "scipy", "mdof", "nfoursid", "control", "pandas"):
        try:
            out.append(f"{name} {version(name)}")
        except PackageNotFoundError:
            out.append(f"{name} (not installed)")
    return ", ".join(out)


def _source() -> str:
    """The git commit and a digest of the identification sources as run (the working tree
    may differ from the commit)."""
    import hashlib
    import subprocess
    from pathlib import Path

    import intervalsysid.identify as pkg

    root = Path(pkg.__file__).parent
    digest = hashlib.sha256()
    for f in sorted([*root.glob("*.py"), root.parent / "simulate.py"]):
        digest.update(f.read_bytes())
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        head = "unknown"
    return f"git {head}, sha256 of identify/*.py + simulate.py {digest.hexdigest()[:12]}"


@dataclass
class ChannelSet:
    name: str
    u: np.ndarray
    y: np.ndarray
    dt: float
    order: int
    other_orders: tuple[int, ...]


def load_sets() -> dict[str, ChannelSet]:
    import scipy.io as sio

    from intervalsysid.examples import cd_player_arm_path, flexible_structure_path

    fs = sio.loadmat(flexible_structure_path())["flexible_structure_dat"]
    cd = sio.loadmat(cd_player_arm_path())["CD_player_arm_dat"]
    u_fs = fs[:, 0:2]
    return {
        "fs-2x1": ChannelSet("fs-2x1", u_fs, fs[:, 2:3], 1 / 1024, 20, (10, 30)),
        "fs-2x4": ChannelSet("fs-2x4", u_fs, fs[:, 2:6], 1 / 1024, 20, (10, 30)),
        "fs-2x28": ChannelSet("fs-2x28", u_fs, fs[:, 2:30], 1 / 1024, 20, (10, 30)),
        "cd-2x2": ChannelSet("cd-2x2", cd[:, 0:2], cd[:, 2:4], 1.0, 8, (6, 12)),
    }


def validation_fit(
    model: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], u: np.ndarray, y: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Fit per channel on ``(u, y)``: initial state by weighted least squares, and zero."""
    from intervalsysid.simulate import free_response, simulate

    A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in model)
    spread = np.linalg.norm(y - y.mean(axis=0), axis=0)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        yhat0 = simulate(A, B, C, D, u)
        if not np.all(np.isfinite(yhat0)):
            bad = np.full(y.shape[1], -np.inf)
            return bad, bad
        fit0 = 100.0 * (1.0 - np.linalg.norm(y - yhat0, axis=0) / spread)
        F = free_response(A, C, y.shape[0])  # (N, q, n)
        w = 1.0 / np.sqrt(np.mean(y**2, axis=0))
        lhs = (F * w[None, :, None]).reshape(-1, A.shape[0])
        rhs = ((y - yhat0) * w).reshape(-1)
        if np.all(np.isfinite(lhs)):
            x0 = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
            yhat = yhat0 + F @ x0
            fit = 100.0 * (1.0 - np.linalg.norm(y - yhat, axis=0) / spread)
        else:  # unstable model: its free response overflows
            fit = np.full(y.shape[1], -np.inf)
    return fit, fit0


def _timed(fn: Callable[[], Any]) -> tuple[Any, float]:
    t0 = time.perf_counter()
    out = fn()
    best = time.perf_counter() - t0
    if best < 2.0:
        for _ in range(2):
            t0 = time.perf_counter()
            out = fn()
            best = min(best, time.perf_counter() - t0)
    return out, best


def srim_model(
    u: np.ndarray, y: np.ndarray, order: int, horizon: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """mdof's SRIM (``mdof.realize.srim``) of ``(N, r)`` inputs and ``(N, q)`` outputs:
    ``(A, B, C, D)``, its warnings silenced."""
    import mdof.realize

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return mdof.realize.srim(u.T, y.T, order=order, horizon=horizon)


def n4sid_model(
    u: np.ndarray, y: np.ndarray, order: int, rows: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """nfoursid's N4SID (PO-MOESP) with ``num_block_rows=rows``: ``(A, B, C, D)``."""
    import pandas as pd
    from nfoursid.nfoursid import NFourSID

    ycols = [f"y{i}" for i in range(y.shape[1])]
    ucols = [f"u{j}" for j in range(u.shape[1])]
    df = pd.DataFrame(np.hstack([u, y]), columns=ucols + ycols)
    n4 = NFourSID(df, output_columns=ycols, input_columns=ucols, num_block_rows=rows)
    n4.subspace_identification()
    ss, _ = n4.system_identification(rank=order)
    return ss.a, ss.b, ss.c, ss.d


def methods(cs: ChannelSet, order: int, quick: bool) -> list[tuple[str, Callable[..., Any]]]:
    """(label, callable(u, y) -> (A, B, C, D)) for the set; expensive ones left out."""
    import control

    from intervalsysid.data import IOData
    from intervalsysid.identify.era import default_hankel_shape
    from intervalsysid.identify.nominal import identify_nominal
    from intervalsysid.identify.okid import default_observer_order, okid

    dt, q = cs.dt, cs.y.shape[1]

    def ours(how: str) -> Callable[..., Any]:
        def run(u: np.ndarray, y: np.ndarray) -> Any:
            m = identify_nominal(IOData(u, y, dt), order, input_matrices=how)
            return m.A, m.B, m.C, m.D

        return run

    def srim(horizon: int) -> Callable[..., Any]:
        def run(u: np.ndarray, y: np.ndarray) -> Any:
            return srim_model(u, y, order, horizon)

        return run

    def n4sid(rows: int) -> Callable[..., Any]:
        def run(u: np.ndarray, y: np.ndarray) -> Any:
            return n4sid_model(u, y, order, rows)

        return run

    def ct_era(u: np.ndarray, y: np.ndarray) -> Any:
        # Our OKID with our default observer order and D estimated (what ``ours`` keeps on
        # these records), then python-control's ERA on the same Hankel shape (D = Y_0).
        p = default_observer_order(order, y.shape[1], u.shape[0], u.shape[1])
        rows, cols = default_hankel_shape(order, y.shape[1], u.shape[1], p)
        fit = okid(u, y, p, feedthrough=True)
        Y = fit.markov(rows + cols + 1)  # (L + 1, q, r)
        sysd, _ = control.era(np.transpose(Y, (1, 2, 0)), order, m=rows, n=cols, dt=True)
        return sysd.A, sysd.B, sysd.C, sysd.D

    n_id = int(TRAIN_FRACTION * cs.u.shape[0])
    out: list[tuple[str, Callable[..., Any]]] = [
        ("ours", ours("auto")),
        ("ours-era", ours("era")),
    ]
    default_h = min(300, n_id)
    if not (q >= 28 and (quick or order != cs.order)):
        out.append((f"srim-h{default_h}", srim(default_h)))
    if q * 600 <= 2400:  # a larger horizon only where the SVD of (q h)^2 stays cheap
        big_h = 600 if n_id > 3000 else 500
        out.append((f"srim-h{big_h}", srim(big_h)))
    rows_n4 = [20, 40]
    for i in rows_n4:
        if i * q >= order:
            out.append((f"n4sid-i{i}", n4sid(i)))
    out.append(("ct-era", ct_era))
    return out


PEERS = ("srim", "n4sid", "ct-era")


def run_set(cs: ChannelSet, order: int, quick: bool) -> list[dict[str, Any]]:
    N = cs.u.shape[0]
    n_id = int(TRAIN_FRACTION * N)
    u_id, y_id = cs.u[:n_id], cs.y[:n_id]
    u_v, y_v = cs.u[n_id:], cs.y[n_id:]
    from intervalsysid.data import IOData
    from intervalsysid.identify.nominal import identify_nominal

    info = identify_nominal(IOData(u_id, y_id, cs.dt), order)
    print(
        f"  {cs.name} m={order} ours' settings: {n_id} samples, observer order "
        f"{info.observer_order}, ARX radius {info.okid.arx_radius:.3f}, Hankel "
        f"{info.hankel_rows} x {info.hankel_cols} blocks, D "
        f"{'estimated' if info.feedthrough['estimated'] else 'zero'}, B and D by "
        f"{info.input_matrices}",
        flush=True,
    )
    rows = []
    for label, fn in methods(cs, order, quick):
        try:
            model, seconds = _timed(lambda fn=fn: fn(u_id, y_id))
        except Exception as exc:  # a peer failing is a result, not a crash of the benchmark
            rows.append({"set": cs.name, "order": order, "method": label, "error": repr(exc)})
            print(f"  {cs.name} m={order} {label}: FAILED {exc!r}", flush=True)
            continue
        fit, fit0 = validation_fit(model, u_v, y_v)
        poles = np.linalg.eigvals(np.atleast_2d(model[0]))
        rows.append(
            {
                "set": cs.name,
                "order": order,
                "method": label,
                "mean": float(np.mean(fit)),
                "min": float(np.min(fit)),
                "mean0": float(np.mean(fit0)),
                "radius": float(np.max(np.abs(poles))),
                "seconds": seconds,
            }
        )
        print(
            f"  {cs.name} m={order} {label}: mean fit {rows[-1]['mean']:.1f} % ({seconds:.3f} s)",
            flush=True,
        )
    return rows


def _f(x: float) -> str:
    if math.isnan(x):
        return f"{'nan':>7}"
    if x < -9999:  # a diverging (or nearly) simulation: the figure itself means nothing
        return f"{'<-9999':>7}"
    return f"{x:7.1f}"


def print_table(rows: list[dict[str, Any]]) -> None:
    print(
        f"{'set':<8} {'m':>3} {'method':<11} {'mean fit':>8} {'min fit':>8} {'fit0':>7} "
        f"{'max |pole|':>10} {'time s':>8}"
    )
    for r in rows:
        if "error" in r:
            print(f"{r['set']:<8} {r['order']:>3} {r['method']:<11} failed: {r['error']}")
            continue
        print(
            f"{r['set']:<8} {r['order']:>3} {r['method']:<11} {_f(r['mean']):>8} "
            f"{_f(r['min']):>8} {_f(r['mean0'])} {r['radius']:>10.5f} {r['seconds']:>8.3f}"
        )


def print_targets(rows: list[dict[str, Any]]) -> None:
    ok = [r for r in rows if "error" not in r]
    for name in dict.fromkeys(r["set"] for r in ok):
        mine = [r for r in ok if r["set"] == name]
        order = mine[0]["order"]
        ours = next(r for r in mine if r["method"] == "ours")
        peers = [r for r in mine if r["method"].startswith(PEERS)]
        best = max(peers, key=lambda r: r["mean"]) if peers else None
        srim = next((r for r in mine if r["method"] == "srim-h300"), None)
        if srim is None:
            srim = next((r for r in mine if r["method"].startswith("srim-h")), None)
        parts = [f"target {name} m={order}:"]
        if best is not None:
            diff = ours["mean"] - best["mean"]
            unstable = " (an unstable model)" if best["radius"] >= 1 else ""
            parts.append(
                f"ours {ours['mean']:.1f} - best peer {best['method']}{unstable} "
                f"{best['mean']:.1f} = {diff:+.1f} points "
                f"({'met' if diff >= -2 else 'MISSED'}: within 2);"
            )
        if srim is not None:
            ratio = srim["seconds"] / ours["seconds"]
            verdict = f"{ratio:.1f}x faster" if ratio >= 1 else f"{1 / ratio:.1f}x slower"
            parts.append(
                f"time ours {ours['seconds']:.3f} s vs {srim['method']} {srim['seconds']:.3f} s "
                f"({verdict})"
            )
        else:
            parts.append(f"time ours {ours['seconds']:.3f} s (SRIM not run)")
        print(" ".join(parts))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="skip SRIM on the 2 x 28 set")
    parser.add_argument(
        "--sets", default="fs-2x1,fs-2x4,fs-2x28,cd-2x2", help="comma-separated channel sets"
    )
    parser.add_argument("--no-orders", action="store_true", help="only the stated order")
    parser.add_argument(
        "--blas-threads", type=int, default=1, help="BLAS threads (0: the library default)"
    )
    args = parser.parse_args()
    # numpy and scipy each bring an OpenBLAS: load every library first, so that the limit
    # reaches them all (threadpoolctl limits only the libraries loaded when it is entered).
    import control  # noqa: F401
    import mdof.realize  # noqa: F401
    import nfoursid.nfoursid  # noqa: F401
    import scipy.linalg
    import scipy.signal  # noqa: F401
    from threadpoolctl import threadpool_info, threadpool_limits

    import intervalsysid.identify.nominal  # noqa: F401

    if args.blas_threads > 0:
        with threadpool_limits(args.blas_threads):
            run(args, parser, threadpool_info())  # the limited pools
    else:
        run(args, parser, threadpool_info())


def run(args: argparse.Namespace, parser: argparse.ArgumentParser, pools: list) -> None:
    print(f"machine: {_machine()}")
    print(f"date: {datetime.date.today().isoformat()}; {_versions()}")
    print(f"source: {_source()}; load average at start {os.getloadavg()[0]:.2f}")
    blas = ", ".join(
        f"{p['internal_api']} {p['version']} ({p['prefix']}) {p['num_threads']} thread(s)"
        for p in pools
    )
    print(f"BLAS: {blas} (all methods alike)")
    print(
        f"identification on the first {100 * TRAIN_FRACTION:.0f} % of each record, "
        f"cross-validation on the last {100 * (1 - TRAIN_FRACTION):.0f} %; 'mean fit'/'min fit' "
        "over output channels with the initial state estimated by least squares on the "
        "validation part, 'fit0' the mean fit from zero initial state"
    )
    sets = load_sets()
    chosen = [s.strip() for s in args.sets.split(",") if s.strip()]
    unknown = [s for s in chosen if s not in sets]
    if unknown:
        parser.error(f"unknown set(s) {unknown}: choose from {', '.join(sets)}")
    stated: list[dict[str, Any]] = []
    others: list[dict[str, Any]] = []
    for name in chosen:
        cs = sets[name]
        stated += run_set(cs, cs.order, args.quick)
        if not args.no_orders:
            for m in cs.other_orders:
                others += run_set(cs, m, args.quick)
    print()
    print(f"load average at end {os.getloadavg()[0]:.2f} (1 min)")
    print("stated orders (flexible structure 20, CD-player arm 8):")
    print_table(stated)
    print_targets(stated)
    if others:
        print()
        print("other orders (SRIM skipped on 2 x 28):")
        print_table(others)
        for m_rows in _group_by_order(others):
            print_targets(m_rows)


def _group_by_order(rows: list[dict[str, Any]]) -> list[list[dict[str, Any]]]:
    keys = list(dict.fromkeys((r["set"], r["order"]) for r in rows))
    return [[r for r in rows if (r["set"], r["order"]) == k] for k in keys]


if __name__ == "__main__":
    main()
