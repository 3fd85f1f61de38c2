"""The planner (paper Alg. 1): proposers → optimiser → the first skeleton whose score passes ε_s,
else the best feasible one once the proposer's budget is spent, else the next proposer.

It takes a planning problem (PDDL task + bindings) and an observation (segmented clouds or
depth + labels, and the map), and nothing of the simulator::

    planner = Planner(PlannerConfig(method="points2plans"))
    result = planner.plan(load_planning_problem("task.pddl"), load_observation("obs/"))
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Final

import numpy as np
import torch

from p2p_tamp.detect.detector import Detection
from p2p_tamp.detect.state import detect_scene, symbolic_state
from p2p_tamp.model.checkpoint import LoadedCheckpoint, load_checkpoint
from p2p_tamp.model.extent import ExtentDecoder, load_extent_decoder
from p2p_tamp.model.interpenetration import (
    InterpenetrationDecoder,
    load_interpenetration_decoder,
)
from p2p_tamp.model.scaling import ScoreScaling
from p2p_tamp.optimise.cem import CemConfig, OptimiseResult, OptimiseStatus
from p2p_tamp.optimise.evaluate import scored_goal
from p2p_tamp.optimise.problem import (
    CHECKERS,
    CLEARANCE,
    EXTENTS,
    OptimisationProblem,
    build_problem,
    learned_extents,
)
from p2p_tamp.optimise.registry import OptimiserContext, TrueState, get_optimiser
from p2p_tamp.perception.cleaning import MaskCleaning
from p2p_tamp.perception.clouds import SceneClouds
from p2p_tamp.perception.observation import Observation, observation_clouds
from p2p_tamp.perception.scene_map import SceneMap
from p2p_tamp.planner.methods import Method, get_method
from p2p_tamp.planner.problem import PlanningProblem
from p2p_tamp.planner.records import (
    Attempt,
    Fallback,
    PlanResult,
    PlanStatus,
    PlanStep,
    ProposerLog,
    StageSeconds,
)
from p2p_tamp.proposers import ProposerConfig, build_proposer, proposer_names
from p2p_tamp.proposers.base import FALLBACK, Proposer, ProposerError
from p2p_tamp.shipped import MODELS
from p2p_tamp.symbolic.bindings import PrimitiveStep
from p2p_tamp.symbolic.facts import FactThresholds, ScoredFact, tracked_facts
from p2p_tamp.symbolic.records import Fact, Skeleton, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel

DEFAULT_MODEL_DIR: Final = MODELS


#: How `PlannerConfig.clean_masks` cleans each PDDL type's masks (perception.cleaning kinds).
CLEANING_KINDS: Final = {"movable": "object", "fixed": "surface"}


#: Which skeleton is planned: "first", the first whose score passes ε_s (the paper's Algorithm
#: 1); "room", of those the proposer offers within its budget (`skeletons`) and the timeout,
#: the one whose placements leave the most room (`OptimiseResult.margin`: the table in front
#: of a cupboard over a crowded shelf), at the cost of optimising them all; the CEM then also
#: ranks the candidates that pass ε_s by their room (`CemConfig.room`).
PREFERENCES: Final = ("first", "room")


@dataclass(frozen=True)
class PlannerConfig:
    """method: a registered method; proposers: tried in this order; skeletons: how many each
    proposer may offer the optimiser; timeout: seconds for the whole call; feasibility_facts:
    False leaves Blocking out of the state the proposers see (the paper's
    Points2Plans−Feasibility ablation; the optimiser's constraints are unchanged); mask_kernel:
    segmentation noise on every observation, erosion or dilation of each object's mask with a
    square kernel of this many pixels (0 none; the paper's appendix uses 5 and 10);
    clean_masks: clean every observation's masks with depth before making clouds
    (:mod:`~p2p_tamp.perception.cleaning`): movable objects as objects, fixed ones (the table,
    shelves) as surfaces, drawers not at all; clearance: the gap (m) the optimiser keeps between
    a placed object's predicted footprint and every other movable object's; constraints: how
    placements' collisions are judged (`optimise.problem.CHECKERS`: the footprints' gap, the
    checkpoint's interpenetration decoder, or both); prefer: which skeleton is planned (`PREFERENCES`);
    extents: where the optimiser takes objects' extents from (`optimise.problem.EXTENTS`: the
    clouds, or the checkpoint's extent decoder; with "crop", the default, each movable object's
    cloud is also cut to its decoded box or stretched to fill it, and each support surface's
    cut to its map box, before the model reads them: `detect.state.crop_to_extents`)."""

    method: str = "points2plans"
    proposers: tuple[str, ...] = FALLBACK
    proposer: ProposerConfig = field(default_factory=ProposerConfig)
    cem: CemConfig = field(default_factory=CemConfig)
    skeletons: int = 4
    timeout: float = 120.0
    seed: int = 0
    #: Below ε_s, the best feasible goal-reaching skeleton is still returned if it scores this.
    fallback_score: float = 0.5
    feasibility_facts: bool = True
    mask_kernel: int = 0
    clean_masks: bool = False
    clearance: float = CLEARANCE
    constraints: str = "geometric"
    prefer: str = "first"
    extents: str = "crop"

    def __post_init__(self) -> None:
        get_method(self.method)
        if self.extents not in EXTENTS:
            raise ValueError(f"extents: unknown {self.extents!r}; known: {', '.join(EXTENTS)}")
        if self.prefer not in PREFERENCES:
            raise ValueError(f"prefer: unknown {self.prefer!r}; known: {', '.join(PREFERENCES)}")
        if self.constraints not in CHECKERS:
            raise ValueError(
                f"constraints: unknown {self.constraints!r}; known: {', '.join(CHECKERS)}"
            )
        if not self.clearance >= 0.0:
            raise ValueError(f"clearance: must be ≥ 0 m, got {self.clearance}")
        if self.mask_kernel < 0:
            raise ValueError(f"mask_kernel: must be ≥ 0 pixels, got {self.mask_kernel}")
        for name in self.proposers:
            if name not in proposer_names():
                raise ValueError(f"unknown proposer {name!r}; known: {', '.join(proposer_names())}")
        if self.skeletons < 1:
            raise ValueError(f"skeletons: must be at least 1, got {self.skeletons}")
        if self.timeout <= 0:
            raise ValueError(f"timeout: must be positive, got {self.timeout}")


class Planner:
    """Holds the method's checkpoint; `plan` may be called for many problems."""

    def __init__(self, config: PlannerConfig, model_dir: Path | str = DEFAULT_MODEL_DIR) -> None:
        self.config = config
        self.method: Method = get_method(config.method)
        self.optimiser = get_optimiser(self.method.optimiser)
        directory = Path(model_dir) / self.method.checkpoint
        self.checkpoint: LoadedCheckpoint = load_checkpoint(directory)
        self.thresholds = FactThresholds.from_mapping(
            self.checkpoint.config.thresholds, f"{directory}/config.json thresholds"
        )
        self.scaling = ScoreScaling.from_extra(
            self.checkpoint.config.extra, f"{directory}/config.json"
        )
        self.extent_decoder: ExtentDecoder | None = None
        if config.extents != "cloud":
            self.extent_decoder = load_extent_decoder(
                directory, self.checkpoint.model.config.feature_dim
            )
        self.interpenetration: InterpenetrationDecoder | None = None
        if config.constraints != "geometric":
            self.interpenetration = load_interpenetration_decoder(
                directory, self.checkpoint.model.config.latent_dim
            )

    def clouds(self, problem: PlanningProblem, observation: Observation, seed: int) -> SceneClouds:
        """Perception on `observation`, with the configured mask noise and cleaning: per-object
        clouds (M, 128, 3); objects it does not show are flagged invalid."""
        kinds = {n: CLEANING_KINDS.get(t, "") for n, t in problem.task.objects().items()}
        return observation_clouds(
            observation,
            np.random.default_rng(seed),
            mask_kernel=self.config.mask_kernel,
            cleaning=MaskCleaning() if self.config.clean_masks else None,
            kinds=kinds,
        )

    def detect(
        self,
        problem: PlanningProblem,
        observation: Observation,
        seed: int,
        memory: Mapping[str, np.ndarray] | None = None,
    ) -> Detection:
        """Perception, then encode once and detect facts (`detect.state.detect_scene`).
        memory: clouds (P, 3) of objects seen earlier, used where `observation` cannot see them
        now."""
        check_observation(problem, observation)
        return detect_scene(
            self.checkpoint.model,
            self.thresholds,
            self.clouds(problem, observation, seed),
            observation.scene_map,
            problem.task.objects(),
            np.random.default_rng(seed),
            memory,
            self.extent_decoder if self.config.extents == "crop" else None,
        )

    def estimate(
        self,
        problem: PlanningProblem,
        observation: Observation,
        memory: Mapping[str, np.ndarray] | None = None,
        truth: TrueState | None = None,
        known: frozenset[Fact] | None = None,
    ) -> tuple[Detection, SymbolicState]:
        """The detection and the symbolic state the proposers plan from
        (`detect.state.symbolic_state`; the true facts for a privileged method). known: the
        facts no camera shows that hold now (default: the problem's :init's). ValueError for a
        problem object that the observation neither names nor explains as hidden."""
        detection = self.detect(problem, observation, self.config.seed, memory)
        estimate = symbolic_state(
            detection,
            observation.scene_map,
            problem.task.objects(),
            problem.static_facts() if known is None else known,
            feasibility_facts=self.config.feasibility_facts,
            true_facts=truth.facts if self.optimiser.privileged and truth is not None else None,
        )
        # Objects the robot names with no points, or remembers, are not seen now: that is
        # what an observation may say. Objects it does not name at all must be explained.
        missing = [n for n in estimate.unexplained if n not in observation.names]
        if missing:
            raise ValueError(
                f"{observation.source}: {', '.join(missing)} of problem {problem.name} "
                "neither observed nor explained as hidden (no single drawer detected); "
                "name it with 0 points if the robot knows it is out of sight"
            )
        return detection, estimate.state

    def optimisation_problem(
        self,
        problem: PlanningProblem,
        detection: Detection,
        scene_map: SceneMap,
        steps: Sequence[PrimitiveStep],
        goal: Sequence[Fact],
    ) -> OptimisationProblem:
        """What the optimiser solves for `steps` over `detection`, scored against `goal`."""
        movable, _ = problem.types_of(detection.names)
        extents = None
        if self.extent_decoder is not None:
            tops = {b.name: b.top for b in scene_map.supports()}
            extents = learned_extents(self.extent_decoder, detection, movable, tops)
        return build_problem(
            detection,
            steps,
            goal,
            self.thresholds,
            movable,
            scene_map.centres(),
            scene_map.shelf_footprints(),
            self.config.clearance,
            self.config.constraints,
            extents,
            self.scaling,
            self.interpenetration,
        )

    def plan(
        self,
        problem: PlanningProblem,
        observation: Observation,
        *,
        memory: Mapping[str, np.ndarray] | None = None,
        truth: TrueState | None = None,
        known: frozenset[Fact] | None = None,
    ) -> PlanResult:
        """Plan `problem` from `observation` (with `memory` for objects it does not show).
        truth: the true state, for a privileged method (the oracle) only; ValueError when such a
        method is not given it. known: the facts no camera shows that hold now (after a plan's
        steps: its `tracked`; default: the problem's :init's)."""
        if self.optimiser.privileged and truth is None:
            raise ValueError(
                f"method {self.method.name} reads the true state: pass truth= (a simulator's "
                "TrueState, e.g. SimRobot.truth())"
            )
        check_goal(problem, observation)
        config = self.config
        start = time.perf_counter()
        detection, state = self.estimate(problem, observation, memory, truth, known)
        present = detection.scene.mask[0].numpy()
        visible = {n for n, ok in zip(detection.names, present, strict=True) if ok}
        task = problem.task.with_initial_state(state)
        perception = time.perf_counter() - start
        context = OptimiserContext(
            self.checkpoint.model,
            self.method.rollout,
            replace(config.cem, room=config.cem.room or config.prefer == "room"),
            torch.Generator().manual_seed(config.seed),
            np.random.default_rng(config.seed),
            truth,
        )
        attempts: list[Attempt] = []
        best: tuple[OptimiseResult, Skeleton, str, bool] | None = None
        proposing = optimising = 0.0
        status = PlanStatus.NO_SKELETON
        message = ""
        used: list[Proposer] = []
        fallbacks: list[Fallback] = []
        with TransitionModel(task) as transitions:
            for n, name in enumerate(config.proposers):
                # Each proposer's share: what remains of the timeout over the proposers left
                # (one that finishes early leaves its time to the next).
                remaining = config.timeout - (time.perf_counter() - start)
                share = max(0.0, remaining) / (len(config.proposers) - n)
                deadline = time.monotonic() + share
                proposer = build_proposer(name, replace(config.proposer, deadline=deadline))
                used.append(proposer)
                tick = time.perf_counter()
                proposals = proposer.propose(task, problem.bindings, transitions)
                offered, failure = 0, ""
                for _ in range(config.skeletons):
                    if time.perf_counter() - start > config.timeout:
                        status, message = PlanStatus.TIMEOUT, f"timed out after {config.timeout} s"
                        break
                    try:
                        proposal = next(proposals, None)
                    except ProposerError as error:
                        proposal, failure = None, f"failed: {error}"
                        message = f"{name} proposer {failure}"
                    proposing += time.perf_counter() - tick
                    if proposal is None:
                        break
                    offered += 1
                    tick = time.perf_counter()
                    steps = problem.bindings.to_primitives(proposal.skeleton)
                    if not steps:
                        continue  # the detected state already holds the goal: the model decides
                    # Steps that move an object no cloud shows wait for a new observation: the
                    # plan is made up to them (without a goal score) and continued later.
                    seen = [s.object in visible for s in steps]
                    if not seen[0]:
                        continue
                    reach = seen.index(False) if not all(seen) else len(steps)
                    if reach < len(seen) and not proposal.reaches_goal:
                        continue  # a prefix is only worth executing on the way to the goal
                    steps = steps[:reach]
                    target = proposal.goal if proposal.goal is not None else task.goal()
                    goal = sorted(target.facts) if reach == len(seen) else []
                    try:
                        opt_problem = self.optimisation_problem(
                            problem, detection, observation.scene_map, steps, goal
                        )
                    except ValueError as error:  # a target neither seen nor in the map
                        proposer.drop(str(proposal.skeleton), str(error))
                        continue
                    if not proposal.reaches_goal and scored_goal(opt_problem)[1]:
                        # The model cannot score goal facts on objects no cloud shows (shut in
                        # a drawer): only a skeleton reaching them symbolically may leave them.
                        continue
                    result = self.optimiser.run(opt_problem, context)
                    optimising += time.perf_counter() - tick
                    attempts.append(
                        Attempt(
                            str(proposal.skeleton),
                            proposal.proposer,
                            proposal.note,
                            proposal.reaches_goal,
                            result.status,
                            result.score,
                            result.rejections,
                            result.candidates,
                            result.seconds,
                            result.margin,
                        )
                    )
                    # Below ε_s, only a skeleton whose symbolic effects reach the goal is kept
                    # as the fallback: the model's word alone must pass ε_s.
                    acceptable = result.status is OptimiseStatus.SOLVED or (
                        result.feasible
                        and proposal.reaches_goal
                        and result.score >= config.fallback_score
                    )
                    if acceptable and _better(result, None if best is None else best[0], config):
                        best = (result, proposal.skeleton, proposal.proposer, reach < len(seen))
                    if result.status is OptimiseStatus.SOLVED and config.prefer == "first":
                        break
                    tick = time.perf_counter()
                if best is not None or status is PlanStatus.TIMEOUT:
                    break  # the best feasible skeleton of this proposer, before the next
                if n + 1 < len(config.proposers):
                    reason = failure or _no_plan(proposer, offered, config.skeletons)
                    fallbacks.append(Fallback(name, reason, config.proposers[n + 1]))
            tracked = () if best is None else tracked_after(transitions, problem, *best[:2])
        seconds = StageSeconds(perception, proposing, optimising, time.perf_counter() - start)
        log = ProposerLog(
            tuple(d for p in used for d in p.dropped),
            tuple(m for p in used for m in p.transcript),
            tuple(fallbacks),
        )
        if best is None:
            if attempts and status is not PlanStatus.TIMEOUT:
                status = PlanStatus.INFEASIBLE
                message = (
                    "no skeleton had a feasible candidate scoring ε_s (or, reaching the goal "
                    f"symbolically, {config.fallback_score})"
                )
            elif status is PlanStatus.NO_SKELETON and not message:
                message = f"no proposer found a skeleton within depth {config.proposer.depth}"
            return self._result(
                problem,
                status,
                (),
                None,
                "",
                attempts,
                detection,
                seconds,
                message,
                task.to_pddl("init: detected"),
                log,
            )
        result, skeleton, proposer_name, partial = best
        if result.status is not OptimiseStatus.SOLVED:
            message = f"best score {result.score:.3f} is below ε_s = {config.cem.success}"
        steps = problem.bindings.to_primitives(skeleton)[: len(result.params)]
        if partial:
            message = f"planned up to {steps[-1]}: the rest moves objects no cloud shows yet"
        values = [
            tuple(float(v) for v in result.params[t, : len(s.parameters)])
            for t, s in enumerate(steps)
        ]
        if partial and steps[-1].primitive == "open":
            # Opened to see what is hidden inside: as far as it goes.
            values[-1] = tuple(p.high for p in steps[-1].parameters)
        plan = tuple(
            PlanStep(s.primitive, s.object, s.target, v) for s, v in zip(steps, values, strict=True)
        )
        planned = self._result(
            problem,
            PlanStatus.SOLVED,
            plan,
            result,
            proposer_name,
            attempts,
            detection,
            seconds,
            message,
            task.to_pddl("init: detected"),
            log,
        )
        return replace(
            planned,
            complete=not partial,
            skeleton=skeleton,
            tracked=tracked,
        )

    def _result(
        self,
        problem: PlanningProblem,
        status: PlanStatus,
        plan: tuple[PlanStep, ...],
        result: OptimiseResult | None,
        proposer: str,
        attempts: list[Attempt],
        detection: Detection,
        seconds: StageSeconds,
        message: str,
        detected_problem: str,
        log: ProposerLog,
    ) -> PlanResult:
        detected: tuple[ScoredFact, ...] = detection.facts
        return PlanResult(
            status,
            problem.name,
            self.method.name,
            plan,
            result.trajectory if result is not None else (),
            result.score if result is not None else 0.0,
            proposer,
            tuple(attempts),
            detected,
            result.unscored if result is not None else (),
            seconds,
            message,
            names=detection.names,
            initial_points=detection.scene.points[0].numpy(),
            present=tuple(bool(v) for v in detection.scene.mask[0]),
            detected_problem=detected_problem,
            proposer_log=log,
        )


def _better(result: OptimiseResult, best: OptimiseResult | None, config: PlannerConfig) -> bool:
    """Whether `result` replaces `best`: the higher score, or, preferring room, of two that pass
    ε_s the one whose placements leave more (a tie keeps the earlier skeleton)."""
    if best is None:
        return True
    solved = OptimiseStatus.SOLVED
    if config.prefer == "room" and result.status is solved and best.status is solved:
        return result.margin > best.margin
    return result.score > best.score


def _no_plan(proposer: Proposer, offered: int, budget: int) -> str:
    """Why a proposer that did not fail gave no plan, in one line."""
    if offered == 0:
        text = "offered no skeleton"
        if proposer.dropped:
            first, k = proposer.dropped[0], len(proposer.dropped)
            text += (
                f" ({k} {'candidate' if k == 1 else 'candidates'} dropped; the first, "
                f"{first.candidate}: {first.reason})"
            )
        return text
    plural = "skeleton" if offered == 1 else "skeletons"
    spent = f", its budget of {budget}," if offered == budget else ""
    return f"offered {offered} {plural}{spent} and the optimiser accepted none"


def tracked_after(
    transitions: TransitionModel,
    problem: PlanningProblem,
    result: OptimiseResult,
    skeleton: Skeleton,
) -> tuple[tuple[Fact, ...], ...]:
    """Per planned step of `skeleton` (as many as `result` has parameters for): the tracked facts
    (`symbolic.facts.tracked_facts`) after it, replaying its actions from the detected state."""
    steps = problem.bindings.to_primitives(skeleton)[: len(result.params)]
    actions = [a for step in steps for a in step.actions]
    why, states = transitions.replay_states(actions)
    if why:
        raise ValueError(f"the accepted skeleton does not replay: {why}")
    ends = np.cumsum([len(step.actions) for step in steps]) - 1
    return tuple(tuple(sorted(tracked_facts(states[int(i)].facts))) for i in ends)


def check_observation(problem: PlanningProblem, observation: Observation) -> None:
    """ValueError naming the observation's field unless every segment is an object of
    `problem`."""
    objects = problem.task.objects()
    for i, name in enumerate(observation.names):
        if name not in objects:
            raise ValueError(
                f"{observation.source}: names[{i}] is {name!r}, not an object of problem "
                f"{problem.name} (its objects: {', '.join(objects)})"
            )


def check_goal(problem: PlanningProblem, observation: Observation) -> None:
    """ValueError unless every fixed part the goal names (not a movable object) is a segment of
    the observation or a box of its map."""
    objects = problem.task.objects()
    known = set(observation.names) | set(observation.scene_map.names)
    for fact in sorted(problem.task.goal().facts):
        for arg in fact.args:
            if objects.get(arg) != "movable" and arg not in known:
                raise ValueError(
                    f"{observation.source}: the goal's {fact} names {arg!r}, which neither the "
                    "observation nor its map has"
                )
