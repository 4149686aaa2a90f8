"""The simulated robot setup of the deploy loop: SimFranka, the camera or ground-truth pose
source, the controller and the task, and the simulated hand-eye calibration.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from pushjax.config import TaskConfig



# --- simulated setup -------------------------------------------------------------------------

@dataclass
class SimSetup:
    tagged: object
    robot: object
    controller: object
    camera: object | None = None

    def close(self):
        if self.camera is not None:
            self.camera.close()
            self.camera = None
        self.robot.close()


def make_sim_setup(object_name: str = "block", task: TaskConfig = TaskConfig(), *, latency_ticks: int = 0,
                   joint_noise_std: float = 0.0, seed: int = 0, camera: bool = True, velocity_scale: float = 1.0,
                   clock=None, robot_xml: str | os.PathLike | None = None,
                   target_tag_id: int | None = None, target_tag_size_m: float | None = None) -> SimSetup:
    """SimFranka in the tagged scene, the mink controller and (optionally) the rendered camera.

    ``robot_xml``: the robot MJCF the controller uses (None: ``mjcf/panda.xml``); the simulated
    robot itself is always the scene's Panda. Validate it first (``robot_model.load_robot_model``).
    ``target_tag_id``: also lay a tag with this id on the table to mark the target
    (``sim_scene.place_target_tag``)."""
    from pushjax.config import EnvConfig
    from pushjax.real.controller import CartesianController, ControllerConfig
    from pushjax.real.pose_source import SimCamera
    from pushjax.real.robot import SimFranka
    from pushjax.real.sim_scene import build_tagged_scene
    extra = {} if target_tag_size_m is None else {"target_tag_size_m": target_tag_size_m}
    tagged = build_tagged_scene(object_name, target_tag_id=target_tag_id, **extra)
    robot = SimFranka(tagged.scene, EnvConfig(object_name=object_name, task=task), latency_ticks=latency_ticks,
                      joint_noise_std=joint_noise_std, seed=seed)
    try:
        ctrl = CartesianController(None if robot_xml is None else str(robot_xml), task,
                                   ControllerConfig(dt=task.control_dt, velocity_scale=velocity_scale),
                                   q_home=robot.core.q_home)
        cam = None
        if camera:
            cam = SimCamera(robot.model, robot.data, tagged.camera, tagged.intrinsics,
                            clock or (lambda: robot.time))
    except BaseException:
        robot.close()
        raise
    return SimSetup(tagged, robot, ctrl, cam)


def calibrate_sim(setup: SimSetup, n_poses: int = 12, seed: int = 0, settle_ticks: int = 8,
                  center=(0.55, 0.0, 0.07), radius_m: float = 0.06, max_tilt_rad: float = 0.35,
                  nominal_yaw: float = -0.6, log=print):
    """Hand-eye calibration in the simulated scene: the hand tag viewed by the camera at
    ``suggest_calibration_poses`` stations reached with mink; returns HandEyeCalibration.

    Uses only measured joints (FK) and camera images; the camera's true pose is not read."""
    from pushjax.geometry import down_rotation
    from pushjax.real.controller import ControllerError
    from pushjax.real.handeye import CalibrationError, CalibrationRecorder, suggest_calibration_poses
    from pushjax.real.perception import AprilTagDetector
    robot, ctrl, cam = setup.robot, setup.controller, setup.camera
    tag = setup.tagged.hand_tag
    det = AprilTagDetector(tag.size_m, tag_id=tag.tag_id)
    # Nominal hand yaw: the hand tag (on the hand's +x face) turned toward the camera. Only
    # a rough direction is needed (the camera's azimuth as set up), not its pose.
    poses = suggest_calibration_poses(n_poses, center, radius_m, max_tilt_rad, seed=seed,
                                      R_nominal=down_rotation(nominal_yaw, np))
    rec = CalibrationRecorder()
    for i, T in enumerate(poses):
        try:
            path = ctrl.plan_to_pose(robot.read_joints(), T[:3, 3], T[:3, :3], max_ticks=200)
        except ControllerError as exc:
            log(f"station {i}: skipped ({exc})")
            continue
        for q in path:
            robot.command_joints(q)
        for _ in range(settle_ticks):
            robot.command_joints(path[-1])
        img, _ = cam.read()
        d = det.detect(img, cam.intrinsics)
        if d is None:
            log(f"station {i}: hand tag not visible, skipped")
            continue
        rec.add(ctrl.T_base_ee(robot.read_joints()), d.T_cam_tag)
    if len(rec) < 3:
        raise CalibrationError(f"only {len(rec)} stations saw the hand tag; need >= 3: raise --poses "
                               f"(now {n_poses})")
    return rec.calibrate()


