"""The method as named stages: each stage alone gives what the composed quantify gives."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import intervalsysid as isd
from intervalsysid.analysis import analyze
from intervalsysid.families.bound import design_bound
from intervalsysid.families.build import build_families
from intervalsysid.families.calibrated import calibrate
from intervalsysid.identify.nominal import identify_nominal
from intervalsysid.pipeline import IdentifySettings, UncertaintySettings, quantify
from intervalsysid.realize.points import realize_points
from intervalsysid.selection import choose_frequencies
from intervalsysid.spectrum import error_spectrum


@pytest.fixture(scope="module")
def staged(noisy_minimast, minimast_run):
    """The stages called one by one on the demo's record, as a user would."""
    data = noisy_minimast.data
    unc = minimast_run.settings
    nominal = identify_nominal(data, 6, num_degree=5)
    spectrum = error_spectrum(data, nominal)
    selection = choose_frequencies(spectrum, unc.bound, modes=nominal.modes)
    points = realize_points(spectrum, selection, nominal)
    structures = build_families(points, nominal)
    calibrated = calibrate(data, nominal, structures, unc)
    bound = design_bound(spectrum, selection, value=unc.bound)
    families = {**structures.families, **calibrated.families}
    run = analyze(families, spectrum, bound)
    return {
        "nominal": nominal,
        "spectrum": spectrum,
        "selection": selection,
        "realizations": points,
        "structures": structures,
        "calibrated": calibrated,
        "bound": bound,
        "analysis": run,
    }


def test_each_stage_alone_gives_the_composed_numbers(staged, minimast_run):
    res = minimast_run
    np.testing.assert_array_equal(staged["nominal"].parameters(), res.nominal.parameters())
    np.testing.assert_array_equal(staged["spectrum"].g_e, res.spectrum.g_e)
    np.testing.assert_array_equal(staged["selection"].indices, res.selection.indices)
    np.testing.assert_array_equal(staged["realizations"].delta_p, res.realizations.delta_p)
    assert staged["realizations"].nominal_refit_error == res.nominal_refit_error
    for name, fam in {**staged["structures"].families, **staged["calibrated"].families}.items():
        assert fam.to_dict() == res.families[name].to_dict(), name
    for name, (num_sv, den_sv) in staged["structures"].singular_values.items():
        np.testing.assert_array_equal(den_sv, res.structures.singular_values[name][1])
        np.testing.assert_array_equal(num_sv, res.structures.singular_values[name][0])
    assert staged["bound"].to_dict() == res.nonparametric.to_dict()
    for name, an in staged["analysis"].analyses.items():
        assert an.to_dict() == res.analysis[name].to_dict(), name
    assert staged["analysis"].envelope_check == res.envelope_check


def test_warnings_are_the_stages_warnings_in_order(staged, minimast_run):
    stages = ["spectrum", "selection", "realizations", "calibrated", "bound", "analysis"]
    collected = [w for key in stages for w in staged[key].warnings]
    assert minimast_run.warnings == minimast_run.identified.warnings + collected


def test_stage_results_have_short_reprs_and_summaries(staged, minimast_run):
    for key, value in [*staged.items(), ("result", minimast_run)]:
        text = repr(value)
        assert len(text) < 300 and "\n" not in text, (key, text)
        assert value.summary().strip(), key
    assert len(repr(minimast_run)) < 300  # 1.8 MB in 0.1
    assert "robustly stable" in minimast_run.summary()


def test_the_flat_api_and_the_old_names():
    assert isd.quantify is quantify and isd.realize_points is realize_points
    assert set(isd.__all__) <= set(dir(isd))
    with pytest.raises(AttributeError):
        isd.no_such_name  # noqa: B018
    from intervalsysid import realize

    with pytest.warns(
        DeprecationWarning, match="realize.realise is now intervalsysid.realize.realize"
    ):
        assert realize.realise is realize.realize
    with pytest.warns(DeprecationWarning, match="realise_chosen_points"):
        from intervalsysid.realize.points import realise_chosen_points  # noqa: F401
    from intervalsysid import pipeline

    assert pipeline.IdentifySettings is isd.IdentifySettings  # the old import path


def test_the_old_keyword_and_attribute_still_work(noisy_minimast, minimast_run):
    with pytest.warns(DeprecationWarning, match="analyse"):
        res = quantify(
            noisy_minimast.data,
            IdentifySettings(6, num_degree=5),
            UncertaintySettings(bound=5e-8, bootstrap=0),
            analyse=False,
        )
    assert res.run_analysis is None
    with pytest.warns(DeprecationWarning, match="realizations"):
        assert minimast_run.realisations is minimast_run.realizations
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert minimast_run.realizations.n_points > 0  # the new name does not warn


def test_progress_reports_every_long_stage(noisy_minimast):
    seen: dict[str, list[tuple[int, int]]] = {}

    def progress(stage: str, done: int, total: int) -> None:
        seen.setdefault(stage, []).append((done, total))

    quantify(
        noisy_minimast.data,
        IdentifySettings(6, num_degree=5),
        UncertaintySettings(bound=5e-8, bootstrap=20, calibration="loo", jobs=1),
        progress=progress,
    )
    assert seen["bootstrap"][-1] == (20, 20)
    assert seen["analysis"][-1] == (6, 6)
    assert [d for d, _ in seen["analysis"]] == [1, 2, 3, 4, 5, 6]
    for stage in ("identification", "error spectrum", "frequencies", "realizations"):
        assert seen[stage] == [(0, 1), (1, 1)], stage
    assert list(seen)[:3] == ["identification", "error spectrum", "frequencies"]
