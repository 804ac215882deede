"""The stabilisation diagram figure (``intervalsysid orders``).

Examples
--------
>>> from intervalsysid.examples import minimast
>>> from intervalsysid.identify.orders import stabilization_diagram
>>> fig = stabilization_figure(stabilization_diagram(minimast.generate(seed=0).data))
>>> [ax.get_xlabel() for ax in fig.axes]
['natural frequency (Hz)', 'index i']
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["stabilization_figure"]

# status -> (marker, colour, label)
_STYLE = {
    "stable": ("o", "tab:green", "stable: frequency, damping (and shape) as at the order below"),
    "frequency": ("^", "tab:blue", "stable in frequency only"),
    "new": (".", "0.55", "new (no match at the order below)"),
    "unstable": ("x", "tab:red", "unstable (|z| >= 1 or negative damping)"),
}


def stabilization_figure(diagram: Any) -> Any:
    """Poles of every order against their frequency, with the stable columns and the
    suggested order, beside the Hankel singular values.

    Examples
    --------
    >>> from intervalsysid.examples import robot_arm_path
    >>> from intervalsysid.data import load_data
    >>> from intervalsysid.identify.orders import stabilization_diagram
    >>> data = load_data(robot_arm_path(), inputs="robot_arm_dat:1",
    ...                  outputs="robot_arm_dat:2", dt=1)
    >>> stabilization_figure(stabilization_diagram(data)).axes[0].get_xlabel()
    'natural frequency (cycles/sample)'
    """
    from matplotlib.figure import Figure

    unit = diagram.frequency_unit
    fig = Figure(figsize=(10.5, 5.8), layout="constrained")
    ax, ax_sv = fig.subplots(1, 2, width_ratios=[3, 1])
    for status, (marker, colour, label) in _STYLE.items():
        pts = [
            (p["frequency_hz"], m)
            for m, ps in zip(diagram.orders, diagram.poles, strict=True)
            for p in ps
            if p["status"] == status
        ]
        if pts:
            f, m = np.array(pts).T
            kw: dict[str, Any] = {"facecolors": "none"} if marker == "o" else {}
            ax.scatter(f, m, marker=marker, s=28, color=colour, label=label, **kw)
    for k, col in enumerate(diagram.columns):
        ax.axvline(
            col["frequency_hz"],
            color="tab:green",
            lw=0.8,
            ls="--",
            alpha=0.7,
            label="stable column" if k == 0 else None,
        )
    ax.axhline(
        diagram.suggested_order,
        color="k",
        lw=1.0,
        ls=":",
        label=f"suggested order {diagram.suggested_order}",
    )
    ax.set_xlabel(f"natural frequency ({unit})")
    ax.set_ylabel("model order m")
    ax.set_title("Stabilisation diagram (OKID/ERA)", fontsize=11)
    ax.set_ylim(0, diagram.orders[-1] + 2)
    # Below the axes: the top orders are where the noise poles crowd.
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=7, frameon=False)
    sv = np.asarray(diagram.hankel_singular_values, dtype=float)
    idx = np.arange(1, sv.size + 1)
    ax_sv.semilogy(idx, sv / sv[0], ".-", color="tab:purple", ms=4)
    ax_sv.axvline(diagram.suggested_order, color="k", lw=1.0, ls=":")
    ax_sv.set_xlabel("index i")
    ax_sv.set_ylabel("Hankel singular value s_i / s_1")
    ax_sv.set_title("Hankel singular values", fontsize=11)
    ax_sv.grid(True, which="both", alpha=0.3)
    return fig
