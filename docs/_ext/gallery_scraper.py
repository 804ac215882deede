"""An image scraper for sphinx-gallery: figures made through matplotlib's object API.

The package's figures are :class:`matplotlib.figure.Figure` objects that pyplot never sees
(no global state, no display), so sphinx-gallery's matplotlib scraper, which asks pyplot,
does not find them.  :func:`object_figure_scraper` takes every figure an example has bound
to a name (directly, or in a list, tuple or dict) and not shown yet, in the order the
names were bound.  ``docs/conf.py`` names it by its qualified name, so that Sphinx can
cache the configuration.
"""

from __future__ import annotations

from typing import Any


def _figures(value: Any) -> list[Any]:
    from matplotlib.figure import Figure

    if isinstance(value, Figure):
        return [value]
    if isinstance(value, dict):
        value = list(value.values())
    if isinstance(value, (list, tuple)):
        return [v for v in value if isinstance(v, Figure)]
    return []


def object_figure_scraper(block: Any, block_vars: dict[str, Any], gallery_conf: Any) -> str:
    """Save the figures a code block bound to names; return the reST that shows them."""
    from sphinx_gallery.scrapers import figure_rst

    new = []
    for value in list(block_vars["example_globals"].values()):
        for fig in _figures(value):
            if not getattr(fig, "_gallery_shown", False):
                fig._gallery_shown = True
                new.append(fig)
    paths = []
    for fig, path in zip(new, block_vars["image_path_iterator"], strict=False):
        fig.savefig(path, dpi=96)
        paths.append(path)
    return figure_rst(paths, gallery_conf["src_dir"])
