"""result.json: the documented layout, and the same bytes from the same run."""

import json

import numpy as np

from intervalsysid.record import complex_pair, jsonable


def test_jsonable_conventions():
    assert jsonable(np.array([1 + 2j, 3])) == [[1.0, 2.0], [3.0, 0.0]]
    assert jsonable({"x": np.float64(np.nan), "n": np.int64(3), "b": np.bool_(True)}) == {
        "x": None,
        "n": 3,
        "b": True,
    }
    assert jsonable(np.eye(2)) == [[1.0, 0.0], [0.0, 1.0]]
    assert complex_pair(None) is None


def test_demo_result_has_the_documented_fields(run_cli, tmp_path):
    # The record's fields (the figures are checked by the report's tests).
    assert run_cli("demo", "minimast", "--out", tmp_path / "a", "-q", "--figures", "none").code == 0
    rec = json.loads((tmp_path / "a" / "result.json").read_text())
    for key in (
        "schema",
        "command",
        "settings",
        "data",
        "nominal",
        "fit_percent",
        "warnings",
        "benchmark",
        "provenance",
    ):
        assert key in rec, key
    nom = rec["nominal"]
    for key in (
        "A",
        "B",
        "C",
        "D",
        "num",
        "den",
        "hankel_singular_values",
        "modes",
        "poles",
        "observer_order",
        "hankel_shape",
        "feedthrough",
        "parameters",
    ):
        assert key in nom, key
    assert nom["den"][0] == 1.0
    hsv = nom["hankel_singular_values"]
    assert hsv == sorted(hsv, reverse=True)
    # p0 in the paper's order (Eq. 7): d_{m-1}..d_0 then n_M..n_0
    assert nom["parameters"] == nom["den"][1:] + nom["num"]
    mode = nom["modes"][0]
    assert set(mode) >= {"pole", "frequency_hz", "damping_ratio", "emac", "msv", "mpc"}
    assert np.allclose(np.array(nom["A"]).shape, (6, 6))


def test_same_seed_same_bytes(run_cli, tmp_path):
    for name in ("a", "b"):
        # A small double bootstrap: the redraws' seeds are part of what must repeat.
        small = ("--bootstrap", "20", "--calibration-draws", "10", "--inner-bootstrap", "3")
        r = run_cli("demo", "minimast", "--seed", "4", *small, "--out", tmp_path / name, "-q")
        assert r.code == 0, r.err
    a = json.loads((tmp_path / "a" / "result.json").read_text())
    b = json.loads((tmp_path / "b" / "result.json").read_text())
    a.pop("provenance")
    b.pop("provenance")
    assert a == b
    assert (tmp_path / "a" / "result.json").read_bytes() == (
        tmp_path / "b" / "result.json"
    ).read_bytes()
    for name in (
        "data.csv",
        "report.html",
        "settings.toml",
        "model.mat",
        ".intervalsysid",
        "envelope_discrete_structure2.png",
        "clusters_discrete_structure2.svg",
    ):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_a_long_record_keeps_its_per_point_arrays_beside_the_record(monkeypatch):
    # A record above 40000 samples: spectra, envelopes and the realisations go to the
    # arrays file; the record names them (a million-sample record: 16 MB of JSON -> 2 MB).
    import intervalsysid.record as record
    from intervalsysid.examples.demo import example_run

    res = example_run()
    inline = record.quantify_record(res, "run")
    monkeypatch.setattr(record, "ARRAY_LIMIT", 10)
    arrays: dict = {}
    extra = {"provenance": record.provenance_record(None)}  # as write_run gives it
    rec = record.quantify_record(res, "run", extra=extra, arrays=arrays)
    real = rec["realizations"]
    assert real["stored_in"] == record.ARRAYS_FILE and "delta_p" not in real
    assert real["n_points"] == inline["realizations"]["n_points"]
    for name in real["arrays"]:
        key = name.removeprefix("realizations.")
        np.testing.assert_array_equal(
            arrays[name], np.asarray(getattr(res.realizations, {"index": "indices"}.get(key, key)))
        )
    np.testing.assert_allclose(arrays["realizations.delta_p"], inline["realizations"]["delta_p"])
    assert real["skipped"] == inline["realizations"]["skipped"]
    assert rec["error_spectrum"]["stored_in"] == record.ARRAYS_FILE
    from intervalsysid.schemas import validate

    rec["settings_used"] = {}  # what write_run adds to the record
    validate("result", json.loads(json.dumps(rec, allow_nan=False)))
