"""The moving track model of :mod:`models.track_model` as an Exudyn object under one wheelset.

One ``ObjectGenericODE2`` per wheelset carries the seven track coordinates (vertical: z_rail_left,
z_rail_right, z_sleeper, roll_sleeper; lateral: y_rail_left, y_rail_right, y_sleeper) with the mass, damping
and stiffness matrices of :func:`models.track_model.vertical_matrices` / ``lateral_matrices``. The track moves
with its wheelset (no longitudinal coordinate), as in the thesis' moving track model. The wheel-rail element
reads the rail displacements of each side and returns its contact reactions to these coordinates through its
load object (one force user function over the wheelsets' and tracks' nodes, at every Runge-Kutta stage).

Coordinate signs: vertical up; lateral along the ground y axis (to the left), like the wheelset coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

from scipy.linalg import block_diag

from .track_model import TrackParameters, lateral_matrices, vertical_matrices

# indices of the rail coordinates: [side][0 = vertical, 1 = lateral], side 0 left, 1 right
RAIL_DOFS = ((0, 4), (1, 5))


@dataclass
class TrackHandles:
    """Exudyn indices of one moving track."""

    node: int
    body: int
    parameters: TrackParameters


def track_matrices(params: TrackParameters):
    """Block-diagonal M, C, K (7 x 7) of the vertical and lateral sets."""
    Mv, Cv, Kv = vertical_matrices(params)
    Ml, Cl, Kl = lateral_matrices(params)
    return block_diag(Mv, Ml), block_diag(Cv, Cl), block_diag(Kv, Kl)


def add_moving_track(mbs, params: TrackParameters | None = None) -> TrackHandles:
    """Add a moving track (its contact forces come from the wheel-rail element's load object)."""
    import exudyn as exu
    import exudyn.itemInterface as eii

    params = params or TrackParameters()
    M, C, K = track_matrices(params)
    node = mbs.AddNode(eii.NodeGenericODE2(referenceCoordinates=[0.0] * 7, initialCoordinates=[0.0] * 7,
                                          initialCoordinates_t=[0.0] * 7, numberOfODE2Coordinates=7))
    body = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=[node], massMatrix=exu.MatrixContainer(M),
                                               stiffnessMatrix=exu.MatrixContainer(K),
                                               dampingMatrix=exu.MatrixContainer(C)))
    return TrackHandles(node, body, params)
