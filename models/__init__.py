"""Exudyn vehicle-track models (vehicle builders, flexible wheelsets, moving track, wheel-rail force element).

Filled by the Exudyn model work; may import ``contact`` but never ``corrsim``.
"""
