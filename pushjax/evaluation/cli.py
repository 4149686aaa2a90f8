"""``eval.py``: evaluate policies on the training block and the unseen objects.

Everything that can be wrong with the input (checkpoints, object files, names, options,
output paths, OpenGL for --video) is checked before the first episode runs; any such
problem is one line on stderr and exit code 2, and no JSON is written. The JSON report is
written last, atomically (temporary file + rename), only when everything succeeded.
"""
from __future__ import annotations

import argparse
import dataclasses
import datetime
import math
import os
import pathlib
import sys
import time
from dataclasses import dataclass

from pushjax.atomic import atomic_write_json
from pushjax.cli_args import (EXIT_INTERRUPTED, EXIT_USAGE, RUN_SUBDIRS, Parser, UsageError, add_checkpoint,
                              add_out, add_seed, nonneg_int, resolve_checkpoint, writable_file)
from pushjax.config import (BUILTIN_OBJECTS, PUSHER_HEIGHT_RANGE_M, SERVO_PROFILES, TRAINING_OBJECT, UNSEEN_OBJECTS,
                             StallExplorationConfig)
from pushjax.errors import first_line
from pushjax.evaluation.runner import STALL_MOVE_M, STALL_STEPS

PROG = "eval.py"
_STALL = StallExplorationConfig()  # --explore-when-stalled's settings
FIGURE_MARKER = "success.png"  # written by every evaluation with figures (pushjax.evaluation.figures)


DESCRIPTION = f"""\
Evaluate a pushing policy on the training object ({TRAINING_OBJECT}) and the unseen objects
({', '.join(UNSEEN_OBJECTS)}), N episodes each with Table 1's randomization (object mass,
friction, position, yaw; pusher start). Prints per object: success rate (object within the
success radius, 2 cm), mean and median steps to success, mean final object-target distance,
mean return. Writes figures (PNG) to --out and, with --json, a JSON report.

Episode i of every object uses the key fold_in(PRNGKey(seed), i) on both backends, so
mujoco and mjx play identical episodes."""

EPILOG = """\
examples:
  eval.py --policy scripted
  eval.py --checkpoint checkpoints/contact --json runs/contact.json
  eval.py --checkpoint runs/contact-s0          # a training run: its best/ (else final/, last/)
  eval.py --compare checkpoints/contact checkpoints/baseline scripted --out runs/table2
  eval.py --checkpoint CKPT --object-xml my_box.xml --objects block
  eval.py --policy scripted --backend mjx --episodes 50
  eval.py --policy scripted --objects block --video runs/block.mp4

--video needs offscreen OpenGL: headless, MUJOCO_GL=osmesa is chosen when unset
(apt-get install -y libosmesa6).
exit codes: 0 ok, 2 bad input (one-line message on stderr)."""


def build_parser() -> argparse.ArgumentParser:
    # Parser: no abbreviations (a misspelt --episode is an error, never --episodes), one-line errors.
    p = Parser(prog=PROG, description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    who = p.add_argument_group("policy (exactly one)")
    add_checkpoint(who)
    who.add_argument("--policy", choices=["scripted"], help="the scripted reference pusher")
    who.add_argument("--compare", nargs="+", metavar="CKPT",
                     help="several checkpoint or run directories and/or 'scripted', side by side "
                          "(paper Table 2 layout)")
    who.add_argument("--explore-when-stalled", action="store_true",
                     help="learned policies: sample the policy's own distribution instead of its mode while "
                          f"the object has been still and the pusher has not closed on it for {_STALL.steps} control "
                          f"steps (< {_STALL.move_m * 1000:g} mm), or neither has closed in by "
                          f"{_STALL.progress_m * 100:g} cm over {_STALL.progress_steps} steps (slow progress), short of "
                          "the target (StallExplorationConfig; C MuJoCo only; a scripted pusher in --compare is "
                          "unchanged)")
    who.add_argument("--explore-progress-steps", type=nonneg_int, metavar="N",
                     help=f"with --explore-when-stalled: the slow-progress window, control steps (default "
                          f"{_STALL.progress_steps}; 0: off, the trigger of every report before 2026-12-18)")
    what = p.add_argument_group("objects and episodes")
    what.add_argument("--objects", nargs="+", metavar="NAME",
                      help=f"built-in objects to evaluate (default: all of {', '.join(BUILTIN_OBJECTS)}; "
                           "none when only --object-xml is given)")
    what.add_argument("--object-xml", nargs="+", metavar="FILE", default=[],
                      help="user object files (MJCF with one body named 'object' of box/convex-mesh geoms, "
                           "like mjcf/objects/*.xml); named after the file")
    what.add_argument("--randomize-physics", action="store_true",
                      help="randomize mass and friction of --object-xml objects too (default: from the file)")
    what.add_argument("--mass-range", type=float, nargs=2, metavar=("LO", "HI"),
                      help="object mass range, kg, instead of Table 1's 0.2-0.5 (an evaluation-only axis; "
                           "implies --randomize-physics)")
    what.add_argument("--friction-range", type=float, nargs=2, metavar=("LO", "HI"),
                      help="sliding friction range instead of Table 1's 0.5-1.0 (evaluation only)")
    what.add_argument("--yaw-range", type=float, nargs=2, metavar=("LO", "HI"),
                      help="initial object yaw range, rad, instead of Table 1's -0.15 0.15 (-3.1416 3.1416: "
                           "every orientation; an evaluation axis for policies trained with --object-yaw-range)")
    what.add_argument("--pusher-start-anywhere", type=float, metavar="F",
                      help="in this fraction of the episodes (0 to 1) the pusher starts anywhere in the "
                           "workspace, its centre >= 3 cm outside the object's bounding circle, instead of the "
                           "task's start (an evaluation axis: recovery from where a pusher ends up after sliding "
                           "off; train.py has the same)")
    what.add_argument("--randomize-target", action="store_true",
                      help="the scripted pusher: a new target per episode (TaskConfig.target_*_range_m) instead of "
                           "the fixed one; a checkpoint's own task decides its targets")
    what.add_argument("--max-steps", type=int, metavar="N",
                      help="step limit of every episode, control steps, instead of each policy's own (its "
                           "training's; 100 = 5 s at 20 Hz): an evaluation axis, e.g. whether a time-out "
                           "is a slow push or a stall")
    what.add_argument("--pusher-height", type=float, metavar="M",
                      help=f"TCP (fingertip) height above the table, m ({PUSHER_HEIGHT_RANGE_M[0]}-"
                           f"{PUSHER_HEIGHT_RANGE_M[1]}), instead of each policy's own (its training's; 0.015 for "
                           "every checkpoint before 2026-12-18): an evaluation axis, the observation has no "
                           "height. Lower pushes tip tall, narrow objects less (BENCHMARKS.md \"The arm did not "
                           "hold the pusher's height\")")
    what.add_argument("--episodes", type=int, default=50, metavar="N", help="episodes per object (default 50)")
    add_seed(what, what="episode i uses fold_in(PRNGKey(seed), i)")
    sim = p.add_argument_group("simulator")
    sim.add_argument("--backend", choices=["mujoco", "mjx"], default="mujoco",
                     help="mujoco: C MuJoCo, one episode at a time (default); mjx: all episodes of an "
                          "object batched with vmap on MJX")
    sim.add_argument("--impl", choices=["auto", "jax", "warp"], default="auto",
                     help="MJX physics implementation for --backend mjx (default auto: warp if installed)")
    sim.add_argument("--servo-profile", choices=SERVO_PROFILES, metavar="{" + ",".join(SERVO_PROFILES) + "}",
                     help="the simulated arm's joint motion generator instead of each policy's own (its "
                          "training's): synchronized moves every joint in step and holds the pusher's height, "
                          "velocity_acceleration (every checkpoint before 2026-12-18) limits each joint alone "
                          "(pushjax.servo; BENCHMARKS.md \"The arm did not hold the pusher's height\")")
    out = p.add_argument_group("output")
    add_out(out, what="figure directory (default runs/eval-<timestamp>)")
    out.add_argument("--json", metavar="FILE",
                     help="write the report as JSON (atomically, only on success; gzip-compressed when FILE "
                          "ends in .json.gz, 6-10 times smaller). While the evaluation runs, each finished "
                          "(policy, object) run is kept in FILE without .json / .json.gz, + .partial.json "
                          "(without --json: partial.json in the figure directory; with --no-figures too: "
                          "nowhere), so a crash or Ctrl-C loses only the run in progress")
    out.add_argument("--no-figures", action="store_true", help="skip the PNG figures")
    out.add_argument("--video", metavar="FILE.mp4",
                     help="render episodes of the first object on C MuJoCo (camera 'overview') to an mp4, or to an "
                          "animated GIF (half size) when FILE ends in .gif")
    out.add_argument("--video-episodes", type=int, default=3, metavar="K", help="episodes in the video (default 3)")
    out.add_argument("--overwrite", action="store_true",
                     help="replace an existing --json / --video file or the figures of an earlier evaluation in --out")
    out.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    xml: str | None = None          # user file; None for a built-in


@dataclass
class Method:
    name: str
    spec: str                       # "scripted" or the checkpoint path as given
    policy: object
    task: object                    # TaskConfig the policy runs in (policy.task: the policy's own)


def _fail(msg: str) -> int:
    print(f"{PROG}: error: {msg}", file=sys.stderr)
    return EXIT_USAGE


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help (0) or a usage error (2, already printed)
        return int(exc.code or 0)
    from pushjax.evaluation.video import VideoError, check_gl_env, choose_gl_backend

    try:  # MuJoCo reads MUJOCO_GL when imported: decide before anything imports it
        choose_gl_backend() if args.video else check_gl_env()
    except VideoError as exc:
        return _fail(first_line(exc))
    from pushjax.config import ConfigError
    from pushjax.scene import ObjectFileError
    from pushjax.training.checkpoint import CheckpointError

    try:
        return run(args)
    except (UsageError, CheckpointError, ObjectFileError, ConfigError, VideoError) as exc:
        return _fail(_with_notes(first_line(exc), exc))
    except OSError as exc:  # unwritable output paths and the like
        msg = f"{exc.strerror or exc}: {exc.filename}" if getattr(exc, "filename", None) else first_line(exc)
        return _fail(_with_notes(msg, exc))
    except KeyboardInterrupt as exc:
        kept = "; ".join(getattr(exc, "__notes__", [])) or "no report written"
        print(f"{PROG}: interrupted; {kept}", file=sys.stderr)
        return EXIT_INTERRUPTED


def _with_notes(msg: str, exc: BaseException) -> str:
    """``msg`` and the exception's notes (where the finished runs were kept) on one line."""
    return "; ".join([msg, *getattr(exc, "__notes__", [])])


# --- input checks ---------------------------------------------------------------------------

def _policy_specs(args) -> list[str]:
    given = [x for x in (args.checkpoint, args.policy, args.compare) if x]
    if len(given) != 1:
        raise UsageError("give exactly one of --checkpoint DIR, --policy scripted, --compare CKPT [CKPT ...]")
    for opt, rng, lo_min in (("--mass-range", args.mass_range, 0.0), ("--friction-range", args.friction_range, 0.0)):
        if rng is not None and not (lo_min < rng[0] <= rng[1] and math.isfinite(rng[1])):
            raise UsageError(f"{opt} takes LO HI with 0 < LO <= HI, got {rng[0]} {rng[1]}")
    if args.yaw_range is not None:
        from pushjax.config import check_yaw_range  # noqa: PLC0415
        check_yaw_range(args.yaw_range, "--yaw-range")   # ConfigError: a one-line error
    if args.pusher_start_anywhere is not None:
        from pushjax.config import check_pusher_start  # noqa: PLC0415
        check_pusher_start(args.pusher_start_anywhere, "--pusher-start-anywhere")
    specs = list(args.compare) if args.compare else [args.checkpoint or args.policy]
    if args.randomize_target and "scripted" not in specs:
        raise UsageError("--randomize-target sets the scripted pusher's targets; a checkpoint's task decides "
                         "its own (train it with --randomize-target)")
    return [s if s == "scripted" else resolve_checkpoint(s) for s in specs]


def _object_specs(args) -> list[ObjectSpec]:
    names = args.objects if args.objects is not None else ([] if args.object_xml else list(BUILTIN_OBJECTS))
    out: list[ObjectSpec] = []
    for n in names:
        if n not in BUILTIN_OBJECTS:
            raise UsageError(f"unknown object {n!r}: choose from {', '.join(BUILTIN_OBJECTS)} "
                             "(or pass an object file with --object-xml)")
        if any(o.name == n for o in out):
            raise UsageError(f"object {n!r} given twice")
        out.append(ObjectSpec(n))
    from pushjax.scene import build_scene

    for f in args.object_xml:
        scene = build_scene(str(f))  # validates: raises ObjectFileError with a one-line message
        name = scene.object_name
        if any(o.name == name for o in out):
            name = str(f)
        out.append(ObjectSpec(name, str(f)))
    if not out:
        raise UsageError("no objects to evaluate")
    return out


def method_name(checkpoint: str) -> str:
    """Column name of a checkpoint: its directory name, or ``RUN/final`` (``best``, ``last``)
    for the checkpoints train.py writes inside a run directory, so several runs' ``final`` differ;
    ``RUN/epochs/012`` for the epochs ``--keep-epochs`` keeps."""
    p = pathlib.Path(checkpoint).resolve()
    if p.name in RUN_SUBDIRS and p.parent.name:
        return f"{p.parent.name}/{p.name}"
    if p.parent.name == "epochs" and p.parent.parent.name:
        return f"{p.parent.parent.name}/epochs/{p.name}"
    return p.name or checkpoint


def _load_methods(specs: list[str], randomize_target: bool = False) -> list[Method]:
    from pushjax.config import TaskConfig
    from pushjax.policy import load_policy

    methods, seen = [], set()
    for s in specs:
        if s == "scripted":
            task = TaskConfig(randomize_target=randomize_target)
            pol = load_policy("scripted", task)
            name = "scripted"
        else:
            pol = load_policy(s)                 # CheckpointError: missing / corrupt / unfit parameters
            task = pol.config.env.task.for_evaluation().validate()  # success at 2 cm, margin or not
            pol.check_fits(task)                 # PolicyMismatchError: observation/action sizes
            name = method_name(s)
        base, k = name, 2
        while name in seen:
            name, k = f"{base}#{k}", k + 1
        seen.add(name)
        methods.append(Method(name, s, pol, task))
    return methods


def with_task_overrides(methods: list[Method], max_steps: int | None = None, servo_profile: str | None = None,
                        pusher_height_m: float | None = None) -> list[Method]:
    """``methods`` with every task's step limit, arm motion generator and pusher height set to
    the values given (None: each policy's own). The observation has none of them (no clock, no
    height, no arm state beyond the pusher's pose), so a policy runs unchanged under others."""
    fields = {k: v for k, v in (("max_steps", max_steps), ("servo_profile", servo_profile),
                                ("pusher_height_m", pusher_height_m)) if v is not None}
    if not fields:
        return methods
    return [dataclasses.replace(m, task=dataclasses.replace(m.task, **fields).validate()) for m in methods]


def stall_config(args) -> StallExplorationConfig | None:
    """The ``StallExplorationConfig`` of ``--explore-when-stalled`` (None without it)."""
    if not args.explore_when_stalled:
        return None
    if args.explore_progress_steps is None:
        return _STALL
    return dataclasses.replace(_STALL, progress_steps=args.explore_progress_steps).validate()


def with_stall_exploration(methods: list[Method], cfg: StallExplorationConfig = _STALL) -> list[Method]:
    """``methods`` with every learned policy wrapped in ``StallExploringPolicy`` (``cfg``) and
    named ``NAME+explore``; the scripted pusher unchanged."""
    from pushjax.stall_exploration import StallExploringPolicy

    out = []
    for m in methods:
        if m.spec != "scripted":
            m = dataclasses.replace(m, name=f"{m.name}+explore",
                                    policy=StallExploringPolicy(m.policy, cfg, m.task))
        out.append(m)
    return out


def physics_randomized(obj: ObjectSpec, args) -> bool:
    """Whether ``obj``'s mass and friction are drawn per episode: a built-in object, or a mass /
    friction range or ``--randomize-physics`` given; otherwise an object file keeps its own."""
    return obj.xml is None or bool(args.mass_range or args.friction_range) or bool(args.randomize_physics)


def _fixed_physics_note(objects: list[ObjectSpec], args) -> str:
    """The report heading's note when some object files keep their own mass and friction."""
    fixed = [o.name for o in objects if not physics_randomized(o, args)]
    if not fixed:
        return ""
    which = "every object file" if len(fixed) == sum(o.xml is not None for o in objects) else ", ".join(fixed)
    return f"; {which} at its own mass and friction (--randomize-physics draws Table 1's)"


def _env_config(obj: ObjectSpec, task, args):
    """The evaluation environment of ``obj`` for a policy of ``task``: Table 1's randomization,
    with the ranges ``args`` gives (``--mass-range``, ``--friction-range``, ``--yaw-range``)."""
    from pushjax.config import EnvConfig, RandomizationConfig

    ranges = {k: tuple(v) if isinstance(v, list) else v for k, v in _ranges(args).items()}
    rand = RandomizationConfig(randomize_physics=physics_randomized(obj, args), **ranges)
    if obj.xml is None:
        return EnvConfig(object_name=obj.name, task=task, randomization=rand)
    return EnvConfig(object_name=obj.name, object_xml=obj.xml, task=task, randomization=rand)


# --- the run --------------------------------------------------------------------------------

def run(args) -> int:
    t_start = time.perf_counter()
    specs = _policy_specs(args)
    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if args.max_steps is not None and args.max_steps < 1:
        raise UsageError(f"--max-steps must be >= 1 control step, got {args.max_steps}")
    if args.video and args.video_episodes < 1:
        raise UsageError(f"--video-episodes must be >= 1, got {args.video_episodes}")
    if args.explore_progress_steps is not None and not args.explore_when_stalled:
        raise UsageError("--explore-progress-steps sets a trigger of --explore-when-stalled: give both")
    if args.explore_when_stalled and args.backend == "mjx":
        raise UsageError("--explore-when-stalled keeps per-episode state and runs on --backend mujoco only")
    if args.explore_when_stalled and all(s == "scripted" for s in specs):
        raise UsageError("--explore-when-stalled samples a learned policy's distribution; the scripted pusher has "
                         "none (give --checkpoint DIR or --compare with checkpoints)")
    json_path = writable_file(args.json, "--json", args.overwrite) if args.json else None
    video_path = writable_file(args.video, "--video", args.overwrite, (".mp4", ".gif")) if args.video else None
    if not args.no_figures and args.out is not None:
        if args.out.exists() and not args.out.is_dir():
            raise UsageError(f"--out {args.out} is a file; give a directory for the figures")
        if (args.out / FIGURE_MARKER).exists() and not args.overwrite:
            raise UsageError(f"--out {args.out} holds the figures of an earlier evaluation; pass --overwrite to "
                             "replace them, or give another --out")

    from pushjax.evaluation import runner as R

    from pushjax.compile_cache import enable_compile_cache

    enable_compile_cache()
    objects = _object_specs(args)
    methods = with_task_overrides(_load_methods(specs, args.randomize_target), args.max_steps,
                                  args.servo_profile, args.pusher_height)
    if args.explore_when_stalled:
        methods = with_stall_exploration(methods, stall_config(args))
    if args.backend == "mjx":
        from pushjax.mjx_env import resolve_impl
        try:
            physics = f"mjx-{resolve_impl(args.impl)}"
        except (RuntimeError, ValueError) as exc:
            raise UsageError(first_line(exc)) from None
        sim = R.MjxRunner(args.impl)
    else:
        physics = "mujoco"
        sim = R.MujocoRunner()
    out_dir = None
    if not args.no_figures:
        out_dir = pathlib.Path(args.out or f"runs/eval-{datetime.datetime.now():%Y%m%d-%H%M%S}")
        out_dir.mkdir(parents=True, exist_ok=True)
        if not os.access(out_dir, os.W_OK):
            raise UsageError(f"--out {out_dir} is not writable")
    if video_path is not None:
        from pushjax.evaluation.video import check_rendering
        from pushjax.scene import build_scene

        check_rendering(build_scene(objects[0].xml or objects[0].name).model)

    total = len(methods) * len(objects) * args.episodes
    partial = partial_path(json_path, out_dir)
    if partial is not None and partial.exists() and not args.overwrite:
        raise UsageError(f"{partial} holds the finished runs of an earlier, interrupted evaluation; move it, "
                         "or pass --overwrite to replace it")
    kept = Kept(partial)
    try:
        results = _evaluate(args, methods, objects, sim, kept, total)
        _report(args, methods, results, physics, out_dir, json_path, video_path, objects, sim, t_start)
    except BaseException as exc:  # noqa: BLE001 (re-raised: the note says where the finished runs are)
        if kept.runs:
            exc.add_note(kept.note())
        raise
    if partial is not None:
        partial.unlink(missing_ok=True)  # the full report (or the printed tables) replaces it
    return 0


@dataclass
class Kept:
    """The partial file (``partial_path``) and how many finished runs it holds."""

    path: pathlib.Path | None
    runs: int = 0

    def note(self) -> str:
        n = self.runs
        return f"the {n} finished (policy, object) run{' is' if n == 1 else 's are'} in {self.path}"


def _evaluate(args, methods, objects, sim, kept: Kept, total_episodes: int) -> dict[str, list]:
    """Every (policy, object) run, each kept in ``kept.path`` (when there is one) as it finishes."""
    from tqdm import tqdm

    bar = tqdm(total=total_episodes, unit="ep", desc="eval", disable=True if args.quiet else None, file=sys.stderr)
    results: dict[str, list] = {}
    try:
        for m in methods:
            results[m.name] = []
            for obj in objects:
                bar.set_postfix_str(f"{m.name}/{obj.name}")
                cfg = _env_config(obj, m.task, args)
                results[m.name].append(sim.run(m.policy, cfg, args.seed, args.episodes, progress=bar,
                                               object_name=obj.name))
                if kept.path is not None:
                    try:
                        kept.runs = write_partial(kept.path, args, methods, results, len(methods) * len(objects))
                    except OSError as exc:  # the safety net must not stop an evaluation that can finish
                        bar.write(f"{PROG}: warning: could not keep the finished runs in {kept.path} "
                                  f"({exc.strerror or exc}); going on", file=sys.stderr)
    finally:
        bar.close()
    return results


def _report(args, methods, results, physics, out_dir, json_path, video_path, objects, sim, t_start) -> None:
    """Print the tables; write the figures, the video and the JSON report."""
    from pushjax.evaluation import figures, runner as R

    summaries = {m: {r.object_name: R.summarize(r) for r in runs} for m, runs in results.items()}
    print_report(methods, summaries, args.episodes, physics,
                 _ranges_note(args) + _override_note(args) + _fixed_physics_note(objects, args))

    figure_paths = []
    if out_dir is not None:
        t = methods[0].task
        figure_paths = figures.write_all(results, out_dir, max(m.task.max_steps for m in methods),
                                         t.control_dt, t.success_radius_m)
        print(f"figures: {', '.join(str(p) for p in figure_paths)}")

    video = None
    if video_path is not None:
        from pushjax.evaluation.video import render_episodes

        m, obj = methods[0], objects[0]
        vr = sim if isinstance(sim, R.MujocoRunner) else R.MujocoRunner()
        keys = R.mujoco_keys(args.seed, args.video_episodes)
        video = render_episodes(vr, m.policy, _env_config(obj, m.task, args), keys,
                                video_path, fps=m.task.control_hz)
        print(f"video: {video_path} ({video['episodes']} episodes of {m.name} on {obj.name}, {video['frames']} frames)")

    if json_path is not None:
        report = build_report(args, methods, summaries, physics, figure_paths, video,
                              time.perf_counter() - t_start, objects)
        atomic_write_json(json_path, report)
        print(f"json: {json_path}")


def partial_path(json_path: pathlib.Path | None, out_dir: pathlib.Path | None) -> pathlib.Path | None:
    """Where the finished (policy, object) runs are kept while an evaluation goes on, so that an
    interrupted or crashed evaluation loses only the run it was in: ``REPORT.partial.json``
    beside ``--json REPORT.json`` (or ``REPORT.json.gz``), else ``partial.json`` in the figures'
    directory; None with neither (``--no-figures`` and no ``--json``). Removed when the evaluation
    finishes."""
    if json_path is not None:
        base = json_path.with_suffix("") if json_path.suffix.lower() == ".gz" else json_path
        return base.with_name(base.stem + ".partial.json")
    return None if out_dir is None else out_dir / "partial.json"


def write_partial(path: pathlib.Path, args, methods: list[Method], results: dict, runs_total: int) -> int:
    """The summaries of the (policy, object) runs finished so far (the report's per-object
    metrics, with every episode), written atomically after each run, with what made them.
    Returns how many runs it holds."""
    from pushjax.evaluation import runner as R  # noqa: PLC0415

    specs = {m.name: m.spec for m in methods}
    done = sum(len(v) for v in results.values())
    atomic_write_json(path, {
        "partial": True, "runs_done": done, "runs_total": runs_total, **_settings(args),
        "checkpoints": [m.spec for m in methods],
        "methods": {m: {"checkpoint": specs[m], "objects": {r.object_name: R.summarize(r) for r in runs}}
                    for m, runs in results.items()},
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    })
    return done


# --- reporting ------------------------------------------------------------------------------

def _fmt(v, spec: str) -> str:
    return "-" if v is None else format(v, spec)


def _ranges(args) -> dict:
    """The randomization settings given on the command line (the others are Table 1's; the
    pusher-start fraction, a number, the paper's fixed start when not given)."""
    given = {"mass_range_kg": args.mass_range, "friction_range": args.friction_range,
             "object_yaw_range_rad": args.yaw_range}
    out = {k: [float(x) for x in v] for k, v in given.items() if v is not None}
    if args.pusher_start_anywhere:  # 0 is the task's start: the same episodes as without the option
        out["pusher_start_anywhere_fraction"] = float(args.pusher_start_anywhere)
    return out


def _ranges_note(args) -> str:
    """``, mass U(0.1, 0.8) kg, start yaw U(-3.14, 3.14) rad`` for the report's headings."""
    units = {"mass_range_kg": ("mass", " kg"), "friction_range": ("friction", ""),
             "object_yaw_range_rad": ("start yaw", " rad")}
    ranges = _ranges(args)
    f = ranges.pop("pusher_start_anywhere_fraction", None)
    parts = [f"{units[k][0]} U({lo:g}, {hi:g}){units[k][1]}" for k, (lo, hi) in ranges.items()]
    if f is not None:
        parts.append(f"pusher start anywhere in {100 * f:g}% of episodes")
    return "".join(f", {x}" for x in parts)


def _settings(args) -> dict:
    """What the command line set for every run: the report's and the partial file's header."""
    return {
        "backend": args.backend,
        "episodes_per_object": int(args.episodes),
        "seed": int(args.seed),
        "ranges": _ranges(args),   # randomization ranges given on the command line; the rest: Table 1
        "randomize_physics": bool(args.randomize_physics),
        "max_steps_override": args.max_steps,  # --max-steps (None: each policy's own; see policy_max_steps)
        "servo_profile_override": args.servo_profile,      # --servo-profile (None: each policy's own)
        "pusher_height_override_m": args.pusher_height,    # --pusher-height (None: each policy's own)
        # --explore-when-stalled: the StallExplorationConfig learned policies ran with (None: the mode)
        "explore_when_stalled": dataclasses.asdict(stall_config(args)) if args.explore_when_stalled else None,
    }


def _override_note(args) -> str:
    """``, step limit 200 control steps (--max-steps)`` (and the arm / pusher height overrides)
    for the headings when they are given."""
    parts = [] if args.max_steps is None else [f", step limit {args.max_steps} control steps (--max-steps)"]
    if args.servo_profile is not None:
        parts.append(f", arm {args.servo_profile} (--servo-profile)")
    if args.pusher_height is not None:
        parts.append(f", pusher at {100 * args.pusher_height:g} cm (--pusher-height)")
    return "".join(parts)


def print_report(methods: list[Method], summaries: dict, episodes: int, physics: str, note: str = "") -> None:
    ow = max([12] + [len(o) + 1 for m in methods for o in summaries[m.name]])  # object column width
    for m in methods:
        s = summaries[m.name]
        radius = m.task.success_radius_m * 100
        print(f"\n{m.name} ({m.spec}) on {physics}, {episodes} episodes per object{note}")
        head = (f"{'object':<{ow}} {'success@' + format(radius, '.0f') + 'cm':>11} {'95% CI':>9} {'steps mean':>10} "
                f"{'steps med':>9} {'final d2 [m]':>12} {'return':>9} {'toppled':>7} {'stalled':>7}")
        print(head)
        print("-" * len(head))
        for obj, r in s.items():
            ci = r.get("success_ci95")
            ci = f"{ci[0]:.2f}-{ci[1]:.2f}" if ci else "-"
            print(f"{obj:<{ow}} {r['success_rate']:>11.2f} {ci:>9} {_fmt(r['mean_steps_success'], '.1f'):>10} "
                  f"{_fmt(r['median_steps_success'], '.1f'):>9} {_fmt(r['final_distance_m_mean'], '.4f'):>12} "
                  f"{r['mean_return']:>9.2f} {r['toppled']:>7d} {r['stalled']:>7d}")
        if any(r["toppled"] or r["stalled"] for r in s.values()):
            from pushjax.task import TOPPLED_TILT_RAD  # noqa: PLC0415 (imports mujoco: keeps --help fast)
            print(f"toppled: episodes in which the object lay on a side face at some step (tilt > "
                  f"{math.degrees(TOPPLED_TILT_RAD):.0f} deg; it can still be pushed to the target); "
                  f"stalled: time-outs with the object at rest (< {STALL_MOVE_M * 1000:.0f} mm) for the "
                  f"last {STALL_STEPS} steps")
        if hasattr(m.policy, "sampled_steps"):  # a StallExploringPolicy (with_stall_exploration)
            n = sum(r.get("episodes_sampled", 0) for r in s.values())
            print(f"+explore: the action was drawn from the policy's distribution, not its mode, at stalls "
                  f"(--explore-when-stalled) in {n} of {episodes * len(s)} episodes")
        bad = [f"{o}: {r['nonfinite']} non-finite" for o, r in s.items() if r["nonfinite"]]
        if bad:
            print("note: " + "; ".join(bad) + " (physics diverged; counted as no success)")
    print("95% CI: the Wilson score interval of the success rate over the episodes")
    if len(methods) > 1:
        objs = list(summaries[methods[0].name])
        names = [m.name for m in methods]
        w = max(9, *(len(n) for n in names))
        print(f"\nSuccess rates, {episodes} episodes per object{note} (paper Table 2 layout)")
        head = f"{'Object':<{ow}}" + "".join(f" {n:>{w}}" for n in names)
        print(head)
        print("-" * len(head))
        for o in objs:
            print(f"{o:<{ow}}" + "".join(f" {summaries[n][o]['success_rate']:>{w}.2f}" for n in names))
        if len(objs) > 1:
            rates = {n: [summaries[n][o]["success_rate"] for o in objs] for n in names}
            print("-" * len(head))
            print(f"{'mean':<{ow}}" + "".join(f" {sum(rates[n]) / len(objs):>{w}.3f}" for n in names))
            print(f"{'lowest':<{ow}}" + "".join(f" {min(rates[n]):>{w}.2f}" for n in names))
            best = max(names, key=lambda n: (min(rates[n]), sum(rates[n])))  # first of equals
            print(f"highest lowest success: {best} ({min(rates[best]):.2f}; mean {sum(rates[best]) / len(objs):.3f})")
        print("\nMean steps to success")
        print(head)
        print("-" * len(head))
        for o in objs:
            print(f"{o:<{ow}}" + "".join(f" {_fmt(summaries[n][o]['mean_steps_success'], '.1f'):>{w}}" for n in names))


def _device() -> str:
    import jax

    d = jax.devices()[0]
    return f"{jax.default_backend()}: {d.device_kind}"


def build_report(args, methods: list[Method], summaries: dict, physics: str, figure_paths, video,
                 wall_s: float, objects: list[ObjectSpec]) -> dict:
    from pushjax.config import to_dict

    common = {
        **_settings(args),
        "physics": physics,
        # objects whose mass and friction were their file's own, not drawn per episode
        "fixed_physics_objects": [o.name for o in objects if not physics_randomized(o, args)],
        "device": _device(),
        "wall_time_s": round(wall_s, 2),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "figures": [str(p) for p in figure_paths],
        "video": video,
    }

    def one(m: Method) -> dict:
        return {"checkpoint": m.spec, "method": m.name, "task": to_dict(m.task),
                "policy_max_steps": m.policy.task.max_steps,
                "policy_servo_profile": m.policy.task.servo_profile,
                "policy_pusher_height_m": m.policy.task.pusher_height_m,
                "policy_success_margin_m": m.policy.task.success_margin_m,
                "objects": summaries[m.name]}

    if len(methods) == 1:
        return {**one(methods[0]), **common}
    return {"checkpoint": ",".join(m.spec for m in methods), "checkpoints": [m.spec for m in methods],
            "compare": True, **common, "methods": {m.name: one(m) for m in methods}}
