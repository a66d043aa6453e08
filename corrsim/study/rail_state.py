"""Rail surface state of the studied section: irregularity + accumulated wear on a rail mesh, per rail.

The mesh covers the updated section (default 195-205 m) with nodes every ``dx`` along the track arc length and
``du`` across the head in the rail profile coordinate u (+ towards the field side), both rails. It holds

* ``irregularity`` (2, nx): the initial vertical irregularity of each rail (m, + up), introduced over the first
  ``ramp_length`` (30 cm, thesis section 5) by a linear ramp from zero, so the wheels do not hit a step;
* ``wear`` (2, nx, nu): accumulated wear depth (m, + = material removed);
* optionally ``lateral`` (2, nx): a lateral shift of the rail profile (m), entering the surface height as
  -dz/du * shift.

The wheels roll on the *rolled* wear (:meth:`RailState.rolled_wear`): the section's mean worn profile plus the
wear's departure from it, the departure ramped in over the first ``ramp_length`` and out over the last, as the
irregularity is ramped in (thesis section 5: "introduced by successively increasing the roughness magnitude over
a total distance of 30 cm"). The accumulated wear itself is kept whole (its volume is the wear's). Without the
ramps the section's end nodes, which only part of a contact patch passes, were worn less than their neighbours:
after 20 iterations 30 um against 85 um at the first node and 5 um against 85 um at the last, a step of 50-80 um
within 1-12 mm that every later passage hit. Spectra and transfer functions use the nodes between the ramps
(:func:`corrsim.analysis.spectra.kept`).

For the dynamics (:meth:`RailState.surface_grid`) the surface height above the design profile,
irregularity - rolled wear (- slope * lateral shift), is given from ``transition_length`` (4 m) before the
section: over that stretch the section's first profile (the mean worn one) is ramped in linearly from the unworn
rail (thesis section 5: "the 4 m long linear ramp from the nominal to the worn rail profile"), and its last one
out again over as much after it. The re-evaluation sees the same surface
(:meth:`RailState.extended`, :class:`corrsim.run.reevaluation.ReevaluationJob`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from corrsim.errors import ConfigError
from corrsim.store import atomic_write_npz

LEFT, RIGHT = 0, 1


@dataclass
class RailState:
    start: float = 195.0            # m, track arc length of the section start
    length: float = 10.0            # m
    dx: float = 1e-3                # m, along the rail
    u_min: float = -0.035           # m, rail profile coordinate of the first node across the head
    du: float = 1e-3                # m
    nu: int = 71
    ramp_length: float = 0.3        # m, irregularity ramp-in at the section start
    transition_length: float = 4.0  # m, mean worn profile ramped in before the section
    irregularity: np.ndarray = field(default=None)
    wear: np.ndarray = field(default=None)
    lateral: np.ndarray | None = None

    def __post_init__(self):
        for name in ("length", "dx", "du"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ConfigError(f"rail mesh {name} must be positive")
        if not (self.ramp_length >= 0 and self.transition_length >= 0 and self.nu >= 2):
            raise ConfigError("rail mesh needs ramp and transition lengths >= 0 and at least 2 nodes across")
        nx = self.nx
        if self.irregularity is None:
            self.irregularity = np.zeros((2, nx))
        if self.wear is None:
            self.wear = np.zeros((2, nx, self.nu))
        if self.irregularity.shape != (2, nx) or self.wear.shape != (2, nx, self.nu):
            raise ConfigError(f"rail state arrays do not match the mesh (2, {nx}) / (2, {nx}, {self.nu})")
        if self.lateral is not None and self.lateral.shape != (2, nx):
            raise ConfigError(f"lateral irregularity must have shape (2, {nx})")

    @property
    def nx(self) -> int:
        return int(round(self.length / self.dx)) + 1

    @property
    def x(self) -> np.ndarray:
        return self.start + self.dx * np.arange(self.nx)

    @property
    def u(self) -> np.ndarray:
        return self.u_min + self.du * np.arange(self.nu)

    def ramp(self) -> np.ndarray:
        """Factor (0 ... 1) on the irregularity along the section: linear over the first ramp_length."""
        if self.ramp_length == 0:
            return np.ones(self.nx)
        return np.clip((self.x - self.start) / self.ramp_length, 0.0, 1.0)

    def wear_ramp(self) -> np.ndarray:
        """Factor (0 ... 1) on the wear's departure from the section's mean worn profile: linear over the first
        ramp_length and over the last, 1 between them."""
        if self.ramp_length == 0:
            return np.ones(self.nx)
        end = self.start + (self.nx - 1) * self.dx
        return np.clip(np.minimum(self.x - self.start, end - self.x) / self.ramp_length, 0.0, 1.0)

    def interior(self) -> np.ndarray:
        """Mask of the x nodes between the ramps (where :meth:`wear_ramp` is 1): what spectra are taken over."""
        inside = self.wear_ramp() >= 1.0 - 1e-9
        if inside.sum() < 2:
            raise ConfigError(f"the rail section of {self.length:g} m leaves no rail between its two ramps of "
                              f"{self.ramp_length:g} m")
        return inside

    def rolled_wear(self, side: int) -> np.ndarray:
        """Wear depth (nx, nu) (m) the wheels roll on: the mean worn profile of the nodes between the ramps, plus
        the departure from it times :meth:`wear_ramp`, so that neither end of the section has a step."""
        wear = self.wear[side]
        mean = wear[self.interior()].mean(axis=0)
        return mean[None, :] + self.wear_ramp()[:, None] * (wear - mean[None, :])

    def set_irregularity(self, side: int, z, lateral=None) -> None:
        """Initial irregularity of one rail from samples z (m) at spacing dx from the section start (ramped)."""
        z = np.asarray(z, dtype=float)
        if z.size < self.nx:
            raise ConfigError(f"irregularity has {z.size} samples, the section needs {self.nx}")
        self.irregularity[side] = z[: self.nx] * self.ramp()
        if lateral is not None:
            if self.lateral is None:
                self.lateral = np.zeros((2, self.nx))
            self.lateral[side] = np.asarray(lateral, dtype=float)[: self.nx] * self.ramp()

    def height(self, side: int, profile_slope=None) -> np.ndarray:
        """Surface height above the design profile (nx, nu) (m) of one rail: irregularity - rolled wear (- slope *
        lateral shift when the rail has a lateral irregularity and ``profile_slope`` is given: (nu,) for both
        rails or (2, nu) per rail, the slope dz/du of the inclined profile at the mesh's u nodes)."""
        h = self.irregularity[side][:, None] - self.rolled_wear(side)
        if self.lateral is not None and profile_slope is not None:
            slope = np.asarray(profile_slope, dtype=float)
            slope = slope[side] if slope.ndim == 2 else slope
            h = h - self.lateral[side][:, None] * slope[None, :]
        return h

    def surface_grid(self, profile_slope=None):
        """(x0, dx, u0, du, dz) for :meth:`models.wheel_rail.WheelRailElement.set_rail_surface`: dz (2, n, nu)
        from transition_length before the section to transition_length after it: the section's first rail
        profile (its worn profile there) ramped in linearly from the design one before it, its last ramped out
        after it, so the surface has no step at either end. Without the ramp out the leading wheelset hit the
        step of the irregularity and of the accumulated wear at the section's end (the normal force doubled on
        the short test section) while the trailing one still wore the section."""
        n_ramp = int(round(self.transition_length / self.dx))
        dz = np.stack([self.extended(self.height(side, profile_slope), n_ramp) for side in (LEFT, RIGHT)])
        return self.start - n_ramp * self.dx, self.dx, self.u_min, self.du, dz

    def outside_factor(self, nodes: int) -> np.ndarray:
        """Factor (nodes,) on the section's first (last) profile at 1 ... ``nodes`` mesh spacings before (after)
        the section, as :meth:`surface_grid` ramps it in (out) over ``transition_length``: 0 where the ramp
        has ended (and everywhere without a ramp)."""
        n_ramp = int(round(self.transition_length / self.dx))
        if n_ramp == 0:
            return np.zeros(nodes)
        return np.clip((n_ramp - np.arange(1, nodes + 1)) / n_ramp, 0.0, 1.0)

    def extended(self, values: np.ndarray, nodes: int) -> np.ndarray:
        """``values`` along the section ((nx,) or (nx, nu)) extended by ``nodes`` mesh spacings on each side with
        the dynamics' ramps (:meth:`outside_factor`): the re-evaluation's patches near the section's ends see
        the surface the dynamics rolled on, not a step to the design profile."""
        values = np.asarray(values, dtype=float)
        f = self.outside_factor(nodes)
        shape = (slice(None),) + (None,) * (values.ndim - 1)
        before = f[::-1][shape] * values[0][None, ...]
        after = f[shape] * values[-1][None, ...]
        return np.concatenate([before, values, after], axis=0)

    def extended_x(self, nodes: int) -> np.ndarray:
        """The mesh's x nodes extended by ``nodes`` spacings on each side (m)."""
        return self.start + self.dx * np.arange(-nodes, self.nx + nodes)

    def copy(self) -> "RailState":
        return RailState(self.start, self.length, self.dx, self.u_min, self.du, self.nu, self.ramp_length,
                         self.transition_length, self.irregularity.copy(), self.wear.copy(),
                         None if self.lateral is None else self.lateral.copy())

    # ------------------------------------------------------------------ files
    def save(self, path) -> Path:
        meta = np.array([self.start, self.length, self.dx, self.u_min, self.du, self.nu, self.ramp_length,
                         self.transition_length])
        extra = {} if self.lateral is None else {"lateral": self.lateral}
        return atomic_write_npz(Path(path), meta=meta, irregularity=self.irregularity, wear=self.wear, **extra)

    @classmethod
    def load(cls, path) -> "RailState":
        from contact.files import read_npz

        z = read_npz(path, "rail state", ConfigError)
        try:
            m = z["meta"]
            state = cls(float(m[0]), float(m[1]), float(m[2]), float(m[3]), float(m[4]), int(m[5]), float(m[6]),
                        float(m[7]), np.array(z["irregularity"], dtype=float), np.array(z["wear"], dtype=float),
                        np.array(z["lateral"], dtype=float) if "lateral" in z else None)
        except (KeyError, ValueError, IndexError, TypeError) as exc:
            raise ConfigError(f"cannot read rail state {path}: {type(exc).__name__}: {exc}") from None
        if not (np.all(np.isfinite(state.irregularity)) and np.all(np.isfinite(state.wear))
                and (state.lateral is None or np.all(np.isfinite(state.lateral)))):
            raise ConfigError(f"rail state {path} holds non-finite values")
        return state

    def save_surface_grid(self, path, profile_slope=None) -> Path:
        """The dynamics' rail surface file (``corrsim simulate --rail-surface``)."""
        x0, dx, u0, du, dz = self.surface_grid(profile_slope)
        return atomic_write_npz(Path(path), x0=x0, dx=dx, y0=u0, dy=du, dz=dz)
