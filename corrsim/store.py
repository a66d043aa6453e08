"""Atomic file writes for run directories (the project's one writer, :mod:`contact.files`), and the check of an
output file before a long computation."""

from pathlib import Path

from contact.errors import InputError
from contact.files import atomic_write, atomic_write_json, atomic_write_npz, atomic_write_text, check_write_target


def writable_file(path) -> Path:
    """``path`` if its folder exists (or can be made) and it is a regular file or a new path (never a device, a
    FIFO, a folder); else an :class:`InputError`."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror or exc}") from None
    check_write_target(path)
    return path


__all__ = ["atomic_write", "atomic_write_json", "atomic_write_npz", "atomic_write_text", "writable_file"]
