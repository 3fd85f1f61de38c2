"""Frozen records of the planner: the plan, why skeletons were rejected, execution outcomes.

`PlanStatus` is the symbolic layer's, re-exported here."""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from p2p_tamp.optimise.cem import OptimiseStatus, PredictedStep
from p2p_tamp.proposers.base import Dropped, Message
from p2p_tamp.symbolic.facts import ScoredFact
from p2p_tamp.symbolic.records import Fact, PlanStatus, Skeleton
from p2p_tamp.vocabulary import PlanStep as PlanStep  # the record the executor takes


@dataclass(frozen=True)
class Attempt:
    """One skeleton the optimiser tried: its best score, and which constraint rejected how many
    candidates at which step (summed over CEM iterations); margin: the room (m) its best
    candidate's placements leave (`OptimiseResult.margin`)."""

    skeleton: str
    proposer: str
    note: str
    reaches_goal: bool  # symbolically, from the detected state
    status: OptimiseStatus
    score: float
    rejections: dict[str, tuple[int, ...]]
    candidates: int
    seconds: float
    margin: float = math.inf

    def why(self) -> str:
        """One line: the best score and, per constraint, the candidates it rejected per step."""
        text = f"{self.status.value}, best score {self.score:.3f} over {self.candidates} candidates"
        if math.isfinite(self.margin):
            text += f", room {self.margin * 100:.1f} cm"
        for name, counts in self.rejections.items():
            steps = ", ".join(f"step {t + 1}: {n}" for t, n in enumerate(counts) if n)
            if steps:
                text += f"; {name} rejected {steps}"
        return text


@dataclass(frozen=True)
class StageSeconds:
    perception: float = 0.0
    proposing: float = 0.0
    optimising: float = 0.0
    total: float = 0.0


@dataclass(frozen=True)
class Fallback:
    """The chain moved on: `proposer` gave no plan (`reason`, one line), so `next` was tried."""

    proposer: str
    reason: str
    next: str

    def __str__(self) -> str:
        return f"the {self.proposer} proposer {self.reason}; fell back to {self.next}"


@dataclass(frozen=True)
class ProposerLog:
    """What the proposers did besides proposing: candidates dropped (and why), messages
    exchanged with an external model, and every fallback from one proposer to the next."""

    dropped: tuple[Dropped, ...] = ()
    transcript: tuple[Message, ...] = ()
    fallbacks: tuple[Fallback, ...] = ()


@dataclass(frozen=True, eq=False)
class PlanResult:
    """What planning produced. `plan` and `predicted` are those of the accepted skeleton: the
    first whose goal score passed ε_s, or, when none did, the best feasible goal-reaching one
    scoring at least the fallback score (`message` then says so)."""

    status: PlanStatus
    problem: str
    method: str
    plan: tuple[PlanStep, ...]
    predicted: tuple[PredictedStep, ...]
    score: float
    proposer: str
    attempts: tuple[Attempt, ...]
    detected: tuple[ScoredFact, ...]
    unscored: tuple[Fact, ...]
    seconds: StageSeconds
    message: str = ""
    #: False when the plan stops before a step that needs an object no cloud shows yet (shut in
    #: a drawer): execution re-observes after it and plans the rest.
    complete: bool = True
    #: the observation the plan was made from (not in `to_dict`): segment names and their
    #: (M, P, 3) clouds, world frame; predicted clouds are these moved by `predicted`.
    names: tuple[str, ...] = ()
    initial_points: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3), np.float32))
    present: tuple[bool, ...] = ()  # which clouds were seen (or remembered)
    detected_problem: str = ""  # the PDDL problem the proposers saw: detected :init, the goal
    proposer_log: ProposerLog = field(default_factory=ProposerLog)
    #: the accepted task plan, every action of it (a partial plan's steps are its first ones)
    skeleton: Skeleton | None = None
    #: per step of `plan`: the facts no camera shows (`symbolic.facts.tracked_facts`) that hold
    #: after it, by the skeleton's symbolic effects
    tracked: tuple[tuple[Fact, ...], ...] = ()

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        del data["initial_points"]
        return _jsonable(data)


@dataclass(frozen=True)
class StepOutcome:
    """One executed primitive: where the object was predicted to go and where it went."""

    step: str
    object: str
    predicted: tuple[float, float, float] | None  # displacement of the object (m)
    actual: tuple[float, float, float]
    error: float | None  # |predicted − actual| (m)
    penetration: float
    fell: tuple[str, ...]
    stable: bool


@dataclass(frozen=True)
class ExecutionResult:
    """Execution in simulation. success: every goal fact holds in the true final state, no
    interpenetration beyond the tolerance, nothing fell off its support."""

    success: bool
    reason: str
    steps: tuple[StepOutcome, ...]
    goal_missing: tuple[Fact, ...]
    final_facts: tuple[Fact, ...]
    replans: int = 0
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return _jsonable(asdict(self))


def _jsonable(value: Any) -> Any:
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, float):
        return round(value, 6) if math.isfinite(value) else None  # strict JSON has no inf
    return value
