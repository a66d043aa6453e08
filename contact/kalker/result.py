"""The solution of one contact problem of Kalker's method (or one transient step): fields on the grid, totals,
frictional power; the element states."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .grid import Grid

# the state of an element (KalkerResult.state): outside the contact, adhering, slipping
EXTERIOR, ADHESION, SLIP = 0, 1, 2
MODES = ("normal", "shift", "steady", "transient")


@dataclass
class KalkerResult:
    """Solution of one contact problem (or one transient step) on a grid; fields are arrays (nx, ny), SI.

    ``shift_x``, ``shift_y`` are the slip distances of the step (m) over the travelled distance
    ``step_length`` (rolling) or the local slip of the shift problem; ``state`` is 0 exterior, 1 adhesion,
    2 slip. Forces act on the upper body (the wheel), Kalker's convention.
    """

    grid: Grid
    mode: str
    pressure: np.ndarray
    traction_x: np.ndarray
    traction_y: np.ndarray
    shift_x: np.ndarray
    shift_y: np.ndarray
    state: np.ndarray
    approach: float
    friction: float
    creepages: tuple = (0.0, 0.0, 0.0)
    rigid_shift: tuple = (0.0, 0.0)
    step_length: float = 0.0
    speed: float | None = None
    iterations: dict = field(default_factory=dict)

    @property
    def normal_force(self) -> float:
        return float(self.pressure.sum() * self.grid.area)

    @property
    def fx(self) -> float:
        return float(self.traction_x.sum() * self.grid.area)

    @property
    def fy(self) -> float:
        return float(self.traction_y.sum() * self.grid.area)

    @property
    def mz(self) -> float:
        X, Y = self.grid.mesh()
        return float(np.sum(X * self.traction_y - Y * self.traction_x) * self.grid.area)

    @property
    def n_contact(self) -> int:
        return int(np.count_nonzero(self.pressure > 0))

    @property
    def n_adhesion(self) -> int:
        return int(np.count_nonzero(self.state == ADHESION))

    @property
    def n_slip(self) -> int:
        return int(np.count_nonzero(self.state == SLIP))

    @property
    def max_pressure(self) -> float:
        return float(self.pressure.max())

    @property
    def frictional_work_per_distance(self) -> float:
        """Energy dissipated by friction per metre rolled (N = J/m); 0 for the shift and normal problems."""
        if self.step_length <= 0:
            return 0.0
        work = -np.sum(self.traction_x * self.shift_x + self.traction_y * self.shift_y) * self.grid.area
        return float(work / self.step_length)

    @property
    def frictional_power(self) -> float | None:
        """Frictional power (W) at the rolling speed, if known."""
        return None if self.speed is None else self.frictional_work_per_distance * self.speed

    def slip_velocity(self):
        """Local slip velocity (m/s) components, arrays (nx, ny); needs the rolling speed."""
        if self.speed is None or self.step_length <= 0:
            raise ValueError("slip velocity needs a rolling speed")
        f = self.speed / self.step_length
        return self.shift_x * f, self.shift_y * f

    def summary(self) -> dict:
        """Totals as a JSON-ready dict (SI units)."""
        return {"mode": self.mode, "normal_force": self.normal_force, "fx": self.fx, "fy": self.fy,
                "mz": self.mz, "approach": self.approach, "max_pressure": self.max_pressure,
                "n_contact": self.n_contact, "n_adhesion": self.n_adhesion, "n_slip": self.n_slip,
                "creepages": list(self.creepages), "shift": list(self.rigid_shift),
                "frictional_power": self.frictional_power,
                "frictional_work_per_distance": self.frictional_work_per_distance,
                "element_size": [self.grid.dx, self.grid.dy], "grid": [self.grid.nx, self.grid.ny],
                "iterations": dict(self.iterations)}

    def fields(self) -> dict:
        """Element fields (arrays (nx, ny)) with the element centre coordinates X, Y (m), for ``np.savez``."""
        X, Y = self.grid.mesh()
        return {"X": X, "Y": Y, "pressure": self.pressure, "traction_x": self.traction_x,
                "traction_y": self.traction_y, "shift_x": self.shift_x, "shift_y": self.shift_y,
                "state": self.state}

    def to_pandas(self):
        """One row per element (SI units)."""
        import pandas as pd

        return pd.DataFrame({k: np.asarray(v).ravel() for k, v in self.fields().items()})
