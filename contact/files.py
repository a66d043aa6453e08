"""Atomic file writing, the one writer every file of the project goes through.

A file is written to a temporary file in the same directory and renamed over its name only when complete, so
a reader (or a resumed run) never sees a half-written file and a failed write leaves the old file in place.
Used by the run directories, the restart states, the contact histories, the figures and the caches.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError


def atomic_write(path, write) -> Path:
    """Write ``path`` atomically: ``write(fh)`` fills a binary file object; returns the path."""
    path = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    except OSError as exc:              # no such folder, a file in the way, no permission: the user's path
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path, text: str) -> Path:
    return atomic_write(path, lambda fh: fh.write(text.encode()))


def atomic_write_json(path, data) -> Path:
    """JSON with numpy scalars and arrays as numbers and lists; non-finite numbers are refused (strict JSON)."""
    return atomic_write_text(path, json.dumps(data, indent=2, default=_json_default, allow_nan=False) + "\n")


def atomic_write_npz(path, compressed: bool = False, **arrays) -> Path:
    save = np.savez_compressed if compressed else np.savez
    return atomic_write(path, lambda fh: save(fh, **arrays))


def _json_default(value):
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def read_npz(path, what: str = "file", error=InputError) -> dict:
    """All arrays of an ``.npz`` file, read eagerly without pickle; a missing, truncated or damaged file (or
    one with object arrays) raises ``error`` (an :class:`InputError` kind) naming ``what`` and the path."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files}
    except Exception as exc:          # OSError, BadZipFile, EOFError, ValueError, KeyError, zlib.error, ...
        reason = (str(exc).splitlines() or [""])[0] or type(exc).__name__
        raise error(f"cannot read {what} {path}: {reason}") from None
