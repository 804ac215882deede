"""Order selection (identify/orders.py): the stabilisation diagram and its suggested order."""

from __future__ import annotations

import json

import numpy as np
import pytest

from intervalsysid.data import write_csv
from intervalsysid.errors import InputError
from intervalsysid.examples import minimast, modal
from intervalsysid.identify.era import era, era_orders
from intervalsysid.identify.orders import parse_orders, stabilization_diagram

MINIMAST_HZ = (0.80, 4.36, 6.16)  # the benchmark's three modes (docs/minimast.md)


@pytest.fixture(scope="module")
def minimast_diagram():
    return stabilization_diagram(minimast.generate(seed=0).data)


def test_minimast_has_its_three_modes_as_stable_columns_and_order_6(minimast_diagram):
    dg = minimast_diagram
    assert dg.orders == tuple(range(2, 31, 2))
    assert [round(c["frequency_hz"], 2) for c in dg.columns] == list(MINIMAST_HZ)
    assert dg.suggested_order == 6
    assert "order 6 is the smallest" in dg.reason and "3 stable column(s)" in dg.reason
    # Each column is stable over most of the range; the noise poles above never line up.
    assert all(len(c["stable_in"]) >= 12 for c in dg.columns)
    assert dg.frequency_unit == "Hz"


def test_noise_free_record_gives_the_same_columns_and_order():
    data = minimast.generate(seed=0, process_noise_std=0.0, measurement_noise_std=0.0).data
    dg = stabilization_diagram(data, range(2, 13, 2))
    assert dg.suggested_order == 6
    assert [round(c["frequency_hz"], 2) for c in dg.columns] == list(MINIMAST_HZ)
    # Above the true order the extra poles are rounding, never mistaken for a column.
    assert len(dg.columns) == 3


def test_statuses_follow_the_definitions(minimast_diagram):
    dg = minimast_diagram
    tol = dg.tolerances
    for prev, ps in zip(dg.poles, dg.poles[1:], strict=False):
        for p in ps:
            if p["status"] == "stable":
                near = min(prev, key=lambda o: abs(o["frequency_hz"] - p["frequency_hz"]))
                assert abs(near["frequency_hz"] - p["frequency_hz"]) <= (
                    tol["freq_tol"] * p["frequency_hz"]
                )
                assert abs(near["damping_ratio"] - p["damping_ratio"]) <= (
                    tol["damping_tol"] * p["damping_ratio"]
                )
            if p["radius"] >= 1:
                assert p["status"] == "unstable"
    assert all(p["status"] == "new" for p in dg.poles[0])  # no order below the first


def test_several_channels_use_the_mode_shapes():
    rec = modal.generate(seed=0, samples=4096)
    dg = stabilization_diagram(rec.data, range(2, 21, 2))
    assert [round(c["frequency_hz"], 1) for c in dg.columns] == [
        round(f, 1) for f in modal.MODE_FREQUENCIES_HZ
    ]
    assert dg.suggested_order == 10
    macs = [p["mac"] for ps in dg.poles[1:] for p in ps if p["status"] == "stable"]
    assert macs and min(macs) >= dg.tolerances["mac_tol"]


def test_orders_share_one_svd_and_equal_separate_realisations():
    Y = minimast.generate(seed=1).data
    from intervalsysid.identify.okid import okid

    fit = okid(Y.u, Y.y, 24)
    markov = fit.markov(121)
    many = era_orders(markov, [4, 6, 8], 60, 60)
    for res, m in zip(many, (4, 6, 8), strict=True):
        one = era(markov, m, 60, 60)
        np.testing.assert_allclose(
            np.sort_complex(np.linalg.eigvals(res.A)),
            np.sort_complex(np.linalg.eigvals(one.A)),
            rtol=1e-10,
        )
        assert res.order == m


@pytest.mark.parametrize(
    "text, expected",
    [("2:8", [2, 4, 6, 8]), ("3:6", [3, 4, 5, 6]), ("2:12:5", [2, 7, 12]), ("8,4,6", [4, 6, 8])],
)
def test_parse_orders(text, expected):
    assert parse_orders(text) == expected


@pytest.mark.parametrize("text", ["x", "2:", "0:4", "4:2", "1:2:3:4"])
def test_parse_orders_refuses_nonsense(text):
    with pytest.raises(InputError, match="--orders"):
        parse_orders(text)


def test_orders_above_what_the_record_supports_are_refused():
    data = minimast.generate(seed=0, samples=300).data
    with pytest.raises(InputError, match="too few"):
        stabilization_diagram(data, [2, 400])


def test_without_a_stable_column_the_hankel_gap_decides():
    # A short record: nothing lines up over the orders, and the suggestion says so.
    dg = stabilization_diagram(minimast.generate(seed=0, samples=300).data, [2, 40])
    assert dg.columns == [] and dg.suggested_order in (2, 40)
    assert "no stable column" in dg.reason and "largest drop" in dg.reason


def test_orders_command_and_run_with_auto_order(run_cli, tmp_path):
    data = tmp_path / "mm.csv"
    write_csv(data, minimast.generate(seed=2).data)
    r = run_cli("orders", data, "--dt", "0.02", "--orders", "2:16", "--out", tmp_path / "o")
    assert r.code == 0, r.err
    rec = json.loads((tmp_path / "o" / "orders.json").read_text())
    from intervalsysid.schemas import validate

    validate("orders", rec)
    validate("manifest", json.loads((tmp_path / "o" / ".intervalsysid").read_text()))
    with pytest.raises(InputError, match="'suggested_order' is a required property"):
        validate("orders", {k: v for k, v in rec.items() if k != "suggested_order"})
    assert rec["schema"] == "intervalsysid.orders/1" and rec["suggested_order"] == 6
    assert set(rec["poles"]) == {str(m) for m in range(2, 17, 2)}
    assert (tmp_path / "o" / "stabilization.svg").stat().st_size > 0
    assert "Suggested order: 6" in r.out
    r = run_cli("identify", data, "--dt", "0.02", "--order", "auto", "--out", tmp_path / "i")
    assert r.code == 0, r.err
    rec = json.loads((tmp_path / "i" / "result.json").read_text())
    assert rec["nominal"]["order"] == 6 and rec["order_selection"]["suggested_order"] == 6
    assert "poles" not in rec["order_selection"]
    # The settings file holds the order chosen: it repeats the run without a new diagram.
    assert "order = 6" in (tmp_path / "i" / "settings.toml").read_text()


def test_a_bad_order_is_one_line(run_cli, tmp_path):
    data = tmp_path / "mm.csv"
    write_csv(data, minimast.generate(seed=2, samples=400).data)
    r = run_cli("identify", data, "--dt", "0.02", "--order", "six", "--out", tmp_path / "i")
    assert r.code == 2 and r.err.startswith("error: ") and "'auto'" in r.err
    assert len(r.err.strip().splitlines()) == 1 and not (tmp_path / "i").exists()


def test_order_auto_in_a_settings_file(run_cli, tmp_path):
    data = tmp_path / "mm.csv"
    write_csv(data, minimast.generate(seed=2).data)
    cfg = tmp_path / "s.toml"
    cfg.write_text('order = "auto"\ndt = 0.02\n')
    r = run_cli("identify", data, "--config", cfg, "--out", tmp_path / "i", "-q")
    assert r.code == 0, r.err
    rec = json.loads((tmp_path / "i" / "result.json").read_text())
    assert rec["nominal"]["order"] == 6 and "order_selection" in rec
