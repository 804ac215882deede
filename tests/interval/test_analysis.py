"""analyze_family on the Mini-Mast stand-ins: the analysis.json layout and its consistency."""

from __future__ import annotations

import json

import numpy as np
import pytest

from intervalsysid.errors import InputError
from intervalsysid.interval import (
    Controller,
    analyze_family,
    closed_loop_polynomial,
    edge_theorem_test,
    minimast_standin,
)
from intervalsysid.interval._poly import instability, roots_batch

from .helpers import brute_force_unstable


@pytest.fixture(scope="module")
def structure2():
    fam = minimast_standin(2)
    return fam, analyze_family(fam)


def test_layout_is_exactly_the_issue_layout(structure2):
    _, res = structure2
    data = json.loads(json.dumps(res.to_dict(), allow_nan=False))
    assert set(data) == {"envelope", "root_clusters", "stability"}
    assert set(data["envelope"]) == {
        "frequency_hz",
        "magnitude_lower",
        "magnitude_upper",
        "phase_lower_deg",
        "phase_upper_deg",
        "unbounded_frequency_hz",
    }
    n = len(data["envelope"]["frequency_hz"])
    assert all(
        len(data["envelope"][k]) == n
        for k in ("magnitude_lower", "magnitude_upper", "phase_lower_deg", "phase_upper_deg")
    )
    for cluster in data["root_clusters"]:
        assert set(cluster) == {"polygon", "frequency_hz", "damping_ratio"}
        assert all(len(v) == 2 for v in cluster["polygon"])
        assert len(cluster["frequency_hz"]) == 2 and len(cluster["damping_ratio"]) == 2
    assert set(data["stability"]) == {
        "robustly_stable",
        "method",
        "margin",
        "destabilizing_member",
        "explanation",  # why it is not robustly stable (null when it is)
    }


def test_structure2_is_stable_and_consistent(structure2):
    fam, res = structure2
    st = res.to_dict()["stability"]
    assert st["robustly_stable"] is True and st["method"] == "zero-exclusion"
    assert st["margin"] > 1 and st["destabilizing_member"] is None
    # Brute force: every vertex and a seeded sample are stable; the edge theorem agrees.
    assert brute_force_unstable(fam.denominator, "z", n=5000, seed=3) < 0
    assert edge_theorem_test(fam.denominator, "z")[0]
    # Scaling the box by the margin (and a little more) breaks it, by the edge theorem.
    assert not edge_theorem_test(fam.denominator.scaled(res.stability.margin * 1.001), "z")[0]
    assert edge_theorem_test(fam.denominator.scaled(res.stability.margin_lower * 0.999), "z")[0]


def test_structure2_envelope_and_clusters(structure2):
    fam, res = structure2
    env = res.envelope
    f = env.frequency_hz
    assert not env.unbounded.any()
    g0 = np.abs(fam.frequency_response(np.zeros(6), np.zeros(6), f))  # the nominal
    assert np.all(env.magnitude_lower <= g0 * (1 + 1e-12))
    assert np.all(g0 <= env.magnitude_upper * (1 + 1e-12))
    a, b = fam.sample_members(500, seed=9)
    g = np.abs(fam.frequency_response(a, b, f))
    assert np.all(g <= env.magnitude_upper * (1 + 1e-9))
    assert np.all(g >= env.magnitude_lower * (1 - 1e-9))
    clusters = res.root_clusters
    poles = roots_batch(
        fam.denominator.coefficients(
            np.vstack([np.zeros((1, 6)), b, fam.denominator.vertex_coordinates()])
        )
    ).ravel()
    assert clusters.contains(poles).all()
    assert len(clusters.clusters) == 6


@pytest.mark.parametrize(("structure", "basis"), [(1, "modal"), (2, "random")])
def test_unstable_stand_ins_report_a_verified_member(structure, basis):
    fam = minimast_standin(structure, basis)
    res = analyze_family(fam, frequency_hz=np.linspace(0.1, 25.0, 200))
    st = res.to_dict()["stability"]
    assert st["robustly_stable"] is False and st["margin"] < 1
    member = st["destabilizing_member"]
    a, b = np.array(member["numerator"]), np.array(member["denominator"])
    assert fam.numerator.contains(a) and fam.denominator.contains(b)
    np.testing.assert_allclose(member["characteristic"], fam.denominator.coefficients(b))
    assert np.max(np.abs(np.roots(member["characteristic"]))) > 1.0
    # Brute force agrees: some sampled members are unstable too.
    assert brute_force_unstable(fam.denominator, "z", n=2000, seed=1) > 0
    assert not edge_theorem_test(fam.denominator, "z")[0]
    # The family then holds members with poles on the unit circle: unbounded frequencies.
    assert res.envelope.unbounded.any()
    data = res.to_dict()["envelope"]
    assert len(data["unbounded_frequency_hz"]) == int(res.envelope.unbounded.sum())
    assert all(
        v is None for v, u in zip(data["magnitude_upper"], res.envelope.unbounded, strict=True) if u
    )


@pytest.mark.parametrize(("gain", "stable"), [(1e5, True), (3e5, False)])
def test_closed_loop_with_a_gain_over_the_joint_12_parameter_box(gain, stable):
    fam = minimast_standin(2)
    ctrl = Controller("z", 0.02, [gain], [1.0])
    res = analyze_family(fam, ctrl, frequency_hz=np.linspace(0.1, 25.0, 100))
    st = res.stability
    assert st.closed_loop and st.robustly_stable is stable
    cl = closed_loop_polynomial(fam, ctrl)
    assert cl.n_params == 12
    worst = brute_force_unstable(cl, "z", n=3000, seed=2)  # all 4096 vertices + a sample
    assert (worst < 0) == stable
    assert (st.margin > 1) == stable
    if not stable:
        m = st.destabilizing_member
        num, den = fam.member(m.numerator, m.denominator)
        np.testing.assert_allclose(m.characteristic, np.polyadd(den, gain * num), rtol=1e-12)
        assert instability(m.characteristic[None, :], "z")[0] > 0
    # The envelope and clusters stay the plant's.
    assert len(res.root_clusters.clusters) == 6


def test_controller_domain_mismatch_and_figures(tmp_path):
    fam = minimast_standin(2)
    with pytest.raises(InputError, match="controller is in domain 's'"):
        analyze_family(fam, Controller("s", None, [1.0], [1.0]))
    res = analyze_family(fam, frequency_hz=np.linspace(0.1, 25.0, 50))
    res.plot_envelope(additive_bound=5e-8).savefig(tmp_path / "env.png")
    res.plot_root_clusters().savefig(tmp_path / "roots.png")
    assert (tmp_path / "env.png").exists() and (tmp_path / "roots.png").exists()
