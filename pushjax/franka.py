"""Franka Emika Panda: the published figures the project uses, in one place.

Sources: Franka Control Interface documentation ("Limits for Panda"); the ready pose is the
one Franka's examples use, kept as the keyframe ``ready`` of ``mjcf/panda.xml`` and read from
there. Units: rad, rad/s, rad/s^2, N m. Order: joint1..joint7.
"""
from __future__ import annotations

import functools
import pathlib

PANDA_XML = pathlib.Path(__file__).resolve().parent.parent / "mjcf" / "panda.xml"  # = config.MJCF_DIR


@functools.cache
def _ready_pose() -> tuple[float, ...]:
    """joint1..7 of the ``ready`` keyframe of mjcf/panda.xml, rad."""
    import mujoco  # noqa: PLC0415 (config-only imports, e.g. train.py --print-config, stay light)
    model = mujoco.MjModel.from_xml_path(str(PANDA_XML))
    return tuple(float(q) for q in model.key("ready").qpos[:7])


def __getattr__(name: str):
    """``READY_Q`` (rad, joint1..7), read from the model on first use."""
    if name == "READY_Q":
        return _ready_pose()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


FRANKA_Q_LOWER = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)           # rad
FRANKA_Q_UPPER = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)                 # rad
FRANKA_MAX_JOINT_VEL = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)                       # rad/s
FRANKA_MAX_JOINT_ACC = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)                            # rad/s^2
FRANKA_MAX_JOINT_TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)                        # N m
