"""Built-in examples: the paper's Mini-Mast benchmark and three measured DaISy records.

``minimast`` rebuilds the paper's actual model and generates seeded data from it;
``robot_arm_path()``, ``flexible_structure_path()`` and ``cd_player_arm_path()`` locate the
DaISy records shipped with the package (BSD-3 licence in ``data/LICENSE-SLICOT``; cite
DaISy, De Moor et al., where you use them).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["cd_player_arm_path", "daisy_batch_path", "flexible_structure_path", "robot_arm_path"]


def _data(name: str) -> Path:
    return Path(str(resources.files("intervalsysid.examples").joinpath(f"data/{name}")))


def robot_arm_path() -> Path:
    """Path of ``robot_arm_dat.mat`` (DaISy 96-009): 1024 samples, torque in, acceleration out.

    Load it with ``load_data(robot_arm_path(), inputs="robot_arm_dat:1",
    outputs="robot_arm_dat:2", dt=1.0)`` (the database gives no sampling period).

    Examples
    --------
    >>> robot_arm_path().name
    'robot_arm_dat.mat'
    """
    return _data("robot_arm_dat.mat")


def flexible_structure_path() -> Path:
    """Path of ``flexible_structure_dat.mat`` (DaISy 96-013): a steel subframe, 8523 samples.

    Columns 1-2 of the matrix ``flexible_structure_dat`` are two shaker forces (white-noise
    inputs), columns 3-30 the 28 accelerometers; sampled at 1024 Hz (dt = 1/1024 s).  Load
    it with ``load_data(flexible_structure_path(), inputs="flexible_structure_dat:1-2",
    outputs="flexible_structure_dat:3-30", dt=1 / 1024)`` (all 28 sensors).

    Examples
    --------
    >>> flexible_structure_path().name
    'flexible_structure_dat.mat'
    """
    return _data("flexible_structure_dat.mat")


def cd_player_arm_path() -> Path:
    """Path of ``CD_player_arm_dat.mat`` (DaISy 96-007): the arm of a CD player, 2048 samples.

    Columns 1-2 of the matrix ``CD_player_arm_dat`` are the two inputs, columns 3-4 the two
    outputs; no sampling period is given (use dt = 1).

    Examples
    --------
    >>> cd_player_arm_path().name
    'CD_player_arm_dat.mat'
    """
    return _data("CD_player_arm_dat.mat")


def daisy_batch_path() -> Path:
    """Path of ``daisy_batch.toml``: the three DaISy records as one ``intervalsysid batch``
    manifest, each with the settings of docs/real-data.md (docs/campaigns.md).

    Examples
    --------
    >>> from intervalsysid.batch import read_manifest
    >>> [r.name for r in read_manifest(daisy_batch_path())]
    ['robot_arm', 'CD_player_1-_1', 'flexible_structure']
    """
    return _data("daisy_batch.toml")
