"""bench/stall_states.py's class for a stalled episode: pinned at the workspace clip, never
pushed, or resting beside the object."""
import importlib.util
import pathlib

import numpy as np
import pytest

from pushjax.config import TaskConfig

_SPEC = importlib.util.spec_from_file_location(
    "stall_states", pathlib.Path(__file__).resolve().parent.parent / "bench" / "stall_states.py")
stall_states = importlib.util.module_from_spec(_SPEC)
_SPEC.loader.exec_module(stall_states)

TASK = TaskConfig()
PUSHED = np.array([[0.50, 0.10], [0.50, 0.05], [0.50, -0.05]])  # the CoM moved 15 cm


@pytest.mark.parametrize("pusher", [(0.55, TASK.ee_y_range_m[0]), (TASK.ee_x_range_m[1] - 5e-4, 0.0),
                                    (TASK.ee_x_range_m[0], TASK.ee_y_range_m[1])])
def test_a_pusher_at_its_workspace_clip_is_edge(pusher):
    assert stall_states.stall_class(np.array(pusher), PUSHED, TASK) == "edge"


def test_a_pusher_inside_the_workspace_beside_a_pushed_object_is_beside():
    pusher = np.array([0.55, TASK.ee_y_range_m[0] + 0.01])
    assert stall_states.stall_class(pusher, PUSHED, TASK) == "beside"


def test_an_object_that_never_moved_1_cm_is_unpushed():
    still = np.array([[0.50, 0.10], [0.505, 0.10], [0.50, 0.103]])
    assert stall_states.stall_class(np.array([0.5, 0.2]), still, TASK) == "unpushed"
