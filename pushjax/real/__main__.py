"""``python -m pushjax.real {calibrate,run} ...`` (or ``pushjax-deploy``): the robot CLI of
``pushjax.real.cli``. It picks a working offscreen ``MUJOCO_GL`` first (OSMesa on a
display-less Linux; the simulated camera renders images), before anything imports MuJoCo."""
import sys


def main(argv=None) -> int:
    from pushjax.evaluation.video import VideoError, choose_gl_backend

    try:
        choose_gl_backend()
    except VideoError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from pushjax.real.cli import main as deploy_main

    return deploy_main(argv)


if __name__ == "__main__":
    sys.exit(main())
