"""Modal intervals of the calibrated family: their level, their place in a run's outputs."""

import io
import json

import numpy as np
import pytest

from intervalsysid.families.calibrated_modes import (
    box_modes,
    calibrated_modes,
    matched_poles,
    modal_intervals,
    mode_frequency_damping,
)

DT = 0.1
F_TRUE, ZETA_TRUE = 0.8, 0.02
NUM = [0.1, 0.05]


def _parameters(f, zeta):
    """Parameter vectors (Eq. 16 order) of one pair of poles with these modes (arrays)."""
    w = 2 * np.pi * np.asarray(f, dtype=float)
    zeta = np.asarray(zeta, dtype=float)
    z = np.exp((-zeta * w + 1j * w * np.sqrt(1 - zeta**2)) * DT)
    den = np.column_stack([-2 * z.real, np.abs(z) ** 2])
    return np.hstack([den, np.broadcast_to(NUM, (den.shape[0], 2))])


def _record(rng, sf, sz, size=1):
    return F_TRUE + sf * rng.standard_normal(size), ZETA_TRUE + sz * rng.standard_normal(size)


def test_leave_one_out_intervals_hold_their_level_when_the_bootstrap_is_exact():
    """Estimates spread about the truth as the redraws spread about an estimate: a 90 %
    pair of intervals must hold the true mode in 90 % of the records (400 records: 3
    standard errors = 4.5 points)."""
    rng = np.random.default_rng(0)
    sf, sz, level, reps = 2e-3, 1e-3, 0.9, 400
    inside = 0
    for _ in range(reps):
        f0, z0 = _record(rng, sf, sz)
        fb, zb = f0 + sf * rng.standard_normal(100), z0 + sz * rng.standard_normal(100)
        out = calibrated_modes(_parameters(fb, zb), _parameters(f0, z0)[0], 2, DT, level)
        md = out["discrete"]["modes"][0]
        (f_lo, f_hi), (z_lo, z_hi) = md["frequency_hz"], md["damping_ratio"]
        inside += f_lo <= F_TRUE <= f_hi and z_lo <= ZETA_TRUE <= z_hi
    assert out["method"] == "leave-one-out"
    assert abs(inside / reps - level) < 0.045, inside / reps


def test_double_bootstrap_sees_a_bootstrap_that_understates_the_spread():
    """Redraws that spread half as much as the estimates do: leave-one-out falls far short,
    the double bootstrap (whose second level understates the same way) widens the
    intervals back towards the level."""
    rng = np.random.default_rng(1)
    sf, sz, level, reps, shrink = 2e-3, 1e-3, 0.9, 80, 0.5
    hits = {"double bootstrap": 0, "leave-one-out": 0}
    for _ in range(reps):
        f0, z0 = _record(rng, sf, sz)
        fb, zb = _record_about(rng, f0, z0, shrink * sf, shrink * sz, 40)
        inner = [
            _parameters(*_record_about(rng, fc, zc, shrink * sf * shrink, shrink * sz * shrink, 10))
            for fc, zc in zip(fb[:15], zb[:15], strict=True)
        ]
        p0 = _parameters(f0, z0)[0]
        for method, kwargs in (
            ("double bootstrap", {"inner": inner, "inner_of": _parameters(fb[:15], zb[:15])}),
            ("leave-one-out", {}),
        ):
            out = calibrated_modes(_parameters(fb, zb), p0, 2, DT, level, **kwargs)
            assert out["method"] == method
            md = out["discrete"]["modes"][0]
            hits[method] += (
                md["frequency_hz"][0] <= F_TRUE <= md["frequency_hz"][1]
                and md["damping_ratio"][0] <= ZETA_TRUE <= md["damping_ratio"][1]
            )
    assert hits["leave-one-out"] / reps < 0.6
    assert hits["double bootstrap"] / reps > 0.8, hits


def _record_about(rng, f, z, sf, sz, n):
    return f + sf * rng.standard_normal(n), z + sz * rng.standard_normal(n)


def test_matched_poles_follow_the_reference_and_a_split_pair_is_counted():
    p0 = _parameters([F_TRUE], [ZETA_TRUE])[0]
    reference = np.roots(np.r_[1.0, p0[:2]])
    rows = matched_poles(_parameters([F_TRUE * 1.01], [ZETA_TRUE]), reference, 2)[0]
    assert np.all(np.abs(rows - reference) < 0.01)
    split = np.r_[-1.8, 0.8099, NUM]  # (z - 0.91)(z - 0.89): the pair became real poles
    draws = np.vstack([_parameters(F_TRUE + 1e-3 * np.arange(20), [ZETA_TRUE] * 20), split])
    out = calibrated_modes(draws, p0, 2, DT, 0.9)
    assert out["discrete"]["modes"][0]["split"] == 1


def test_fewer_than_ten_second_level_sets_fall_back_to_leave_one_out():
    rng = np.random.default_rng(2)
    f, z = _record_about(rng, F_TRUE, ZETA_TRUE, 1e-3, 1e-3, (50, 1))
    inner = [(np.array([F_TRUE]), np.array([ZETA_TRUE]), f[:5], z[:5])] * 9
    out = modal_intervals([F_TRUE], [ZETA_TRUE], f, z, 0.9, inner)
    assert out["method"] == "leave-one-out" and out["ratios"] == 50


def test_the_continuous_entries_are_the_bilinear_map_of_the_discrete_ones():
    z = np.exp((-0.1 + 2j) * DT)
    f_s, _ = mode_frequency_damping([z], DT, continuous=True)
    f_z, _ = mode_frequency_damping([z], DT)
    # The bilinear map warps a frequency f to tan(pi f T) / (pi T) (near-undamped pole).
    assert f_s[0] == pytest.approx(np.tan(np.pi * f_z[0] * DT) / (np.pi * DT), rel=1e-2)


def test_a_run_carries_intervals_that_hold_its_nominal_modes(minimast_run):
    modes = minimast_run.calibrated.modes
    assert modes["source"] == "redraws"
    assert modes["method"] == "double bootstrap" and modes["level"] == 0.95
    nominal = sorted(m.frequency_hz for m in minimast_run.nominal.modes)
    for domain in ("discrete", "continuous"):
        entries = modes[domain]["modes"]
        assert len(entries) == 3
        for md in entries:
            f_lo, f_hi = md["frequency_hz"]
            z_lo, z_hi = md["damping_ratio"]
            assert f_lo < md["nominal_frequency_hz"] < f_hi
            assert z_lo < md["nominal_damping_ratio"] < z_hi
            assert md["factor"] > 0 and md["split"] == 0
    discrete = [md["nominal_frequency_hz"] for md in modes["discrete"]["modes"]]
    assert discrete == pytest.approx(nominal, rel=1e-9)


def test_box_ranges_hold_the_nominal_modes_and_are_wider(minimast_run):
    from intervalsysid.interval import family_root_clusters

    fam = minimast_run.families["discrete_calibrated"]
    box = box_modes(
        family_root_clusters(fam), minimast_run.nominal.parameters(), 6, minimast_run.data.dt
    )
    redraws = minimast_run.calibrated.modes["discrete"]["modes"]
    for b, r in zip(box, redraws, strict=True):
        assert b["source"] == "box"
        assert b["frequency_hz"][0] < b["nominal_frequency_hz"] < b["frequency_hz"][1]
        width = b["frequency_hz"][1] - b["frequency_hz"][0]
        assert width > r["frequency_hz"][1] - r["frequency_hz"][0]


def test_result_json_writes_them_beside_structure3_and_reads_them_back(minimast_run):
    from dataclasses import replace

    from intervalsysid.record import quantify_record

    rec = json.loads(json.dumps(quantify_record(minimast_run, "run")))
    keys = list(rec)
    assert keys.index("calibrated_modes") == keys.index("structure3") + 1
    assert rec["calibrated_modes"] == json.loads(json.dumps(minimast_run.calibrated.modes))
    without = replace(minimast_run, calibrated=None)  # --bootstrap 0
    assert quantify_record(without, "run")["calibrated_modes"] is None


def test_terminal_and_report_show_them(minimast_run):
    from rich.console import Console

    from intervalsysid.cli import _Say
    from intervalsysid.record import quantify_record
    from intervalsysid.report import render_report

    say = _Say(quiet=False)
    # An 80-column terminal (or a log): every interval whole, nothing cut to an ellipsis.
    say.console = Console(file=io.StringIO(), width=80, highlight=False)
    say._calibrated_modes(minimast_run, "Hz")
    text = say.console.file.getvalue()
    assert "Modal intervals of the calibrated family (95 %, double bootstrap" in text
    assert "…" not in text and max(len(line) for line in text.splitlines()) <= 80
    for md in minimast_run.calibrated.modes["discrete"]["modes"]:
        lo, hi = md["frequency_hz"]
        assert f"[{lo:.5g}, {hi:.5g}]" in text
        lo, hi = md["damping_ratio"]
        assert f"[{100 * lo:.4g}, {100 * hi:.4g}]" in text
    html = render_report(quantify_record(minimast_run, "run"))
    assert "Calibrated family: modal intervals (95 %, from the redraws' poles)" in html
    assert "factor k" in html
