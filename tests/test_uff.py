"""Universal File Format data-set 58 time records (uff.py), written here by pyuff."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import pyuff

from intervalsysid.data import load_data
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast
from intervalsysid.schemas import validate
from intervalsysid.uff import uff_channels


def _record(name, data, dt=0.01, func_type=1, node=1, x=None):
    data = np.asarray(data)
    return pyuff.prepare_58(
        binary=0,
        id1=name,
        id2=f"{name} (test)",
        func_type=func_type,
        rsp_node=node,
        rsp_dir=3,
        ref_node=1,
        ref_dir=3,
        data=data,
        x=np.arange(data.size) * dt if x is None else x,
        abscissa_spacing=1 if x is None else 0,
        abscissa_spec_data_type=17,
        ordinate_spec_data_type=12,
        orddenom_spec_data_type=13,
    )


def _write(path: Path, records) -> Path:
    pyuff.UFF(str(path)).write_sets(list(records), mode="add")
    return path


@pytest.fixture(scope="module")
def lab(tmp_path_factory) -> Path:
    """Four channels of one measurement (a force, three accelerations), an FRF, a shorter
    record and one sampled at another rate."""
    rng = np.random.default_rng(0)
    n = 300
    names = ["force", "acc1", "acc2", "acc3"]
    records = [_record(name, rng.standard_normal(n), node=k + 1) for k, name in enumerate(names)]
    records.append(_record("H11", rng.standard_normal(50) + 1j, func_type=4))
    records.append(_record("short", rng.standard_normal(n - 10)))
    records.append(_record("fast", rng.standard_normal(n), dt=0.005))
    records.append(_record("acc1", rng.standard_normal(n)))  # a repeated name
    return _write(tmp_path_factory.mktemp("uff") / "lab.uff", records)


def test_channels_by_name_and_number_with_dt_from_the_file(lab: Path) -> None:
    d = load_data(lab, inputs="force", outputs=["3", "acc3"])
    assert (d.samples, d.inputs, d.outputs, d.dt) == (300, 1, 2, 0.01)
    assert d.input_names == ("force",) and d.output_names == ("acc2", "acc3")
    raw = {c: pyuff.UFF(str(lab)).read_sets(k)["data"] for k, c in enumerate(["force", "acc1"])}
    np.testing.assert_array_equal(d.u[:, 0], raw["force"])
    listing = uff_channels(lab)
    assert [c.name for c in listing][:5] == ["force", "acc1", "acc2", "acc3", "H11"]
    assert listing[4].function_type == 4 and listing[6].dt == pytest.approx(0.005)
    # a name shared by two records is chosen by number, and named with it
    d = load_data(lab, inputs="1", outputs="2,8")
    assert d.output_names == ("acc1 (record 2)", "acc1 (record 8)")
    assert load_data(lab, inputs="force", outputs="acc2", dt=0.01).dt == 0.01


@pytest.mark.parametrize(
    ("inputs", "outputs", "dt", "message"),
    [
        ("force", "short", None, r"different lengths \(1 'force': 300, 6 'short': 290 samples\)"),
        ("force", "fast", None, "different sampling periods .*same rate, or resample"),
        ("force", "H11", None, "function type 4 .*not a time response"),
        ("force", "acc1", None, r"2 records .* named 'acc1' \(records 2, 8\).*--output 2"),
        ("force", "acc9", None, "no record named 'acc9' .*records: 1 'force', 2 'acc1'"),
        ("force", "12", None, "records 1 to 8"),
        ("force", "acc2", 0.02, "--dt 0.02 disagrees with the file's sampling period 0.01"),
    ],
)
def test_bad_choices_are_one_line_with_the_fix(lab, inputs, outputs, dt, message) -> None:
    with pytest.raises(InputError, match=message) as info:
        load_data(lab, inputs=inputs, outputs=outputs, dt=dt)
    assert "\n" not in str(info.value)


def test_files_that_are_not_time_records(tmp_path: Path) -> None:
    (tmp_path / "junk.unv").write_text("not a universal file\n")
    with pytest.raises(InputError, match="holds no data-set 58 records"):
        load_data(tmp_path / "junk.unv", inputs="1", outputs="2")
    t = np.array([0.0, 0.1, 0.3, 0.4])
    uneven = _write(tmp_path / "uneven.uff", [_record("a", np.ones(4), x=t), _record("b", t)])
    with pytest.raises(InputError, match="not sampled uniformly"):
        load_data(uneven, inputs="a", outputs="b")


def test_identify_on_a_uff_file(run_cli, tmp_path: Path) -> None:
    data = minimast.generate(seed=0).data
    path = _write(
        tmp_path / "minimast.unv",
        [_record("torque", data.u[:, 0], data.dt), _record("rate", data.y[:, 0], data.dt, node=2)],
    )
    out = tmp_path / "id"
    r = run_cli(
        "identify", path, "--input", "torque", "--output", "2", "--order", "6", "--out", out
    )
    assert r.code == 0, r.err
    rec = json.loads((out / "result.json").read_text())
    validate("result", rec)
    assert rec["data"] == {
        "samples": 2000,
        "dt": 0.02,
        "inputs": ["torque"],
        "outputs": ["rate"],
        "source": "minimast.unv",
    }
    assert rec["nominal"]["stable"] and rec["fit_percent"][0] > 90
    bad = run_cli("identify", path, "--output", "rate", "--order", "6", "--out", tmp_path / "x")
    assert bad.code == 2 and bad.err.startswith("error: no record named 'u'")
    assert len(bad.err.strip().splitlines()) == 1
