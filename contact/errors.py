"""Typed exceptions of the contact kernels.

Every error caused by the user's input derives from :class:`InputError` (a ``ValueError``), so callers such as
the command line can turn it into one clear line and exit code 2.
"""


class InputError(ValueError):
    """Invalid input to a kernel: non-physical value, wrong shape, NaN, unreadable file."""


class ProfileError(InputError):
    """A profile file or point set that cannot be used (unreadable, too short, not monotone)."""


class ContactGeometryError(InputError):
    """The wheelset cannot be placed on the track (no contact found, profiles do not overlap)."""
