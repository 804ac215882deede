"""What a run shows a user: figures (matplotlib), the HTML report, and exports (one channel
and several: :mod:`.mimo`)."""

from .export import (
    export_mat,
    family_members_to_control,
    nominal_to_control,
    weight_to_control,
)
from .figures import (
    cluster_figure,
    envelope_figure,
    error_figure,
    noise_figure,
    save_figure,
)
from .html import render_report, write_report
from .mimo import (
    channel_summary,
    choose_channels,
    export_mimo_mat,
    render_mimo_report,
    to_control_members,
    write_mimo_figures,
    write_mimo_report,
)
from .run import write_run_figures

__all__ = [
    "channel_summary",
    "choose_channels",
    "cluster_figure",
    "envelope_figure",
    "error_figure",
    "export_mat",
    "export_mimo_mat",
    "family_members_to_control",
    "noise_figure",
    "nominal_to_control",
    "render_mimo_report",
    "render_report",
    "save_figure",
    "to_control_members",
    "weight_to_control",
    "write_mimo_figures",
    "write_mimo_report",
    "write_report",
    "write_run_figures",
]
