"""Franka Emika Panda: the published figures the project uses, in one place.

Sources: Franka Control Interface documentation ("Limits for Panda"); the ready pose is the
one Franka's examples use. Units: rad, rad/s, rad/s^2, N m. Order: joint1..joint7.
"""
from __future__ import annotations

import math

READY_Q = (0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4)        # rad
FRANKA_Q_LOWER = (-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973)           # rad
FRANKA_Q_UPPER = (2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973)                 # rad
FRANKA_MAX_JOINT_VEL = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)                       # rad/s
FRANKA_MAX_JOINT_ACC = (15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0)                            # rad/s^2
FRANKA_MAX_JOINT_TORQUE = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)                        # N m
