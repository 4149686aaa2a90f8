"""What every pushjax command line shares, so that an option means the same in each of them.

* :class:`Parser`: no abbreviated options (``--num-env`` is an error, never ``--num-envs``) and a
  one-line error that points to ``--help``, exit code 2.
* Exit codes: 0 done, 1 ran but the task failed (deploy), 2 bad input, 130 interrupted (Ctrl-C).
* The shared arguments: ``--checkpoint`` (a checkpoint or a training run directory),
  ``--object`` (a built-in name or an object file), ``--seed``, ``--out``; each command adds them
  with its own default and says in its help what the seed draws.
* :func:`resolve_checkpoint`: a training run directory stands for its best checkpoint.

Used by ``train.py`` (pushjax.training.cli), ``eval.py`` (pushjax.evaluation.cli) and
``python -m pushjax.real`` (pushjax.real.cli).
"""
from __future__ import annotations

import argparse
import math
import os
import pathlib
import sys

from pushjax.config import BUILTIN_OBJECTS
from pushjax.errors import PushjaxError

EXIT_OK = 0
EXIT_FAILED = 1        # deploy: the run ended without reaching the target
EXIT_USAGE = 2         # bad input: a one-line message on stderr
EXIT_INTERRUPTED = 130  # 128 + SIGINT, what shells report for Ctrl-C


class UsageError(PushjaxError, ValueError):
    """Bad command-line input; the message is printed as one line."""


class Parser(argparse.ArgumentParser):
    """argparse without abbreviations, with one-line errors (exit code 2). Sub-command parsers
    made with ``add_subparsers().add_parser`` are of this class too."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):  # one line instead of usage + message
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see --help)\n")


def add_checkpoint(group, *, default: str | None = None, scripted: bool = False) -> None:
    """``--checkpoint DIR``: a checkpoint directory or a training run directory (see
    :func:`resolve_checkpoint`); with ``scripted`` the word 'scripted' names the scripted pusher."""
    extra = ", or 'scripted' (the scripted reference pusher)" if scripted else ""
    dflt = f" (default {default})" if default else ""
    group.add_argument("--checkpoint", metavar="DIR", default=default,
                       help="checkpoint directory (pushjax.training.checkpoint), or a training run directory: "
                            f"its best/ checkpoint, else final/, else last/{extra}{dflt}")


def add_object(group, *, what: str, default: str = "block") -> None:
    """``--object NAME|FILE``: a built-in object name or an object MJCF file."""
    group.add_argument("--object", default=default, metavar="NAME|FILE",
                       help=f"{what}: a built-in name ({', '.join(BUILTIN_OBJECTS)}) or an object .xml "
                            f"(default {default})")


SEED_MAX = 2**32 - 1  # numpy's and JAX's seeds are unsigned 32-bit words


def _parsed(text: str, convert, what: str):
    """``convert(text)``, or the argparse error "expected WHAT, not 'TEXT'"."""
    try:
        return convert(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, not {text!r}") from None


def seed_int(text: str) -> int:
    """argparse type of a seed: a whole number in [0, SEED_MAX] (numpy refuses negatives, JAX
    overflows past 32 bits; both with a traceback)."""
    value = _parsed(text, int, "a whole number")
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"must be in [0, {SEED_MAX}], got {value}")
    return value


def _whole(text: str) -> int:
    """A whole number from ``text`` ("64", "1e3"; not "0.5", "inf" or "abc")."""
    value = _parsed(text, float, "a whole number")
    if not (math.isfinite(value) and value.is_integer()):
        raise argparse.ArgumentTypeError(f"expected a whole number, not {text!r}")
    return int(value)


def positive_int(text: str) -> int:
    """argparse type of a whole number >= 1."""
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def nonneg_int(text: str) -> int:
    """argparse type of a whole number >= 0."""
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def positive_float(text: str) -> float:
    """argparse type of a finite number > 0 (a size, a time-out)."""
    value = finite_nonneg_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text}")
    return value


def unit_fraction(text: str) -> float:
    """argparse type of a fraction in (0, 1] (a scale of a limit)."""
    value = positive_float(text)
    if value > 1:
        raise argparse.ArgumentTypeError(f"must be in (0, 1], got {text}")
    return value


def finite_nonneg_float(text: str) -> float:
    """argparse type of a finite number >= 0 (a noise std, a tolerance)."""
    value = _parsed(text, float, "a number")
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0, got {text}")
    return value


def add_seed(group, *, what: str, default: int = 0) -> None:
    """``--seed N``; ``what`` says what it draws in this command."""
    group.add_argument("--seed", type=seed_int, default=default, help=f"random seed: {what} (default {default})")


def add_out(group, *, what: str, default=None, required: bool = False) -> None:
    """``--out DIR|FILE``, a pathlib.Path; ``what`` says what is written and the default."""
    group.add_argument("--out", type=pathlib.Path, default=default, required=required, metavar="PATH", help=what)


def writable_file(path, option: str, overwrite: bool = False, suffixes: tuple[str, ...] = ()) -> pathlib.Path:
    """The output file ``path`` of ``option``, checked before a long job (its result would be
    lost at the end): a file name (ending in one of ``suffixes`` if given) in a writable
    directory, created if missing; an existing file only with ``overwrite``. UsageError otherwise."""
    p = pathlib.Path(path)
    if p.is_dir():
        raise UsageError(f"{option} {p} is a directory; give a file name")
    if suffixes and p.suffix.lower() not in suffixes:
        raise UsageError(f"{option} {p}: the file name must end in {' or '.join(suffixes)}")
    if p.exists() and not overwrite:
        raise UsageError(f"{option} {p} exists; pass --overwrite to replace it, or give another name")
    parent = p.parent if str(p.parent) else pathlib.Path(".")
    if parent.exists() and not parent.is_dir():
        raise UsageError(f"{option} {p}: {parent} is not a directory")
    parent.mkdir(parents=True, exist_ok=True)
    if not os.access(parent, os.W_OK):
        raise UsageError(f"{option} {p}: directory {parent} is not writable")
    return p


# --- Checkpoints named on the command line ------------------------------------------------

RUN_SUBDIRS = ("final", "best", "last")  # train.py's checkpoint directories inside a run
# What --checkpoint RUN loads: the first of these a run directory holds, and what it is.
RUN_PREFERENCE = (("best", "best evaluation"), ("final", "end of training"), ("last", "latest checkpoint"))


def resolve_checkpoint(path: str) -> str:
    """The checkpoint directory to load for ``path``: ``path`` itself when it is a checkpoint
    (or not a directory at all: loading then says what is wrong), else, for a training run
    directory, ``RUN/best``, ``RUN/final`` or ``RUN/last`` (the first that exists), announced
    on stderr. Raises UsageError for a directory that is neither."""
    from pushjax.training.checkpoint import META, read_meta  # noqa: PLC0415 (keeps --help fast)

    p = pathlib.Path(path)
    if not p.is_dir() or (p / META).exists():
        return str(path)
    for sub, what in RUN_PREFERENCE:
        if (p / sub / META).is_file():
            chosen = p / sub
            print(f"using {chosen} ({what}: {checkpoint_summary(read_meta(chosen))})", file=sys.stderr)
            return str(chosen)
    raise UsageError(f"{p} is neither a checkpoint (no {META}) nor a training run directory (no "
                     f"{'/, '.join(s for s, _ in RUN_PREFERENCE)}/ checkpoint); pass RUN/final or RUN/best")


def checkpoint_summary(meta: dict) -> str:
    """'success 0.84 at epoch 12, 240,000 env steps' from a checkpoint's metadata."""
    rate = meta.get("success_rate")
    success = f"success {rate:.2f}" if isinstance(rate, (int, float)) else "success rate not recorded"
    steps = meta.get("env_steps")
    steps = f"{steps:,}" if isinstance(steps, int) else "?"
    return f"{success} at epoch {meta.get('epoch', '?')}, {steps} env steps"
