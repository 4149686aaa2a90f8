"""The root of pushjax's exceptions and the error-text helper shared by every command line.

Every error pushjax raises on purpose derives from ``PushjaxError`` (as mink's from
``MinkError``), so a caller can catch them all at once; each keeps its built-in base too
(``ValueError`` for bad input, ``RuntimeError`` for a failure), for code that catches those.
Errors reach users as one line (never a traceback): ``first_line`` turns any exception into the
first line of its message.
"""
from __future__ import annotations


class PushjaxError(Exception):
    """Base class of every error pushjax raises on purpose; the message is one line to show."""


def first_line(exc: BaseException, *, with_type: bool = False) -> str:
    """The first line of ``exc``'s message (its type name if the message is empty);
    ``with_type``: prefixed with ``Type: ``."""
    text = str(exc).strip()
    if not text:
        return type(exc).__name__
    line = text.splitlines()[0]
    return f"{type(exc).__name__}: {line}" if with_type else line
