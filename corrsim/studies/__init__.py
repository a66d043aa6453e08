"""Workflows over runs: validation against the thesis, sweeps, optimisation, the grinding plan command,
benchmarks, and the track model's calibration against receptances.

May import every lower room of ``corrsim``; nothing imports it but ``cli``."""
