"""The run's report and exports: opens in a real browser, loads back, recomputes."""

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
    ):
        png = demo_dir / f"{stem}.png"
        svg = demo_dir / f"{stem}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert svg.read_text().lstrip().startswith("<?xml") and "<svg" in svg.read_text()


def test_report_is_self_contained(demo_dir):
    text = (demo_dir / "report.html").read_text()
    assert text.startswith("<!DOCTYPE html>")
    # nothing is fetched: every image is inline and there are no external links or scripts
    assert "http://" not in text and "https://" not in text and "<script" not in text
    assert text.count('src="data:image/png;base64,') == 9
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
        "Settings used",
    ):
        assert heading in text
    assert "discrete_calibrated" in text and "double-bootstrap" in text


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
        assert len(images) == 9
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
