"""All settings in one typed place.

Every value the paper gives is a named field here, with its source. Values the paper leaves
open (step limit, action scale, workspace, failure cost, pusher start) are chosen here and
documented with their reasons; README "Choices where the paper is silent" lists them.

Frames: the world frame is the robot base frame (x forward, y left, z up); the table top is
z = 0. Units: metres, radians, kilograms, seconds.

All dataclasses are frozen; build variants with ``dataclasses.replace``.
"""
from __future__ import annotations

import dataclasses
import math
import pathlib
from dataclasses import dataclass, field
from typing import Literal

from pushjax.errors import PushjaxError
from pushjax.servo import SERVO_PROFILES

REPO_ROOT = pathlib.Path(__file__).resolve().parent.parent
MJCF_DIR = REPO_ROOT / "mjcf"
OBJECTS_DIR = MJCF_DIR / "objects"

TRAINING_OBJECT = "block"
UNSEEN_OBJECTS = ("triangle", "circle", "hexagon", "square")
BUILTIN_OBJECTS = (TRAINING_OBJECT,) + UNSEEN_OBJECTS

RewardName = Literal["contact", "baseline"]
RewardNames = ("contact", "baseline")


class ConfigError(PushjaxError, ValueError):
    """A setting is out of range or inconsistent; the message says which and why."""


@dataclass(frozen=True)
class RandomizationConfig:
    """Domain randomization, drawn afresh at every episode (paper Table 1).

    Table 1 lists the object position as ``[(0.1, 0.2), (0.45, 0.55)] m``. We read it as
    x (forward) in (0.45, 0.55) m and y (lateral) in (0.10, 0.20) m in the robot base frame:
    0.45-0.55 m forward is the Panda's comfortable table reach, 0.1-0.2 m lateral keeps the
    object beside the target line. The pair order in the paper is ambiguous (NOTES.md).
    """

    mass_range_kg: tuple[float, float] = (0.2, 0.5)           # Table 1
    friction_range: tuple[float, float] = (0.5, 1.0)          # Table 1 (sliding coefficient)
    object_x_range_m: tuple[float, float] = (0.45, 0.55)      # Table 1 (our reading)
    object_y_range_m: tuple[float, float] = (0.10, 0.20)      # Table 1 (our reading)
    object_yaw_range_rad: tuple[float, float] = (-0.15, 0.15)  # Table 1
    randomize_physics: bool = True  # False: mass and friction come from the object file
    randomize_pose: bool = True
    # Not in the paper (its pusher always starts at the same place): in this fraction of the
    # episodes the pusher starts anywhere in the end-effector workspace (TaskConfig.ee_*_range_m,
    # uniform), its centre at least ``pusher_start_clearance_m`` outside the object's bounding
    # circle (about the body origin; TaskModel.start_radius_m), instead of
    # TaskConfig.pusher_start_xy_m +/- jitter. It shows the learner states the fixed start never
    # does: the pusher past the object, beside it, at the workspace edge (where eval09_T's stalled
    # pushers sit; NOTES.md). 0: the paper's start (default; evaluation keeps it unless
    # eval.py --pusher-start-anywhere F). pushjax.randomization.pusher_start draws it.
    pusher_start_anywhere_fraction: float = 0.0
    pusher_start_clearance_m: float = 0.03  # > the pusher box's half-diagonal (1.75 cm), m


MAX_SHAPE_DIRECTIONS = 64  # observe_object_shape's upper bound
# TaskConfig.pusher_height_m's range, m: >= 3 mm (the pusher does not collide with the table, so a
# lower command would hide a real robot's table strike; the synchronized arm holds the height
# within ~1 mm), <= 3 cm (the objects are 4 cm tall: the pusher must still meet their faces).
PUSHER_HEIGHT_RANGE_M = (0.003, 0.030)


@dataclass(frozen=True)
class TaskConfig:
    """The pushing task: observation, action, termination and reward settings.

    Observation (paper Eq. 4), all in the base frame: ``[d1, d2, theta, px, py, ex, ey]``
      d1: pusher-to-object distance in the table plane, m (pusher site xy to object CoM xy)
      d2: object-to-target distance in the table plane, m
      theta: end-effector yaw about world z relative to the neutral hand yaw, rad
      px, py: object CoM position, m;  ex, ey: pusher site position, m
    With ``randomize_target`` the target ``[tx, ty]`` is appended (9 values); with
    ``observe_object_yaw`` then ``[cos psi, sin psi]`` of the object's yaw psi (2 more); with
    ``observe_object_shape = K`` then K support distances of the object's footprint, m
    (``pushjax.footprint``).

    Action (paper Eq. 5): ``[dx, dy, dtheta]`` in [-1, 1]^3, scaled by ``max_dxy_m`` and
    ``max_dyaw_rad`` and added to the end-effector *target* pose each 20 Hz step.
    """

    # Paper values.
    control_hz: float = 20.0                 # paper 3.1: robot pose updated at 20 Hz
    success_radius_m: float = 0.02           # paper 4.3.1: success within 2 cm of target
    contact_lambda: float = 30.0             # paper Eq. 6: lambda = 30

    # Our choices (the paper is silent). See README.
    max_steps: int = 100                     # 5 s per episode at 20 Hz
    max_dxy_m: float = 0.02                  # 0.4 m/s at most: under Franka's 1.7 m/s
    max_dyaw_rad: float = 0.1                # 2 rad/s at most: under Franka's 2.5 rad/s
    target_xy_m: tuple[float, float] = (0.50, -0.10)  # a 20-30 cm push in -y
    randomize_target: bool = False
    # Our addition, off by default (the paper's observation has no object orientation): append
    # [cos psi, sin psi] of the object's yaw psi (its body x axis in the base frame; on the robot
    # the AprilTag pose's yaw). On the block with one fixed target the policy does without it;
    # on L shapes and offset centres of mass it is what tells the policy where the faces are.
    observe_object_yaw: bool = False
    # Our addition, off by default (0): append the object's shape descriptor, the support
    # function of its footprint about the CoM in this many base-frame directions (m; see
    # pushjax.footprint). For a family of shapes: how far each face is from the CoM, which the
    # yaw alone cannot tell. On the robot it comes from the object's MJCF file (deploy --object).
    observe_object_shape: int = 0
    target_x_range_m: tuple[float, float] = (0.45, 0.55)
    target_y_range_m: tuple[float, float] = (-0.12, -0.05)
    pusher_start_xy_m: tuple[float, float] = (0.50, 0.30)   # behind the object, beside the table
    pusher_start_jitter_m: float = 0.02      # uniform +/- jitter of the start, per episode
    pusher_height_m: float = 0.015           # TCP height above the table (fingertips)
    neutral_yaw_rad: float = 0.0             # hand yaw with theta = 0 (fingers' long side along y)
    yaw_limit_rad: float = 1.5               # |theta| clipped here
    # End-effector target workspace (clipped every step), m, base frame.
    ee_x_range_m: tuple[float, float] = (0.30, 0.70)
    ee_y_range_m: tuple[float, float] = (-0.30, 0.40)
    # Object workspace: leaving it is a failure termination, m, base frame.
    object_x_range_m: tuple[float, float] = (0.30, 0.72)
    object_y_range_m: tuple[float, float] = (-0.30, 0.40)

    reward: RewardName = "contact"
    # Cost of a failure termination (object left the workspace). All per-step rewards are
    # negative (contact: <= 0; reaching: in (-2, -1]), so without a cost ending an episode
    # early would look attractive. -200 = -2 / (1 - 0.99): as bad as the worst reaching reward
    # forever. Ablation in BENCHMARKS.md.
    failure_penalty: float = -200.0
    success_bonus: float = 0.0               # the paper has none
    # Training only, our addition, off by default (0 = the paper): an episode ends as a success
    # only within ``success_radius_m - success_margin_m`` (m) of the target, so that the learner
    # aims inside the 2 cm radius instead of at its edge. Why: most of the family policies'
    # time-outs on eval07_irregular and eval09_T end 2.1-4.6 cm from the target with the object
    # at rest, as if the radius's edge looked done. Measured (BENCHMARKS.md "A tighter training
    # radius", 5 mm, two seeds): alone, level from the home start and no fewer stalls; with
    # eval.py --explore-when-stalled, more of the stalls break than without the margin
    # (``checkpoints/contact_family_anywhere`` trained with it). eval.py and the robot loop
    # always judge success at ``success_radius_m`` (``for_evaluation``; eval reports record the
    # policy's margin as ``policy_success_margin_m``); the learner's own per-epoch evaluation
    # runs the training task, so it judges at the tighter radius.
    success_margin_m: float = 0.0
    # Potential-based progress shaping (Ng et al., 1999), our addition, off by default:
    # + k * (d2_prev - gamma * d2) per step with Phi(s) = -k * d2 and Phi(terminal) = 0.
    # It leaves the optimal policy of the paper's reward unchanged and gives the learner a
    # dense signal for moving the object toward the target, which Eq. 6 lacks (leaning on the
    # object scores as well as pushing it). k in reward per metre; gamma must be SAC's discount.
    progress_shaping_per_m: float = 0.0
    # The same for the pusher's distance to the object (d1, Eq. 4), our addition, off by default:
    # + k * (d1_prev - gamma * d1), Phi(s) = -k * d1, Phi(terminal) = 0. The reach branch
    # exp(-d1) - 2 is nearly flat over the table: a 2 cm step toward the object changes it by
    # ~0.016 at 20 cm away (k = 20 pays 0.4 for the same step), and 8 of the 18 stalls of the family
    # policy on a long T are a pusher that slid off the object and ended 18-49 cm away against
    # the workspace clip (BENCHMARKS.md, nineteenth session). Potential-based, it changes no
    # optimal policy; it only tells the learner sooner. k in reward per metre.
    reach_shaping_per_m: float = 0.0
    shaping_discount: float = 0.99
    # Floor of Eq. 6's contact branch (our addition, off by default: None = the paper). On shapes
    # with a long lever arm (L shapes, an offset CoM) -theta - 30*d3 is -1.5 to -4 per step
    # for a clumsy first touch, worse than hovering beside the object (exp(-d1) - 2 >= -1.3), so
    # a learner on a family of shapes learns to avoid contact. A floor of -1 (the reach
    # branch's best value) makes touching never worse than hovering; the clipped amount is
    # logged as the ``contact_floor`` term.
    contact_reward_floor: float | None = None
    # Contact decoding: a sensor slot counts as touching above this normal force, N.
    contact_force_threshold_n: float = 1e-3
    # The simulated arm's joint motion generator (pushjax.servo): per physics substep the
    # servo reference moves toward the IK target within Franka's joint velocity and
    # acceleration limits, with velocity feed-forward. "synchronized" (default since
    # 2026-12-18): every joint in step, on the straight joint-space line, as the real robot's
    # time-synchronized generator (franky / Ruckig) moves; the pusher holds its height within
    # ~1 mm. "velocity_acceleration" (every checkpoint before): each joint limited alone; the
    # pusher leaves its height by up to ~18 mm on the way (BENCHMARKS.md "The arm did not hold
    # the pusher's height").
    # "velocity": velocity limits only; "step": jumps to the target (the arm before 2026-12-15).
    # A checkpoint stores its own profile; eval.py --servo-profile runs it on another.
    servo_profile: Literal["velocity", "velocity_acceleration", "synchronized", "step"] = "synchronized"
    # IK (JAX damped least squares).
    ik_iterations: int = 3
    ik_damping: float = 1e-2
    ik_posture_gain: float = 0.05

    @property
    def control_dt(self) -> float:
        """Seconds per control step."""
        return 1.0 / self.control_hz

    @property
    def observation_size(self) -> int:
        return 7 + 2 * self.randomize_target + 2 * self.observe_object_yaw + self.observe_object_shape

    @property
    def action_size(self) -> int:
        return 3

    def for_evaluation(self) -> "TaskConfig":
        """This task as every evaluation runs it: success judged at ``success_radius_m`` (a
        training ``success_margin_m`` removed), everything else unchanged."""
        return dataclasses.replace(self, success_margin_m=0.0)

    def validate(self) -> "TaskConfig":
        if self.reward not in RewardNames:
            raise ConfigError(f"unknown reward {self.reward!r}; choose one of {', '.join(RewardNames)}")
        if self.max_steps < 1:
            raise ConfigError(f"max_steps must be >= 1, got {self.max_steps}")
        if self.servo_profile not in SERVO_PROFILES:
            raise ConfigError(f"unknown servo_profile {self.servo_profile!r}; choose one of {', '.join(SERVO_PROFILES)}")
        if not 0 <= self.observe_object_shape <= MAX_SHAPE_DIRECTIONS:
            raise ConfigError(f"observe_object_shape (directions of the shape descriptor) must be 0 (off) to "
                              f"{MAX_SHAPE_DIRECTIONS}, got {self.observe_object_shape}")
        if not (math.isfinite(self.progress_shaping_per_m) and self.progress_shaping_per_m >= 0):
            raise ConfigError(f"progress shaping must be a finite number >= 0, got {self.progress_shaping_per_m}")
        if not (math.isfinite(self.reach_shaping_per_m) and self.reach_shaping_per_m >= 0):
            raise ConfigError(f"reach shaping must be a finite number >= 0, got {self.reach_shaping_per_m}")
        for name in ("failure_penalty", "success_bonus", "contact_reward_floor"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise ConfigError(f"{name} must be a finite number, got {value}")
        lo, hi = PUSHER_HEIGHT_RANGE_M
        if not (math.isfinite(self.pusher_height_m) and lo <= self.pusher_height_m <= hi):
            raise ConfigError(f"pusher height (pusher_height_m, --pusher-height) must be {lo}-{hi} m above the "
                              f"table (the pusher does not collide with the table; above {100 * hi:g} cm it would "
                              f"miss the faces of the 4 cm tall objects), got {self.pusher_height_m}")
        for name in ("max_dxy_m", "max_dyaw_rad", "success_radius_m", "control_hz"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ConfigError(f"{name} must be a finite number > 0, got {getattr(self, name)}")
        if not (math.isfinite(self.success_margin_m) and 0 <= self.success_margin_m < self.success_radius_m):
            raise ConfigError(f"success_margin_m (--success-margin) must be >= 0 m and below the "
                              f"{self.success_radius_m} m success radius (training ends episodes within "
                              f"radius - margin), got {self.success_margin_m}")
        return self


@dataclass(frozen=True)
class EnvConfig:
    """Which scene, which physics backend, which task."""

    object_name: str = TRAINING_OBJECT       # a built-in name, or None with object_xml
    object_xml: str | None = None            # path to a user object file (overrides the name)
    impl: Literal["auto", "jax", "warp"] = "auto"  # auto: warp where warp-lang imports, else jax
    # Train on a family of procedural shapes (pushjax.shapes.FAMILIES) instead of
    # one object: family_count shapes drawn with family_seed, one chosen per episode (MJX only).
    object_family: str | None = None
    family_count: int = 10
    family_seed: int = 0
    task: TaskConfig = field(default_factory=TaskConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)


@dataclass(frozen=True)
class SACConfig:
    """Soft Actor-Critic hyperparameters; defaults are the paper's (section 3.4)."""

    batch_size: int = 100                    # paper
    learning_rate: float = 1e-3              # paper
    replay_buffer_size: int = 1_000_000      # paper
    discount: float = 0.99                   # paper
    tau: float = 0.005                       # paper: polyak 0.995 -> tau = 1 - 0.995
    alpha: float | None = 0.2                # paper: fixed 0.2; None = learned ("auto")
    grad_updates_per_step: int = 1
    hidden_sizes: tuple[int, ...] = (256, 256)
    min_replay_size: int = 1000
    normalize_observations: bool = True
    reward_scaling: float = 1.0
    # Not in the paper. LayerNorm after each hidden layer of the critics (Brax's
    # q_network_layer_norm), a common remedy for late critic over-estimation; measured as an
    # ablation of the post-peak collapse (BENCHMARKS.md).
    critic_layer_norm: bool = False
    # Not in the paper (pushjax learner only; Brax's sac.train has none of these).
    alpha_init: float = 1.0                  # learned alpha's start (alpha = None); Brax: 1.0
    target_entropy: float | None = None      # learned alpha's target; None: -0.5 * action_size (Brax)
    weight_decay: float = 0.0                # > 0: AdamW with this decoupled weight decay
    # n-step returns (FastTD3 uses 1-3): the critic's target sums n rewards of one environment's
    # own next transitions, cut at an episode end, then bootstraps; 1 = one-step SAC (the paper).
    # The prefill is raised to n vectorized steps if --min-replay is smaller.
    n_step: int = 1
    # Scripted exploration (our addition, off: 0): in training, this fraction of each device's
    # environments acts with the scripted reference pusher (pushjax.scripted: to the stand-off
    # point behind the object, then along the object->target line; it reads only Eq. 4 and the
    # target) plus Gaussian noise of std demo_noise (in action units, clipped to [-1, 1]),
    # for the first demo_steps env steps (0: the whole run). SAC is off-policy: those transitions
    # train the critics and the actor like the others; evaluation always runs the actor. The
    # training episodes' figures (train_success_rate) then include the scripted ones.
    demo_fraction: float = 0.0
    demo_noise: float = 0.3
    demo_steps: int = 0
    # Actor delay (our addition, off: 0): no actor (nor learned-alpha) updates for the first
    # actor_delay_steps env steps of the run, prefill included; the critics train as usual. For
    # fine-tuning from a policy-only checkpoint (--init-from, pushjax.training.warm_start): the
    # critics start fresh, and an actor steered by untrained critics unlearns the warm policy.
    actor_delay_steps: int = 0
    # Behaviour-cloning anchor (our addition, off: 0): with --init-from, the actor loss adds
    # bc_weight * the squared Euclidean distance between the actor's mode and the source actor's
    # mode (tanh-squashed actions, each in [-1, 1]; summed over the 3 components, averaged over the
    # minibatch observations): TD3+BC's term, with the frozen source policy (and its normalizer)
    # as the data. It keeps a fine-tune near its source while fresh critics learn; the SAC terms
    # (alpha * log pi - Q) are in reward units, so the weight is relative to the size of Q. The
    # logged actor loss includes it.
    bc_weight: float = 0.0


def check_yaw_range(yaw_range, option: str) -> None:
    """Raise ConfigError (one line naming ``option``) unless ``yaw_range`` = (LO, HI) rad is a
    finite range with LO <= HI <= LO + 2 pi (train.py --object-yaw-range, eval.py --yaw-range)."""
    lo, hi = yaw_range
    if not (math.isfinite(lo) and math.isfinite(hi) and lo <= hi <= lo + 2 * math.pi + 1e-3):
        raise ConfigError(f"{option} takes LO HI (rad) with LO <= HI <= LO + 2 pi (e.g. -3.1416 3.1416: "
                          f"every orientation), got {lo} {hi}")


def check_pusher_start(fraction: float, option: str) -> None:
    """Raise ConfigError (one line naming ``option``) unless the fraction of episodes whose
    pusher starts anywhere is in [0, 1] (train.py and eval.py --pusher-start-anywhere)."""
    if not (math.isfinite(fraction) and 0.0 <= fraction <= 1.0):
        raise ConfigError(f"{option} takes the fraction of episodes (0 to 1) whose pusher starts anywhere "
                          f"in the workspace, got {fraction}")


@dataclass(frozen=True)
class StallExplorationConfig:
    """Sampled actions once a deterministic policy has stalled (not in the paper; evaluation and
    deployment only, ``pushjax.stall_exploration``).

    A trained actor runs at the mode of its tanh-Gaussian. Where that mode is a fixed point (the
    pusher at rest beside the object, or pushing into the workspace clip, the object short of
    the target) the episode times out. With this on, once the object has moved less than
    ``move_m`` over the last ``steps`` control steps, and the pusher has come no closer to it than
    ``move_m`` (not an approach), while the object is farther than the success radius from the
    target, the action is drawn from the policy's own distribution instead of its mode, until
    the object moves or the pusher closes in again. The defaults were chosen before any
    measurement (0.25 s at 20 Hz; 2 mm, 40 % of the stall detector's 5 mm) and measured on the
    validation and evaluation sets (BENCHMARKS.md "Sampled actions at stalls").

    A second trigger, slow progress (2026-12-18): over the last ``progress_steps`` control steps
    the object came closer to the target by less than ``progress_m`` (d2) and the pusher came no
    closer to the object than ``progress_m`` (d1). It catches the push / back-off cycle in which
    the object creeps a millimetre a cycle, never still for ``steps`` steps (BENCHMARKS.md "A
    second stall trigger: slow progress"). ``progress_steps = 0`` turns it off (every report
    before 2026-12-18). 1 cm and a first window of 10 steps were chosen before any measurement;
    the window of 5 was then chosen on the validation set among 5, 10 and 20 (rule in NOTES.md).
    With it any push that moves the object less than 2 mm a step toward the target samples too,
    not only the cycle.
    """

    steps: int = 5          # control steps the object must have been still (5 = 0.25 s at 20 Hz)
    move_m: float = 0.002   # m: "still" is less than this from where it is now, over those steps
    temperature: float = 1.0  # scale of the policy's own pre-tanh standard deviation (1: as trained)
    progress_steps: int = 5   # control steps of the slow-progress window (5 = 0.25 s; 0: off)
    progress_m: float = 0.01  # m: "slow" is closing by less than this over that window (d2 and d1)

    def validate(self) -> "StallExplorationConfig":
        if isinstance(self.steps, bool) or not (isinstance(self.steps, int) and self.steps >= 1):
            raise ConfigError(f"stall exploration needs steps >= 1 control step, got {self.steps}")
        if not (math.isfinite(self.move_m) and self.move_m > 0):
            raise ConfigError(f"stall exploration needs move_m > 0 m, got {self.move_m}")
        if not (math.isfinite(self.temperature) and self.temperature > 0):
            raise ConfigError(f"stall exploration needs temperature > 0, got {self.temperature}")
        if isinstance(self.progress_steps, bool) or not (isinstance(self.progress_steps, int)
                                                         and self.progress_steps >= 0):
            raise ConfigError(f"stall exploration needs progress_steps >= 0 control steps (0: off), "
                              f"got {self.progress_steps}")
        if not (math.isfinite(self.progress_m) and self.progress_m > 0):
            raise ConfigError(f"stall exploration needs progress_m > 0 m, got {self.progress_m}")
        return self


@dataclass(frozen=True)
class TrainConfig:
    """A whole training run."""

    env: EnvConfig = field(default_factory=EnvConfig)
    sac: SACConfig = field(default_factory=SACConfig)
    num_envs: int = 64
    total_steps: int = 3_000_000             # paper: 150 epochs x 20,000 steps
    epochs: int = 150                        # paper: one evaluation per epoch
    eval_episodes: int = 50                  # paper: 50 evaluation episodes per epoch
    seed: int = 0
    devices: int | None = None               # None: all local devices
    # "pushjax": pushjax.training.learner (one compiled program for prefill, training and
    # evaluation); "brax": Brax's own sac.train, the design card's reference, for comparison.
    algo: Literal["pushjax", "brax"] = "pushjax"
    # pushjax learner: vectorized environment steps per call of the compiled program (progress
    # and Ctrl-C are seen between calls); evaluations run ceil(max_steps / this) calls.
    steps_per_call: int = 20
    save_replay_buffer: bool = False         # pushjax learner: RUN/last also holds the buffer
    # RUN/epochs/NNN/: every evaluated epoch's policy (policy-only, ~0.1 MB each), so that a
    # checkpoint can be chosen on held-out shapes afterwards (eval.py --compare RUN/epochs/*):
    # the training family's own success ranks checkpoints poorly (BENCHMARKS.md, issue 17).
    keep_epochs: bool = False
    # pushjax learner: a checkpoint directory whose networks this run starts from (fine-tuning;
    # pushjax.training.warm_start says what carries over); None: fresh networks.
    init_from: str | None = None

    def validate(self) -> "TrainConfig":
        self.env.task.validate()
        if self.env.object_family is not None:
            from pushjax.shapes import FAMILIES  # noqa: PLC0415

            if self.env.object_family not in FAMILIES:
                raise ConfigError(f"unknown --object-family {self.env.object_family!r}; choose one of "
                                  f"{', '.join(FAMILIES)}")
            if self.env.family_count < 1:
                raise ConfigError(f"--family-count must be >= 1, got {self.env.family_count}")
            if self.env.family_seed < 0:
                raise ConfigError(f"--family-seed must be >= 0, got {self.env.family_seed}")
        check_yaw_range(self.env.randomization.object_yaw_range_rad, "--object-yaw-range")
        rand = self.env.randomization
        check_pusher_start(rand.pusher_start_anywhere_fraction, "--pusher-start-anywhere")
        if not (math.isfinite(rand.pusher_start_clearance_m) and rand.pusher_start_clearance_m >= 0.0):
            raise ConfigError(f"pusher_start_clearance_m must be a finite distance >= 0 m, got "
                              f"{rand.pusher_start_clearance_m}")
        if self.num_envs < 1:
            raise ConfigError(f"--num-envs must be >= 1, got {self.num_envs}")
        if self.epochs < 1:
            raise ConfigError(f"--epochs must be >= 1, got {self.epochs}")
        if self.total_steps < self.epochs:
            raise ConfigError(f"--total-steps ({self.total_steps}) must be >= --epochs ({self.epochs})")
        if self.sac.batch_size < 1 or self.sac.grad_updates_per_step < 1:
            raise ConfigError("batch size and gradient updates per step must be >= 1")
        if self.sac.alpha is not None and not (math.isfinite(self.sac.alpha) and self.sac.alpha >= 0):
            raise ConfigError(f"--alpha must be a finite number >= 0 or 'auto', got {self.sac.alpha}")
        if not 0.0 < self.sac.discount <= 1.0 or not 0.0 < self.sac.tau <= 1.0:
            raise ConfigError(f"--discount and --tau must be in (0, 1], got {self.sac.discount} and {self.sac.tau}")
        if not (math.isfinite(self.sac.learning_rate) and self.sac.learning_rate > 0):
            raise ConfigError(f"--learning-rate must be a finite number > 0, got {self.sac.learning_rate}")
        if self.algo not in ("pushjax", "brax"):
            raise ConfigError(f"unknown --algo {self.algo!r}; choose pushjax or brax")
        if self.steps_per_call < 1:
            raise ConfigError(f"steps_per_call must be >= 1, got {self.steps_per_call}")
        if self.sac.batch_size > self.sac.replay_buffer_size:
            raise ConfigError(f"--batch-size ({self.sac.batch_size}) is larger than --buffer-size "
                              f"({self.sac.replay_buffer_size})")
        if not (math.isfinite(self.sac.alpha_init) and self.sac.alpha_init > 0):
            raise ConfigError(f"--alpha-init must be a finite number > 0, got {self.sac.alpha_init}")
        if not (math.isfinite(self.sac.weight_decay) and self.sac.weight_decay >= 0):
            raise ConfigError(f"--weight-decay must be a finite number >= 0, got {self.sac.weight_decay}")
        if self.sac.target_entropy is not None and not math.isfinite(self.sac.target_entropy):
            raise ConfigError(f"--target-entropy must be a finite number, got {self.sac.target_entropy}")
        if not 1 <= self.sac.n_step <= self.env.task.max_steps:
            raise ConfigError(f"--n-step must be in [1, --max-steps = {self.env.task.max_steps}], got {self.sac.n_step}")
        if not (0.0 <= self.sac.demo_fraction <= 1.0 and math.isfinite(self.sac.demo_noise)
                and self.sac.demo_noise >= 0 and self.sac.demo_steps >= 0):
            raise ConfigError(f"--demo-fraction must be in [0, 1], --demo-noise and --demo-steps >= 0; got "
                              f"{self.sac.demo_fraction}, {self.sac.demo_noise}, {self.sac.demo_steps}")
        if not 0 <= self.sac.actor_delay_steps < self.total_steps:
            raise ConfigError(f"--actor-delay must be >= 0 env steps and below --total-steps ({self.total_steps}: "
                              f"the actor would never train), got {self.sac.actor_delay_steps}")
        if not (math.isfinite(self.sac.bc_weight) and self.sac.bc_weight >= 0):
            raise ConfigError(f"--bc-weight must be a finite number >= 0, got {self.sac.bc_weight}")
        if self.sac.bc_weight and self.init_from is None:
            raise ConfigError("--bc-weight anchors the actor to an --init-from checkpoint's policy: "
                              "add --init-from CHECKPOINT, or drop --bc-weight")
        if max(self.sac.demo_steps, self.total_steps) >= 2**31:
            raise ConfigError("--total-steps and --demo-steps must be below 2**31 env steps (int32 step counters)")
        if self.algo == "brax":
            brax_lacks = [name for name, value, default in (
                ("--alpha-init", self.sac.alpha_init, 1.0), ("--target-entropy", self.sac.target_entropy, None),
                ("--weight-decay", self.sac.weight_decay, 0.0), ("--save-replay-buffer", self.save_replay_buffer, False),
                ("--n-step", self.sac.n_step, 1), ("--demo-fraction", self.sac.demo_fraction, 0.0),
                ("--init-from", self.init_from, None), ("--actor-delay", self.sac.actor_delay_steps, 0),
                ("--bc-weight", self.sac.bc_weight, 0.0))
                if value != default]
            if brax_lacks:
                raise ConfigError(f"--algo brax has no {', '.join(brax_lacks)} (Brax's sac.train lacks "
                                  "the setting); drop it or use --algo pushjax")
        task = self.env.task
        shaped = task.progress_shaping_per_m or task.reach_shaping_per_m
        if shaped and abs(task.shaping_discount - self.sac.discount) > 1e-12:
            raise ConfigError(f"shaping_discount ({task.shaping_discount}) must equal the SAC discount "
                              f"({self.sac.discount}) for the shaping to leave the optimal policy unchanged")
        return self


def to_dict(cfg) -> dict:
    """A JSON-ready dict of any config dataclass (tuples become lists)."""
    return dataclasses.asdict(cfg)


def _build(cls, data: dict):
    kwargs = {}
    hints = {f.name: f for f in dataclasses.fields(cls)}
    for key, value in data.items():
        if key not in hints:
            continue  # tolerate keys from newer versions
        sub = {"env": EnvConfig, "sac": SACConfig, "task": TaskConfig,
               "randomization": RandomizationConfig}.get(key)
        if sub is not None:
            if not isinstance(value, dict):
                raise TypeError(f"{cls.__name__}.{key} must be a mapping of {sub.__name__}'s fields, "
                                f"got {type(value).__name__}")
            value = _build(sub, value)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[key] = value
    return cls(**kwargs)


def train_config_from_dict(data: dict) -> TrainConfig:
    """Inverse of ``to_dict`` for a TrainConfig (checkpoints store it this way)."""
    return _build(TrainConfig, data)
