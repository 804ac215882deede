"""A small MIMO interval family and controller for examples, tests and the documentation.

:func:`mimo_example` is the family of ``docs/examples/mimo_family.json`` (3 outputs, 2
inputs, discrete time with ``dt = 0.1`` s, a second-order shared denominator with poles near
``0.6 +- 0.3j``, four numerator and two denominator coordinates, a constant bound 0.01);
:func:`mimo_example_controller` is ``docs/examples/mimo_controller.json``
(``K = P / (z - 0.5)``, 2 x 3).
"""

from __future__ import annotations

from typing import Any

from intervalsysid.interval.mimo import MIMOController, MIMOFamily

__all__ = ["MIMO_EXAMPLE", "MIMO_EXAMPLE_CONTROLLER", "mimo_example", "mimo_example_controller"]


def _zeros() -> list[list[list[float]]]:
    return [[[0.0, 0.0, 0.0] for _ in range(2)] for _ in range(3)]


def _basis() -> list[list[list[list[float]]]]:
    b1, b2, b3 = _zeros(), _zeros(), _zeros()
    b1[0][0] = [0.0, 1.0, 0.0]
    b2[1][1] = [0.0, 1.0, 0.0]
    b3[2] = [[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]]
    b4 = [[[0.0, 0.1, 0.0] for _ in range(2)] for _ in range(3)]
    return [b1, b2, b3, b4]


MIMO_EXAMPLE: dict[str, Any] = {
    "name": "mimo_example",
    "domain": "z",
    "dt": 0.1,
    "inputs": ["u1", "u2"],
    "outputs": ["y1", "y2", "y3"],
    "numerator": {
        "nominal": [
            [[0.0, 0.5, 0.2], [0.0, 0.1, 0.0]],
            [[0.0, 0.0, 0.3], [0.0, 0.4, -0.1]],
            [[0.0, 0.2, 0.1], [0.0, 0.2, 0.2]],
        ],
        "basis": _basis(),
        "lower": [-0.05, -0.05, -0.02, -0.1],
        "upper": [0.05, 0.05, 0.02, 0.1],
    },
    "denominator": {
        "nominal": [1.0, -1.2, 0.45],
        "basis": [[0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "lower": [-0.05, -0.03],
        "upper": [0.05, 0.03],
    },
    "bound": 0.01,
    "description": (
        "A 3-output, 2-input example: second-order shared denominator (poles 0.6 +- 0.3j), "
        "four numerator and two denominator coordinates."
    ),
}
"""The layout of ``docs/examples/mimo_family.json``."""

MIMO_EXAMPLE_CONTROLLER: dict[str, Any] = {
    "domain": "z",
    "dt": 0.1,
    "inputs": ["y1", "y2", "y3"],
    "outputs": ["u1", "u2"],
    "numerator": [
        [[0.0, 0.06], [0.0, 0.0], [0.0, 0.02]],
        [[0.0, 0.0], [0.0, 0.06], [0.0, 0.02]],
    ],
    "denominator": [1.0, -0.5],
}
"""The layout of ``docs/examples/mimo_controller.json``."""


def mimo_example() -> MIMOFamily:
    """The 3 x 2 example family of ``docs/examples/mimo_family.json``.

    Examples
    --------
    >>> fam = mimo_example()
    >>> fam.shape, fam.n_params, fam.bound
    ((3, 2), (4, 2), 0.01)
    """
    return MIMOFamily.from_dict(MIMO_EXAMPLE)


def mimo_example_controller() -> MIMOController:
    """The 2 x 3 example controller of ``docs/examples/mimo_controller.json``.

    Examples
    --------
    >>> mimo_example_controller().shape
    (2, 3)
    """
    return MIMOController.from_dict(MIMO_EXAMPLE_CONTROLLER)
