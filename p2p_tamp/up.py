"""Points2Plans as a unified-planning engine: ``import p2p_tamp.up`` registers ``points2plans``
with unified-planning's factory, so that

    with OneshotPlanner(name="points2plans", params={"observation": "obs", "domain": DOMAIN}) as p:
        result = p.solve(problem)  # a Problem that PDDLReader read from DOMAIN and a problem file

plans it from the observation (`p2p_tamp.perception.observation`) with the planner of
`p2p plan`. The plan is a `SequentialPlan` of the user's own problem's actions; each step's
continuous parameters are on the result (`Points2PlansResult.steps`), not in the plan: giving the
actions real-valued parameters (unified-planning's REAL_ACTION_PARAMETERS) would make them
actions of another problem, whose plans the user's PlanValidator could not check.
"""

from __future__ import annotations

import tempfile
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, Any, Final

from unified_planning.engines import Credits, Engine, PlanGenerationResultStatus
from unified_planning.engines.mixins import OneshotPlannerMixin
from unified_planning.engines.results import LogLevel, LogMessage, PlanGenerationResult
from unified_planning.environment import get_environment
from unified_planning.exceptions import UPUsageError
from unified_planning.io import PDDLWriter
from unified_planning.model import AbstractProblem, Problem, ProblemKind
from unified_planning.plans import SequentialPlan

from p2p_tamp.optimise.cem import CemConfig
from p2p_tamp.optimise.problem import CLEARANCE
from p2p_tamp.perception.observation import Observation, load_observation
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import PlanningProblem
from p2p_tamp.planner.records import PlanResult, PlanStatus
from p2p_tamp.proposers import fallback_chain
from p2p_tamp.shipped import MODELS
from p2p_tamp.symbolic.bindings import bindings_path_for, load_bindings
from p2p_tamp.symbolic.pddl import PddlTask

NAME: Final = "points2plans"

#: What the planner plans: classical, action-based, Boolean fluents, with the PDDL condition and
#: effect forms the proposers (Fast Downward, pddlgym's successors) take.
SUPPORTED_KIND = ProblemKind(
    {
        "ACTION_BASED",
        "FLAT_TYPING",
        "HIERARCHICAL_TYPING",
        "NEGATIVE_CONDITIONS",
        "DISJUNCTIVE_CONDITIONS",
        "EQUALITIES",
        "EXISTENTIAL_CONDITIONS",
        "UNIVERSAL_CONDITIONS",
        "CONDITIONAL_EFFECTS",
        "FORALL_EFFECTS",
    }
)

_STATUS: Final = {
    PlanStatus.SOLVED: PlanGenerationResultStatus.SOLVED_SATISFICING,
    PlanStatus.INFEASIBLE: PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
    PlanStatus.NO_SKELETON: PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
    PlanStatus.TIMEOUT: PlanGenerationResultStatus.TIMEOUT,
    PlanStatus.ERROR: PlanGenerationResultStatus.INTERNAL_ERROR,
}


@dataclass(frozen=True)
class ContinuousParameter:
    """One continuous parameter of a step: its name in the bindings, value, unit and frame (the
    values are world frame, whatever frame the bindings give the bounds in)."""

    name: str
    value: float
    unit: str
    frame: str = "world"


@dataclass(frozen=True)
class ContinuousStep:
    """The primitive one action of the plan runs, with its parameters: `action` indexes
    `plan.actions` (the place of a pick/place pair carries the pair's primitive; the pick has
    no step of its own)."""

    action: int
    primitive: str
    object: str
    target: str | None
    parameters: tuple[ContinuousParameter, ...]


@dataclass
class Points2PlansResult(PlanGenerationResult):
    """unified-planning's result with the continuous parameters of the plan's steps and the
    planner's own record (`p2p_tamp.planner.PlanResult`: prediction, attempts, timings)."""

    steps: tuple[ContinuousStep, ...] = ()
    planned: PlanResult | None = None


@dataclass(frozen=True)
class EngineSettings:
    """The engine's params (OneshotPlanner(params=...)). observation: a folder (or .npz) of
    observation files, or an Observation; map: its map file when not beside it; domain: the
    domain file the problem was read from (bindings beside it unless `bindings` is given; without
    it the problem's own domain is written out and `bindings` is needed); constraints, extents,
    prefer, clearance: as `PlannerConfig`'s (`p2p plan --constraints` …)."""

    observation: str | Path | Observation | None = None
    map: str | Path | None = None
    domain: str | Path | None = None
    bindings: str | Path | None = None
    model_dir: str | Path = MODELS
    method: str = "points2plans"
    proposer: str = "pddl"
    samples: int = 256
    iterations: int = 4
    skeletons: int = 4
    seed: int = 0
    timeout: float = 120.0
    constraints: str = "geometric"
    extents: str = "crop"
    prefer: str = "first"
    clearance: float = CLEARANCE

    def config(self, timeout: float | None) -> PlannerConfig:
        limit = self.timeout if timeout is None else min(self.timeout, timeout)
        return PlannerConfig(
            method=self.method,
            proposers=fallback_chain(self.proposer),
            cem=CemConfig(
                samples=self.samples, iterations=self.iterations, elites=min(16, self.samples)
            ),
            skeletons=self.skeletons,
            timeout=limit,
            seed=self.seed,
            clearance=self.clearance,
            constraints=self.constraints,
            prefer=self.prefer,
            extents=self.extents,
        )


KNOWN_PARAMS: Final = tuple(EngineSettings.__dataclass_fields__)


#: Planners by (checkpoint folder, method, extents, constraints): a checkpoint (and the side
#: decoders those two load) is loaded once per process, however many engines `OneshotPlanner`
#: makes.
_PLANNERS: dict[tuple[str, str, str, str], Planner] = {}


class Points2PlansEngine(Engine, OneshotPlannerMixin):
    """The engine over `Planner.plan`; the planner's checkpoint is loaded once per process."""

    def __init__(self, **params: Any) -> None:
        Engine.__init__(self)
        OneshotPlannerMixin.__init__(self)
        unknown = sorted(set(params) - set(KNOWN_PARAMS))
        if unknown:
            raise UPUsageError(
                f"{NAME}: unknown params {', '.join(unknown)}; known: {', '.join(KNOWN_PARAMS)}"
            )
        self.settings = EngineSettings(**params)
        if self.settings.observation is None:
            raise UPUsageError(f"{NAME}: params need an observation (a folder or an Observation)")
        try:
            self.settings.config(None)  # the planner's settings, checked before any work
        except ValueError as error:
            raise UPUsageError(f"{NAME}: {error}") from None

    @property
    def name(self) -> str:
        return NAME

    @staticmethod
    def supported_kind() -> ProblemKind:
        return SUPPORTED_KIND

    @staticmethod
    def supports(problem_kind: ProblemKind) -> bool:
        return problem_kind <= SUPPORTED_KIND

    @staticmethod
    def get_credits(**kwargs: Any) -> Credits:
        return Credits(
            NAME,
            "p2p_tamp",
            "see the project's README",
            "https://arxiv.org/abs/2408.14769",
            "MIT",
            "Points2Plans: long-horizon manipulation plans from partial-view point clouds.",
            "Task plans proposed over the facts a learned relational dynamics model detects in "
            "segmented point clouds, their continuous parameters chosen by CEM over its rollout.",
        )

    def _solve(
        self,
        problem: AbstractProblem,
        heuristic: Callable[..., Any] | None = None,
        timeout: float | None = None,
        output_stream: IO[str] | None = None,
    ) -> Points2PlansResult:
        assert isinstance(problem, Problem)
        if not self.supports(problem.kind):
            extra = sorted(str(f) for f in problem.kind.features - SUPPORTED_KIND.features)
            return self._failed(
                PlanGenerationResultStatus.UNSUPPORTED_PROBLEM,
                f"{NAME} plans classical action-based problems; this one also has "
                f"{', '.join(extra)}",
            )
        with tempfile.TemporaryDirectory(prefix="p2p_up_") as folder:
            planning = self._planning_problem(problem, Path(folder))
            observation = self._observation()
            planner = self._planner_for(timeout)
            planned = planner.plan(planning, observation)
        return self._result(problem, planning, planned)

    # ---------------------------------------------------------------------------- helpers
    def _planner_for(self, timeout: float | None) -> Planner:
        config = self.settings.config(timeout)
        key = (str(self.settings.model_dir), config.method, config.extents, config.constraints)
        planner = _PLANNERS.get(key)
        if planner is None:
            planner = _PLANNERS[key] = Planner(config, self.settings.model_dir)
        planner.config = config  # the checkpoint is the method's; the config is this call's
        return planner

    def _observation(self) -> Observation:
        given = self.settings.observation
        if isinstance(given, Observation):
            return given
        assert given is not None
        return load_observation(given, self.settings.map)

    def _planning_problem(self, problem: Problem, folder: Path) -> PlanningProblem:
        """The user's problem itself, with its bindings."""
        settings = self.settings
        if settings.domain is not None:
            domain = Path(settings.domain)
        elif settings.bindings is not None:
            domain = folder / f"{problem.name}-domain.pddl"
            domain.write_text(PDDLWriter(problem).get_domain())
        else:
            raise UPUsageError(f"{NAME}: params need the domain file or the bindings file")
        bindings = Path(settings.bindings) if settings.bindings else bindings_path_for(domain)
        task = PddlTask(domain, Path(f"<unified-planning problem {problem.name}>"), problem)
        return PlanningProblem(task, load_bindings(bindings, problem))

    def _failed(self, status: PlanGenerationResultStatus, why: str) -> Points2PlansResult:
        return Points2PlansResult(
            status, None, NAME, log_messages=[LogMessage(LogLevel.ERROR, why)]
        )

    def _result(
        self, problem: Problem, planning: PlanningProblem, planned: PlanResult
    ) -> Points2PlansResult:
        status = _STATUS[planned.status]
        if planned.status is not PlanStatus.SOLVED or planned.skeleton is None:
            why = [planned.message] + [f"{a.skeleton}: {a.why()}" for a in planned.attempts]
            return replace(self._failed(status, "; ".join(w for w in why if w)), planned=planned)
        if not planned.complete:
            return replace(
                self._failed(
                    PlanGenerationResultStatus.UNSOLVABLE_INCOMPLETELY,
                    f"{planned.message} (a new observation is needed to go on)",
                ),
                planned=planned,
            )
        actions = planned.skeleton.actions
        plan = SequentialPlan([planning.task.action_instance(a) for a in actions])
        steps, index = [], 0
        for step, primitive in zip(
            planned.plan, planning.bindings.to_primitives(planned.skeleton), strict=True
        ):
            index += len(primitive.actions)
            values = tuple(
                ContinuousParameter(spec.name, value, spec.unit)
                for spec, value in zip(primitive.parameters, step.params, strict=True)
            )
            steps.append(
                ContinuousStep(index - 1, step.primitive, step.object, step.target, values)
            )
        messages = [LogMessage(LogLevel.INFO, planned.message)] if planned.message else []
        return Points2PlansResult(
            status,
            plan,
            NAME,
            metrics={"score": f"{planned.score:.4f}", "seconds": f"{planned.seconds.total:.3f}"},
            log_messages=messages,
            steps=tuple(steps),
            planned=planned,
        )


def register() -> None:
    """Add the engine to unified-planning's factory (once)."""
    factory = get_environment().factory
    if NAME not in factory.engines:
        factory.add_engine(NAME, __name__, "Points2PlansEngine")


register()
