"""The pddl proposer: a classical planner (Fast Downward or pyperplan through unified-planning)
on the domain, the detected initial state and the goal.

The optimiser may reject the first skeleton, so more distinct ones come on demand:
reorderings of the plan's primitive steps (no planner call; the protocol drops those whose
preconditions fail), then plans of the problem with one of an earlier plan's ground actions
forbidden (one planner call each), e.g. the blocker put on the high shelf instead of the table.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import replace
from typing import Final

from unified_planning.shortcuts import And, Equals, Not

from p2p_tamp.proposers.base import Proposal, Proposer, ProposerError, register_proposer
from p2p_tamp.symbolic.bindings import Bindings, PrimitiveStep
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.planning import PlanCache, solve
from p2p_tamp.symbolic.records import GroundAction, PlanStatus, Skeleton
from p2p_tamp.symbolic.successors import TransitionModel

#: Reorderings tried per planner plan, and planner calls with a forbidden action, at most.
REORDERINGS: Final = 3
REPLANS: Final = 6


def forbid(task: PddlTask, actions: tuple[GroundAction, ...]) -> PddlTask:
    """`task` with each ground action in `actions` made inapplicable."""
    problem = task.problem.clone()
    for ground in actions:
        action = problem.action(ground.name)
        same = [
            Equals(param, problem.object(arg))
            for param, arg in zip(action.parameters, ground.args, strict=True)
        ]
        action.add_precondition(Not(And(*same)))
    return replace(task, problem=problem)


def reorderings(steps: tuple[PrimitiveStep, ...]) -> Iterator[Skeleton]:
    """Skeletons with the same primitive steps in other orders (identity first, then others)."""
    for order in itertools.islice(itertools.permutations(steps), 1, None):
        yield Skeleton(tuple(a for step in order for a in step.actions))


@register_proposer("pddl")
class PddlProposer(Proposer):
    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        forbidden: list[tuple[GroundAction, ...]] = [()]
        tried: set[tuple[GroundAction, ...]] = set()
        calls = 0
        folder = self.config.plan_cache
        cache = None if folder is None else PlanCache(folder)
        while forbidden and calls <= REPLANS:
            banned = forbidden.pop(0)
            if banned in tried:
                continue
            tried.add(banned)
            calls += 1
            result = solve(
                forbid(task, banned),
                self.config.planner,
                self.config.left(self.config.timeout),
                cache=cache,
            )
            if result.status is PlanStatus.ERROR:
                if banned:
                    continue  # an alternative failed; the plans found so far stand
                raise ProposerError(f"{self.config.planner}: {result.message}")
            if result.skeleton is None:
                continue  # infeasible (or timed out) with these actions banned
            note = "planner" if not banned else "without " + ", ".join(map(str, banned))
            yield Proposal(result.skeleton, self.name, note, validated=result.valid is True)
            try:
                steps = bindings.to_primitives(result.skeleton)
            except ValueError:
                continue
            for skeleton in itertools.islice(reorderings(steps), REORDERINGS):
                yield Proposal(skeleton, self.name, "reordered")
            # Next: ban one of this plan's target-choosing actions (place, toss, …) at a time.
            for action in result.skeleton.actions:
                binding = bindings.actions[action.name]
                if binding.primitive is not None and binding.target_arg is not None:
                    forbidden.append(tuple(sorted({*banned, action})))
