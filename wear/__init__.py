"""Wear: Archard's law per contact element and its volume-preserving mapping onto the rail mesh."""

from .archard import HARDNESS, WEAR_COEFFICIENT, archard_depth, slip_distance
from .mapping import WearMesh

__all__ = ["HARDNESS", "WEAR_COEFFICIENT", "WearMesh", "archard_depth", "slip_distance"]
