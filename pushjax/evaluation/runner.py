"""Run evaluation episodes of one policy on one object, on C MuJoCo or on MJX.

Both backends play the same episodes: episode ``i`` gets the key
``k_i = fold_in(PRNGKey(seed), i)``. ``PushEnv.reset(k_i)`` (MJX) draws its episode from
``split(k_i)[1]``, so the C MuJoCo path resets with that same sub-key; the Table 1 draws
(mass, friction, object pose, pusher start) are then identical on both backends.

Per episode we record: success (object within the success radius; the episode ends
there), the control steps taken, the final object-target distance d2 (at the step the
episode ended: success, failure or the step limit), the undiscounted return, whether the
object left the workspace (failure) and whether the physics turned non-finite. For the
first few episodes the whole trace (d2 and the action per step) is kept for figures.

Speed (C MuJoCo): ``MujocoPushEnv`` jits its IK, start-pose IK and episode draw per
instance. Built once per object, that is three fresh compilations per object (~5 s on a
2-core CPU). ``MujocoRunner`` reuses the compiled functions of an earlier environment when
what they close over (kinematics, home posture, task and randomization settings, nominal
mass/friction) is identical, so only the first object pays for compilation. The JAX
persistent compilation cache (``pushjax.compile_cache``) removes most of the rest across
processes.
"""
from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass, field
from typing import Callable

import numpy as np



from pushjax.config import EnvConfig
from pushjax.evaluation.stats import wilson_interval

TRACE_EPISODES = 3  # episodes per object whose full trace is kept (figures)
# A time-out is "stalled" when the object stayed within STALL_MOVE_M of where it ended over the
# episode's last STALL_STEPS control steps: the policy settled short of the target (issue 17's
# failure mode: zero action beside the object), rather than still pushing when time ran out.
STALL_STEPS = 20        # control steps (1 s at 20 Hz)
STALL_MOVE_M = 0.005    # m


@dataclass
class EpisodeResult:
    success: bool
    steps: int                 # control steps until the episode ended
    final_distance_m: float    # object-target distance when it ended (nan if non-finite)
    ret: float                 # undiscounted return
    failure: bool = False      # object left the workspace
    nonfinite: bool = False
    toppled: bool = False      # the object lay on a side face at some step (pushjax.task.toppled)
    stalled: bool = False      # a time-out with the object at rest for the last STALL_STEPS steps
    sampled_steps: int = 0     # steps whose action was drawn, not the mode (pushjax.stall_exploration)


def stalled(object_xy: np.ndarray, steps: int, ended_early: bool) -> bool:
    """Whether an episode timed out stalled (STALL_STEPS, STALL_MOVE_M). ``object_xy``: (T + 1, 2)
    m, the object's position at the reset and after each step; ``ended_early``: success,
    failure or non-finite physics ended it."""
    from pushjax.stall_exploration import object_still  # noqa: PLC0415 (imports jax: keeps eval.py --help fast)

    if ended_early or steps < STALL_STEPS:
        return False
    return object_still(object_xy[steps - STALL_STEPS:steps + 1], STALL_MOVE_M)


@dataclass
class Trace:
    """One episode over time: d2[t] before step t (and after the last), action[t]."""

    d2: np.ndarray        # (T + 1,)
    actions: np.ndarray   # (T, 3)
    success: bool
    object_name: str = ""


@dataclass
class ObjectRun:
    object_name: str
    episodes: list[EpisodeResult]
    traces: list[Trace] = field(default_factory=list)
    wall_s: float = 0.0


def episode_keys(seed: int, n: int):
    """The per-episode keys ``fold_in(PRNGKey(seed), i)``, stacked (n, 2)."""
    import jax
    import jax.numpy as jnp

    base = jax.random.PRNGKey(seed)
    return jax.vmap(lambda i: jax.random.fold_in(base, i))(jnp.arange(n))


def mujoco_keys(seed: int, n: int) -> np.ndarray:
    """The keys C MuJoCo resets with: ``split(k_i)[1]``, what ``PushEnv.reset(k_i)`` draws from."""
    import jax

    return np.asarray(jax.vmap(lambda k: jax.random.split(k)[1])(episode_keys(seed, n)))


def _digest(*parts) -> str:
    h = hashlib.sha1()
    for p in parts:
        if isinstance(p, np.ndarray):
            h.update(str(p.dtype).encode() + str(p.shape).encode() + np.ascontiguousarray(p).tobytes())
        elif isinstance(p, (tuple, list)):
            h.update(_digest(*p).encode())
        else:
            h.update(repr(p).encode())
    return h.hexdigest()


class MujocoRunner:
    """C MuJoCo episodes, one at a time, reusing compiled JAX functions across objects."""

    def __init__(self):
        self._compiled: dict[str, dict[str, Callable]] = {}

    def make_env(self, cfg: EnvConfig):
        from pushjax.mujoco_env import MujocoPushEnv

        env = MujocoPushEnv(cfg)
        core = env.core
        kin = dataclasses.astuple(core.kin)
        shared = {
            # IK and start pose: the arm's kinematics, home posture and task settings.
            "_ik": _digest(kin, np.asarray(core.q_home), repr(core.task_cfg)),
            "_start_q": _digest(kin, np.asarray(core.q_home), repr(core.task_cfg),
                                cfg.randomization.pusher_start_anywhere_fraction > 0),  # its IK iterations
            # Episode draw: randomization, task, nominal object mass and friction, and (pusher
            # starts anywhere only: otherwise objects of one mass and friction share a program)
            # the object's bounding circle, which the start keeps clear of.
            "_episode": _digest(repr(cfg.randomization), repr(core.task_cfg),
                                float(core.ids.nominal_mass), float(core.nominal_friction),
                                core.start_radius_m if cfg.randomization.pusher_start_anywhere_fraction > 0 else ()),
        }
        for attr, key in shared.items():
            if not hasattr(env, attr):
                continue  # the env changed shape: just use its own functions
            fn = self._compiled.setdefault(attr, {}).setdefault(key, getattr(env, attr))
            setattr(env, attr, fn)
        return env

    def run(self, policy, cfg: EnvConfig, seed: int, episodes: int, progress=None,
            trace_episodes: int = TRACE_EPISODES, object_name: str = "") -> ObjectRun:
        import time

        t0 = time.perf_counter()
        env = self.make_env(cfg)
        keys = mujoco_keys(seed, episodes)
        results, traces = [], []
        for i in range(episodes):
            res, tr = run_mujoco_episode(env, policy, keys[i], record=i < trace_episodes)
            results.append(res)
            if tr is not None:
                tr.object_name = object_name
                traces.append(tr)
            if progress is not None:
                progress.update(1)
        return ObjectRun(object_name, results, traces, time.perf_counter() - t0)


def run_mujoco_episode(env, policy, key, record: bool = False, on_step: Callable | None = None):
    """One episode on a ``MujocoPushEnv`` reset with ``key``. Returns (EpisodeResult, Trace|None).

    ``on_step(env)`` is called after the reset and after every step (e.g. to render). A policy
    with ``reset(key)`` is reset with the episode's key after the environment.
    """
    obs = env.reset(key)
    if hasattr(policy, "reset"):  # a per-episode policy (pushjax.stall_exploration)
        policy.reset(key)
    target = np.asarray(env.params.target_xy)
    if on_step is not None:
        on_step(env)
    ret, toppled = 0.0, False
    d2s, actions, object_xy = [float(obs[1])], [], [np.array(obs[3:5])]
    while True:
        action = np.asarray(policy.act(obs, target), np.float64)
        obs, done, info = env.step(action)
        ret += info.reward
        toppled |= info.toppled
        object_xy.append(np.array(obs[3:5]))
        if record:
            d2s.append(float(info.d2))
            actions.append(action)
        if on_step is not None:
            on_step(env)
        if done:
            break
    res = EpisodeResult(success=bool(info.success), steps=int(env.steps),
                        final_distance_m=float("nan") if info.nonfinite else float(info.d2),
                        ret=float(ret), failure=bool(info.failure), nonfinite=bool(info.nonfinite),
                        toppled=toppled,
                        stalled=stalled(np.asarray(object_xy), int(env.steps),
                                        bool(info.success or info.failure or info.nonfinite)),
                        sampled_steps=int(getattr(policy, "sampled_steps", 0)))
    tr = Trace(np.asarray(d2s), np.asarray(actions).reshape(-1, 3), res.success) if record else None
    return res, tr


class MjxRunner:
    """All episodes of one object at once: ``vmap`` of ``PushEnv.reset``/``step`` under one
    jitted ``lax.while_loop`` of at most ``max_steps`` steps. Each episode's first ``done``
    ends it (its later steps are computed but masked); the loop stops when all have ended."""

    def __init__(self, impl: str = "auto", env_factory: Callable | None = None):
        """env_factory(cfg, max_worlds) -> PushEnv replaces ``PushEnv(cfg, max_worlds=...)``, e.g.
        to run a scene with other physics options (bench/bench_physics_shortcuts.py)."""
        self.impl = impl
        self.env_factory = env_factory
        self.backend_name = None

    def run(self, policy, cfg: EnvConfig, seed: int, episodes: int, progress=None,
            trace_episodes: int = TRACE_EPISODES, object_name: str = "") -> ObjectRun:
        import time

        import jax
        import jax.numpy as jnp

        from pushjax.mjx_env import PushEnv

        if hasattr(policy, "reset"):
            raise ValueError(f"{policy.name}: a per-episode policy (stall exploration) runs on C MuJoCo only")
        t0 = time.perf_counter()
        cfg = dataclasses.replace(cfg, impl=self.impl)
        _quiet_warp()
        env = (self.env_factory or (lambda c, n: PushEnv(c, max_worlds=n)))(cfg, episodes)
        self.backend_name = env.backend
        max_steps = cfg.task.max_steps
        reset, step = jax.vmap(env.reset), jax.vmap(env.step)

        def rollout(keys):
            s = reset(keys)
            n = keys.shape[0]
            false = jnp.zeros(n, bool)
            d2_buf = jnp.zeros((max_steps, n), s.obs.dtype)
            act_buf = jnp.zeros((max_steps, n, env.action_size), s.obs.dtype)
            xy_buf = jnp.zeros((max_steps, n, 2), s.obs.dtype)  # the object's position after each step
            carry = (jnp.zeros((), jnp.int32), s, false, jnp.zeros(n, jnp.int32), jnp.zeros(n), s.obs[:, 1],
                     false, false, false, false, d2_buf, act_buf, xy_buf)

            def cond(c):  # stop at the step limit or once every episode has ended
                return (c[0] < max_steps) & ~jnp.all(c[2])

            def body(c):
                t, s, done, steps, ret, final_d2, succ, fail, nonfinite, toppled, d2_buf, act_buf, xy_buf = c
                a = policy.act_batch(s.obs, s.info["target"])
                s2 = step(s, a)
                live = ~done
                ret = ret + jnp.where(live, s2.reward, 0.0)
                steps = steps + live.astype(jnp.int32)
                final_d2 = jnp.where(live, s2.obs[:, 1], final_d2)
                succ = succ | (live & (s2.metrics["success"] > 0))
                fail = fail | (live & (s2.metrics["failure"] > 0))
                nonfinite = nonfinite | (live & (s2.metrics["nonfinite"] > 0))
                toppled = toppled | (live & (s2.metrics["toppled"] > 0))
                done = done | (s2.done > 0)
                d2_buf = d2_buf.at[t].set(s2.obs[:, 1])
                act_buf = act_buf.at[t].set(a.astype(act_buf.dtype))
                xy_buf = xy_buf.at[t].set(s2.obs[:, 3:5])
                return (t + 1, s2, done, steps, ret, final_d2, succ, fail, nonfinite, toppled, d2_buf, act_buf,
                        xy_buf)

            c = jax.lax.while_loop(cond, body, carry)
            return c[3:10], s.obs[:, 1], c[10], c[11], s.obs[:, 3:5], c[12]

        (steps, ret, final_d2, succ, fail, nonfinite, toppled), d2_0, d2s, acts, xy_0, xys = jax.device_get(
            jax.jit(rollout)(episode_keys(seed, episodes)))
        results = [EpisodeResult(success=bool(succ[i]), steps=int(steps[i]),
                                 final_distance_m=float("nan") if nonfinite[i] else float(final_d2[i]),
                                 ret=float(ret[i]), failure=bool(fail[i]), nonfinite=bool(nonfinite[i]),
                                 toppled=bool(toppled[i]),
                                 stalled=stalled(np.concatenate([xy_0[i][None], xys[:, i]]), int(steps[i]),
                                                 bool(succ[i] or fail[i] or nonfinite[i])))
                   for i in range(episodes)]
        traces = []
        for i in range(min(trace_episodes, episodes)):
            t = results[i].steps
            traces.append(Trace(np.concatenate([[d2_0[i]], d2s[:t, i]]), np.asarray(acts[:t, i]),
                                results[i].success, object_name))
        if progress is not None:
            progress.update(episodes)
        return ObjectRun(object_name, results, traces, time.perf_counter() - t0)


def _quiet_warp() -> None:
    """Keep Warp's init banner and per-kernel load timings off stdout (the report is there)."""
    from pushjax.mjx_env import quiet_warp, warp_available  # noqa: PLC0415

    if warp_available():
        quiet_warp()


def summarize(run: ObjectRun) -> dict:
    """The per-object metrics of the JSON report."""
    eps = run.episodes
    n = len(eps)
    succ_steps = [e.steps for e in eps if e.success]
    final = np.array([e.final_distance_m for e in eps], float)
    finite = final[np.isfinite(final)]
    return {
        "success_rate": float(np.mean([e.success for e in eps])) if n else 0.0,
        "success_ci95": [round(x, 4) for x in wilson_interval(len(succ_steps), n)],  # Wilson score interval
        "mean_steps_success": float(np.mean(succ_steps)) if succ_steps else None,
        "median_steps_success": float(np.median(succ_steps)) if succ_steps else None,
        "final_distance_m_mean": float(finite.mean()) if finite.size else None,
        "final_distance_m_median": float(np.median(finite)) if finite.size else None,
        "mean_return": float(np.mean([e.ret for e in eps])) if n else 0.0,
        "episodes": n,
        "successes": len(succ_steps),
        "failures": int(sum(e.failure for e in eps)),
        "nonfinite": int(sum(e.nonfinite for e in eps)),
        "toppled": int(sum(e.toppled for e in eps)),
        "stalled": int(sum(e.stalled for e in eps)),
        "episodes_sampled": int(sum(e.sampled_steps > 0 for e in eps)),  # stall exploration drew in these
        "wall_s": round(run.wall_s, 3),
        "per_episode": [{"success": e.success, "steps": e.steps,
                         "final_distance_m": None if not np.isfinite(e.final_distance_m) else e.final_distance_m,
                         "return": e.ret, "toppled": e.toppled, "stalled": e.stalled,
                         "sampled_steps": e.sampled_steps} for e in eps],
    }


def steps_to_success(run: ObjectRun) -> list[int]:
    return [e.steps for e in run.episodes if e.success]
