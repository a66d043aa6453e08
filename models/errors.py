"""Errors of the vehicle-track models."""


class DynamicsError(RuntimeError):
    """The time integration failed: a wheelset derailed or lost its rail for too long, or the state diverged or
    became non-finite. Not the user's input (a study may derail at a speed the curve does not allow): the message
    names the wheelset, the time and the track position where known."""
