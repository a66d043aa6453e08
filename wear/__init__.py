"""Wear kernels (Archard's law, volume-preserving mapping onto the rail mesh); numpy only.

Filled by the wear work; never imports Exudyn or ``corrsim``.
"""
