"""Kalker re-evaluation of one passage's recorded contacts, and the Archard wear it leaves on the rail mesh.

The recorded histories of the studied rail's contacts of the selected wheelsets become one
:class:`ReevaluationJob` per wheelset (plain data: arrays, settings, profiles as points), solved in a worker
process by :func:`run_job` (:func:`contact.reevaluate.reevaluate_sequence`, Archard depth per element mapped
onto the rail mesh with :class:`wear.WearMesh`). The rail, wheel, inclination and material of a job are the
study's, the dynamics' own.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .rail_state import RIGHT, RailState
from .study import SIDES, ProfileData


@dataclass(frozen=True)
class ReevaluationJob:
    """One contact sequence: a wheelset's samples on one rail (time order), with everything to solve it."""

    wheelset: int
    mirror: bool                 # a right-rail contact, solved mirrored
    samples: dict                # arrays named as contact.reevaluate.SAMPLE_FIELDS, plus grid_u
    settings: object             # contact.reevaluate.ReevaluationSettings
    rail: ProfileData            # the rail, upright (inclined by settings.inclination in the worker)
    wheel: ProfileData           # this wheelset's wheel
    x: np.ndarray                # rail mesh along the track (m)
    u: np.ndarray                # rail mesh across the head (m, rail profile coordinate)
    irregularity: np.ndarray     # (nx,) m
    removed: np.ndarray          # (nx, nu) m: wear (+ the lateral shift's height change)
    wear_y: np.ndarray           # (nu,) lateral coordinate of the u nodes in the inclined rail frame (m)
    wear_coefficient: float      # Archard k (-)
    hardness: float              # Pa

    @property
    def size(self) -> int:
        return int(self.samples["contact_x"].size)


@dataclass(frozen=True)
class JobResult:
    """Wear depth of one passage of one wheelset on the rail mesh (m), and what the solver did."""

    wheelset: int
    depth: np.ndarray
    lost_volume: float           # m^3 mapped outside the mesh
    steps: int
    skipped: int
    skipped_grid: int
    skipped_convergence: int
    max_pressure: float          # Pa
    mean_contact_elements: float
    seconds: float


def run_job(job: ReevaluationJob) -> JobResult:
    """Solve one contact sequence (in a worker process): Kalker re-evaluation and Archard wear."""
    from contact.reevaluate import reevaluate_sequence
    from contact.surface import RailSurface
    from wear import WearMesh, archard_depth, slip_distance

    t0 = time.perf_counter()
    s = job.settings
    inclined = job.rail.profile().transformed(angle=math.atan(s.inclination))
    rail = RailSurface(inclined, job.x, job.irregularity, job.removed, job.wear_y)
    mesh = WearMesh(job.x[0], job.x[1] - job.x[0], job.x.size, job.u[0], job.u[1] - job.u[0], job.u.size)
    area = s.element_size ** 2

    def on_step(res, x_centres, u_centres):
        depth = archard_depth(res.pressure, slip_distance(res.shift_x, res.shift_y), job.wear_coefficient,
                              job.hardness)
        mesh.add(depth, x_centres, u_centres, area)

    summary = reevaluate_sequence(job.samples, rail, job.wheel.profile(), s, on_step, mirror=job.mirror)
    return JobResult(job.wheelset, mesh.depth, mesh.lost_volume, summary.steps, summary.skipped,
                     summary.skipped_grid, summary.skipped_convergence, summary.max_pressure,
                     summary.mean_contact_elements, time.perf_counter() - t0)


def one_contact_per_sample(g, fields) -> dict:
    """One contact problem per time sample of a wheel: the pose, position and creepages of its most loaded
    point, the total normal force, and the grid centred at the force-weighted rail coordinate of its points."""
    g = g.sort_values(["t", "normal_force"], ascending=[True, False])
    total = g.groupby("t", sort=True).normal_force.transform("sum")
    weighted_u = (g.rail_u * g.normal_force).groupby(g.t).transform("sum") / total
    g = g.assign(total_force=total, grid_u=weighted_u)
    first = g.groupby("t", sort=True).head(1)
    out = {f: first[f].to_numpy() for f in fields}
    out["normal_force"] = first.total_force.to_numpy()
    out["grid_u"] = first.grid_u.to_numpy()
    return out


def make_jobs(study, contacts, rail: RailState, side: int) -> list:
    """The jobs of one passage: the studied rail's contacts of each selected wheelset within the section
    (plus the grid's half length), longest first so that workers finish together."""
    from contact.reevaluate import SAMPLE_FIELDS, inclined_lateral

    config = study.config
    sec, k = config.section, config.contact
    settings = study.reevaluation_settings(side)
    inclined = study.inclined_rail(side)
    beta = math.atan(study.inclinations[side])
    wear_y = inclined_lateral(inclined, rail.u, beta)
    # a lateral shift of the profile lowers the surface by slope * shift: carried as extra "wear" on the mesh
    removed = rail.wear[side]
    if rail.lateral is not None:
        removed = removed + rail.lateral[side][:, None] * inclined.height_slope(wear_y)[1][None, :]
    rail_data = ProfileData.of(study.rails[side])
    wheels = {}
    jobs = []
    selected = contacts[(contacts.side == SIDES[side]) & contacts.wheelset.isin(list(k.wheelsets))
                        & (contacts.contact_x >= sec.start - k.half_length)
                        & (contacts.contact_x <= sec.start + sec.length + k.half_length)]
    for wheelset, g in selected.groupby("wheelset", sort=True):
        wheel = study.wheels[int(wheelset) - 1]
        if id(wheel) not in wheels:
            wheels[id(wheel)] = ProfileData.of(wheel)
        jobs.append(ReevaluationJob(int(wheelset), side == RIGHT, one_contact_per_sample(g, SAMPLE_FIELDS),
                                    settings, rail_data, wheels[id(wheel)], rail.x, rail.u, rail.irregularity[side],
                                    removed, wear_y, config.wear.coefficient, config.wear.hardness))
    return sorted(jobs, key=lambda j: -j.size)


def reevaluate(study, contacts, rail: RailState, side: int, pool=None) -> list:
    """Re-evaluate one passage's contacts on rail ``side`` (on ``pool`` if given); results by wheelset."""
    jobs = make_jobs(study, contacts, rail, side)
    results = list(pool.map(run_job, jobs)) if pool is not None else [run_job(j) for j in jobs]
    return sorted(results, key=lambda r: r.wheelset)
