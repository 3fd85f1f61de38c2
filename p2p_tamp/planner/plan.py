"""The planner (paper Alg. 1): proposers → optimiser → the first skeleton whose score passes ε_s,
else the best feasible one once the proposer's budget is spent, else the next proposer.

    planner = Planner(PlannerConfig(method="points2plans"))
    with World(problem.scene) as world:
        result = planner.plan(problem, world)
        outcome = execute(world, problem, result)
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Final

import numpy as np
import torch

from p2p_tamp.detect.detector import Detection, detect
from p2p_tamp.model.checkpoint import LoadedCheckpoint, load_checkpoint
from p2p_tamp.optimise.cem import CemConfig, OptimiseResult, OptimiseStatus, optimise
from p2p_tamp.optimise.evaluate import scored_goal
from p2p_tamp.optimise.greedy import greedy
from p2p_tamp.optimise.problem import CLEARANCE, OptimisationProblem, build_problem
from p2p_tamp.perception.cleaning import MaskCleaning
from p2p_tamp.perception.clouds import SceneClouds
from p2p_tamp.perception.completion import complete_surface
from p2p_tamp.planner.methods import Method, get_method
from p2p_tamp.planner.oracle import oracle
from p2p_tamp.planner.problem import PlanningProblem, with_initial_state
from p2p_tamp.planner.records import (
    Attempt,
    PlanResult,
    PlanStatus,
    PlanStep,
    ProposerLog,
    StageSeconds,
)
from p2p_tamp.proposers import ProposerConfig, build_proposer, proposer_names
from p2p_tamp.proposers.base import FALLBACK, Proposer, ProposerError
from p2p_tamp.sim.scene import CameraSpec
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.bindings import PrimitiveStep
from p2p_tamp.symbolic.facts import FactThresholds, ScoredFact
from p2p_tamp.symbolic.records import Fact, Skeleton, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel
from p2p_tamp.translate import SceneTensors

DEFAULT_MODEL_DIR = Path("learned_models")


#: How `PlannerConfig.clean_masks` cleans each PDDL type's masks (perception.cleaning kinds).
CLEANING_KINDS: Final = {"movable": "object", "fixed": "surface"}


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
    a placed object's predicted footprint and every other movable object's."""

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

    def __post_init__(self) -> None:
        get_method(self.method)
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
        directory = Path(model_dir) / self.method.checkpoint
        self.checkpoint: LoadedCheckpoint = load_checkpoint(directory)
        self.thresholds = FactThresholds.from_mapping(
            self.checkpoint.config.thresholds, f"{directory}/config.json thresholds"
        )

    def clouds(
        self, problem: PlanningProblem, world: World, seed: int, camera: CameraSpec | None = None
    ) -> SceneClouds:
        """Render `camera` (default the scene's) and segment it, with the configured mask noise
        and cleaning; objects the view does not show are flagged invalid."""
        kinds = {n: CLEANING_KINDS.get(t, "") for n, t in problem.task.objects().items()}
        return world.observe(
            np.random.default_rng(seed),
            camera,
            mask_kernel=self.config.mask_kernel,
            cleaning=MaskCleaning() if self.config.clean_masks else None,
            kinds=kinds,
            on_empty="flag",
        )

    def observe(
        self,
        problem: PlanningProblem,
        world: World,
        seed: int,
        memory: Mapping[str, np.ndarray] | None = None,
    ) -> Detection:
        """Render the scene's camera, segment, encode once and detect facts. memory: clouds
        (P, 3) of objects seen earlier, used where the observation cannot see them now. A shelf
        the view shows only in part is completed from the map (`perception.completion`)."""
        clouds = self.clouds(problem, world, seed)
        points, present = clouds.points.copy(), clouds.valid.copy()
        for i, name in enumerate(clouds.names):
            if not present[i] and memory is not None and name in memory:
                points[i], present[i] = memory[name], True
        movable, drawers = problem.types_of(clouds.names)
        objects = points[present & movable].reshape(-1, 3)
        shelves, rng = problem.shelf_footprints(), np.random.default_rng(seed)
        for i, name in enumerate(clouds.names):
            if present[i] and name in shelves:
                points[i] = complete_surface(points[i], *shelves[name], objects, rng)
        scene = SceneTensors.from_clouds(clouds.names, points, present)
        return detect(self.checkpoint.model, self.thresholds, scene, movable, drawers)

    def symbolic_state(
        self, problem: PlanningProblem, detection: Detection, world: World
    ) -> SymbolicState:
        """The state the proposers plan from: the detected facts, the map's facts for
        unsegmented surfaces and hidden objects, and the problem's static facts. The oracle
        reads the true facts off the simulator instead."""
        if self.method.optimiser == "oracle":
            facts = set(world.pddl_facts())
        else:
            points = detection.scene.points[0].numpy()
            present = detection.scene.mask[0].numpy()
            facts = {f.fact for f in detection.facts}
            facts |= problem.map_support_facts(detection.names, points, present, facts)
            facts |= problem.hidden_object_facts(detection.names, present, facts)
        if not self.config.feasibility_facts:
            facts = {f for f in facts if f.predicate != "blocking"}
        return SymbolicState(frozenset(facts) | problem.static_facts())

    def optimisation_problem(
        self,
        problem: PlanningProblem,
        detection: Detection,
        steps: Sequence[PrimitiveStep],
        goal: Sequence[Fact],
    ) -> OptimisationProblem:
        """What the optimiser solves for `steps` over `detection`, scored against `goal`."""
        movable, _ = problem.types_of(detection.names)
        return build_problem(
            detection,
            steps,
            goal,
            self.thresholds,
            movable,
            problem.fixed_centres(),
            problem.shelf_footprints(),
            self.config.clearance,
        )

    def plan(
        self,
        problem: PlanningProblem,
        world: World,
        memory: Mapping[str, np.ndarray] | None = None,
    ) -> PlanResult:
        """Observe `world` (with `memory` for hidden objects), propose, optimise; `world` is not
        changed."""
        with tempfile.TemporaryDirectory(prefix="p2p_detected_") as folder:
            return self._plan(problem, world, memory, Path(folder))

    def _plan(
        self,
        problem: PlanningProblem,
        world: World,
        memory: Mapping[str, np.ndarray] | None,
        folder: Path,
    ) -> PlanResult:
        config = self.config
        start = time.perf_counter()
        detection = self.observe(problem, world, config.seed, memory)
        present = detection.scene.mask[0].numpy()
        visible = {n for n, ok in zip(detection.names, present, strict=True) if ok}
        state = self.symbolic_state(problem, detection, world)
        task = with_initial_state(problem.task, state, folder)
        perception = time.perf_counter() - start
        generator = torch.Generator().manual_seed(config.seed)
        rng = np.random.default_rng(config.seed)
        attempts: list[Attempt] = []
        best: tuple[OptimiseResult, Skeleton, str, bool] | None = None
        proposing = optimising = 0.0
        status = PlanStatus.NO_SKELETON
        message = ""
        used: list[Proposer] = []
        warnings: list[str] = []
        with TransitionModel(task) as transitions:
            for name in config.proposers:
                proposer = build_proposer(name, config.proposer)
                used.append(proposer)
                tick = time.perf_counter()
                proposals = proposer.propose(task, problem.bindings, transitions)
                for _ in range(config.skeletons):
                    if time.perf_counter() - start > config.timeout:
                        status, message = PlanStatus.TIMEOUT, f"timed out after {config.timeout} s"
                        break
                    try:
                        proposal = next(proposals, None)
                    except ProposerError as error:
                        proposal, message = None, f"{name} proposer failed: {error}"
                        warnings.append(message)
                    proposing += time.perf_counter() - tick
                    if proposal is None:
                        break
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
                    opt_problem = self.optimisation_problem(problem, detection, steps, goal)
                    if not proposal.reaches_goal and scored_goal(opt_problem)[1]:
                        # The model cannot score goal facts on objects no cloud shows (shut in
                        # a drawer): only a skeleton reaching them symbolically may leave them.
                        continue
                    result = self._choose(opt_problem, world, generator, rng)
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
                        )
                    )
                    # Below ε_s, only a skeleton whose symbolic effects reach the goal is kept
                    # as the fallback: the model's word alone must pass ε_s.
                    acceptable = result.status is OptimiseStatus.SOLVED or (
                        result.feasible
                        and proposal.reaches_goal
                        and result.score >= config.fallback_score
                    )
                    if acceptable and (best is None or result.score > best[0].score):
                        best = (result, proposal.skeleton, proposal.proposer, reach < len(seen))
                    if result.status is OptimiseStatus.SOLVED:
                        break
                    tick = time.perf_counter()
                if best is not None or status is PlanStatus.TIMEOUT:
                    break  # the best feasible skeleton of this proposer, before the next
        seconds = StageSeconds(perception, proposing, optimising, time.perf_counter() - start)
        log = ProposerLog(
            tuple(d for p in used for d in p.dropped),
            tuple(m for p in used for m in p.transcript),
            tuple(warnings),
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
                task.problem_path.read_text(),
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
            task.problem_path.read_text(),
            log,
        )
        return replace(planned, complete=not partial)

    def _choose(
        self,
        problem: OptimisationProblem,
        world: World,
        generator: torch.Generator,
        rng: np.random.Generator,
    ) -> OptimiseResult:
        model, method, cem = self.checkpoint.model, self.method, self.config.cem
        if method.optimiser == "greedy":
            return greedy(model, problem, cem.samples, generator)
        if method.optimiser == "oracle":
            return oracle(world, problem, cem.samples, rng)
        return optimise(model, method.rollout, problem, cem, generator)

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
