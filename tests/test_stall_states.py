"""bench/stall_states.py's class for a stalled episode: pinned at the workspace clip, never
pushed, or ended near the object or away from it."""
import numpy as np
import pytest
from bench_scripts import load_script

from pushjax.config import TaskConfig

stall_states = load_script("stall_states")

# a workspace unlike the default, so only the pusher's own clip (ee_*_range_m) can say "edge"
TASK = TaskConfig(ee_x_range_m=(0.35, 0.65), ee_y_range_m=(-0.25, 0.35))
PUSHED = np.array([[0.50, 0.10], [0.50, 0.05], [0.50, -0.05]])  # the CoM moved 15 cm, ends at (0.5, -0.05)


@pytest.mark.parametrize("pusher", [(0.55, -0.25), (0.65 - 5e-4, 0.0), (0.35, 0.35)])
def test_a_pusher_at_its_workspace_clip_is_edge(pusher):
    assert stall_states.stall_class(np.array(pusher), PUSHED, TASK) == "edge"


def test_two_millimetres_inside_the_clip_is_not_edge():
    assert stall_states.stall_class(np.array([0.55, -0.25 + 0.002]), PUSHED, TASK) != "edge"


def test_a_pusher_within_10_cm_of_the_pushed_object_is_near():
    assert stall_states.stall_class(np.array([0.55, -0.10]), PUSHED, TASK) == "near"


def test_a_pusher_far_from_the_pushed_object_is_away():
    assert stall_states.stall_class(np.array([0.50, 0.20]), PUSHED, TASK) == "away"


def test_an_object_that_never_moved_1_cm_is_unpushed():
    still = np.array([[0.50, 0.10], [0.505, 0.10], [0.50, 0.103]])
    assert stall_states.stall_class(np.array([0.5, 0.2]), still, TASK) == "unpushed"


def test_edge_wins_over_unpushed():
    still = np.array([[0.50, 0.10], [0.50, 0.10]])
    assert stall_states.stall_class(np.array([0.5, -0.25]), still, TASK) == "edge"
