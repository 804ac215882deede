"""Quality gates of the nominal model (stages.py): cross-validated fit and fit warnings."""

from __future__ import annotations

import numpy as np
import pytest

from intervalsysid.data import load_data
from intervalsysid.examples import cd_player_arm_path, minimast
from intervalsysid.settings import IdentifySettings
from intervalsysid.stages import (
    FIT_WARNING_PERCENT,
    HOLDOUT_FRACTION,
    fit_warnings,
    identify,
)


def test_cross_validated_fit_of_a_noise_free_model_is_100(noise_free_minimast):
    res = identify(noise_free_minimast.data, IdentifySettings(6, num_degree=5))
    assert res.cross_validated_fit is not None
    np.testing.assert_allclose(res.cross_validated_fit, 100.0, atol=1e-6)
    assert not any("fit" in w for w in res.warnings)  # (OKID's rank warning is expected)


def test_no_fit_warning_on_the_benchmark(noisy_minimast):
    res = identify(noisy_minimast.data, IdentifySettings(6))
    assert np.all(res.cross_validated_fit > 90) and not any("fit" in w for w in res.warnings)


def test_fit_warnings_fire_on_the_cd_player_record():
    # DaISy CD-player arm, input 1 to output 3 at order 8: worse than the output's mean.
    data = load_data(
        cd_player_arm_path(), inputs="CD_player_arm_dat:1", outputs="CD_player_arm_dat:3", dt=1.0
    )
    res = identify(data, IdentifySettings(8))
    assert res.fit_percent[0] < 0
    (w,) = [w for w in res.warnings if "fits" in w]
    assert "worse than the output's own mean" in w and "intervalsysid orders" in w
    assert f"{FIT_WARNING_PERCENT:.0f} %" in w


def test_overfitting_and_long_channel_lists():
    names = [f"y{k}" for k in range(10)]
    fit = np.full(10, 90.0)
    cv = np.full(10, 60.0)  # 30 points below: the order may fit the noise
    (w,) = fit_warnings(names, fit, cv)
    assert "more than 20 points below" in w and "and 4 more" in w
    cv[0] = 10.0  # below the level: said as such, not as overfitting
    ws = fit_warnings(names, fit, cv)
    assert len(ws) == 2 and "y0 at 10.0 %" in ws[0] and "y0" not in ws[1]
    assert f"first {100 * HOLDOUT_FRACTION:.0f} %" in ws[0]


def test_a_record_too_short_for_the_held_out_part_says_so():
    data = minimast.generate(seed=0, samples=40).data
    res = identify(data, IdentifySettings(6))
    assert res.cross_validated_fit is None
    assert any(w.startswith("no cross-validated fit") for w in res.warnings)


@pytest.mark.parametrize("fit", [np.nan, -np.inf])
def test_undefined_fits_are_warned_about(fit):
    assert fit_warnings(["y"], np.array([fit]), None)
