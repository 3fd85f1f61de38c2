"""The cross-entropy method over a skeleton's continuous parameters (paper Eq. 2–3, Alg. 1).

Each iteration samples K parameter sequences from a Gaussian clipped to the bounds, rolls them
all out in one batch (`evaluate`), keeps the E best (feasible ones first, then by goal score) and
refits the Gaussian to them; the elites are carried into the next iteration's population, as in
STAP's CEM. Defaults, measured with `p2p bench plan`, see the README: K = 256, I = 4, E = 16.
The first observation is encoded once (by detection) and broadcast to all K candidates.
"""

from __future__ import annotations

import enum
import math
import time
from dataclasses import dataclass
from functools import partial
from typing import Final

import numpy as np
import torch
from torch import Tensor

from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.optimise.evaluate import CONSTRAINTS, Evaluation, evaluate, scored_goal
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.optimise.seed import packing_seed
from p2p_tamp.symbolic.facts import RelationArrays, ScoredFact, fact_value, facts_from_relations
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import MAX_PARAMETERS

#: Shortfall (m) at which an infeasible candidate's closeness is one half.
SHORTFALL_SCALE: Final = 0.01
#: Room (m) beyond which more does not rank a passing candidate higher (`CemConfig.room`).
ROOM_CAP: Final = 0.05
#: Spread (m) of the first population's samples around the packing seed.
SEED_STD: Final = 0.005


@dataclass(frozen=True)
class CemConfig:
    """samples K, iterations I, elites E; success: ε_s on the goal score; min_std (m) keeps the
    search from collapsing onto one point; stop_early: stop once a feasible candidate passes
    ε_s."""

    samples: int = 256
    iterations: int = 4
    elites: int = 16
    success: float = 0.9
    min_std: float = 0.005
    stop_early: bool = True
    #: After an iteration in which no candidate scored this, the skeleton is given up.
    hopeless: float = 0.02
    #: True: the first sampling distribution fills each surface from the back (the k-th of n
    #: placements onto one region centred at the k-th of n slots along y, far side first).
    #: Off by default: on the 20 four-object packing problems it did worse (see the README).
    back_first: bool = False
    #: Share of the first population drawn around the packing seed (`optimise.seed`), where
    #: a skeleton places several objects on one surface; 0 samples uniformly only.
    seeded: float = 0.25
    #: Stop rolling out a candidate once it can no longer be an elite (`evaluate`'s elites);
    #: False rolls every candidate to the end: the same elites, more model work.
    stop_candidates: bool = True
    #: True: of the feasible candidates that pass ε_s, the one whose placements leave the most
    #: room (`Evaluation.margin`, counted up to ROOM_CAP) ranks first; the score ranks the rest.
    room: bool = False

    def __post_init__(self) -> None:
        if self.samples < 1:
            raise ValueError(f"samples: must be at least 1, got {self.samples}")
        if self.iterations < 1:
            raise ValueError(f"iterations: must be at least 1, got {self.iterations}")
        if not 1 <= self.elites <= self.samples:
            raise ValueError(f"elites: must be in 1..samples ({self.samples}), got {self.elites}")
        if not 0.0 < self.success <= 1.0:
            raise ValueError(f"success: must be in (0, 1], got {self.success}")
        if not 0.0 <= self.seeded <= 1.0:
            raise ValueError(f"seeded: must be in [0, 1], got {self.seeded}")


class OptimiseStatus(enum.Enum):
    SOLVED = "solved"  # a feasible candidate scored at least ε_s
    BELOW_THRESHOLD = "below-threshold"  # feasible candidates, none scored ε_s
    INFEASIBLE = "infeasible"  # every candidate violated a constraint


@dataclass(frozen=True)
class PredictedStep:
    """The best candidate's prediction after one step: displacement (m, world frame, since the
    observation) of every cloud that moved, the facts decoded there, and the goal score."""

    step: str
    displacements: dict[str, tuple[float, float, float]]
    facts: tuple[ScoredFact, ...]
    score: float


@dataclass(frozen=True)
class OptimiseResult:
    """params (H, MAX_PARAMETERS) world frame of the best candidate; rejections: constraint →
    candidates that violated it at each step, summed over iterations (of those rolled out to
    that step: `evaluate` stops candidates that cannot become elites); history: best score per
    iteration (feasible candidates only, 0 when none); margin: the room (m) the best
    candidate's placements leave (`Evaluation.margin`; inf where the optimiser does not
    measure it)."""

    status: OptimiseStatus
    params: np.ndarray
    score: float
    feasible: bool
    history: tuple[float, ...]
    rejections: dict[str, tuple[int, ...]]
    candidates: int
    trajectory: tuple[PredictedStep, ...]
    unscored: tuple[Fact, ...]
    seconds: float
    margin: float = math.inf


def optimise(
    model: RDModel,
    strategy: str,
    problem: OptimisationProblem,
    config: CemConfig,
    generator: torch.Generator,
) -> OptimiseResult:
    """CEM for `problem`; randomness only from `generator`."""
    start = time.perf_counter()
    h, k, e = problem.horizon, config.samples, config.elites
    low = torch.as_tensor(np.stack([s.low for s in problem.steps]))  # (H, P)
    high = torch.as_tensor(np.stack([s.high for s in problem.steps]))
    used = torch.zeros(h, MAX_PARAMETERS, dtype=torch.bool)
    for t, s in enumerate(problem.steps):
        used[t, : s.dims] = True
    mean, std = _initial(problem, low, high, config.back_first)
    seed = packing_seed(problem) if config.seeded > 0 else None
    rejections = torch.zeros(len(CONSTRAINTS), h, dtype=torch.long)
    elites: torch.Tensor | None = None
    best: tuple[float, torch.Tensor, Evaluation, int] | None = None
    history = []
    for _ in range(config.iterations):
        noise = torch.randn(k, h, MAX_PARAMETERS, generator=generator)
        params = torch.clamp(mean + std * noise, low, high) * used
        if elites is not None:
            params[: len(elites)] = elites
        elif seed is not None:
            n = int(config.seeded * k)
            around = torch.as_tensor(seed[0]) + SEED_STD * noise[:n]
            has = torch.as_tensor(seed[1])[None, :, None]
            params[:n] = torch.where(has, torch.clamp(around, low, high) * used, params[:n])
        result = evaluate(
            model, strategy, problem, params, e if config.stop_candidates else None, config.room
        )
        for c, name in enumerate(CONSTRAINTS):
            rejections[c] += result.violations[name].sum(0)
        key = ranking(result, config.success if config.room else None)
        order = torch.argsort(key, descending=True)
        elites = params[order[:e]]
        top = int(order[0])
        feasible_score = float(result.score[top]) if bool(result.feasible[top]) else 0.0
        history.append(feasible_score)
        if best is None or float(key[top]) > best[0]:
            best = (float(key[top]), params[top].clone(), result, top)
        mean = elites.mean(0)
        std = torch.clamp(elites.std(0, unbiased=False), min=config.min_std) * used
        if config.stop_early and bool(result.feasible[top]) and feasible_score >= config.success:
            break
        if float(result.score.max()) < config.hopeless:
            # No candidate rolled out to the end comes near the goal: the skeleton, not the
            # search, is wrong.
            break
    assert best is not None
    _, best_params, evaluation, row = best
    feasible = bool(evaluation.feasible[row])
    score = float(evaluation.score[row])
    if not feasible:
        status = OptimiseStatus.INFEASIBLE
    elif score >= config.success:
        status = OptimiseStatus.SOLVED
    else:
        status = OptimiseStatus.BELOW_THRESHOLD
    _, unscored = scored_goal(problem)
    return OptimiseResult(
        status,
        best_params.numpy(),
        score,
        feasible,
        tuple(history),
        {name: tuple(int(v) for v in rejections[c]) for c, name in enumerate(CONSTRAINTS)},
        k * len(history),
        _trajectory(problem, evaluation, row),
        tuple(unscored),
        time.perf_counter() - start,
        float(evaluation.margin[row]),
    )


def ranking(result: Evaluation, room_above: float | None = None) -> Tensor:
    """The CEM's sort key (K,), higher is better. Feasible candidates rank above infeasible ones
    by score; infeasible ones by how many steps they get through before the first violation,
    then by how far their placements miss the clearance and the surfaces (a measure CEM can
    follow; a count is flat): elites of a hard problem first fix the early placements, then
    the later ones. room_above: ε_s, when feasible candidates scoring it rank by their room
    instead (`CemConfig.room`), above every other."""
    violated = torch.stack(list(result.violations.values())).any(0)  # (K, H)
    clean = torch.cumprod((~violated).long(), -1).sum(-1)  # leading steps without one
    closeness = 1.0 / (1.0 + result.shortfall / SHORTFALL_SCALE)  # (0, 1]
    rank = clean.float() - violated.shape[1] - 1 + 0.9 * closeness + 0.1 * result.score
    key = torch.where(result.feasible, result.score, rank)
    if room_above is not None:
        passing = result.feasible & (result.score >= room_above)
        key = torch.where(passing, room_above + result.margin.clamp(0.0, ROOM_CAP), key)
    return key


def _initial(
    problem: OptimisationProblem, low: torch.Tensor, high: torch.Tensor, back_first: bool
) -> tuple[torch.Tensor, torch.Tensor]:
    """Mean and std (H, MAX_PARAMETERS) of the first iteration's Gaussian."""
    mean, std = (low + high) / 2, (high - low) / 2
    if not back_first:
        return mean, std
    targets = [s.target if s.region is not None and s.dims == 2 else None for s in problem.steps]
    for target in {t for t in targets if t is not None}:
        rows = [i for i, t in enumerate(targets) if t == target]
        for k, t in enumerate(rows):
            slot = (high[t, 1] - low[t, 1]) / len(rows)
            mean[t, 1] = high[t, 1] - (k + 0.5) * slot
            std[t, 1] = slot
    return mean, std


def _trajectory(
    problem: OptimisationProblem, evaluation: Evaluation, row: int
) -> tuple[PredictedStep, ...]:
    """The predicted states of candidate `row`, step by step."""
    names = problem.detection.names
    present = problem.detection.scene.mask[0].numpy()
    scored, _ = scored_goal(problem)
    out = []
    for t, step in enumerate(problem.steps):
        rel = evaluation.rollout.relations[t + 1]
        arrays = RelationArrays(
            names, rel.unary[row].numpy(), rel.spatial[row].numpy(), rel.feasibility[row].numpy()
        )
        facts = facts_from_relations(
            arrays, problem.thresholds, problem.movable & present, problem.drawers & present
        )
        disp = evaluation.rollout.displacements[row, t + 1].numpy()
        moved = {
            names[i]: (float(d[0]), float(d[1]), float(d[2]))
            for i, d in enumerate(disp)
            if present[i] and float(np.linalg.norm(d)) > 0.002
        }
        score = 1.0
        for fact, idx in scored:
            score *= float(fact_value(fact.predicate, partial(_at, arrays, idx)))
        out.append(PredictedStep(str(step), moved, facts, score))
    return tuple(out)


def _at(arrays: RelationArrays, indices: tuple[int, ...], relation: str) -> float:
    return float(arrays.relation(relation)[indices])
