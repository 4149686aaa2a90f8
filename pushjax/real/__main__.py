"""``python -m pushjax.real {calibrate,run} ...`` (or ``pushjax-deploy``): the robot CLI of
``pushjax.real.cli``. When the command renders (the simulated camera: ``calibrate``, ``run``
with camera perception) it picks a working offscreen ``MUJOCO_GL`` first (OSMesa on a
display-less Linux), before anything imports MuJoCo; ``--help`` and ``--perception truth``
need no rendering."""
import sys


def _last_value(argv: list[str], option: str) -> str | None:
    """The value of the last ``option VALUE`` / ``option=VALUE`` in ``argv`` (argparse keeps the last)."""
    value = None
    for i, a in enumerate(argv):
        if a == option and i + 1 < len(argv):
            value = argv[i + 1]
        elif a.startswith(option + "="):
            value = a.split("=", 1)[1]
    return value


def renders(argv: list[str]) -> bool:
    """Whether the command line would render with MuJoCo's simulated camera: ``calibrate`` or
    ``run`` (camera perception, the default) on the simulated robot. A cheap look at ``argv``
    (the parser proper, which imports MuJoCo, runs afterwards); the subcommand comes first."""
    if not argv or argv[0] not in ("run", "calibrate") or any(a in ("-h", "--help") for a in argv):
        return False
    if _last_value(argv, "--robot") == "franka":  # a real camera
        return False
    return argv[0] == "calibrate" or _last_value(argv, "--perception") != "truth"


def main(argv=None) -> int:
    from pushjax.evaluation.video import VideoError, choose_gl_backend

    args = sys.argv[1:] if argv is None else list(argv)
    if renders(args):
        try:
            choose_gl_backend(needed_by="the simulated camera (calibrate, run --perception camera)")
        except VideoError as exc:
            hint = "; or run with --perception truth" if args[0] == "run" else ""
            print(f"error: {exc}{hint}", file=sys.stderr)
            return 2
    from pushjax.real.cli import main as deploy_main

    return deploy_main(argv)


if __name__ == "__main__":
    sys.exit(main())
