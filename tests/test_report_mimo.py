"""The report of a multi-channel run (report/mimo.py): figures, report.html, model.mat."""

from __future__ import annotations

import html
import json
import re
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import scipy.io as sio

from intervalsysid.data import IOData
from intervalsysid.errors import InputError
from intervalsysid.examples import modal
from intervalsysid.interval.analysis import analyze_family
from intervalsysid.multichannel import quantify_multichannel
from intervalsysid.report.mimo import (
    MIMO_FIGURES,
    channel_matrix_figure,
    channel_summary,
    choose_channels,
    display_names,
    matlab_name,
    singular_values_figure,
    to_control_members,
)
from intervalsysid.run_folder import RunSettings, write_run
from intervalsysid.settings import IdentifySettings, UncertaintySettings

# Names a report must show as written: markup, an entity and a quote; and mathtext that
# would not parse.
OUTPUTS = ('<b>&"x', "a3", "a5")
INPUTS = ("f1", "$\\bad{$")


@pytest.fixture(scope="module")
def result() -> Any:
    """3 outputs x 2 inputs of the modal benchmark; the discrete families analysed."""
    rec = modal.generate(seed=0, samples=2048).data
    data = IOData(rec.u, rec.y[:, [0, 2, 4]], rec.dt, input_names=INPUTS, output_names=OUTPUTS)
    res = quantify_multichannel(
        data, IdentifySettings(10), UncertaintySettings(bootstrap=0), analyze=False
    )
    analysis = {n: analyze_family(f) for n, f in res.families.items() if f.domain == "z"}
    return replace(res, analysis=analysis)


@pytest.fixture(scope="module")
def folder(result: Any, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The run folder, written through the library's hook (run_folder._write_multichannel)."""
    out = tmp_path_factory.mktemp("mimo") / "run"
    settings = RunSettings(IdentifySettings(10), UncertaintySettings(bootstrap=0))
    return write_run(out, result, settings)


def test_the_figures_are_valid_png_and_svg(folder: Path) -> None:
    for name in MIMO_FIGURES:
        png, svg = folder / f"{name}.png", folder / f"{name}.svg"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", name
        root = ET.parse(svg).getroot()
        assert root.tag.endswith("svg"), name
    from intervalsysid.schemas import validate

    summary = json.loads((folder / "channel_summary.json").read_text())
    validate("channel_summary", summary)
    with pytest.raises(InputError, match="'coverage' is a required property"):
        summary["channels"][0].pop("coverage")
        validate("channel_summary", summary)


def test_the_report_escapes_every_channel_name(folder: Path) -> None:
    text = (folder / "report.html").read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    for name in OUTPUTS + INPUTS:
        assert html.escape(name) in text, name
    assert '<b>&"x' not in text and "<b>&amp;" not in text
    # Self-contained: every figure inline, no file linked.
    assert text.count('src="data:image/png;base64,') == len(MIMO_FIGURES)
    assert "largest factor by which the parameter box can be scaled" in text
    assert "robustly stable" in text
    assert "mode 1" in text


def test_model_mat_holds_the_nominal_model_and_every_family(folder: Path, result: Any) -> None:
    mat = sio.loadmat(folder / "model.mat", squeeze_me=False)
    nom = result.nominal
    np.testing.assert_array_equal(mat["A"], nom.A)
    np.testing.assert_array_equal(mat["num"], nom.num)
    assert [str(v[0]) for v in mat["outputs"].ravel()] == list(OUTPUTS)
    assert [str(v[0]) for v in mat["inputs"].ravel()] == list(INPUTS)
    for name, fam in result.families.items():
        key = matlab_name(name)
        assert re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,62}", key)
        s = mat[key][0, 0]
        np.testing.assert_array_equal(s["num_nominal"], fam.numerator.nominal)
        np.testing.assert_array_equal(s["num_basis"], fam.numerator.basis)
        np.testing.assert_array_equal(s["num_lower"].ravel(), fam.numerator.lower)
        np.testing.assert_array_equal(s["den_basis"], fam.denominator.basis)
        np.testing.assert_array_equal(s["den_upper"].ravel(), fam.denominator.upper)
        assert str(s["name"][0]) == name
    modes = mat["modes"][0, 0]
    k = len(result.structure3["discrete"]["modes"])
    assert modes["frequency_hz"].shape == (k, 2)
    assert modes["residue_lower"].shape == (k, 3, 2)


def test_matlab_names_are_valid_and_distinct() -> None:
    taken: list[str] = []
    for name in ["a b", "a-b", "1x", "end", "x" * 80, "a b"]:
        key = matlab_name(name, taken)
        assert re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,62}", key), key
        assert key not in taken
        taken.append(key)


def test_every_channel_is_shown_up_to_16_and_8_beyond() -> None:
    outs = [f"y{k}" for k in range(1, 5)]
    assert len(choose_channels(outs, ["u1", "u2", "u3", "u4"])) == 16
    outs = [f"y{k}" for k in range(1, 29)]
    rng = np.random.default_rng(0)
    err, width = rng.random((28, 2)), rng.random((28, 2))
    shown = choose_channels(outs, ["u1", "u2"], error=err, width=width)
    assert len(shown) == 8 and shown == sorted(shown)
    flat = [i * 2 + j for i, j in shown]
    top_err = set(np.argsort(-err.ravel())[:4].tolist())
    assert top_err <= set(flat)  # half by error; the rest by width
    rest = [k for k in np.argsort(-width.ravel()).tolist() if k not in top_err][:4]
    assert set(flat) == top_err | set(rest)
    # An unbounded (infinite) width ranks first, an undefined (NaN) one last.
    err, width = np.zeros((28, 2)), np.zeros((28, 2))
    err[1:5, 0] = [4.0, 3.0, 2.0, 1.0]
    width[5, 1], width[6, 0] = np.inf, np.nan
    shown = choose_channels(outs, ["u1", "u2"], error=err, width=width)
    assert shown == [(0, 0), (0, 1), (1, 0), (1, 1), (2, 0), (3, 0), (4, 0), (5, 1)]


def test_channels_can_be_chosen_by_name(result: Any) -> None:
    assert choose_channels(OUTPUTS, INPUTS, "a5/f1, a3/$\\bad{$") == [(1, 1), (2, 0)]
    assert choose_channels(OUTPUTS, INPUTS, [("a3", 0), (0, "f1")]) == [(0, 0), (1, 0)]
    with pytest.raises(InputError, match="no channel 'y9/f1'"):
        choose_channels(OUTPUTS, INPUTS, "y9/f1")
    with pytest.raises(InputError, match="no channel given"):
        choose_channels(OUTPUTS, INPUTS, " , ")
    summary = channel_summary(result, "a3/f1")
    assert summary.shown == [(1, 0)] and summary.chosen_by == "given"
    fig = channel_matrix_figure(result, summary)
    assert sum(ax.get_visible() for ax in fig.axes) == 1


def test_the_summary_counts_coverage_and_width(result: Any) -> None:
    s = channel_summary(result)
    assert s.chosen_by == "all" and len(s.shown) == 6
    assert np.all((s.coverage >= 0) & (s.coverage <= 1))
    assert np.all(s.relative_width > 0)
    # The nominal model's residues lie in the intervals of the realised models.
    assert np.all(s.mode_lower <= s.mode_nominal) and np.all(s.mode_nominal <= s.mode_upper)
    d = s.to_dict()
    assert [c["output"] for c in d["channels"][:2]] == [OUTPUTS[0]] * 2


def test_figures_without_an_analysis(result: Any) -> None:
    bare = replace(result, analysis=None)
    assert singular_values_figure(bare) is None
    fig = channel_matrix_figure(bare, channel_summary(bare, "a5/f1"))
    assert sum(ax.get_visible() for ax in fig.axes) == 1


def test_display_names_drop_a_common_prefix() -> None:
    names = [f"flexible_structure_dat:{k}" for k in range(3, 31)]
    short, prefix = display_names(names)
    assert prefix == "flexible_structure_dat:" and short[:2] == ["3", "4"]
    assert display_names(["y_", "y_2"]) == (["y_", "y_2"], "")  # "" and "2": kept
    assert display_names(["a1", "a2"]) == (["a1", "a2"], "")  # no separator


@pytest.mark.parametrize("name", ["discrete_structure2", "continuous_structure2"])
def test_control_members_have_the_family_members_response(result: Any, name: str) -> None:
    fam = result.families[name]
    A, B = fam.sample_members(3, seed=1)
    tfs = to_control_members(fam, zip(A, B, strict=True))
    assert len(tfs) == 3
    f = np.array([0.3, 2.9, 5.6, 11.0])
    x = fam.points(f)
    for g, a, b in zip(tfs, A, B, strict=True):
        assert (g.noutputs, g.ninputs) == fam.shape
        assert g.dt == (fam.dt if fam.domain == "z" else 0)
        want = fam.frequency_response(a, b, f)
        got = np.array([g(xk) for xk in x])
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-10 * np.abs(want).max())


def test_control_members_refuse_points_outside_the_box(result: Any) -> None:
    fam = result.families["discrete_structure2"]
    (g,) = to_control_members(fam)  # the box centre
    assert g.noutputs == 3
    a, b = fam.center()
    with pytest.raises(InputError, match="outside the family's box"):
        to_control_members(fam, [(fam.numerator.upper + 1.0, b)])
    with pytest.raises(InputError, match="coordinates"):
        to_control_members(fam, [(a[:-1], b)])
