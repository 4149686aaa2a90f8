"""Error text helpers shared by every command line and loader.

Errors reach users as one line (never a traceback): ``first_line`` turns any exception into the
first line of its message.
"""
from __future__ import annotations


def first_line(exc: BaseException, *, with_type: bool = False) -> str:
    """The first line of ``exc``'s message (its type name if the message is empty);
    ``with_type``: prefixed with ``Type: ``."""
    text = str(exc).strip()
    if not text:
        return type(exc).__name__
    line = text.splitlines()[0]
    return f"{type(exc).__name__}: {line}" if with_type else line
