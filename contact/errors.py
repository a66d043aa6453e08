"""Typed exceptions of the contact kernels.

Every error caused by the user's input derives from :class:`InputError` (a ``ValueError``), so callers such as
the command line can turn it into one clear line and exit code 2. A solver that did not converge raises
:class:`ConvergenceError`, which is not the user's input: where a step may be left out (the re-evaluation of a
recorded passage) it is counted, elsewhere it is reported. Anything else is a bug and stops the run.
"""


class InputError(ValueError):
    """Invalid input to a kernel: non-physical value, wrong shape, NaN, unreadable file."""


class ProfileError(InputError):
    """A profile file or point set that cannot be used (unreadable, too short, not monotone)."""


class ContactGridError(InputError):
    """The contact does not fit the element grid: it reaches the grid's edge or beyond a profile's end, or
    covers fewer elements than the solver needs."""


class ConvergenceError(RuntimeError):
    """An iterative solver did not converge (normal or tangential problem, steady state, force matching)."""


class ContactGeometryError(InputError):
    """The wheelset cannot be placed on the track (no contact found, profiles do not overlap)."""
