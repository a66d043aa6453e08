"""Atomic file writes for run directories (the project's one writer, :mod:`contact.files`)."""

from contact.files import atomic_write, atomic_write_json, atomic_write_npz, atomic_write_text

__all__ = ["atomic_write", "atomic_write_json", "atomic_write_npz", "atomic_write_text"]
