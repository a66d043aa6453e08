"""Contact kernels of corrsim: profiles, wheel-rail contact geometry, Hertz, creep coefficients, FASTSIM.

This package computes with numpy, scipy and numba only (pandas is imported lazily by the ``to_pandas``
helpers; figures are drawn by :mod:`corrsim.figures.contact`); it never imports Exudyn or ``corrsim``.
All interfaces use SI units (m, N, Pa, rad; spin creepage in 1/m).
"""

from .errors import ContactGeometryError, ContactGridError, ConvergenceError, InputError, ProfileError
from .profile_files import read_profile
from .profiles import Profile, rail_50e3, wheel_s1002
from .hertz import HertzContact, hertz_from_curvatures, hertz_from_semi_axes, combined_modulus
from .creep import kalker_coefficients, linear_creep_forces, KalkerCoefficients
from .fastsim import FastsimResult, fastsim, fastsim_batch, fastsim_flexibilities
from .geometry import TrackSetup, WheelsetContact, ContactPoint, ContactTable, wheelset_contact, contact_table, equivalent_conicity

__all__ = [
    "InputError", "ProfileError", "ContactGeometryError", "ContactGridError", "ConvergenceError",
    "Profile", "read_profile", "rail_50e3", "wheel_s1002",
    "HertzContact", "hertz_from_curvatures", "hertz_from_semi_axes", "combined_modulus",
    "kalker_coefficients", "linear_creep_forces", "KalkerCoefficients",
    "FastsimResult", "fastsim", "fastsim_batch", "fastsim_flexibilities",
    "TrackSetup", "WheelsetContact", "ContactPoint", "ContactTable", "wheelset_contact", "contact_table",
    "equivalent_conicity",
]
