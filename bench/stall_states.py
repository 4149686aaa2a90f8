"""Where a policy stalls: the end state of every stalled episode of one object, drawn.

A stall (``pushjax.evaluation.runner.stalled``) is a time-out with the object at rest for the
last second, short of the target. This plays the evaluation's episodes on C MuJoCo (the same
keys as ``eval.py --seed``), and for each stalled one draws the object's footprint, its CoM's
path, the pusher's path and final position, and the target: one panel per stall, in the world
frame (x forward, y left), m. It also prints, per stall, the final distance to the target, the
pusher's distance to the object's CoM, whether they touched in the last step (the task's contact
test), the last action's xy part (action units, +-1 = +-2 cm), and the angle between the
CoM->target and CoM->pusher lines (180 deg: the pusher sits right behind the object for the push
the target needs). Each stall gets one class, the first that fits: ``edge`` (the pusher ended
within 1 mm of its workspace clip, ``TaskConfig.ee_*_range_m``), ``unpushed`` (the CoM moved less
than 1 cm in the whole episode), ``near`` (the pusher within 10 cm of the CoM: at the object, the
largest evaluation shapes reach ~10 cm from it), else ``away``. A JSON file with the same name as
``--out`` keeps the numbers.

    python bench/stall_states.py --checkpoint checkpoints/contact_family_ft30 \\
        --object-xml mjcf/objects/eval_set/eval09_T.xml --randomize-physics --episodes 200 \\
        --out docs/generalization/family_ft30_eval09_steplimit/stalls_eval09_T.png
"""
from __future__ import annotations

import argparse
import json
import math
import pathlib
import sys

import numpy as np

REPO = pathlib.Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def _geom_outlines(model, data, body: int) -> list[np.ndarray]:
    """World xy (h + 1, 2) closed outline of each colliding geom of ``body`` (its points' convex
    hull in the table plane: a box's rectangle, a prism's polygon), m."""
    from pushjax.footprint import colliding_geoms, geom_points  # noqa: PLC0415
    from pushjax.shapes import convex_hull_2d  # noqa: PLC0415

    out = []
    for g in colliding_geoms(model, body):
        world = geom_points(model, g) @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        hull = convex_hull_2d(world[:, :2])
        out.append(np.concatenate([hull, hull[:1]]))
    return out


EDGE_TOL_M = 1e-3      # a pusher this close to its workspace clip counts as pinned there, m
UNPUSHED_TOL_M = 0.01  # a CoM that moved less than this in the episode was never pushed, m
NEAR_M = 0.10          # a pusher this close to the CoM at the end is at the object, m
STALL_CLASSES = ("edge", "unpushed", "near", "away")


def stall_class(pusher_xy: np.ndarray, com_path: np.ndarray, task_cfg) -> str:
    """One of ``STALL_CLASSES`` for a stalled episode (the module docstring): ``pusher_xy`` its
    final pusher position, ``com_path`` (T, 2) the object's CoM over the episode, world frame, m."""
    at_edge = any(min(abs(v - lo), abs(hi - v)) <= EDGE_TOL_M
                  for v, (lo, hi) in zip(pusher_xy, (task_cfg.ee_x_range_m, task_cfg.ee_y_range_m)))
    if at_edge:
        return "edge"
    if float(np.linalg.norm(com_path - com_path[0], axis=1).max()) < UNPUSHED_TOL_M:
        return "unpushed"
    return "near" if float(np.linalg.norm(np.asarray(pusher_xy) - com_path[-1])) <= NEAR_M else "away"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--checkpoint", required=True)
    p.add_argument("--object-xml", required=True)
    p.add_argument("--randomize-physics", action="store_true", help="Table 1 mass and friction (eval.py's flag)")
    p.add_argument("--pusher-start-anywhere", type=float, default=0.0, metavar="F",
                   help="this fraction of the episodes starts the pusher anywhere (eval.py's flag)")
    p.add_argument("--episodes", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", required=True, help="PNG file")
    args = p.parse_args(argv)
    out = pathlib.Path(args.out)
    if out.suffix != ".png" or not out.parent.is_dir():
        p.error(f"--out {out}: give a .png file in an existing directory")

    import matplotlib  # noqa: PLC0415
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415

    from pushjax import task  # noqa: PLC0415
    from pushjax.cli_args import resolve_checkpoint  # noqa: PLC0415
    from pushjax.config import EnvConfig, RandomizationConfig, check_pusher_start  # noqa: PLC0415
    from pushjax.errors import PushjaxError  # noqa: PLC0415
    from pushjax.evaluation import runner as R  # noqa: PLC0415
    from pushjax.policy import load_policy  # noqa: PLC0415

    try:
        check_pusher_start(args.pusher_start_anywhere, "--pusher-start-anywhere")
        pol = load_policy(resolve_checkpoint(args.checkpoint))
    except PushjaxError as exc:
        p.error(str(exc).splitlines()[0])
    name = pathlib.Path(args.object_xml).stem
    cfg = EnvConfig(object_name=name, object_xml=args.object_xml, task=pol.task.for_evaluation(),
                    randomization=RandomizationConfig(randomize_physics=args.randomize_physics,
                                                      pusher_start_anywhere_fraction=args.pusher_start_anywhere))
    env = R.MujocoRunner().make_env(cfg)
    keys = R.mujoco_keys(args.seed, args.episodes)
    stalls = []
    for i in range(args.episodes):
        path, pusher = [], []

        def record(e):  # the object's CoM and the pusher after each control step
            path.append(np.array(e._last_view.object_xy))
            pusher.append(np.array(e._last_view.pusher_xy))

        res, tr = R.run_mujoco_episode(env, pol, keys[i], record=True, on_step=record)
        if not res.stalled:
            continue
        touching = bool(task.contact_geometry(env._last_view, pol.task, np).in_contact)  # the task's test, last step
        target = np.asarray(env.params.target_xy, float)
        com = path[-1]
        to_target, to_pusher = target - com, pusher[-1] - com
        angle = math.degrees(math.acos(np.clip(np.dot(to_target, to_pusher) /
                                               (np.linalg.norm(to_target) * np.linalg.norm(to_pusher) + 1e-12), -1, 1)))
        stalls.append(dict(episode=i, d2=res.final_distance_m, d1=float(np.linalg.norm(to_pusher)), touching=touching,
                           action=float(np.linalg.norm(tr.actions[-1][:2])), angle=angle, path=np.array(path),
                           pusher=np.array(pusher), target=target,
                           kind=stall_class(pusher[-1], np.array(path), pol.task),
                           outline=_geom_outlines(env.model, env.data, env.core.ids.object_body)))
        print(f"episode {i:>3}: {res.final_distance_m * 100:5.1f} cm short, pusher {stalls[-1]['d1'] * 100:4.1f} cm "
              f"from the CoM, {'touching' if touching else 'apart   '}, last xy action {tr.actions[-1][0]:+.2f} "
              f"{tr.actions[-1][1]:+.2f} (|.| {stalls[-1]['action']:.2f}), "
              f"target-object-pusher angle {angle:5.1f} deg, pusher at ({pusher[-1][0]:.3f}, {pusher[-1][1]:.3f}) m, "
              f"{stalls[-1]['kind']}", flush=True)
    kinds = {k: sum(s["kind"] == k for s in stalls) for k in STALL_CLASSES}
    print(f"{len(stalls)} stalled of {args.episodes}: " + ", ".join(f"{n} {k}" for k, n in kinds.items()))
    keep = ("episode", "d2", "d1", "touching", "action", "angle", "kind")
    out.with_suffix(".json").write_text(json.dumps(
        {"checkpoint": args.checkpoint, "object_xml": args.object_xml, "randomize_physics": args.randomize_physics,
         "pusher_start_anywhere": args.pusher_start_anywhere, "episodes": args.episodes, "seed": args.seed,
         "stalled": len(stalls), "kinds": kinds,
         "stalls": [{k: s[k] for k in keep} | {"pusher_xy": s["pusher"][-1].tolist()} for s in stalls]}, indent=1))
    if not stalls:
        return 0
    cols = min(6, len(stalls))
    rows = math.ceil(len(stalls) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.8 * cols, 2.8 * rows + 0.4), squeeze=False)
    for ax, s in zip(axes.flat, stalls):
        for o in s["outline"]:
            ax.fill(o[:, 0], o[:, 1], color="tab:blue", alpha=0.5, lw=0)
        ax.plot(s["path"][:, 0], s["path"][:, 1], color="tab:blue", lw=0.8)
        ax.plot(s["pusher"][:, 0], s["pusher"][:, 1], color="tab:orange", lw=0.8)
        ax.plot(*s["pusher"][-1], "o", color="tab:orange", ms=5)
        ax.add_patch(plt.Circle(s["target"], pol.task.success_radius_m, color="tab:green", fill=False))
        ax.plot(*s["target"], "+", color="tab:green")
        pts = np.concatenate([s["path"], s["pusher"], s["target"][None]])
        c, half = (pts.max(0) + pts.min(0)) / 2, max(0.08, float((pts.max(0) - pts.min(0)).max()) / 2 + 0.03)
        ax.set_xlim(c[0] - half, c[0] + half)
        ax.set_ylim(c[1] - half, c[1] + half)
        ws = pol.task
        ax.add_patch(plt.Rectangle((ws.ee_x_range_m[0], ws.ee_y_range_m[0]), ws.ee_x_range_m[1] - ws.ee_x_range_m[0],
                                   ws.ee_y_range_m[1] - ws.ee_y_range_m[0], fill=False, ls=":", color="grey"))
        ax.set_aspect("equal")
        ax.set_xticks([]), ax.set_yticks([])
        ax.set_title(f"ep {s['episode']}: {s['d2'] * 100:.1f} cm, {s['angle']:.0f} deg, {s['kind']}", fontsize=8)
    for ax in list(axes.flat)[len(stalls):]:
        ax.axis("off")
    fig.suptitle(f"{pathlib.Path(args.checkpoint).name} on {name}: end states of the stalled episodes "
                 "(blue object and path, orange pusher, green 2 cm target, dotted: the pusher's workspace; angle: target-object-pusher)", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
