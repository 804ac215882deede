"""The identified Mini-Mast families through the interval analysis (issue 4's checks)."""

import json

import numpy as np
import pytest

from intervalsysid.schemas import validate


@pytest.fixture(scope="module")
def run(minimast_run):
    return minimast_run


def _response(p, z):
    return np.polyval(p[6:], z) / np.polyval(np.r_[1.0, p[:6]], z)


@pytest.mark.parametrize("name", ["discrete_structure1", "discrete_structure2"])
def test_every_realised_model_lies_inside_the_envelope(run, name):
    env = run.analysis[name].envelope
    z = np.exp(2j * np.pi * env.frequency_hz * 0.02)
    p0 = run.nominal.parameters()
    lo, up = env.magnitude_lower, env.magnitude_upper
    for dp in run.realizations.delta_p:
        mag = np.abs(_response(p0 + dp, z))
        assert np.all(mag >= lo * (1 - 1e-9)) and np.all(mag <= up * (1 + 1e-9))


def test_ghat_at_every_chosen_point_lies_inside_the_structure2_envelope(run):
    env = run.analysis["discrete_structure2"].envelope
    np.testing.assert_array_equal(env.frequency_hz, run.spectrum.frequency_hz)
    idx = run.realizations.indices
    ghat = np.abs(run.spectrum.g_hat[idx])
    assert np.all(ghat >= env.magnitude_lower[idx] * (1 - 1e-9))
    assert np.all(ghat <= env.magnitude_upper[idx] * (1 + 1e-9))
    # with the paper's |Delta G| = 5e-8 the widened envelope holds |ghat| almost everywhere
    g = np.abs(run.spectrum.g_hat)
    inside = (g <= env.magnitude_upper + 5e-8) & (g >= env.magnitude_lower - 5e-8)
    assert inside.mean() > 0.9


@pytest.mark.parametrize("name", ["discrete_structure2", "continuous_structure2"])
def test_root_clusters_hold_the_poles_of_every_realised_model(run, name):
    clusters = run.analysis[name].root_clusters
    p0 = run.nominal.parameters() if name.startswith("discrete") else run.p_s0
    if name.startswith("discrete"):
        rows = run.realizations.delta_p
    else:
        from intervalsysid.families.continuous import bilinear_deltas

        _, rows = bilinear_deltas(run.realizations.delta_p, run.nominal.parameters(), 6, 5, 0.02)
    poles = np.concatenate([np.roots(np.r_[1.0, (p0 + dp)[:6]]) for dp in rows])
    assert np.all(clusters.contains(poles, tol=1e-9))
    assert len([c for c in clusters.clusters if c.polygon.imag.max() > 0]) == 3


def test_structure1_box_holds_unstable_members_and_structure2_does_not(run):
    s1 = run.analysis["discrete_structure1"].stability
    s2 = run.analysis["discrete_structure2"].stability
    assert not s1.robustly_stable and s1.margin < 1
    member = s1.destabilizing_member
    assert member is not None and np.max(np.abs(np.roots(member.characteristic))) >= 1
    assert s2.robustly_stable and s2.margin > 1
    assert any("discrete_structure1 is not robustly stable" in w for w in run.warnings)


@pytest.fixture(scope="module")
def demo_result(tmp_path_factory):
    """The demo's result.json (default settings; no figures: these tests read the record)."""
    from intervalsysid.cli import main

    out = tmp_path_factory.mktemp("demo") / "d"
    assert main(["demo", "minimast", "--out", str(out), "-q", "--figures", "none"]) == 0
    return out / "result.json"


def test_result_json_carries_the_analysis(demo_result):
    rec = json.loads(demo_result.read_text())
    assert sorted(rec["analysis"]) == sorted(rec["families"])
    a = rec["analysis"]["discrete_structure2"]
    assert set(a) == {"envelope", "root_clusters", "stability"}
    assert len(a["envelope"]["frequency_hz"]) == len(rec["error_spectrum"]["frequency_hz"])
    assert a["stability"]["robustly_stable"] is True


def test_analyze_command(run_cli, demo_result, tmp_path):
    res = demo_result
    r = run_cli(
        "analyze",
        res,
        "--family",
        "discrete_structure2",
        "--freq-hz",
        "0.1:25:200",
        "--log",
        "--out",
        tmp_path / "a",
    )
    assert r.code == 0, r.err
    assert "robustly stable" in r.out
    rec = json.loads((tmp_path / "a" / "analysis.json").read_text())
    validate("analysis", rec)
    assert rec["family"] == "discrete_structure2"
    assert rec["figures"] == ["envelope", "root_clusters"]
    f = rec["envelope"]["frequency_hz"]
    assert len(f) == 200 and f[0] == pytest.approx(0.1) and f[-1] == pytest.approx(25.0)
    assert np.allclose(np.diff(np.log(f)), np.log(250) / 199)
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == [
        ".intervalsysid",
        "analysis.json",
        "envelope.png",
        "envelope.svg",
        "root_clusters.png",
        "root_clusters.svg",
    ]
    # a family file of its own, with a controller
    fam = json.loads(res.read_text())["families"]["discrete_structure2"]
    (tmp_path / "fam.json").write_text(json.dumps(fam))
    ctrl = {"domain": "z", "dt": 0.02, "numerator": [1e3], "denominator": [1.0]}
    (tmp_path / "c.json").write_text(json.dumps(ctrl))
    validate("family", fam)
    validate("controller", ctrl)
    r = run_cli(
        "analyze",
        tmp_path / "fam.json",
        "--controller",
        tmp_path / "c.json",
        "--out",
        tmp_path / "b",
        "-q",
    )
    assert r.code == 0, r.err
    rec = json.loads((tmp_path / "b" / "analysis.json").read_text())
    validate("analysis", rec)
    assert rec["controller"]["numerator"] == [1e3]
    assert isinstance(rec["stability"]["robustly_stable"], bool)


def test_a_family_that_is_not_robustly_stable_says_why_and_what_to_do():
    # The DaISy robot arm at order 6 (dt = 1): every family reaches the unit circle.
    from intervalsysid.data import load_data
    from intervalsysid.examples import robot_arm_path
    from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify

    data = load_data(robot_arm_path(), inputs="robot_arm_dat:1", outputs="robot_arm_dat:2", dt=1)
    res = quantify(data, IdentifySettings(6), UncertaintySettings(bootstrap=0))
    said = [w for w in res.warnings if "is not robustly stable" in w]
    assert len(said) == 4
    s2 = next(w for w in said if w.startswith("discrete_structure2"))
    assert "reaches the unit circle first" in s2 and "cycles/sample" in s2
    assert "moved there mostly by coordinate" in s2 and "narrow the ranges" in s2
    assert "its box would have to shrink to" in s2
    ex = res.analysis["discrete_structure2"].stability.explanation
    # The second mode (the third, 0.339, is outside the sweep's band and has no range).
    assert ex["mode"]["frequency_hz"] == pytest.approx(0.1267, abs=1e-3)
    s1 = next(w for w in said if w.startswith("discrete_structure1"))
    assert "structure 2 or the calibrated family" in s1
