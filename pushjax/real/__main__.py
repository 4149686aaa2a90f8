"""``python -m pushjax.real {calibrate,run} ...`` (or ``pushjax-deploy``): the robot CLI of
``pushjax.real.cli``. When the command renders (the simulated camera: ``calibrate``, ``run``
with camera perception) it picks a working offscreen ``MUJOCO_GL`` first (OSMesa on a
display-less Linux), before anything imports MuJoCo; ``--help`` and ``--perception truth``
need no rendering."""
import sys


def renders(argv: list[str]) -> bool:
    """Whether the command line would render with MuJoCo's simulated camera (a cheap look at
    ``argv``; the parser proper runs afterwards)."""
    if any(a in ("-h", "--help") for a in argv):
        return False
    if "calibrate" in argv:
        return "--robot" not in argv or argv[argv.index("--robot") + 1:argv.index("--robot") + 2] != ["franka"]
    if "--robot" in argv and argv[argv.index("--robot") + 1:argv.index("--robot") + 2] == ["franka"]:
        return False  # a real camera
    if "--perception" in argv:
        return argv[argv.index("--perception") + 1:argv.index("--perception") + 2] != ["truth"]
    return any(a.startswith("--perception=") and a != "--perception=truth" for a in argv) or \
        not any(a.startswith("--perception=") for a in argv)


def main(argv=None) -> int:
    from pushjax.evaluation.video import VideoError, choose_gl_backend

    args = sys.argv[1:] if argv is None else list(argv)
    if renders(args):
        try:
            choose_gl_backend(needed_by="the simulated camera (calibrate, run --perception camera)")
        except VideoError as exc:
            print(f"error: {exc}; or run with --perception truth", file=sys.stderr)
            return 2
    from pushjax.real.cli import main as deploy_main

    return deploy_main(argv)


if __name__ == "__main__":
    sys.exit(main())
