"""Train the pushing policy with SAC on the MJX environment.

  python train.py                               # the measured best recipe (preset fast)
  python train.py --num-envs 64                 # the same with 64 environments
  python train.py --preset paper                # the paper's settings (Eq. 6 alone, UTD 1, 3M steps)
  python train.py --preset smoke                # a CPU run of a few minutes
  python train.py --algo brax                   # Brax's own sac.train (the reference learner)
  python train.py --reward baseline --seed 1
  python train.py --resume runs/contact-s0      # continue a killed run
  python train.py --resume runs/contact-s0 --total-steps 960000 --epochs 12   # extend a finished one
  python train.py --object-family train-stratified ... --init-from runs/fam-s0/last   # fine-tune on new shapes
  python train.py --preset fast --seed 3 --print-config   # show the configuration, train nothing

Options default to the preset (fast unless --preset names another); where a preset is
silent, to the paper's value (SAC: batch 100, lr 1e-3, buffer 1e6, discount 0.99, polyak
0.995, alpha 0.2; 150 epochs x 20,000 steps; 50 evaluation episodes per epoch); the help
below gives the paper's values. Options given on the command line override the preset.
Options must be spelled out (--num-env is an error, not --num-envs). Ctrl-C stops a run at
once (exit code 130) and says how to resume it. A progress bar with an ETA runs within each
epoch (off with --quiet); TensorBoard logs are in RUN/tensorboard.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import pathlib
import signal
import socket
import sys
import threading
import time
from typing import Callable

PROCESS_START = time.time()  # metrics' wall_s counts from here: imports, model load, compile, training

from pushjax.cli_args import (EXIT_INTERRUPTED, EXIT_USAGE, Parser, add_object, add_out, add_seed,  # noqa: E402
                              finite_nonneg_float, positive_int, seed_int)
from pushjax.training.presets import DEFAULT_PRESET, PRESETS, UTD_ONE  # noqa: E402  (config only: no JAX)
from pushjax.config import PUSHER_HEIGHT_RANGE_M, SERVO_PROFILES, TaskConfig  # noqa: E402  (config only: no JAX)


def _alpha(text: str):
    if text == "auto":
        return "auto"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--alpha takes a number or 'auto', not {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError("--alpha must be >= 0")
    return value


def _sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--hidden takes sizes like 256,256, not {text!r}") from None
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError("--hidden sizes must be >= 1")
    return sizes


def parser() -> argparse.ArgumentParser:
    # Parser: no abbreviations (a misspelt --num-env is an error, never --num-envs), one-line errors.
    p = Parser(prog="train.py", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--preset", choices=sorted(PRESETS), default=None,
                   help="a bundle of settings: fast (the measured best recipe, default), paper (the paper's "
                        "settings, UTD 1), smoke (CPU, minutes)")
    p.add_argument("--reward", choices=("contact", "baseline"), default="contact",
                   help="contact: paper Eq. 6 (default); baseline: paper Eq. 7")
    add_object(p, what="training object")
    p.add_argument("--object-family", metavar="NAME",
                   help="train on a family of procedural shapes instead (pushjax.shapes: train, "
                        "train-stratified, train-stable (recommended), train-broad (longer, thinner L's and T's), "
                        "train-slivers (train-broad with narrow irregulars that may topple), "
                        "train-slivers-inertia (the same shapes, each with its own inertia); eval and eval-inertia "
                        "are the evaluation families), "
                        "one drawn per episode")
    p.add_argument("--family-count", type=positive_int, help="shapes in the family (default 10)")
    p.add_argument("--family-seed", type=seed_int, metavar="SEED",
                   help="seed of the family's shape draw (default 0; pushjax.shapes.generate), independent "
                        "of --seed")
    p.add_argument("--object-yaw-range", type=float, nargs=2, metavar=("LO", "HI"),
                   help="initial object yaw of each training episode, rad (Table 1: -0.15 0.15; -3.1416 "
                        "3.1416: every orientation of a shape); evaluation keeps Table 1's")
    p.add_argument("--pusher-start-anywhere", type=float, metavar="F",
                   help="in this fraction of the episodes (0 to 1) the pusher starts anywhere in the workspace, "
                        "its centre >= 3 cm outside the object's bounding circle, instead of the task's start "
                        "(default 0, the paper's; "
                        "RandomizationConfig); the per-epoch evaluation draws the same, eval.py keeps the task's")
    p.add_argument("--num-envs", type=positive_int, help="parallel environments (paper: 64)")
    p.add_argument("--total-steps", type=positive_int, help="environment steps in all (default 3,000,000)")
    p.add_argument("--epochs", type=positive_int, help="epochs; one evaluation after each (default 150)")
    p.add_argument("--eval-episodes", type=positive_int, help="evaluation episodes per epoch (default 50)")
    add_seed(p, what="networks, episodes and exploration")
    add_out(p, what="run directory (default runs/<reward>-s<seed>-<time>)")
    p.add_argument("--resume", type=pathlib.Path, metavar="DIR",
                   help="continue the run in DIR from its last checkpoint (learner state restored); "
                        "only --total-steps / --epochs (to extend it) and --impl may change")
    p.add_argument("--init-from", type=pathlib.Path, metavar="CHECKPOINT",
                   help="fine-tune: a new run (its own options, step 0, empty buffer) whose networks start "
                        "from CHECKPOINT (runs/X/last: actor, critics, normalizer; a policy-only one: "
                        "actor and normalizer); same observation options and --hidden (pushjax learner; "
                        "README)")
    g = p.add_argument_group("SAC (defaults: the preset; in brackets: the paper)")
    g.add_argument("--batch-size", type=positive_int, help="minibatch size (paper 100)")
    g.add_argument("--learning-rate", "--lr", type=float, help="Adam learning rate (paper 1e-3)")
    g.add_argument("--buffer-size", type=positive_int, help="replay buffer size (paper 1e6)")
    g.add_argument("--discount", type=float, help="discount gamma (paper 0.99)")
    g.add_argument("--tau", type=float, help="target-network rate; polyak = 1 - tau (paper 0.005)")
    g.add_argument("--alpha", type=_alpha, default=None,
                   help="entropy coefficient: a number (paper: 0.2, fixed) or 'auto' (learned, Brax's default)")
    g.add_argument("--grad-updates-per-step", type=positive_int, help="gradient updates per vectorized environment step (paper preset: = --num-envs, "
                        "one update per environment step)")
    g.add_argument("--hidden", type=_sizes, help="hidden layer sizes for actor and critics (256,256)")
    g.add_argument("--min-replay", type=positive_int, help="transitions collected before learning (1000)")
    g.add_argument("--critic-layer-norm", action="store_true", default=None,
                   help="LayerNorm in the critics' hidden layers (not in the paper; off)")
    g.add_argument("--alpha-init", type=float, help="learned alpha's initial value (with --alpha auto; 1.0)")
    g.add_argument("--target-entropy", type=float, help="learned alpha's entropy target (-0.5 x action size)")
    g.add_argument("--weight-decay", type=float, help="AdamW decoupled weight decay (0: Adam)")
    g.add_argument("--n-step", type=positive_int, metavar="N",
                   help="n-step returns for the critic (1: one-step SAC, the paper; pushjax learner)")
    g.add_argument("--demo-fraction", type=float, metavar="F",
                   help="scripted exploration: this fraction of the training environments acts with the "
                        "scripted pusher plus noise (0: none, the paper; pushjax learner; see SACConfig)")
    g.add_argument("--demo-noise", type=float, metavar="STD",
                   help="std of the Gaussian noise on the scripted actions, action units (default 0.3)")
    g.add_argument("--demo-steps", type=int, metavar="N",
                   help="scripted exploration only for the first N env steps (default 0: the whole run)")
    g.add_argument("--actor-delay", type=int, metavar="N",
                   help="no actor (nor learned-alpha) updates for the first N env steps, prefill included: "
                        "critics only (default 0); for --init-from a policy-only checkpoint, whose critics start fresh")
    g.add_argument("--bc-weight", type=float, metavar="W",
                   help="with --init-from: add W x the squared distance between the actor's mode action and the "
                        "source policy's to the actor loss (TD3+BC's term; default 0: off)")
    g.add_argument("--algo", choices=("pushjax", "brax"), default=None,
                   help="pushjax: our learner, one compiled program (default); brax: Brax's sac.train, "
                        "the reference, for comparison")
    g.add_argument("--steps-per-call", type=positive_int,
                   help="vectorized env steps per call of the compiled program (pushjax learner; 20)")
    g.add_argument("--save-replay-buffer", action="store_true", default=None,
                   help="keep the replay buffer in RUN/last, so --resume continues with it (pushjax learner)")
    g.add_argument("--keep-epochs", action="store_true", default=None,
                   help="also keep every evaluated epoch's policy in RUN/epochs/NNN/ (pushjax learner: "
                        "000 is the policy before training), to choose one on held-out shapes afterwards: "
                        "eval.py --compare RUN/epochs/* --object-xml ...")
    t = p.add_argument_group("task choices (the paper is silent; see README)")
    t.add_argument("--failure-penalty", type=float, help="reward when the object leaves the workspace (-200)")
    t.add_argument("--max-steps", type=positive_int, help="step limit per episode (100 = 5 s)")
    t.add_argument("--progress-shaping", type=float, metavar="K",
                   help="potential-based progress term K*(d2_prev - gamma*d2), reward per metre "
                        "(paper: none, 0; fast preset: 30). Leaves the optimal policy unchanged")
    t.add_argument("--reach-shaping", type=float, metavar="K",
                   help="potential-based reach term K*(d1_prev - gamma*d1) on the pusher-object distance, "
                        "reward per metre (paper: none, 0): pulls a pusher that slid off the object back to it")
    t.add_argument("--contact-floor", type=float, metavar="R",
                   help="lowest reward of Eq. 6's contact branch (paper: none; -1 makes touching never "
                        "worse than hovering, for families of shapes with long lever arms)")
    t.add_argument("--success-bonus", type=float,
                   help="reward on the step that reaches the target (paper: none, 0; fast preset: see README)")
    t.add_argument("--success-margin", type=finite_nonneg_float, metavar="M",
                   help="end training episodes as successes only within the success radius (2 cm) less M metres "
                        "(paper: 0; e.g. 0.005), so the policy aims inside it; eval.py and deploy judge at the radius")
    t.add_argument("--randomize-target", action="store_true", default=None,
                   help="a new target per episode over the table region of TaskConfig.target_*_range_m; "
                        "the observation then ends with the target [tx, ty] (9 values)")
    t.add_argument("--observe-object-yaw", action="store_true", default=None,
                   help="append [cos, sin] of the object's yaw to the observation (paper: no; for "
                        "families of shapes, whose faces the policy cannot see otherwise)")
    t.add_argument("--observe-object-shape", type=int, metavar="K",
                   help="append the object's shape descriptor: its footprint's extent from the centre of "
                        "mass in K base-frame directions, m (paper: no, 0; e.g. 8; pushjax.footprint)")
    t.add_argument("--pusher-height", type=float, metavar="M",
                   help=f"TCP (fingertip) height above the table, m ({TaskConfig().pusher_height_m}; "
                        f"{PUSHER_HEIGHT_RANGE_M[0]}-{PUSHER_HEIGHT_RANGE_M[1]}): lower pushes tip tall, narrow "
                        "objects less (BENCHMARKS.md \"The arm did not hold the pusher's height\")")
    t.add_argument("--servo-profile", choices=SERVO_PROFILES,
                   help="the simulated arm's joint motion generator (pushjax.servo; default "
                        f"{TaskConfig().servo_profile}): synchronized moves every joint in step and holds the "
                        "pusher's height; velocity_acceleration (every checkpoint before 2026-12-18) limits each "
                        "joint alone, and the pusher leaves its height by up to ~18 mm on the way")
    t.add_argument("--impl", choices=("auto", "jax", "warp"), default="auto",
                   help="MJX physics backend (auto: warp if installed, else jax)")
    p.add_argument("--devices", type=positive_int, help="local devices to use (default: all)")
    p.add_argument("--quiet", action="store_true", help="no per-epoch progress lines")
    p.add_argument("--print-config", action="store_true",
                   help="print the resolved configuration as JSON (the 'config' of RUN/config.json and of "
                        "checkpoints) and exit without training")
    p.add_argument("--no-compile-cache", action="store_true",
                   help="on a GPU, do not keep compiled programs in ~/.cache/pushjax/xla ($PUSHJAX_JAX_CACHE or "
                        "$JAX_COMPILATION_CACHE_DIR; PUSHJAX_JAX_CACHE=0 turns it off everywhere)")
    return p


def build_config(args):
    """The TrainConfig of a command line: the preset (``pushjax.training.presets``) with every
    option given replacing its field."""
    from pushjax.config import EnvConfig  # noqa: PLC0415

    name = args.preset or DEFAULT_PRESET
    base = PRESETS[name]
    pick = lambda cli, default: cli if cli is not None else default  # noqa: E731
    sac_b, task_b = base.sac, base.env.task
    alpha = {None: sac_b.alpha, "auto": None}.get(args.alpha, args.alpha)
    num_envs = pick(args.num_envs, base.num_envs)
    updates = args.grad_updates_per_step
    if updates is None:
        updates = num_envs if name in UTD_ONE else sac_b.grad_updates_per_step
    sac = dataclasses.replace(
        sac_b, batch_size=pick(args.batch_size, sac_b.batch_size),
        learning_rate=pick(args.learning_rate, sac_b.learning_rate),
        replay_buffer_size=pick(args.buffer_size, sac_b.replay_buffer_size),
        discount=pick(args.discount, sac_b.discount), tau=pick(args.tau, sac_b.tau), alpha=alpha,
        grad_updates_per_step=updates, hidden_sizes=pick(args.hidden, sac_b.hidden_sizes),
        min_replay_size=pick(args.min_replay, sac_b.min_replay_size),
        critic_layer_norm=pick(args.critic_layer_norm, sac_b.critic_layer_norm),
        alpha_init=pick(args.alpha_init, sac_b.alpha_init),
        target_entropy=pick(args.target_entropy, sac_b.target_entropy),
        weight_decay=pick(args.weight_decay, sac_b.weight_decay),
        # --algo brax has no n-step returns: a preset's n-step gives way to one-step there
        n_step=pick(args.n_step, 1 if pick(args.algo, base.algo) == "brax" else sac_b.n_step),
        demo_fraction=pick(args.demo_fraction, sac_b.demo_fraction), demo_noise=pick(args.demo_noise, sac_b.demo_noise),
        demo_steps=pick(args.demo_steps, sac_b.demo_steps),
        actor_delay_steps=pick(args.actor_delay, sac_b.actor_delay_steps),
        bc_weight=pick(args.bc_weight, sac_b.bc_weight))
    task = dataclasses.replace(
        task_b, reward=args.reward, failure_penalty=pick(args.failure_penalty, task_b.failure_penalty),
        success_bonus=pick(args.success_bonus, task_b.success_bonus),
        success_margin_m=pick(args.success_margin, task_b.success_margin_m),
        contact_reward_floor=pick(args.contact_floor, task_b.contact_reward_floor),
        progress_shaping_per_m=pick(args.progress_shaping, task_b.progress_shaping_per_m),
        reach_shaping_per_m=pick(args.reach_shaping, task_b.reach_shaping_per_m),
        shaping_discount=sac.discount, max_steps=pick(args.max_steps, task_b.max_steps),
        randomize_target=pick(args.randomize_target, task_b.randomize_target),
        observe_object_yaw=pick(args.observe_object_yaw, task_b.observe_object_yaw),
        observe_object_shape=pick(args.observe_object_shape, task_b.observe_object_shape),
        pusher_height_m=pick(args.pusher_height, task_b.pusher_height_m),
        servo_profile=pick(args.servo_profile, task_b.servo_profile))
    rand = base.env.randomization
    if args.object_yaw_range is not None:
        rand = dataclasses.replace(rand, object_yaw_range_rad=tuple(args.object_yaw_range))
    if args.pusher_start_anywhere is not None:
        rand = dataclasses.replace(rand, pusher_start_anywhere_fraction=float(args.pusher_start_anywhere))
    env = dataclasses.replace(base.env, object_name=args.object, impl=args.impl, task=task, randomization=rand,
                              object_family=args.object_family,
                              family_count=pick(args.family_count, EnvConfig().family_count),
                              family_seed=pick(args.family_seed, EnvConfig().family_seed))
    return dataclasses.replace(
        base, env=env, sac=sac, num_envs=num_envs, total_steps=pick(args.total_steps, base.total_steps),
        epochs=pick(args.epochs, base.epochs), eval_episodes=pick(args.eval_episodes, base.eval_episodes),
        seed=args.seed, devices=args.devices, algo=pick(args.algo, base.algo),
        steps_per_call=pick(args.steps_per_call, base.steps_per_call),
        save_replay_buffer=pick(args.save_replay_buffer, base.save_replay_buffer),
        keep_epochs=pick(args.keep_epochs, base.keep_epochs),
        init_from=None if args.init_from is None else str(args.init_from.resolve()))


def extend_for_resume(cfg, args):
    """--resume keeps the run's configuration; only --total-steps and --epochs may change it
    (to extend a finished run). Other options given with --resume are an error."""
    import dataclasses as dc  # noqa: PLC0415

    from pushjax.config import ConfigError  # noqa: PLC0415

    fresh = parser().parse_args([])
    allowed = {"resume", "total_steps", "epochs", "quiet", "no_compile_cache", "impl", "print_config"}
    extra = [k for k, v in vars(args).items() if k not in allowed and v != getattr(fresh, k)]
    if extra:
        names = ", ".join("--" + k.replace("_", "-") for k in sorted(extra))
        raise ConfigError(f"--resume continues a run with its own configuration; drop {names} "
                          "(only --total-steps and --epochs may extend it)")
    if args.impl != "auto":  # the physics backend may change with the machine
        cfg = dc.replace(cfg, env=dc.replace(cfg.env, impl=args.impl))
    return dc.replace(cfg, total_steps=args.total_steps or cfg.total_steps, epochs=args.epochs or cfg.epochs).validate()


def default_out(cfg) -> pathlib.Path:
    """runs/<reward>-s<seed>-<local time>."""
    return pathlib.Path("runs") / f"{cfg.env.task.reward}-s{cfg.seed}-{time.strftime('%Y%m%d-%H%M%S')}"


def resumed_config(run_dir: pathlib.Path):
    """The TrainConfig of the last checkpoint of a run directory (metadata only: no learner
    state, no environment). Raises ConfigError with a one-line message."""
    from pushjax.config import ConfigError, train_config_from_dict  # noqa: PLC0415
    from pushjax.training import checkpoint as ckpt  # noqa: PLC0415

    if (run_dir / "checkpoint.json").is_file():
        raise ConfigError(f"{run_dir} is a checkpoint; --resume takes the run directory that holds it: "
                          f"--resume {run_dir.parent}")
    if not run_dir.is_dir():
        raise ConfigError(f"--resume {run_dir}: no such run directory")
    if not (run_dir / "last").is_dir():
        if (run_dir / "metrics.jsonl").is_file():
            raise ConfigError(f"--resume {run_dir}: the run stopped before its first checkpoint; nothing to "
                              "resume (start again with another --out)")
        raise ConfigError(f"--resume {run_dir}: not a training run directory (no last/ checkpoint in it)")
    try:
        meta = ckpt.read_meta(run_dir / "last")
        return train_config_from_dict(meta["config"])
    except ckpt.CheckpointError as exc:
        raise ConfigError(str(exc)) from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"checkpoint {run_dir / 'last'}: its configuration does not parse ({exc})") from None


def run_config(args):
    """(validated TrainConfig, run directory) of this command line, building nothing.
    Raises ConfigError (one line) for a bad configuration or a run directory in the way."""
    from pushjax.config import ConfigError  # noqa: PLC0415

    if args.resume is not None:
        cfg = extend_for_resume(resumed_config(args.resume), args)
        from pushjax.training.checkpoint import LEARNER  # noqa: PLC0415

        learner = args.resume / "last" / LEARNER
        if not args.print_config and not learner.is_file():
            raise ConfigError(f"checkpoint {learner.parent}: learner-state file {learner.name} is missing "
                              "(a policy-only checkpoint cannot be resumed)")
        return cfg, args.resume
    if args.object_family is None and (args.family_count is not None or args.family_seed is not None):
        raise ConfigError("--family-count and --family-seed choose the shapes of --object-family NAME: give it "
                          "too, or drop them")
    from pushjax.config import BUILTIN_OBJECTS  # noqa: PLC0415

    if args.object_family is None and args.object not in BUILTIN_OBJECTS and not pathlib.Path(args.object).is_file():
        raise ConfigError(f"--object {args.object}: neither a built-in object ({', '.join(BUILTIN_OBJECTS)}) nor an "
                          "existing object .xml file")
    cfg = build_config(args).validate()
    out = args.out or default_out(cfg)
    if cfg.init_from is not None:  # the checkpoint's metadata, before anything is built
        from pushjax.training import warm_start  # noqa: PLC0415

        warm_start.check(cfg, cfg.init_from)
        note = warm_start.arm_note(cfg, cfg.init_from)
        if note and not args.print_config:
            print(note, file=sys.stderr)
    if args.print_config:
        return cfg, out
    if (out / "last").exists():
        raise ConfigError(f"{out} already holds a run; use --resume {out} or another --out")
    if (out / "metrics.jsonl").exists():  # killed before its first checkpoint: nothing to resume
        raise ConfigError(f"{out} holds the log of a run that stopped before its first checkpoint; "
                          f"use another --out (or delete {out})")
    _check_out(out)
    return cfg, out


RUN_FILES = {"config.json", "metrics.jsonl", "tensorboard", "last", "best", "final", "epochs", ".lock"}  # a run directory's


def _check_out(out: pathlib.Path) -> None:
    """ConfigError unless ``out`` can become this run's directory: missing (created), empty, or
    a run directory (refused below with how to resume); never a file or a folder of other files
    (a run writes config.json and metrics.jsonl there, replacing files of those names)."""
    from pushjax.config import ConfigError  # noqa: PLC0415

    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out} is a file; give a directory for the run")
    for parent in out.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ConfigError(f"--out {out}: {parent} is a file, not a directory")
            if not os.access(parent, os.W_OK | os.X_OK) and not out.exists():
                raise ConfigError(f"--out {out}: cannot create it in {parent} (not writable); choose another --out")
            break
    if out.is_dir():
        if (out / "epochs").is_dir() and any((out / "epochs").iterdir()) and not (out / "last").is_dir():
            raise ConfigError(f"--out {out} holds another run's kept epochs (epochs/), which this run's "
                              "epochs would mix with: give a new or empty directory")
        others = sorted(p.name for p in out.iterdir() if p.name not in RUN_FILES)
        if others:
            shown = ", ".join(others[:3]) + (", ..." if len(others) > 3 else "")
            raise ConfigError(f"--out {out} is a directory of other files ({shown}); give a new or empty "
                              "directory for the run")


def print_config(args) -> int:
    """--print-config: the configuration as JSON on stdout, exactly the ``config`` that
    RUN/config.json and every checkpoint.json hold (``pushjax.config.to_dict``); imports no
    JAX unless --resume has to read a checkpoint."""
    from pushjax.config import ConfigError, to_dict  # noqa: PLC0415

    try:
        cfg, _ = run_config(args)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    print(json.dumps(to_dict(cfg), indent=2))
    return 0


def _remove_if_empty_run(out: pathlib.Path | None) -> None:
    """A run directory this command created and that holds nothing but config.json (and an empty
    TensorBoard log; the run
    failed before training: bad object file, missing warp-lang) is removed again."""
    if out is not None and out.is_dir() and {p.name for p in out.iterdir()} <= {"config.json", "tensorboard", ".lock"}:
        import shutil  # noqa: PLC0415

        shutil.rmtree(out, ignore_errors=True)


def interrupt_message(out: pathlib.Path | None) -> str:
    """What to tell the user after Ctrl-C: how to resume, or that there is nothing to resume."""
    if out is None:
        return "interrupted before the run started"
    if (out / "last" / "checkpoint.json").is_file():
        return f"interrupted: resume with python train.py --resume {out}"
    return (f"interrupted before the first checkpoint of {out}: nothing to resume; "
            f"start again with another --out (or delete {out})")


def family_backend_note(cfg, impl: str | None = None) -> str | None:
    """A note for a family scene on MJX-JAX, else None. ``impl``: the resolved backend (default:
    ``resolve_impl(cfg.env.impl)``, only asked for a family scene). MJX-JAX
    has no broadphase: it runs every parked object's table and pusher pairs at every substep, so a
    family of N shapes costs ~N times one object's collision work (BENCHMARKS.md "A family of 30
    shapes on MJX-JAX": three 30-shape runs on one H200 took 240-252 s for their first
    evaluation; on Warp, ten-shape family runs trained at 2.7k-9.3k env steps/s sharing an H100,
    39k alone)."""
    if cfg.env.object_family is None or cfg.env.family_count < 2:
        return None
    if impl is None:
        from pushjax.mjx_env import resolve_impl  # noqa: PLC0415

        impl = resolve_impl(cfg.env.impl)
    if impl != "jax":
        return None
    return (f"note: a family of {cfg.env.family_count} shapes on MJX-JAX collides every parked shape "
            "at every step (slow); MJX-Warp (--impl warp, pip install 'pushjax[warp]') prunes them")


def _train(args, cfg, out: pathlib.Path):
    """Set up JAX (compile cache, notes on stderr) and run ``sac.train``."""
    from pushjax.training import sac  # noqa: PLC0415
    import jax  # noqa: PLC0415

    from pushjax.compile_cache import enable_compile_cache  # noqa: PLC0415

    cache = enable_compile_cache(disabled=args.no_compile_cache, cpu=False)
    if jax.default_backend() == "cpu" and args.preset != "smoke" and cfg.total_steps > 100_000:
        print(f"note: no GPU found (JAX backend: cpu). {cfg.total_steps:,} steps will take a long time "
              "here; for a run of a few minutes use: python train.py --preset smoke", file=sys.stderr)
    note = family_backend_note(cfg)
    if note:
        print(note, file=sys.stderr)
    print(f"run directory: {out}  (devices: {cfg.devices or jax.local_device_count()} x "
          f"{jax.devices()[0].device_kind}; reward {cfg.env.task.reward}; {cfg.num_envs} envs; "
          f"alpha {'auto' if cfg.sac.alpha is None else cfg.sac.alpha})", file=sys.stderr, flush=True)
    if cache:
        print(f"compile cache: {cache}", file=sys.stderr)
    return sac.train(cfg, out, resume_dir=args.resume, quiet=args.quiet, started_at=PROCESS_START)


def main(argv=None, on_run_dir: Callable[[pathlib.Path], None] | None = None) -> int:
    """The command line; returns the exit code (0 done, 2 bad input, 130 interrupted).
    ``on_run_dir(path)`` is told the run directory as soon as it is known."""
    args = parser().parse_args(argv)
    if args.print_config:
        return print_config(args)
    os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")
    out = None
    try:
        from pushjax.config import ConfigError  # noqa: PLC0415
        from pushjax.errors import PushjaxError  # noqa: PLC0415
        from pushjax.scene import ObjectFileError  # noqa: PLC0415
        from pushjax.training import checkpoint as ckpt  # noqa: PLC0415

        cfg, out = run_config(args)
        created = not out.exists()
        if on_run_dir is not None:
            on_run_dir(out)
        result = _train(args, cfg, out)
    except (ConfigError, ObjectFileError, ckpt.CheckpointError, PushjaxError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        from pushjax.training.sac import RunDirInUse  # noqa: PLC0415

        if not isinstance(exc, RunDirInUse):  # never the directory another process trains into
            _remove_if_empty_run(out if "created" in locals() and created else None)
        return EXIT_USAGE
    except OSError as exc:  # a file that cannot be written: the run directory's, or another
        in_run = out is not None and exc.filename is not None and \
            pathlib.Path(str(exc.filename)).resolve().is_relative_to(out.resolve())
        if in_run:
            print(f"error: cannot write the run: {exc.filename}: {exc.strerror or exc}; choose another --out",
                  file=sys.stderr)
            _remove_if_empty_run(out if "created" in locals() and created else None)
        else:
            where = f" {exc.filename}:" if exc.filename else ""
            print(f"error:{where} {exc.strerror or exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"\n{interrupt_message(out)}", file=sys.stderr)
        return EXIT_INTERRUPTED
    print(f"done: success {result.final_success_rate:.2f} after {result.env_steps:,} steps in "
          f"{result.wall_s / 60:.1f} min; policy in {result.run_dir / 'final'}", file=sys.stderr)
    if args.preset == "smoke":
        print("(the smoke preset checks the pipeline in minutes; it is far too short to learn, so 0.00 "
              "is expected. A policy that pushes: python train.py, on a GPU)", file=sys.stderr)
    print(f"next: python eval.py --checkpoint {result.run_dir / 'final'}", file=sys.stderr)
    return 0


class InterruptWatch:
    """Ctrl-C that always ends the process within a moment.

    Python turns SIGINT into KeyboardInterrupt only when the main thread runs Python code,
    which it may not do for minutes inside a compiled JAX/Warp call, and even then the
    interpreter's exit waits on threads that JAX and Warp leave running. Instead the signal
    wakes this helper thread (``signal.set_wakeup_fd``), which prints where the run stands
    and ends the process with ``os._exit(130)``. What was written stays whole: metrics.jsonl
    is appended and closed per epoch, checkpoint files are renamed into place one by one
    (a stop in the middle of saving RUN/last can leave its new policy with its old metadata)."""

    def __init__(self):
        self.run_dir: pathlib.Path | None = None
        self._read, self._write = socket.socketpair()
        self._write.setblocking(False)

    def install(self) -> "InterruptWatch":
        signal.signal(signal.SIGINT, lambda signum, frame: None)  # the helper thread acts
        signal.set_wakeup_fd(self._write.fileno(), warn_on_full_buffer=False)
        threading.Thread(target=self._wait, name="train-interrupt", daemon=True).start()
        return self

    def _wait(self) -> None:
        while True:
            data = self._read.recv(64)
            if signal.SIGINT in data:
                self.exit()

    def exit(self) -> None:
        """Print the resume hint, flush, and end the process (code 130) at once."""
        try:
            sys.stdout.flush()
            print(f"\n{interrupt_message(self.run_dir)}", file=sys.stderr, flush=True)
        finally:
            os._exit(EXIT_INTERRUPTED)

    def set_run_dir(self, path: pathlib.Path) -> None:
        self.run_dir = path


def cli() -> int:
    """``python train.py``: main() with the Ctrl-C watch installed."""
    watch = InterruptWatch().install()
    code = main(on_run_dir=watch.set_run_dir)
    if code == EXIT_INTERRUPTED:  # a KeyboardInterrupt got through: do not wait on threads either
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


if __name__ == "__main__":
    sys.exit(cli())
