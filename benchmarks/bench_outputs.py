"""What each output of ``demo minimast`` costs: time per figure, report, record, model.mat.

Run: ``python benchmarks/bench_outputs.py [--jobs 1] [--repeat 3]`` (prints figures, no
asserts).  The demo is computed once (default settings: double bootstrap); then, in a
fresh temporary folder per repeat, every figure is drawn and saved alone (PNG and SVG,
timed apart), and ``report.html``, ``result.json`` and ``model.mat`` are written, each
timed; the sizes are printed beside.  The last line is ``write_run`` whole with the
figures spread over ``--jobs`` processes, as the command line writes the folder, and the
whole ``demo minimast`` end to end.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import platform
import tempfile
import time
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=None, help="figure processes (default: cores)")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many")
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    from intervalsysid.examples.demo import minimast_demo
    from intervalsysid.outputs import write_json
    from intervalsysid.record import quantify_record
    from intervalsysid.report import export_mat, write_report
    from intervalsysid.report.run import draw_figure, figure_jobs
    from intervalsysid.run_folder import RunSettings, write_run
    from intervalsysid.settings import IdentifySettings, UncertaintySettings

    print(f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}")
    t0 = time.perf_counter()
    demo = minimast_demo()
    t_compute = time.perf_counter() - t0
    res = demo.result
    bench = demo.figure_inputs
    names = figure_jobs(res, bench)
    best: dict[str, float] = {}
    sizes: dict[str, int] = {}
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as d:
            folder = Path(d)
            figs = {}
            for name in names:
                t = time.perf_counter()
                draw_figure(res, bench, folder, name)
                best[name] = min(best.get(name, 1e9), time.perf_counter() - t)
                figs[name] = folder / f"{name}.png"
                sizes[name] = figs[name].stat().st_size + (folder / f"{name}.svg").stat().st_size
            record = quantify_record(res, "demo minimast")
            for out, fn in (
                ("result.json", lambda p, rec=record: write_json(p, rec)),
                ("report.html", lambda p, rec=record, f=figs: write_report(p, rec, f, None)),
                ("model.mat", lambda p: export_mat(p, res)),
            ):
                t = time.perf_counter()
                fn(folder / out)
                best[out] = min(best.get(out, 1e9), time.perf_counter() - t)
                sizes[out] = (folder / out).stat().st_size
    print(f"demo computed in {t_compute:.2f} s (identification, bootstrap, analysis)")
    print(f"{'output':40s} {'time s':>8s} {'size kB':>9s}")
    for name in [*names, "result.json", "report.html", "model.mat"]:
        print(f"{name:40s} {best[name]:8.3f} {sizes[name] / 1e3:9.1f}")
    print(f"{'sum of the parts':40s} {sum(best.values()):8.3f}")
    with tempfile.TemporaryDirectory() as d:
        settings = RunSettings(IdentifySettings(6), UncertaintySettings(), benchmark=demo.settings)
        t = time.perf_counter()
        write_run(Path(d) / "run", res, settings, demo, jobs=args.jobs)
        print(
            f"{'write_run whole (jobs ' + str(args.jobs or os.cpu_count()) + ')':40s} "
            f"{time.perf_counter() - t:8.3f}"
        )
    from intervalsysid.cli import main as cli

    with tempfile.TemporaryDirectory() as d:
        t = time.perf_counter()
        cli(["demo", "minimast", "--out", str(Path(d) / "demo"), "-q"])
        print(f"{'demo minimast end to end':40s} {time.perf_counter() - t:8.3f}")


if __name__ == "__main__":
    main()
