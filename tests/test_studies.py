"""The study scripts run (a two-seed smoke run; the full studies are in docs/)."""

import importlib.util
import sys
from pathlib import Path

STUDIES = Path(__file__).resolve().parents[1] / "studies"


def _load(name):
    spec = importlib.util.spec_from_file_location(f"studies_{name}", STUDIES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[f"studies_{name}"] = module  # dataclasses look their module up here
    spec.loader.exec_module(module)
    return module


def test_coverage_study_runs_and_counts(capsys):
    cov = _load("coverage")
    results = cov.main(["--seeds", "2", "--jobs", "1", "--weightings", "sk"])
    (summary,) = results.values()
    assert summary["runs"] == 2 and summary["failed"] == 0
    for name in cov.FAMILIES:
        assert 0.0 <= summary[name]["inside"] <= 1.0
        assert summary[name]["ratio"] > 0
    assert "discrete_structure2" in capsys.readouterr().out


def test_coverage_study_calibration_curve_is_published(tmp_path, capsys):
    """One bootstrap per run sizes the calibrated families at every stated level; the
    published study carries the curve."""
    cov = _load("coverage")
    pub = _load("publish_coverage")
    saved = tmp_path / "curve.json"
    args = ["--seeds", "1", "--jobs", "1", "--weightings", "sk", "--no-responses"]
    args += ["--bootstrap", "20", "--calibration-draws", "10", "--inner", "5"]
    results = cov.main([*args, "--levels", "0.8", "0.95", "0.99", "--save", str(saved)])
    (summary,) = results.values()
    for name in cov.CALIBRATED:
        curve = summary[name]["curve"]
        assert curve["levels"] == [0.8, 0.95, 0.99] and curve["runs"] == 1
        # The run's own level (0.95) is the study's membership test.
        assert curve["coverage"][1] == summary[name]["inside"]
        assert curve["coverage"] == sorted(curve["coverage"])
        assert curve["median_factor"] == sorted(curve["median_factor"])
    assert "calibration curve" in capsys.readouterr().out
    published = pub.collect([saved])
    assert published["calibration_curve"]["rule"] == "double"
    (curves,) = published["calibration_curve"]["configurations"].values()
    assert set(curves) == set(cov.CALIBRATED)
    assert "stated 99 %" in pub.curve_markdown(published)


def test_residual_leverage_study_runs_and_compares_the_redraws(capsys):
    study = _load("residual_leverage")
    s = study.main(["--seeds", "2", "--jobs", "1"])
    assert s["records"] == 2
    for name in study.VARIANTS:
        z = s[name]["rms_z_per_axis"]
        assert len(z) == 12 and all(v > 0 for v in z)
    # The fit leaves less of the noise's power in the first mode's bin than elsewhere, and
    # the correction finds a kept share below one there.
    assert s["kept_estimated_leverage"]["0.8"] < 0.9
    assert "oracle" in capsys.readouterr().out
