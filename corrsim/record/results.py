"""What a run recorded per iteration, read back: :class:`IterationResult` (an iteration's ``summary.json``) and
:func:`load_results` over a run directory's completed iterations."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

from corrsim.errors import ConfigError
from corrsim.record.rundir import RunDirectory


@dataclass(frozen=True)
class IterationResult:
    """What one iteration did (its ``summary.json``): wear volume of one passage per wheelset (m^3), the
    largest accumulated wear depth (m), the re-evaluation's counts, the timings (s), the car's speed over the
    section as its passage measured it (m/s: mean, and min and max over 0.1 m windows of the studied
    wheelsets) and the part of the section each studied wheelset wore (``worn_from``, ``worn_to``, m); in a
    traffic mix the last two per class."""

    iteration: int
    passes: int
    side: str
    wear_volume_per_passage: dict
    wear_volume_per_passage_total: float
    max_wear_depth: float
    lost_volume_per_passage: float
    reevaluated_steps: int
    skipped_steps: int
    skipped_grid: int
    skipped_convergence: int
    max_pressure: float
    timings: dict = field(default_factory=dict)
    classes: dict = field(default_factory=dict)    # traffic mix: per class its share and wear per passage
    section_speed: dict = field(default_factory=dict)   # m/s over the section: mean, min, max (per class in a mix)
    worn: dict = field(default_factory=dict)            # per wheelset (per class in a mix): worn_from, worn_to (m)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> "IterationResult":
        known = {f for f in cls.__dataclass_fields__}
        values = {k: v for k, v in data.items() if k in known}
        values.setdefault("skipped_grid", 0)
        values.setdefault("skipped_convergence", 0)
        try:
            return cls(**values)
        except TypeError as exc:
            raise ConfigError(f"an iteration summary is incomplete ({exc})") from None


def load_results(run: RunDirectory) -> list:
    """The :class:`IterationResult` of every completed iteration of a run directory."""
    return [IterationResult.from_dict(run.iteration_summary(k))
            for k in range(1, run.completed_iterations() + 1)]
