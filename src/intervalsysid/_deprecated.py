"""Old names kept working for a while: each use warns once with the new name."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Mapping
from typing import Any

__all__ = ["aliases"]


def aliases(
    module: str, old_to_new: Mapping[str, str], namespace: Mapping[str, Any]
) -> Callable[[str], Any]:
    """A module ``__getattr__`` resolving each old name to its new one, with a warning.

    Examples
    --------
    >>> __getattr__ = aliases("m", {"realise": "realize"}, {"realize": len})
    >>> import pytest
    >>> with pytest.warns(DeprecationWarning, match="m.realise is now m.realize"):
    ...     __getattr__("realise") is len
    True
    """

    def __getattr__(name: str) -> Any:
        new = old_to_new.get(name)
        if new is None:
            raise AttributeError(f"module {module!r} has no attribute {name!r}")
        warnings.warn(
            f"{module}.{name} is now {module}.{new}; the old name will be removed in 0.3",
            DeprecationWarning,
            stacklevel=2,
        )
        return namespace[new]

    return __getattr__
