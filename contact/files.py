"""Atomic file writing, the one writer every file of the project goes through.

A file is written to a temporary file in the same directory and renamed over its name only when complete, so
a reader (or a resumed run) never sees a half-written file and a failed write leaves the old file in place.
Used by the run directories, the restart states, the contact histories, the figures and the caches.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from pathlib import Path

import numpy as np

from .errors import InputError


_KINDS = ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
          (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def check_write_target(path: Path) -> None:
    """Nothing but a regular file (or nothing) may be replaced: a write never removes a device, a FIFO, a
    socket or a folder, nor a symbolic link (which could point out of the folder the write is meant for)."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    except OSError as exc:              # too long, a file as a folder: the user's path
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(mode):
        kind = next((name for test, name in _KINDS if test(mode)), "not a regular file")
        raise InputError(f"cannot write {path}: it is {kind}; give a regular file or a new path")


def atomic_write(path, write) -> Path:
    """Write ``path`` atomically: ``write(fh)`` fills a binary file object in the target's folder, which then
    replaces the target; returns the path. Only a regular file or a new path is written."""
    path = Path(path)
    if "\0" in str(path):
        raise InputError(f"cannot write {str(path)!r}: the path holds a NUL character")
    check_write_target(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix="." + path.name + ".", suffix=".tmp", dir=path.parent)
    except OSError as exc:              # no such folder, a file in the way, no permission: the user's path
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        check_write_target(path)        # again: something may have been put there meanwhile
        os.replace(tmp, path)
    except (OSError, InputError) as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, InputError):
            raise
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


# Largest input file of each kind (bytes): far above any real input, small enough that a wrong file (a disk
# image, /dev/zero) is refused at once instead of filling the memory.
INPUT_LIMITS = {
    "config": 4 << 20,           # a study config, a contact case, a track-model file: a few hundred lines
    "profile": 32 << 20,         # a profile: a few hundred thousand points of about 30 characters
    "table": 256 << 20,          # a roughness record or a receptance: 1e6-1e7 rows
    "array": 1 << 30,            # an .npz: a rail mesh, an undeformed distance, a restart state
}


def check_input_file(path, what: str, kind: str = "config", error=InputError) -> Path:
    """``path`` if it is a regular file (symbolic links followed) of at most ``INPUT_LIMITS[kind]`` bytes; else
    ``error`` naming ``what``. A FIFO, a device or a socket is refused without opening it, so nothing waits."""
    path = Path(path)
    try:
        info = os.stat(path)
    except (OSError, ValueError) as exc:          # missing, too long a name, a NUL in it
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise error(f"cannot read {what} {path}: {reason}") from None
    if not stat.S_ISREG(info.st_mode):
        kind_name = next((name for test, name in _KINDS if test(info.st_mode)), "not a regular file")
        raise error(f"cannot read {what} {path}: it is {kind_name}, not a regular file")
    if info.st_size > INPUT_LIMITS[kind]:
        raise error(f"cannot read {what} {path}: {info.st_size} bytes, more than the {INPUT_LIMITS[kind]} a "
                    f"{kind} file may have")
    return path


def read_input_bytes(path, what: str, kind: str = "config", error=InputError) -> bytes:
    """The content of an input file checked by :func:`check_input_file`, opened without blocking and read up
    to its limit (a file that grows or is swapped meanwhile cannot make the read wait or run without bound)."""
    path = check_input_file(path, what, kind, error)
    limit = INPUT_LIMITS[kind]
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
                raise error(f"cannot read {what} {path}: not a regular file")
            data = fh.read(limit + 1)
    except OSError as exc:
        raise error(f"cannot read {what} {path}: {exc.strerror or exc}") from None
    if len(data) > limit:
        raise error(f"cannot read {what} {path}: more than the {limit} bytes a {kind} file may have")
    return data


def read_input_text(path, what: str, kind: str = "config", error=InputError) -> str:
    """The content of an input file (:func:`read_input_bytes`) as UTF-8 text; other bytes are one ``error``
    naming the file and where its text breaks."""
    data = read_input_bytes(path, what, kind, error)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"cannot read {what} {path}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None


def read_npz(path, what: str = "file", error=InputError) -> dict:
    """All arrays of an ``.npz`` file, read eagerly without pickle; a missing, truncated or damaged file (or
    one with object arrays) raises ``error`` (an :class:`InputError` kind) naming ``what`` and the path."""
    check_input_file(path, what, "array", error)
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files}
    except Exception as exc:          # OSError, BadZipFile, EOFError, ValueError, KeyError, zlib.error, ...
        reason = (str(exc).splitlines() or [""])[0] or type(exc).__name__
        raise error(f"cannot read {what} {path}: {reason}") from None
