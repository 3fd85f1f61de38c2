"""Two runs of a suite compared trial by trial: did they reach the same outcomes, and where did
their time go? For a change that should alter only speed (a cache, a faster kernel), run the same
command into two folders and compare them here."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Final

from p2p_tamp.evaluation.runner import TRIALS_FILE, TrialRecord, read_trials

#: What must agree for two trials to have the same outcome.
OUTCOME: Final = ("status", "success", "score", "steps")
#: The per-trial time summed besides the stages: the whole trial, load and execution included.
WALL: Final = "wall"


def outcome(trial: TrialRecord) -> tuple[Any, ...]:
    return tuple(getattr(trial, field) for field in OUTCOME)


@dataclass(frozen=True)
class RunComparison:
    """common: trial keys finished in both runs, sorted; only_first / only_second: in one alone;
    differing: common keys whose `OUTCOME` differs; seconds: per run, every stage of
    `TrialRecord.seconds` and `WALL` summed over the common trials."""

    common: tuple[str, ...]
    only_first: tuple[str, ...]
    only_second: tuple[str, ...]
    differing: tuple[str, ...]
    seconds: tuple[dict[str, float], dict[str, float]]

    def to_dict(self) -> dict[str, Any]:
        return {
            "common": len(self.common),
            "only_first": len(self.only_first),
            "only_second": len(self.only_second),
            "same_outcome": len(self.common) - len(self.differing),
            "differing": list(self.differing),
            "seconds": [dict(s) for s in self.seconds],
        }


def _trials(folder: Path | str) -> dict[str, TrialRecord]:
    path = Path(folder) / TRIALS_FILE
    if not path.is_file():
        raise ValueError(f"{folder}: no {TRIALS_FILE} (not a `p2p evaluate --out` folder)")
    return read_trials(path)


def _summed(trials: dict[str, TrialRecord], keys: tuple[str, ...]) -> dict[str, float]:
    total: dict[str, float] = {}
    for key in keys:
        trial = trials[key]
        for stage, seconds in [*trial.seconds.items(), (WALL, trial.wall_seconds)]:
            total[stage] = total.get(stage, 0.0) + seconds
    return {stage: round(value, 3) for stage, value in sorted(total.items())}


def compare_runs(first: Path | str, second: Path | str) -> RunComparison:
    """Compare the finished trials of two `p2p evaluate` output folders."""
    a, b = _trials(first), _trials(second)
    common = tuple(sorted(a.keys() & b.keys()))
    return RunComparison(
        common=common,
        only_first=tuple(sorted(a.keys() - b.keys())),
        only_second=tuple(sorted(b.keys() - a.keys())),
        differing=tuple(k for k in common if outcome(a[k]) != outcome(b[k])),
        seconds=(_summed(a, common), _summed(b, common)),
    )
