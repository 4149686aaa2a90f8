"""Atomic file writes (a temporary file in the same directory, fsync, then rename), and JSON
files that may be gzip-compressed (``*.json.gz``: evaluation reports shrink 6-10 times)."""
from __future__ import annotations

import gzip
import json
import os
import pathlib
import tempfile
import zlib


def atomic_write(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the whole new one."""
    path = pathlib.Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent if str(path.parent) else ".", prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_json(path: str | os.PathLike, obj) -> None:
    """``obj`` as indented JSON; gzip-compressed when ``path`` ends in ``.gz`` (no file name or
    time in the gzip header, so the same object always gives the same bytes)."""
    data = (json.dumps(obj, indent=2, allow_nan=False) + "\n").encode()
    if pathlib.Path(path).suffix.lower() == ".gz":
        data = gzip.compress(data, compresslevel=9, mtime=0)
    atomic_write(path, data)


def read_json(path: str | os.PathLike):
    """The JSON value in ``path``, gzip-compressed or not (told by its first two bytes, not its
    name). Raises OSError (missing, unreadable, or a broken gzip stream), EOFError (a truncated
    gzip stream) or ValueError (not JSON)."""
    raw = pathlib.Path(path).read_bytes()
    if raw[:2] == b"\x1f\x8b":
        try:
            raw = gzip.decompress(raw)
        except zlib.error as exc:  # a corrupt deflate stream: report it as the file's fault
            raise OSError(f"corrupt gzip data ({exc})") from None
    return json.loads(raw)
