"""Kalker re-evaluation of one passage's recorded contacts, and the Archard wear it leaves on the rail mesh.

The recorded histories of the studied rail's contacts of the selected wheelsets become :class:`ReevaluationJob`
pieces of each wheelset's section (plain data: arrays, settings, profiles as points;
:class:`StreamingReevaluation`, which also takes them while the dynamics still runs), solved in worker processes
by :func:`run_job` (:func:`contact.reevaluate.reevaluate_sequence`, Archard depth per element mapped onto the
rail mesh with :class:`wear.WearMesh`). The rail, wheel, inclination and material of a job are the study's, the
dynamics' own.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from corrsim.study.rail_state import RIGHT, RailState
from corrsim.study.study import SIDES, ProfileData


@dataclass(frozen=True)
class ReevaluationJob:
    """One contact sequence: a wheelset's samples on one rail (time order), with everything to solve it."""

    wheelset: int
    mirror: bool                 # a right-rail contact, solved mirrored
    samples: dict                # arrays named as contact.reevaluate.SAMPLE_FIELDS, plus grid_u
    settings: object             # contact.reevaluate.ReevaluationSettings
    rail: ProfileData            # the rail, upright (inclined by settings.inclination in the worker)
    wheel: ProfileData           # this wheelset's wheel
    x: np.ndarray                # rail surface along the track (m): the mesh, ``margin`` nodes more on each side
    u: np.ndarray                # rail mesh across the head (m, rail profile coordinate)
    irregularity: np.ndarray     # (nx,) m, on x
    removed: np.ndarray          # (nx, nu) m, on x: wear (+ the lateral shift's height change)
    wear_y: np.ndarray           # (nu,) lateral coordinate of the u nodes in the inclined rail frame (m)
    wear_coefficient: float      # Archard k (-)
    hardness: float              # Pa
    warm_up: int = 0             # leading samples solved only for the transient's traction memory (no wear)
    margin: int = 0              # surface nodes beyond each end of the wear mesh (the dynamics' ramps)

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
    m = job.margin
    mesh = WearMesh(job.x[m], job.x[1] - job.x[0], job.x.size - 2 * m, job.u[0], job.u[1] - job.u[0], job.u.size)
    area = s.element_size ** 2

    def on_step(res, x_centres, u_centres):
        depth = archard_depth(res.pressure, slip_distance(res.shift_x, res.shift_y), job.wear_coefficient,
                              job.hardness)
        mesh.add(depth, x_centres, u_centres, area)

    summary = reevaluate_sequence(job.samples, rail, job.wheel.profile(), s, on_step, mirror=job.mirror,
                                  warm_up=job.warm_up)
    return JobResult(job.wheelset, mesh.depth, mesh.lost_volume, summary.steps, summary.skipped,
                     summary.skipped_grid, summary.skipped_convergence, summary.max_pressure,
                     summary.mean_contact_elements, time.perf_counter() - t0)


def one_contact_per_sample(g, fields) -> dict:
    """One contact problem per time sample of a wheel: the pose (relative to its rail), position and creepages of
    its most loaded point, the total normal force, and the grid centred at the force-weighted rail coordinate of
    its points."""
    g = g.sort_values(["t", "normal_force"], ascending=[True, False])
    total = g.groupby("t", sort=True).normal_force.transform("sum")
    weighted_u = (g.rail_u * g.normal_force).groupby(g.t).transform("sum") / total
    g = g.assign(total_force=total, grid_u=weighted_u)
    first = g.groupby("t", sort=True).head(1)
    out = {f: first[f].to_numpy() for f in fields}
    if "roll" in out and "rail_roll" in first:
        # the wheel's roll relative to its rail, which rolls on its pad on the moving track (older histories,
        # without the rail's roll, had none)
        out["roll"] = out["roll"] - first.rail_roll.to_numpy()
    out["normal_force"] = first.total_force.to_numpy()
    out["grid_u"] = first.grid_u.to_numpy()
    return out


class _JobMaker:
    """What every job of one passage on rail ``side`` shares (settings, profiles, the rail mesh and its wear),
    and the jobs made from per-sample arrays."""

    def __init__(self, study, rail: RailState, side: int):
        from contact.reevaluate import inclined_lateral

        config = study.config
        self.study, self.rail, self.side = study, rail, side
        self.settings = study.reevaluation_settings(side)
        inclined = study.inclined_rail(side)
        beta = math.atan(study.inclinations[side])
        self.wear_y = inclined_lateral(inclined, rail.u, beta)
        # a lateral shift of the profile lowers the surface by slope * shift: carried as extra "wear" on the mesh
        removed = rail.rolled_wear(side)      # what the dynamics rolled on (no step at the ends)
        if rail.lateral is not None:
            removed = removed + rail.lateral[side][:, None] * inclined.height_slope(self.wear_y)[1][None, :]
        # the surface a little beyond both ends, as the dynamics ramps it: patches there see no step
        self.margin = int(math.ceil(3.0 * config.contact.half_length / rail.dx))
        self.removed = rail.extended(removed, self.margin)
        self.irregularity = rail.extended(rail.irregularity[side], self.margin)
        self.x = rail.extended_x(self.margin)
        self.rail_data = ProfileData.of(study.rails[side])
        self.wheels = {}
        self.wear = (config.wear.coefficient, config.wear.hardness)

    def samples(self, contacts) -> dict:
        """Per selected wheelset (in order), its per-sample arrays on the studied rail within the section (plus
        the grid's half length)."""
        from contact.reevaluate import SAMPLE_FIELDS

        config = self.study.config
        sec, k = config.section, config.contact
        selected = contacts[(contacts.side == SIDES[self.side]) & contacts.wheelset.isin(list(k.wheelsets))
                            & (contacts.contact_x >= sec.start - k.half_length)
                            & (contacts.contact_x <= sec.start + sec.length + k.half_length)]
        return {int(w): one_contact_per_sample(g, SAMPLE_FIELDS)
                for w, g in selected.groupby("wheelset", sort=True)}

    def job(self, wheelset: int, samples: dict, warm_up: int = 0) -> ReevaluationJob:
        wheel = self.study.wheels[wheelset - 1]
        if id(wheel) not in self.wheels:
            self.wheels[id(wheel)] = ProfileData.of(wheel)
        rail = self.rail
        return ReevaluationJob(wheelset, self.side == RIGHT, samples, self.settings, self.rail_data,
                               self.wheels[id(wheel)], self.x, rail.u, self.irregularity, self.removed,
                               self.wear_y, *self.wear, warm_up=warm_up, margin=self.margin)


def make_jobs(study, contacts, rail: RailState, side: int) -> list:
    """The studied rail's contacts of each selected wheelset within the section (plus the grid's half length)
    as one whole-sequence job per wheelset, longest first: the reference the pieces of
    :class:`StreamingReevaluation` (what the studies solve) equal."""
    maker = _JobMaker(study, rail, side)
    jobs = [maker.job(w, samples) for w, samples in maker.samples(contacts).items()]
    return sorted(jobs, key=lambda j: -j.size)


def reevaluate(study, contacts, rail: RailState, side: int, pool=None) -> list:
    """Re-evaluate one passage's contacts on rail ``side`` (on ``pool`` if given, else here); results by
    wheelset and piece. Always in the pieces of :class:`StreamingReevaluation`, so the wear does not depend on
    where, or whether beside the dynamics, it was solved."""
    return StreamingReevaluation(study, rail, side, pool).finish(contacts)


# m of the section per piece when the re-evaluation runs beside the dynamics: about 2000 steps, 2-3 s of a
# worker, so that the pieces of the first metres are solved while the dynamics still runs
PIECE_LENGTH = 2.0
# m: the section's last PIECE_LENGTH goes in pieces of at most this. The trailing studied wheelset passes it at the
# end of the dynamics, so its pieces there are what is left to solve afterwards: with 2 m pieces that was one
# piece of 2.2 s and the 4 s left after each iteration's dynamics (reference study, 2026-12-23); each shorter piece
# costs its warm-up (WARM_UP_AREAS) more
TAIL_PIECE_LENGTH = 0.25
# a piece's solve starts this many lengths of the potential contact area (2 half_length) before its first
# recorded step, from rest. The transient's traction memory travels with the material, one element per step, and
# the restart's trace fades as the patch rolls on: on the short test study the largest wear difference to the
# whole sequence was 3e-3 after 1 length, 7e-6 after 2 and 1e-10 after 4 (of the largest depth)
WARM_UP_AREAS = 4
# m a wheelset must be beyond a piece's end before the piece is taken from the running recorder: a contact point
# leads or trails its wheelset by a few cm at most (yaw, flange lead); after the dynamics every piece is checked
# against the complete record
READY_MARGIN = 0.2
# m before a piece's warm-up where the record's tail taken for it begins (contact points move back by mm at most)
TAKE_MARGIN = 0.3


def piece_bounds(study) -> np.ndarray:
    """Boundaries (m, contact point's arc length) of the section's re-evaluation pieces: the section plus the
    grid's half length either side, in equal pieces of at most :data:`PIECE_LENGTH`, the last
    :data:`PIECE_LENGTH` of it in equal pieces of at most :data:`TAIL_PIECE_LENGTH`."""
    sec, k = study.config.section, study.config.contact
    lo, hi = sec.start - k.half_length, sec.start + sec.length + k.half_length
    tail = min(PIECE_LENGTH, hi - lo)
    body = np.linspace(lo, hi - tail, max(1, math.ceil((hi - tail - lo) / PIECE_LENGTH - 1e-9)) + 1)
    last = np.linspace(hi - tail, hi, max(1, math.ceil(tail / TAIL_PIECE_LENGTH - 1e-9)) + 1)
    return np.concatenate([body[:-1], last]) if hi - tail > lo else last


def piece(samples: dict, bounds: np.ndarray, j: int, warm: float):
    """Piece ``j`` of one wheelset's per-sample arrays: the samples whose contact point (its running maximum
    along the sequence, so every sample belongs to exactly one piece) lies in ``bounds[j:j+2]``, preceded by
    those within ``warm`` (m) before it as warm-up; returns (arrays, number of warm-up samples)."""
    reach = np.maximum.accumulate(samples["contact_x"])
    first = int(np.searchsorted(reach, bounds[j], side="left")) if j > 0 else 0
    start = int(np.searchsorted(reach, bounds[j] - warm, side="left")) if j > 0 else 0
    end = int(np.searchsorted(reach, bounds[j + 1], side="left")) if j + 2 < bounds.size else reach.size
    return {f: a[start:end] for f, a in samples.items()}, first - start


class StreamingReevaluation:
    """The re-evaluation of one passage run beside its dynamics: each selected wheelset's section is cut into
    pieces (:func:`piece_bounds`), and a piece goes to the ``pool`` as soon as the running recorder holds all of
    it, at most ``in_flight`` at a time while the dynamics runs (the dynamics keeps a core of its own); what
    is left goes when the dynamics ends (:meth:`finish`). A piece starts :data:`WARM_UP_AREAS` lengths of the
    potential contact area early, so that its steps equal those of the whole sequence."""

    def __init__(self, study, rail: RailState, side: int, pool, in_flight: int = 1):
        from corrsim.pool import InProcess

        self.maker = _JobMaker(study, rail, side)
        self.pool, self.in_flight = pool if pool is not None else InProcess(), max(1, int(in_flight))
        self.failure = None               # what stopped the taking of pieces while the dynamics ran
        self.bounds = piece_bounds(study)
        k = study.config.contact
        self.warm = WARM_UP_AREAS * 2 * k.half_length
        self._next = {int(w): 0 for w in sorted(k.wheelsets)}     # per wheelset, its next piece to take
        self._queue = []                  # ready pieces not yet submitted: (wheelset, piece, job)
        self._running = []                # (wheelset, piece, job, future)
        self._calls = 0

    def on_sample(self, t: float, recorder) -> None:
        """The recorder's per-sample hook: take the pieces whose end the wheelsets have passed (they may have
        slowed down: their arc lengths are read, not predicted from the time), submit what the workers can take.
        An error here (a broken pool) stops the taking, not the dynamics; :meth:`finish` meets it again."""
        if self.failure is not None:
            return
        try:
            self._take(recorder)
        except Exception as exc:      # e.g. a broken pool: the dynamics goes on, finish() meets it again
            self.failure = exc

    def _take(self, recorder) -> None:
        self._calls += 1
        arcs = recorder.wheelset_arcs()
        due = [w for w, j in self._next.items()
               if j + 1 < self.bounds.size and arcs[w - 1] >= self.bounds[j + 1] + READY_MARGIN]
        if due:
            # only the record's tail from a little before the earliest warm-up of the due pieces: converting the
            # whole record at every piece cost the dynamics seconds per passage (a piece that came out different
            # from the complete record's is made again by finish())
            first = min(recorder.first_row(w, self.bounds[self._next[w]] - self.warm - TAKE_MARGIN) for w in due)
            per_wheelset = self.maker.samples(recorder.to_pandas(first))
            for w in due:
                j = self._next[w]
                self._next[w] = j + 1
                if w in per_wheelset:
                    arrays, warm_up = piece(per_wheelset[w], self.bounds, j, self.warm)
                    if arrays["contact_x"].size > warm_up:          # some samples to wear
                        self._queue.append((w, j, self.maker.job(w, arrays, warm_up)))
        if self._queue and (self._calls % 50 == 0 or not self._running):
            busy = sum(not future.done() for *_, future in self._running)
            while self._queue and busy < self.in_flight:
                w, j, job = self._queue.pop(0)
                self._running.append((w, j, job, self.pool.submit(run_job, job)))
                busy += 1

    def finish(self, contacts) -> list:
        """After the dynamics: every piece from the complete ``contacts`` (a piece taken while the dynamics ran
        is checked against it and made again if it differs), all solved; the results in wheelset and piece
        order."""
        per_wheelset = self.maker.samples(contacts)
        expected = {}
        for w, samples in per_wheelset.items():
            for j in range(self.bounds.size - 1):
                arrays, warm_up = piece(samples, self.bounds, j, self.warm)
                if arrays["contact_x"].size > warm_up:
                    expected[(w, j)] = (arrays, warm_up)

        def same(job, key):
            arrays, warm_up = expected.get(key, (None, None))
            return arrays is not None and job.warm_up == warm_up and all(
                np.array_equal(job.samples[f], arrays[f], equal_nan=True) for f in arrays)

        futures = {}
        for w, j, job, future in self._running:
            if same(job, (w, j)):
                futures[(w, j)] = future
            else:
                future.cancel()             # made again below (a running one just finishes unused)
        futures.update({(w, j): self.pool.submit(run_job, job) for w, j, job in self._queue if same(job, (w, j))})
        self._queue, self._running = [], []
        for key in sorted(expected, key=lambda key: -expected[key][0]["contact_x"].size):
            if key not in futures:
                futures[key] = self.pool.submit(run_job, self.maker.job(key[0], *expected[key]))
        return [futures[key].result() for key in sorted(futures)]
