"""The passages of one iteration: a :class:`Leg` is one vehicle class on the rail (the study alone, or one class of
its traffic mix), and :func:`run_leg` runs its passage, the dynamics and the re-evaluation of its contacts, the
same way whether it runs here or in a worker of the process pool (:func:`leg_worker`)."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from corrsim.analysis.spectra import band_u
from corrsim.record.rundir import RunDirectory
from corrsim.study.study import SIDES


@dataclass(frozen=True)
class Leg:
    """One vehicle class's passage of an iteration: its traffic class (``name``, None for a study without a
    traffic mix) and ``share`` of the passages, its :class:`corrsim.study.study.Study`, its run-in directory, and
    where its continuations start (``start``, m: where its run-in and continuations are built) and end (``end``, m;
    positions of the vehicle centre)."""

    name: str | None
    share: float
    study: object
    run_in: Path
    end: float
    start: float

    def dynamics_folder(self, work: Path) -> Path:
        """The leg's dynamics folder inside an iteration's working directory."""
        return work / ("dynamics" if self.name is None else f"dynamics_{self.name}")

    def what(self, k: int) -> str:
        """How an error line names this leg's passage of iteration ``k``."""
        return f"iteration {k}" + ("" if self.name is None else f" (traffic class {self.name!r})")


def traffic_legs(study, run: RunDirectory, manifest: dict) -> list:
    """The :class:`Leg` of one iteration: the study alone, or each class of its traffic mix with its own run-in
    (``traffic/<name>/run_in``) and positions (``manifest``)."""
    if not study.traffic:
        return [Leg(None, 1.0, study, run.run_in, manifest["end"], manifest["run_in_from"])]
    return [Leg(cls.name, cls.share, s, run.path / "traffic" / cls.name / "run_in", manifest["traffic"][cls.name]["end"],
                manifest["traffic"][cls.name]["run_in_from"]) for cls, s in study.traffic]


@dataclass(frozen=True)
class LegPassage:
    """What a leg's passage gave: the re-evaluation's results (:class:`corrsim.run.reevaluation.JobResult`, by
    wheelset and piece), the dynamics' wall time and what the re-evaluation added after it (s), and the running
    band of its leading studied wheelset on the studied rail (``band_u``, m across the head: where its contacts
    lay over the section, :func:`corrsim.analysis.spectra.band_u`)."""

    jobs: list
    dynamics_s: float
    reevaluation_s: float
    band_u: float


def run_leg(leg: Leg, rail, side: int, out: Path, surface: Path, pool=None, in_flight: int = 1) -> LegPassage:
    """One passage of ``leg`` over the current ``rail`` (its surface grid in ``surface``), recorded in ``out``,
    and the re-evaluation of its rail ``side``'s contacts. With a ``pool`` the re-evaluation runs beside the
    dynamics, piece by piece as the recorder fills, at most ``in_flight`` pieces at a time (the dynamics keeps a
    core of its own); without, the same pieces are solved here afterwards, so the wear does not depend on where
    it was solved."""
    import pandas as pd

    from corrsim.run.reevaluation import StreamingReevaluation
    from corrsim.run.simulate import simulate

    stream = StreamingReevaluation(leg.study, rail, side, pool, in_flight=in_flight)
    t0 = time.perf_counter()
    simulate(leg.study, out, leg.start, leg.end, from_state=leg.run_in, restart_at=leg.end, rail_surface=surface,
             sample_distance=leg.study.config.dynamics.sample_distance,
             on_sample=None if pool is None else stream.on_sample)
    dynamics_s = time.perf_counter() - t0
    contacts = pd.read_parquet(Path(out) / "contacts.parquet")
    t0 = time.perf_counter()
    jobs = stream.finish(contacts)
    reevaluation_s = time.perf_counter() - t0
    config = leg.study.config
    sec = config.section
    band = band_u(contacts, SIDES[side], min(config.contact.wheelsets), sec.start, sec.start + sec.length)
    return LegPassage(jobs, dynamics_s, reevaluation_s, band)


def leg_job(leg: Leg, rail_file: Path, surface: Path, out: Path, side: int) -> dict:
    """A leg as plain data for a worker (:func:`leg_worker`): its config as a dict and paths, no objects."""
    return {"config": leg.study.config.to_dict(), "name": leg.name, "share": leg.share, "run_in": str(leg.run_in),
            "end": leg.end, "start": leg.start, "rail": str(rail_file), "surface": str(surface), "out": str(out),
            "side": side}


def leg_worker(job: dict) -> LegPassage:
    """Worker: one traffic class's passage (:func:`run_leg`, the re-evaluation in the worker itself) from the
    plain data of :func:`leg_job`."""
    from corrsim.study.config import load_config
    from corrsim.study.rail_state import RailState
    from corrsim.study.study import build_study

    leg = Leg(job["name"], job["share"], build_study(load_config(None, job["config"])), Path(job["run_in"]),
              job["end"], job["start"])
    return run_leg(leg, RailState.load(job["rail"]), job["side"], Path(job["out"]), Path(job["surface"]))


def passage_wear(jobs: list, shape: tuple) -> dict:
    """One passage's wear depth (m) on the rail mesh (``shape`` (nx, nu)) per wheelset, summed over the
    re-evaluation's pieces ``jobs``."""
    out = {}
    for r in jobs:
        out.setdefault(r.wheelset, np.zeros(shape))
        out[r.wheelset] += r.depth
    return out
