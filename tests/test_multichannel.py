"""The method end to end for several inputs and outputs (multichannel.py, run on q x r data)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from intervalsysid.data import IOData, write_csv
from intervalsysid.examples import modal
from intervalsysid.families.matrix import matrix_parameter_membership as membership
from intervalsysid.multichannel import MultichannelResult, quantify_multichannel
from intervalsysid.pipeline import quantify
from intervalsysid.schemas import validate
from intervalsysid.settings import IdentifySettings, UncertaintySettings


@pytest.fixture(scope="module")
def record() -> IOData:
    return modal.generate(seed=1, samples=2048).data


@pytest.fixture(scope="module")
def result(record: IOData) -> MultichannelResult:
    return quantify_multichannel(
        record,
        IdentifySettings(10),
        UncertaintySettings(bootstrap=20, calibration="loo", jobs=1),
        analyze=False,
    )


def test_quantify_hands_several_channels_to_the_matrix_path(record: IOData) -> None:
    res = quantify(record, IdentifySettings(10), UncertaintySettings(bootstrap=0), analyze=False)
    assert isinstance(res, MultichannelResult)
    assert res.spectrum.shape == (6, 2)
    assert "1 of" not in repr(res) and len(repr(res)) < 200


def test_every_realised_model_fits_every_channel_at_its_point(result: MultichannelResult) -> None:
    pts = result.realizations
    assert pts.n_points > 5
    assert np.all(pts.fit_error < 1e-8)
    nom = result.nominal
    m = nom.order
    q, r = result.spectrum.shape
    for k, i in enumerate(pts.indices):
        p = nom.parameters() + pts.delta_p[k]
        z = result.spectrum.z[i]
        den = np.concatenate([[1.0], p[:m]])
        num = p[m:].reshape(q, r, -1)
        G = np.array([[np.polyval(num[a, b], z) for b in range(r)] for a in range(q)])
        G = G / np.polyval(den, z)
        target = result.spectrum.g_hat[i]
        assert np.abs(G - target).max() <= 1e-8 * np.abs(target).max()


def test_families_hold_the_realised_models_and_the_nominal(result: MultichannelResult) -> None:
    nom = result.nominal
    p0 = nom.parameters()
    for name in ("discrete_structure1", "discrete_structure2"):
        fam = result.families[name]
        for dp in result.realizations.delta_p:
            assert membership(fam, p0 + dp) == (True, True), name
    cal = result.families["discrete_calibrated"]
    assert membership(cal, p0) == (True, True)
    assert result.calibration["discrete_calibrated"]["loo_coverage"] >= 0.9
    # Per-channel axes: every numerator basis element lives in one channel.
    basis = cal.numerator.basis.reshape(cal.numerator.n_params, 12, -1)
    assert np.all(np.count_nonzero(np.abs(basis).sum(axis=2), axis=1) == 1)


def test_double_bootstrap_sizes_the_calibrated_families(record: IOData) -> None:
    # The second level as for one channel: the factor is the quantile of how far p0 lies
    # in the redrawn records' own boxes, and the family still holds the nominal model.
    res = quantify_multichannel(
        record,
        IdentifySettings(10),
        UncertaintySettings(bootstrap=20, calibration_draws=10, inner_bootstrap=3, jobs=1),
        analyze=False,
    )
    assert not any("double" in w for w in res.warnings)
    p0 = res.nominal.parameters()
    for name in ("discrete_calibrated", "continuous_calibrated"):
        cal = res.calibration[name]
        assert cal["method"] == "double bootstrap" and "double-bootstrap ratios" in cal["rule"]
        assert 0.9 <= cal["double_coverage"] <= 1.0 and cal["factor"] > 0
    assert membership(res.families["discrete_calibrated"], p0) == (True, True)
    assert res.bootstrap.inner is not None and len(res.bootstrap.inner) == 10


def test_families_read_back_from_their_files(result: MultichannelResult) -> None:
    # More coordinates than a polynomial has coefficients (132 here): the box still reads.
    from intervalsysid.interval.mimo import MIMOFamily

    fam = result.families["discrete_structure1"]
    assert fam.numerator.n_params > 101
    again = MIMOFamily.from_dict(json.loads(json.dumps(fam.to_dict())))
    assert again.to_dict() == fam.to_dict()


def test_bound_is_one_value_per_channel(result: MultichannelResult) -> None:
    assert result.bound.shape == (6, 2)
    assert np.all(result.bound > 0)
    for fam in result.families.values():
        assert np.array_equal(fam.bound_matrix, result.bound)


def test_noise_free_recovery_of_poles_and_numerators() -> None:
    rec = modal.generate(seed=0, samples=2048, process_noise_std=0, measurement_noise_std=0)
    res = quantify_multichannel(
        rec.data, IdentifySettings(10), UncertaintySettings(bootstrap=0), analyze=False
    )
    actual = modal.actual_system()
    assert np.allclose(np.sort_complex(res.nominal.poles), np.sort_complex(actual.poles), atol=1e-7)
    assert np.allclose(res.nominal.den, actual.den, atol=1e-7)
    assert np.allclose(res.nominal.num, actual.num, atol=1e-6 * np.abs(actual.num).max())


def test_run_writes_a_multichannel_folder(tmp_path: Path, record: IOData) -> None:
    from click.testing import CliRunner

    from intervalsysid.cli import cli

    data = tmp_path / "modal.csv"
    write_csv(data, record)
    args = [
        "run",
        str(data),
        "--input",
        "f1,f2",
        "--output",
        "a1,a2,a3",
        "--order",
        "10",
        "--bootstrap",
        "20",
        "--calibration",
        "loo",
        "--jobs",
        "1",
        "--quiet",
    ]
    outs = []
    for k in range(2):
        out = tmp_path / f"out{k}"
        # The second run is compared by its record only: no figures (they change no number).
        quick = ["--figures", "none"] if k else []
        res = CliRunner().invoke(cli, [*args, *quick, "--out", str(out)])
        assert res.exit_code == 0, res.output
        outs.append(out)
    names = sorted(p.name for p in outs[0].iterdir())
    assert {"result.json", "settings.toml", "model.mat", "families"} <= set(names)
    rec = json.loads((outs[0] / "result.json").read_text())
    validate("result", rec)
    for family_file in (outs[0] / "families").iterdir():
        validate("family", json.loads(family_file.read_text()))
    validate("channel_summary", json.loads((outs[0] / "channel_summary.json").read_text()))
    validate("manifest", json.loads((outs[0] / ".intervalsysid").read_text()))
    assert rec["channels"]["outputs"] == ["a1", "a2", "a3"]
    assert len(rec["bound"]["value"]) == 3
    assert "discrete_calibrated" in rec["families"]
    cal = rec["calibration"]
    assert (
        cal["bootstrap"]["draws"] == 20 and cal["discrete_calibrated"]["method"] == "leave-one-out"
    )
    assert (
        cal["continuous_calibrated"]["factor"] > 0
        and cal["discrete_calibrated"]["double_coverage"] is None
    )
    # Deterministic: the same run gives the same record (apart from its provenance).
    again = json.loads((outs[1] / "result.json").read_text())
    rec.pop("provenance"), again.pop("provenance")
    assert rec == again
    from intervalsysid.interval import load_family

    fam = load_family(outs[0] / "families" / "discrete_structure2.json")
    assert fam.shape == (3, 2)


def test_records_per_shaker(tmp_path: Path, run_cli) -> None:
    # The classical test-lab setup: one record per shaker, the DFT least squares over them.
    first, second = modal.generate_per_shaker(seed=2, samples=2048)
    write_csv(tmp_path / "s1.csv", first.data)
    write_csv(tmp_path / "s2.csv", second.data)
    write_csv(tmp_path / "short.csv", modal.generate(seed=3, samples=1024).data)
    base = ["run", tmp_path / "s1.csv", "--input", "f1,f2", "--output", "a1,a2,a3"]
    opts = ["--order", "10", "--bootstrap", "0", "--quiet"]
    res = run_cli(*base, "--record", tmp_path / "s2.csv", *opts, "--out", tmp_path / "o")
    assert res.code == 0, res.err
    rec = json.loads((tmp_path / "o" / "result.json").read_text())
    assert rec["error_spectrum"]["estimator"] == "dft" and rec["error_spectrum"]["records"] == 2
    assert rec["settings_used"]["records"] == [str((tmp_path / "s2.csv").resolve())]
    # Records of different lengths: one line, exit 2, nothing written.
    bad = run_cli(*base, "--record", tmp_path / "short.csv", *opts, "--out", tmp_path / "b")
    assert bad.code == 2
    assert bad.err.startswith("error: ") and len(bad.err.strip().splitlines()) == 1
    assert "common length" in bad.err
    assert not (tmp_path / "b").exists()
