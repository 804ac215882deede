"""The run's report and exports: opens in a real browser, loads back, recomputes."""

import itertools
import json
import os
import shutil
from pathlib import Path

import numpy as np
import pytest
from scipy import io as sio


@pytest.fixture(scope="module")
def demo_dir(tmp_path_factory):
    from intervalsysid.cli import main

    out = tmp_path_factory.mktemp("demo") / "run"
    assert main(["demo", "minimast", "--seed", "2", "--out", str(out), "-q"]) == 0
    return out


def test_figures_exist_in_both_formats(demo_dir):
    for stem in (
        "error",
        "noise",
        "envelope_discrete_structure1",
        "envelope_discrete_structure2",
        "clusters_discrete_structure2",
        "clusters_continuous_structure2",
        "calibration_curve",
    ):
        png = demo_dir / f"{stem}.png"
        svg = demo_dir / f"{stem}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert svg.read_text().lstrip().startswith("<?xml") and "<svg" in svg.read_text()


def test_png_figures_have_a_palette_and_the_report_embeds_the_files(demo_dir):
    import base64
    import re

    from PIL import Image

    from intervalsysid.report.figures import FIGURE_DPI, PNG_COLOURS

    text = (demo_dir / "report.html").read_text()
    inline = {base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([^"]+)"', text)}
    for png in sorted(demo_dir.glob("*.png")):
        with Image.open(png) as im:
            assert im.mode == "P" and len(im.getcolors()) <= PNG_COLOURS, png.name
            # The envelope figures are 8 x 6 inches: the PNG has the size of the figure.
            if png.name.startswith("envelope_"):
                assert im.size == (8 * FIGURE_DPI, 6 * FIGURE_DPI)
        assert png.read_bytes() in inline, f"{png.name} is not the image in the report"
    assert (demo_dir / "report.html").stat().st_size < 1_000_000


def test_log_axes_are_labelled_in_plain_text_superscripts(tmp_path):
    from matplotlib.figure import Figure

    from intervalsysid.report.figures import save_figure

    fig = Figure()
    ax = fig.subplots()
    ax.loglog([1e-3, 10.0], [1e-6, 1e2])
    save_figure(fig, tmp_path / "log")
    labels = [t.get_text() for t in ax.get_yticklabels() if t.get_text()]
    assert "10⁻⁴" in labels and not any("$" in x for x in labels), labels
    svg = (tmp_path / "log.svg").read_text()
    assert "10⁻⁴" in svg  # the SVG carries the label as text (svg.fonttype none)


def test_the_minor_log_grid_is_drawn_as_lines_where_the_ticks_were(tmp_path):
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    from intervalsysid.report.figures import save_figure

    fig = Figure()
    top, bottom = fig.subplots(2, 1, sharex=True)  # shared axes share their locators
    top.loglog([1e-3, 10.0], [1e-6, 1e2])
    bottom.semilogx([1e-3, 10.0], [0.0, 1.0])
    for ax in (top, bottom):
        ax.grid(True, which="both", alpha=0.3)
    views = [(ax.get_xlim(), ax.get_ylim()) for ax in (top, bottom)]
    lo, hi = views[0][0]
    expected_x = [v for v in top.xaxis.get_minor_locator()() if lo <= v <= hi]
    save_figure(fig, tmp_path / "grid")
    assert [(ax.get_xlim(), ax.get_ylim()) for ax in (top, bottom)] == views
    for ax, axes_with_grid in ((top, 2), (bottom, 1)):
        grids = [c for c in ax.collections if isinstance(c, LineCollection)]
        assert len(grids) == axes_with_grid  # x (and y on the log-log panel)
        xs = sorted(seg[0, 0] for seg in grids[0].get_segments())
        assert np.allclose(xs, expected_x) and len(xs) >= 20
        assert grids[0].get_alpha() == 0.3
        assert len(ax.xaxis.get_minorticklocs()) == 0  # no minor tick objects left to draw
    # The linear y axis keeps matplotlib's own (major) grid.
    assert bottom.yaxis.get_gridlines()[0].get_visible()


def test_report_is_self_contained(demo_dir):
    text = (demo_dir / "report.html").read_text()
    assert text.startswith("<!DOCTYPE html>")
    # nothing is fetched: every image is inline and there are no external links or scripts
    assert "http://" not in text and "https://" not in text and "<script" not in text
    assert (
        text.count('src="data:image/png;base64,') == 11
    )  # with the measured-against-simulated output and the calibration curve
    for heading in (
        "Nominal model",
        "Interval models",
        "Table 1",
        "Table 2",
        "Table 3",
        "Nonparametric bound",
        "Analysis of the families",
        "Families side by side",
        "Coverage study of the benchmark",
        "Calibration curve",
        "Settings used",
    ):
        assert heading in text
    assert "discrete_calibrated" in text and "double-bootstrap" in text


def test_report_shows_the_published_calibration_curve(demo_dir):
    """The curve's table and figure come from the published study, not recomputed."""
    from intervalsysid.examples.minimast import calibration_curve_study, coverage_study

    text = (demo_dir / "report.html").read_text()
    curves = calibration_curve_study()
    assert set(curves) == {"noise x1 (the default)", "noise x3"}
    for setting, conf in coverage_study()["configurations"].items():
        # The curve's 95 % is the published row: the same study.
        inside = conf["families"]["discrete_calibrated"]["inside"]
        assert curves[setting]["discrete_calibrated"]["coverage"][2] == inside
    for fams in curves.values():
        assert set(fams) == {"discrete_calibrated", "continuous_calibrated"}
        for c in fams.values():
            assert c["levels"] == [0.8, 0.9, 0.95, 0.99] and c["runs"] == 100
            for cov, se in zip(c["coverage"], c["standard_error"], strict=True):
                assert f"{100 * cov:.0f} % &plusmn; {100 * se:.1f}" in text
    assert "rule double" in text and "97.6 %" in text  # the rank's promise at 0.99


def test_envelope_check_recomputed_from_result_json(demo_dir):
    rec = json.loads((demo_dir / "result.json").read_text())
    dG = rec["nonparametric"]["value"]
    ghat = rec["error_spectrum"]["g_hat"]
    for name, check in rec["envelope_check"].items():
        env = rec["analysis"][name]["envelope"]
        up = [np.inf if v is None else v for v in env["magnitude_upper"]]
        inside = [
            max(lo - dG, 0.0) <= abs(complex(*g)) <= u + dG
            for g, lo, u in zip(ghat, env["magnitude_lower"], up, strict=True)
            if g is not None
        ]
        assert check["points"] == len(inside)
        assert check["fraction"] == pytest.approx(np.mean(inside), abs=1e-12)
    # the paper's claim for structure 2 (Fig. 7): all frequencies; measured: most of them
    assert rec["envelope_check"]["discrete_structure2"]["fraction"] > 0.9


def test_mat_export_loads_back_with_the_same_numbers(demo_dir):
    mat = sio.loadmat(demo_dir / "model.mat", squeeze_me=True, struct_as_record=False)
    rec = json.loads((demo_dir / "result.json").read_text())
    nom = mat["nominal"]
    np.testing.assert_array_equal(np.atleast_2d(nom.A), np.array(rec["nominal"]["A"]))
    np.testing.assert_array_equal(nom.den, rec["nominal"]["den"])
    np.testing.assert_array_equal(nom.num, rec["nominal"]["num"])
    assert mat["dt"] == rec["data"]["dt"]
    for name, fam in rec["families"].items():
        m = mat[name]
        for part, key in (("num", "numerator"), ("den", "denominator")):
            np.testing.assert_array_equal(getattr(m, f"{part}_nominal"), fam[key]["nominal"])
            np.testing.assert_array_equal(
                np.atleast_2d(getattr(m, f"{part}_basis")), np.array(fam[key]["basis"])
            )
            np.testing.assert_array_equal(getattr(m, f"{part}_lower"), fam[key]["lower"])
            np.testing.assert_array_equal(getattr(m, f"{part}_upper"), fam[key]["upper"])
    assert mat["nonparametric"].value == rec["nonparametric"]["value"]


def test_calibrated_families_in_the_record(demo_dir):
    rec = json.loads((demo_dir / "result.json").read_text())
    assert {"discrete_calibrated", "continuous_calibrated"} <= set(rec["families"])
    cal = rec["calibration"]
    assert cal["bootstrap"]["draws"] == 100 and cal["bootstrap"]["failed"] == 0
    for name in ("discrete_calibrated", "continuous_calibrated"):
        c = cal[name]
        assert c["method"] == "double bootstrap" and c["level"] == 0.95
        assert c["double_coverage"] >= 0.95 and c["factor"] > 0
        fam = rec["families"][name]
        # symmetric about the nominal: the nominal model is a member
        assert all(
            lo == -hi
            for lo, hi in zip(fam["denominator"]["lower"], fam["denominator"]["upper"], strict=True)
        )
        assert name in rec["analysis"] and name in rec["benchmark"]["membership"]
    assert "discrete_calibrated" in rec["envelope_check"]
    assert rec["envelope_check"]["discrete_calibrated"]["median_width"] > 0


def test_python_control_exports():
    import control

    from intervalsysid.examples import minimast
    from intervalsysid.families.bound import fit_weight
    from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify
    from intervalsysid.report.export import (
        family_members_to_control,
        nominal_to_control,
        weight_to_control,
    )

    res = quantify(
        minimast.generate(seed=0).data,
        IdentifySettings(6, num_degree=5),
        UncertaintySettings(bound=5e-8),
        analyze=False,
    )
    ss = nominal_to_control(res)
    assert isinstance(ss, control.StateSpace) and ss.dt == 0.02
    members = family_members_to_control(res, "discrete_structure2", members="sample", n=5)
    assert len(members) == 5 and all(m.dt == 0.02 for m in members)
    w = weight_to_control(res.nonparametric)
    assert abs(control.frequency_response(w, [1.0]).magnitude.ravel()[0] - 5e-8) < 1e-20
    weight = fit_weight(res.spectrum, res.selection, order=2)
    wz, ws = weight_to_control(weight), weight_to_control(weight, continuous=True)
    f = 3.0
    fs = np.tan(np.pi * f * 0.02) / (np.pi * 0.02)
    mz = control.frequency_response(wz, [2 * np.pi * f]).magnitude.ravel()[0]
    ms = control.frequency_response(ws, [2 * np.pi * fs]).magnitude.ravel()[0]
    assert mz == pytest.approx(ms, rel=1e-9)


def _browser():
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    if not (chromium and driver):
        if os.environ.get("INTERVALSYSID_SKIP_BROWSER") == "1":
            pytest.skip("browser test opted out with INTERVALSYSID_SKIP_BROWSER=1")
        pytest.fail(
            "the browser test needs Debian's chromium and chromium-driver (.ci/run installs "
            "them); set INTERVALSYSID_SKIP_BROWSER=1 to opt out locally"
        )
    return chromium, driver


def test_report_renders_in_headless_chromium(demo_dir, tmp_path):
    chromium, driver_path = _browser()
    from selenium import webdriver
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = chromium
    for arg in (
        "--headless=new",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-dev-shm-usage",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1200,1600",
        f"--user-data-dir={tmp_path / 'profile'}",
    ):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service(driver_path), options=opts)
    try:
        driver.get(Path(demo_dir / "report.html").as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, i.alt])"
        )
        assert len(images) == 11
        assert all(done and width > 0 for done, width, _ in images), images
        tables = driver.execute_script("return document.querySelectorAll('table').length")
        assert tables >= 8
        rows = driver.execute_script(
            "return Array.from(document.querySelectorAll('table')).map(t => t.rows.length)"
        )
        assert all(r >= 2 for r in rows)
        text = driver.find_element("tag name", "body").text
        assert "Table 1" in text and "robustly stable" in text
        errors = [e for e in driver.get_log("browser") if e["level"] in ("SEVERE", "ERROR")]
        assert errors == []
        driver.save_screenshot(str(tmp_path / "report.png"))
        assert (tmp_path / "report.png").stat().st_size > 10_000
    finally:
        driver.quit()


# ---------------------------------------------------------------------------- self-explaining
# The figures and the report explain themselves: legends, units, definitions, words for
# unbounded ranges, cycles/sample for a record without a time base.
def _drawn(fig):
    """``fig`` drawn on an Agg canvas; returns its renderer (extents are then final)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _inside(inner, outer, slack=0.5):
    return (
        inner.x0 >= outer.x0 - slack
        and inner.x1 <= outer.x1 + slack
        and inner.y0 >= outer.y0 - slack
        and inner.y1 <= outer.y1 + slack
    )


@pytest.fixture(scope="module")
def calibrated_clusters(minimast_run):
    """The calibrated family's cluster figure of the seed-0 demo pipeline, drawn."""
    from intervalsysid.report.figures import cluster_figure

    fig = cluster_figure(minimast_run, "discrete_calibrated")
    return fig, _drawn(fig)


@pytest.fixture(scope="module")
def unbounded_clusters():
    """One cluster holding z = 0 and z = 1 (f from 0, unbounded; every damping), dt = 1."""
    from intervalsysid.interval import AffinePolynomial, plot_root_clusters, root_clusters

    poly = AffinePolynomial([1.0, -1.0, 0.0], [[0, 1, 0], [0, 0, 1]], [-40.0, -40.0], [40.0, 40.0])
    rc = root_clusters(poly, "z", dt=1.0)
    title = "discrete_calibrated: root clusters and poles of the realised models (Fig. 8)"
    fig = plot_root_clusters(rc, extra_roots=[0.5, 500.0], extra_label="marked", title=title)
    return rc, fig, _drawn(fig)


def test_cluster_figure_legend_names_every_marker(calibrated_clusters):
    fig, _ = calibrated_clusters
    (legend,) = fig.legends
    labels = [t.get_text() for t in legend.get_texts()]
    assert labels == [
        "root cluster (outer approximation)",
        "root loci of exposed box edges",
        "box-centre member's roots",
        "nominal model's poles",
        "poles of the realised models p^γ",
        "unit circle |z| = 1 (stability boundary)",
    ]
    # a calibrated family is not built from the realised models: the figure says so
    note = legend.get_title().get_text().replace("\n", " ")
    assert "lie outside every cluster" in note and "not built from the realised models" in note


def test_cluster_figure_axis_labels_carry_units(calibrated_clusters, unbounded_clusters):
    from intervalsysid.interval import AffinePolynomial, plot_root_clusters, root_clusters

    fig, _ = calibrated_clusters
    assert {(ax.get_xlabel(), ax.get_ylabel()) for ax in fig.axes} == {("Re z", "Im z")}
    assert all(" Hz" in ax.get_title() for ax in fig.axes)
    s_rc = root_clusters(AffinePolynomial([1.0, 1.0, 4.5], [[0, 1, 0]], [-0.1], [0.1]), "s")
    for unit, freq in (("s", "Hz"), ("sample", "cycles/sample")):
        s_fig = plot_root_clusters(s_rc, show_loci=False, time_unit=unit)
        ax = s_fig.axes[0]
        assert (ax.get_xlabel(), ax.get_ylabel()) == (f"Re s (rad/{unit})", f"Im s (rad/{unit})")
        assert f" {freq}" in ax.get_title()
        labels = [t.get_text() for t in s_fig.legends[0].get_texts()]
        assert "imaginary axis Re s = 0 (stability boundary)" in labels
    # dt = 1 (no time base): frequencies per sample without being told
    _, z_fig, _ = unbounded_clusters
    assert "cycles/sample" in z_fig.axes[0].get_title()


def test_cluster_figure_title_legend_and_panels_fit(calibrated_clusters, unbounded_clusters):
    for fig, renderer in (calibrated_clusters, unbounded_clusters[1:]):
        box = fig.bbox
        texts = [fig._suptitle, fig.legends[0]] + [ax.title for ax in fig.axes]
        for text in texts:
            assert _inside(text.get_window_extent(renderer), box), text
    # the single-cluster figure is wide enough for a legend of two columns or more
    _, fig, _ = unbounded_clusters
    assert fig.get_figwidth() >= 7.0 and fig.legends[0]._ncols >= 2


def test_cluster_figure_tick_labels_do_not_overlap(calibrated_clusters, unbounded_clusters):
    for fig, renderer in (calibrated_clusters, unbounded_clusters[1:]):
        for ax in fig.axes:
            for axis, lo, hi in ((ax.xaxis, "x0", "x1"), (ax.yaxis, "y0", "y1")):
                boxes = sorted(
                    (t.get_window_extent(renderer) for t in axis.get_ticklabels() if t.get_text()),
                    key=lambda b: getattr(b, lo),
                )
                assert len(boxes) >= 2
                for a, b in itertools.pairwise(boxes):
                    assert getattr(a, hi) <= getattr(b, lo), (ax.get_title(), axis)


def test_cluster_panels_go_by_increasing_frequency(calibrated_clusters, demo_dir):
    import re

    fig, _ = calibrated_clusters
    titles = [ax.get_title() for ax in fig.axes]
    assert [t.split(":")[0] for t in titles] == [f"cluster {k}" for k in range(1, 4)]
    lows = [float(re.search(r"f ([0-9.]+) to", t).group(1)) for t in titles]
    assert lows == sorted(lows) and lows[0] < 1.0 < 6.0 < lows[-1]
    # the report's cluster tables are in the same order
    text = (demo_dir / "report.html").read_text()
    table = text.split("discrete_structure2 cluster</th>")[1].split("</table>")[0]
    rows = [float(x) for x in re.findall(r'<td class="l">\d+</td><td>([0-9.]+) &ndash;', table)]
    assert len(rows) == 3 and rows == sorted(rows)


def test_unbounded_cluster_is_in_words_in_the_figure(unbounded_clusters):
    rc, fig, _ = unbounded_clusters
    (c,) = rc.clusters
    assert c.frequency_hz == (0.0, np.inf) and c.damping_ratio == (-1.0, 1.0)
    title = fig.axes[0].get_title()
    assert "unbounded" in title and "inf" not in title and "-1-1" not in title
    assert "z = 1 (on the stability boundary)" in title and "z = 0" in title
    # the view spans |z| up to about 40: the panel says why the unit circle is not seen
    notes = [t.get_text() for t in fig.axes[0].texts]
    assert any("unit circle" in n for n in notes)
    # one of the two marked roots (500) is outside the cluster, and the legend counts it
    assert fig.legends[0].get_title().get_text().startswith("1 of 2 marked (*) lie outside")


def test_report_defines_what_a_reader_must_interpret(demo_dir):
    text = (demo_dir / "report.html").read_text()
    plain = " ".join(text.replace("&#x27;", "'").split())
    for term in ("Stability margin.", "Envelope.", "Root cluster.", "Nonparametric bound."):
        assert f'<p class="def"><b>{term}</b>' in text, term
    assert (
        "the largest factor by which the parameter box can be scaled about the nominal "
        "model with the verdict still holding" in plain
    )
    assert "“not robustly stable (margin 0.875)”" in plain
    # each definition comes before the figures and tables it explains
    assert text.index("<b>Envelope.</b>") < text.index('alt="discrete_structure1: envelopes')
    assert text.index("<b>Root cluster.</b>") < text.index("discrete_structure1 cluster</th>")


def test_unbounded_ranges_and_margins_read_as_words():
    from intervalsysid.report import render_report

    cluster = {
        "polygon": [[-2.0, -1.0], [2.0, -1.0], [2.0, 1.0], [-2.0, 1.0]],
        "frequency_hz": [0.0, None],
        "damping_ratio": [-1.0, 1.0],
    }
    record = {
        "command": "run",
        "data": {"samples": 10, "dt": 0.1, "inputs": ["u"], "outputs": ["y"], "source": "x"},
        "analysis": {
            "discrete_calibrated": {
                "stability": {"robustly_stable": False, "method": "zero-exclusion", "margin": 0.5},
                "root_clusters": [cluster],
                "envelope": {"unbounded_frequency_hz": [1.0]},
            },
            "continuous_structure2": {
                "stability": {"robustly_stable": True, "method": "kharitonov", "margin": None},
                "root_clusters": [{**cluster, "frequency_hz": [0.0, 3.0]}],
                "envelope": {"unbounded_frequency_hz": []},
            },
        },
    }
    text = render_report(record)
    table = text.split("discrete_calibrated cluster</th>")[1].split("</table>")[0]
    assert "0 &ndash; unbounded" in table and "holds z = 0" in table and "holds z = 1" in table
    assert "&ndash; &ndash;" not in text and "inf" not in table.lower()
    assert "holds s = 0" in text.split("continuous_structure2 cluster</th>")[1]
    # a margin of JSON null (no destabilising scaling) is a word, not a dash
    side = text.split("Families side by side")[1]
    assert "<td>unbounded</td>" in side and "continuous_structure2" in side


@pytest.fixture(scope="module")
def robot_arm_run():
    """The robot arm (DaISy 96-009, no sampling period: dt = 1), no bootstrap, analysed."""
    from intervalsysid.data import load_data
    from intervalsysid.examples import robot_arm_path
    from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify
    from intervalsysid.record import quantify_record

    data = load_data(robot_arm_path(), inputs="robot_arm_dat:1", outputs="robot_arm_dat:2", dt=1)
    res = quantify(data, IdentifySettings(6), UncertaintySettings(bootstrap=0))
    return res, quantify_record(res, "run")


def test_a_dt_1_run_is_in_cycles_per_sample(robot_arm_run):
    from intervalsysid.report import cluster_figure, error_figure, render_report

    res, record = robot_arm_run
    text = render_report(record)
    assert "cycles/sample" in text and "(Hz)" not in text
    assert "frequency (cycles/sample)" in text and "range (cycles/sample)" in text
    assert " Hz)" not in text  # nor the uncovered frequencies of the nonparametric bound
    assert error_figure(res).axes[0].get_xlabel() == "frequency (cycles/sample)"
    fig = cluster_figure(res, "continuous_structure2")
    assert fig.axes[0].get_xlabel() == "Re s (rad/sample)"
    assert all("cycles/sample" in ax.get_title() for ax in fig.axes)


def test_settings_agree_with_how_the_ranges_were_chosen(demo_dir):
    import re

    rec = json.loads((demo_dir / "result.json").read_text())
    assert rec["selected"]["method"] == "auto" and rec["settings_used"]["auto_ranges"] is False
    text = (demo_dir / "report.html").read_text()
    assert "(auto ranges;" in text
    row = re.search(r'<td class="l">auto_ranges</td><td class="l">([^<]*)</td>', text).group(1)
    assert row.startswith("yes") and "default" in row


def test_families_side_by_side_lists_every_family(demo_dir):
    rec = json.loads((demo_dir / "result.json").read_text())
    assert any(n.startswith("continuous") for n in rec["analysis"])
    text = (demo_dir / "report.html").read_text()
    side = text.split("<h2>Families side by side</h2>")[1].split("</table>")[0]
    for name in rec["analysis"]:
        assert f'<td class="l">{name}</td>' in side, name


def test_the_report_shows_the_measured_against_the_simulated_output(demo_dir):
    # The fit figure: both curves, the fit and the cross-validated fit in its title.
    text = (demo_dir / "report.html").read_text()
    assert "Measured output and the nominal model&#x27;s simulated output" in text or (
        "Measured output and the nominal model's simulated output" in text
    )
    assert "cross-validated fit (identified on the first 70 %" in text
    assert (demo_dir / "fit.png").exists() and (demo_dir / "fit.svg").exists()
