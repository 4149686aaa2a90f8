"""Render evaluation episodes to an mp4 or an animated GIF (offscreen ``mujoco.Renderer``, camera "overview").

Headless machines render through OSMesa (CPU) or EGL (GPU). MuJoCo picks the OpenGL
backend from ``MUJOCO_GL`` when it is *imported*, so ``choose_gl_backend`` must run before
anything imports mujoco: without a display and without ``MUJOCO_GL`` it selects
``osmesa``. Needs the system library ``libosmesa6`` (``apt-get install -y libosmesa6``)
and PyOpenGL (a mujoco dependency).

Frames are written with imageio (if installed, via its ffmpeg plugin) or OpenCV's
``VideoWriter`` with the ``mp4v`` codec (opencv-python-headless).
"""
from __future__ import annotations

import os
import pathlib
import sys
import warnings

from pushjax.errors import PushjaxError, first_line

CAMERA = "overview"
WIDTH, HEIGHT = 480, 360
INSTALL_HINT = ("install OSMesa (apt-get install -y libosmesa6) and run with MUJOCO_GL=osmesa, "
                "or MUJOCO_GL=egl on a machine with a GPU driver")


class VideoError(PushjaxError, RuntimeError):
    """Rendering or writing the video is impossible here; the message says what to install."""


def osmesa_available() -> bool:
    """Whether PyOpenGL will find the OSMesa library (``libOSMesa.so``, package libosmesa6)."""
    import ctypes.util

    return ctypes.util.find_library("OSMesa") is not None


def check_gl_env() -> None:
    """With ``MUJOCO_GL=osmesa`` but no OSMesa library, ``import mujoco`` itself fails deep in
    PyOpenGL (AttributeError); say what to install instead."""
    if os.environ.get("MUJOCO_GL", "").strip().lower() == "osmesa" and "mujoco" not in sys.modules \
            and not osmesa_available():
        raise VideoError("MUJOCO_GL=osmesa but the OSMesa library is not installed: "
                         "apt-get install -y libosmesa6 (or unset MUJOCO_GL / use MUJOCO_GL=egl)")


def choose_gl_backend(needed_by: str = "--video") -> str:
    """Set ``MUJOCO_GL=osmesa`` on a display-less Linux unless the user chose a backend.

    Raises VideoError when offscreen rendering cannot work (no OSMesa library); its message
    names ``needed_by``, what renders."""
    if "MUJOCO_GL" not in os.environ and sys.platform.startswith("linux") and not os.environ.get("DISPLAY") \
            and not os.environ.get("WAYLAND_DISPLAY"):
        if "mujoco" in sys.modules:
            return os.environ.get("MUJOCO_GL", "")  # too late to choose; keep what mujoco took
        if not osmesa_available():
            raise VideoError(f"{needed_by} on a machine without a display needs OSMesa: apt-get install -y "
                             "libosmesa6 (then MUJOCO_GL=osmesa is used), or set MUJOCO_GL=egl with a GPU driver")
        os.environ["MUJOCO_GL"] = "osmesa"
    check_gl_env()
    return os.environ.get("MUJOCO_GL", "")


def make_renderer(model, width: int = WIDTH, height: int = HEIGHT):
    """A ``mujoco.Renderer`` or VideoError with a one-line install hint."""
    import mujoco

    try:
        with warnings.catch_warnings():  # GLFW warns per failed call; the error below says it all
            warnings.simplefilter("ignore")
            r = mujoco.Renderer(model, height=height, width=width)
    except Exception as exc:  # ImportError / OSError / RuntimeError / mujoco.FatalError from GL setup
        gl = os.environ.get("MUJOCO_GL", "(unset)")
        raise VideoError(f"cannot render video (MUJOCO_GL={gl}: {first_line(exc, with_type=True)}); {INSTALL_HINT}") from None
    return r


def check_rendering(model) -> None:
    """Fail early (before a long evaluation) if offscreen rendering does not work here."""
    import mujoco

    r = make_renderer(model, 64, 48)
    try:
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        r.update_scene(data, camera=CAMERA)
        r.render()
    except VideoError:
        raise
    except Exception as exc:
        raise VideoError(f"cannot render video ({first_line(exc, with_type=True)}); {INSTALL_HINT}") from None
    finally:
        r.close()


class _GifWriter:
    """An animated GIF (Pillow), for the README: frames are kept and written at ``close``,
    with one adaptive palette per frame; ``scale`` shrinks them (kB matter in a README)."""

    def __init__(self, path: pathlib.Path, fps: float, scale: float = 0.5):
        self.path, self.fps, self.scale, self.frames = path, fps, scale, []

    def add(self, rgb) -> None:
        from PIL import Image  # noqa: PLC0415

        img = Image.fromarray(rgb)
        if self.scale != 1.0:
            img = img.resize((int(img.width * self.scale), int(img.height * self.scale)), Image.LANCZOS)
        self.frames.append(img.convert("P", palette=Image.ADAPTIVE, colors=64))

    def close(self) -> None:
        if self.frames:
            self.frames[0].save(str(self.path), format="GIF", save_all=True, append_images=self.frames[1:],
                                duration=int(round(1000 / self.fps)), loop=0, optimize=True)
            self.frames = []


class _Writer:
    def __init__(self, path: pathlib.Path, fps: float, size: tuple[int, int]):
        self.path = path
        self._iio = None
        self._cv = None
        try:
            import imageio.v2 as iio  # noqa: F401

            self._iio = iio.get_writer(str(path), fps=fps, codec="libx264", macro_block_size=8)
        except Exception:
            self._iio = None
        if self._iio is None:
            try:
                import cv2
            except ImportError:
                raise VideoError("cannot write mp4: install imageio[ffmpeg] or opencv-python-headless") from None
            self._cv2 = cv2
            self._cv = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, size)
            if not self._cv.isOpened():
                raise VideoError(f"cannot open {path} for writing with OpenCV's mp4v codec")

    def add(self, rgb) -> None:
        if self._iio is not None:
            self._iio.append_data(rgb)
        else:
            self._cv.write(self._cv2.cvtColor(rgb, self._cv2.COLOR_RGB2BGR))

    def close(self) -> None:
        if self._iio is not None:
            self._iio.close()
        elif self._cv is not None:
            self._cv.release()


def render_episodes(runner, policy, cfg, keys, path: pathlib.Path, fps: float,
                    width: int = WIDTH, height: int = HEIGHT, hold_frames: int = 10) -> dict:
    """Play ``keys`` episodes on C MuJoCo, one frame per control step, into ``path``.

    Written to a temporary name next to ``path`` and renamed into place when complete.
    Returns a small summary (frames, episodes).
    """
    from pushjax.evaluation.runner import run_mujoco_episode

    env = runner.make_env(cfg)
    renderer = make_renderer(env.model, width, height)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    writer = _GifWriter(tmp, fps) if path.suffix.lower() == ".gif" else _Writer(tmp, fps, (width, height))
    frames = 0
    last = None
    try:
        def grab(e):
            nonlocal frames, last
            renderer.update_scene(e.data, camera=CAMERA)
            last = renderer.render()
            writer.add(last)
            frames += 1

        for key in keys:
            run_mujoco_episode(env, policy, key, on_step=grab)
            for _ in range(hold_frames):  # pause on the final state
                writer.add(last)
                frames += 1
        writer.close()
        os.replace(tmp, path)
    except BaseException:
        writer.close()
        if tmp.exists():
            tmp.unlink()
        raise
    finally:
        renderer.close()
    return {"path": str(path), "frames": frames, "episodes": len(keys)}
