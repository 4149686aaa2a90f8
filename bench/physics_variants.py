"""Physics variants that could buy MJX throughput, shared by bench_env.py (GPU speed) and
bench_physics_shortcuts.py (does the task survive them? C MuJoCo).

Each variant changes the compiled scene's ``mjOption`` before an environment is built from it,
so the substep count (control_dt / timestep) follows the timestep.

``shipped`` is read from ``mjcf/arena.xml``: since 2026-12-15 (4 line-search iterations, no
joint-limit constraint rows: +28 % control steps/s on an H100, with no measured loss of task
success, BENCHMARKS.md). ``previous`` is the physics before it (8 line-search iterations, limit
rows on), which the checkpoints in ``checkpoints/`` were trained with. The other variants are
named relative to ``previous``, as they were measured.
"""
from __future__ import annotations

import dataclasses
import pathlib

import mujoco

ARENA_XML = pathlib.Path(__file__).resolve().parents[1] / "mjcf" / "arena.xml"


@dataclasses.dataclass(frozen=True)
class Variant:
    """timestep_s: physics step, s; iterations / ls_iterations: Newton solver and line-search
    iterations; joint_limits: False disables the joint-limit constraint rows (mjDSBL_LIMIT)."""

    timestep_s: float = 0.005
    iterations: int = 6
    ls_iterations: int = 8
    joint_limits: bool = True

    @property
    def label(self) -> str:
        parts = [f"timestep {self.timestep_s * 1e3:g} ms", f"{self.iterations} solver iterations",
                 f"{self.ls_iterations} line-search iterations"]
        if not self.joint_limits:
            parts.append("no joint-limit rows")
        return ", ".join(parts)

    @classmethod
    def of(cls, model: mujoco.MjModel) -> "Variant":
        """The variant a compiled model already runs."""
        return cls(timestep_s=float(model.opt.timestep), iterations=int(model.opt.iterations),
                   ls_iterations=int(model.opt.ls_iterations),
                   joint_limits=not model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_LIMIT))

    def apply(self, model: mujoco.MjModel) -> None:
        """Set these options on ``model`` in place (before put_model / make_data)."""
        model.opt.timestep = self.timestep_s
        model.opt.iterations = self.iterations
        model.opt.ls_iterations = self.ls_iterations
        if self.joint_limits:
            model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
        else:
            model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_LIMIT)


VARIANTS = {
    "shipped": Variant.of(mujoco.MjModel.from_xml_path(str(ARENA_XML))),  # read from mjcf/arena.xml
    "previous": Variant(),  # before 2026-12-15; the checkpoints were trained with it
    "dt10": Variant(timestep_s=0.01),
    "iter3": Variant(iterations=3),
    "ls4": Variant(ls_iterations=4),
    "ls2": Variant(ls_iterations=2),
    "nolimit": Variant(joint_limits=False),
}
