"""Shared fixtures: benchmark records and a way to run the command line in-process."""

from __future__ import annotations

import os
from dataclasses import dataclass

import matplotlib
import pytest
from hypothesis import HealthCheck, settings

matplotlib.use("Agg")

# Under pytest-xdist every test runner process is one of several on the machine already:
# runs inside it use one process (the results do not depend on it; the tests of the pools
# pass jobs explicitly), instead of pools that contend with the other runners.
if "PYTEST_XDIST_WORKER" in os.environ:
    os.environ.setdefault("INTERVALSYSID_JOBS", "1")
    # And one BLAS thread in each, as the command line runs (cli.main): two runners with two
    # BLAS threads each on two cores contend (the suite took 311 s instead of 253 s in CI,
    # where nothing sets OPENBLAS_NUM_THREADS).  Process pools started by a test inherit it.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)

# Deterministic property tests by default (the same examples on every run); a longer,
# exploring fuzz run: ``python -m pytest tests/test_fuzz.py --fuzz-examples 20000``.
settings.register_profile(
    "default", derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "explore", derandomize=False, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.load_profile("default")


def pytest_addoption(parser):
    parser.addoption(
        "--fuzz-examples",
        type=int,
        default=None,
        help="examples per fuzz test (default 150; more explores with random seeds)",
    )


def pytest_configure(config):
    n = config.getoption("--fuzz-examples")
    if n is not None:
        os.environ["INTERVALSYSID_FUZZ_EXAMPLES"] = str(n)
        settings.load_profile("explore")


def pytest_collection_modifyitems(config, items):
    # Longest first: with --dist loadfile a file goes whole to one runner, in the order of
    # first appearance, and the README's examples (the longest file by far, a third of the
    # suite's wall time) collected late would finish alone while the other runner idles.
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)  # stable


from intervalsysid.cli import main  # noqa: E402
from intervalsysid.examples import minimast  # noqa: E402


@dataclass
class CliRun:
    code: int
    out: str
    err: str


@pytest.fixture
def run_cli(capsys):
    """Run ``intervalsysid ARGS`` in-process; returns exit code, stdout, stderr."""

    def _run(*args: str) -> CliRun:
        code = main([str(a) for a in args])
        captured = capsys.readouterr()
        return CliRun(code, captured.out, captured.err)

    return _run


@pytest.fixture(scope="session")
def noise_free_minimast():
    return minimast.generate(seed=0, process_noise_std=0.0, measurement_noise_std=0.0)


@pytest.fixture(scope="session")
def noisy_minimast():
    return minimast.generate(seed=0)


@pytest.fixture(scope="session")
def minimast_run(noisy_minimast):
    """The demo's pipeline on seed 0 (order 6, numerator degree 5, bound 5e-8), analysed."""
    from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify

    return quantify(
        noisy_minimast.data, IdentifySettings(6, num_degree=5), UncertaintySettings(bound=5e-8)
    )


FAST_RUN_SETTINGS = 'order = 6\nnum_degree = 5\nbootstrap = 20\ncalibration = "loo"\n'
"""Settings of a quick `run` of a Mini-Mast record (a small leave-one-out bootstrap)."""


def _write_minimast_csv(path, seed, samples=1500):
    import numpy as np

    rec = minimast.generate(seed=seed, samples=samples)
    t = np.arange(samples) * rec.data.dt
    np.savetxt(
        path,
        np.column_stack([t, rec.data.u[:, 0], rec.data.y[:, 0]]),
        delimiter=",",
        header="t,u,y",
        comments="",
    )
    return path


@pytest.fixture(scope="session")
def minimast_csv():
    """``minimast_csv(path, seed, samples=1500)`` writes a Mini-Mast record as a CSV file."""
    return _write_minimast_csv


@pytest.fixture(scope="session")
def fast_run_settings():
    return FAST_RUN_SETTINGS
