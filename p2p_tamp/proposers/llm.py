"""The llm proposer: the paper's LLM task planner over any OpenAI-compatible chat endpoint.

Two calls (as in the authors' release): the model first predicts up to N symbolic goals for the
instruction and the detected scene, then one task plan per goal, at the same index. Answers are
read as data (`language.answers`), mapped onto the domain's names and checked here, so that the
optimiser only ever sees candidates that make sense:

- a goal must use a goal predicate of the domain (on, inside, opened, closed; not blocking or
  holding) over known objects of the right types and arity; On(a, c) with c a container becomes
  Inside(a, c) (placing into a container gives inside in our domain). An invalid goal is dropped
  with the reason and is not sent to the plan call, so its plan is never asked for;
- a plan's actions are the domain's, named case-insensitively (Pick, Place, Toss, Open, Close),
  over known objects; Place(a, b) into a bin becomes Toss(a, b) (our domain fills bins only by
  tossing); then `Proposer.invalid` (preconditions from the detected state, step by step;
  bindability; depth). A plan without a goal at its index is dropped.

Both calls ask for JSON constrained to the problem (`language.schemas`: enums of its typed ground
goal facts and actions) where the endpoint takes a `response_format`, else free text; the answer
is read the same way in either case.

The valid ones are yielded in the model's order as Proposal(skeleton, "llm", "candidate i",
goal=the predicted goal), for the optimiser to score against that goal. A failed call or an
answer that cannot be read at all raises ProposerError: the planner then falls back.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator, Sequence
from typing import Final

import unified_planning.model as up_model

# Modules, not names: p2p_tamp.language imports proposers.base, whose package imports this
# module, so names would not exist yet when p2p_tamp.language is imported first.
from p2p_tamp.language import answers, client, prompts, schemas
from p2p_tamp.proposers.base import (
    Proposal,
    Proposer,
    ProposerConfig,
    ProposerError,
    register_proposer,
)
from p2p_tamp.symbolic.bindings import Bindings
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.records import Fact, Goal, GroundAction, Skeleton
from p2p_tamp.symbolic.successors import TransitionModel

#: How a fallback's reason says that the model's answer could not be read at all.
UNREADABLE: Final = "unreadable answer"
#: Predicates a predicted goal may use (the paper's goal vocabulary).
GOAL_PREDICATES: Final = ("on", "inside", "opened", "closed")


class Vocabulary:
    """A task's actions, predicates and objects, to map what the model wrote onto them. Every
    method raises ValueError with a one-line reason for what does not map."""

    def __init__(self, task: PddlTask) -> None:
        self.problem = task.problem
        self.objects = {name.lower(): name for name in task.objects()}
        self.actions = {a.name.lower(): a for a in self.problem.actions}
        self.fluents = {f.name.lower(): f for f in self.problem.fluents}
        self.containers = {
            f.args[0] for f in task.initial_state().facts if f.predicate == "container" and f.args
        }

    def _object(self, name: str, where: object) -> str:
        found = self.objects.get(name.lower())
        if found is None:
            raise ValueError(f"{where}: unknown object {name!r}")
        return found

    def _typed(self, where: object, args: tuple[str, ...], types: Sequence[up_model.Type]) -> None:
        for arg, expected in zip(args, types, strict=True):
            actual = self.problem.object(arg).type
            if not expected.is_compatible(actual):
                raise ValueError(f"{where}: {arg} is a {actual.name}, not a {expected.name}")

    def action(self, action: GroundAction) -> GroundAction:
        """The domain's ground action for one the model wrote."""
        up_action = self.actions.get(action.name.lower())
        if up_action is None:
            known = ", ".join(self.actions)
            raise ValueError(f"{action}: unknown action {action.name!r}; known: {known}")
        params = up_action.parameters
        if len(params) != len(action.args):
            raise ValueError(
                f"{action}: {up_action.name} takes {len(params)} arguments, got {len(action.args)}"
            )
        args = tuple(self._object(a, action) for a in action.args)
        name = up_action.name
        toss = self.actions.get("toss")
        if name == "place" and toss is not None and len(toss.parameters) == 2 == len(args):
            target = toss.parameters[1].type
            # only when toss's target type is narrower than place's (a bin, not any object)
            if target != params[1].type and target.is_compatible(self.problem.object(args[1]).type):
                name, params = toss.name, toss.parameters
        self._typed(action, args, [p.type for p in params])
        return GroundAction(name, args)

    def skeleton(self, items: Sequence[str]) -> Skeleton:
        if not items:
            raise ValueError("empty plan")
        return Skeleton(tuple(self.action(answers.read_action(item)) for item in items))

    def fact(self, fact: Fact) -> Fact:
        """The domain's goal fact for one the model wrote."""
        usable = [p for p in GOAL_PREDICATES if p in self.fluents]
        fluent = self.fluents.get(fact.predicate.lower())
        if fluent is None or fluent.name.lower() not in usable:
            raise ValueError(
                f"{prompts.paper_fact(fact)}: {fact.predicate!r} is not a goal predicate; "
                f"goals use {', '.join(usable)}"
            )
        if fluent.arity != len(fact.args):
            raise ValueError(
                f"{prompts.paper_fact(fact)}: {fluent.name} takes {fluent.arity} arguments, "
                f"got {len(fact.args)}"
            )
        args = tuple(self._object(a, prompts.paper_fact(fact)) for a in fact.args)
        name = fluent.name
        if name == "on" and len(args) == 2 and args[1] in self.containers and "inside" in usable:
            name, fluent = "inside", self.fluents["inside"]
        self._typed(prompts.paper_fact(fact), args, [p.type for p in fluent.signature])
        return Fact(name, args)

    def goal(self, items: Sequence[str]) -> Goal:
        if not items:
            raise ValueError("empty goal")
        return Goal.of(self.fact(answers.read_fact(item)) for item in items)

    def _signature(self, types: Sequence[up_model.Type]) -> list[list[str]]:
        """Per parameter, the objects of its type."""
        objects = list(self.objects.values())
        return [
            [o for o in objects if expected.is_compatible(self.problem.object(o).type)]
            for expected in types
        ]

    def goal_items(self) -> tuple[str, ...]:
        """Every well-typed goal fact, as the prompts write them (the goal schema's enum)."""
        items: list[str] = []
        for name in GOAL_PREDICATES:
            fluent = self.fluents.get(name)
            if fluent is not None:
                paper = prompts.PAPER_PREDICATES.get(name, name)
                signature = self._signature([p.type for p in fluent.signature])
                items += schemas.ground_items(paper, signature)
        return schemas.bounded(items)

    def action_items(self) -> tuple[str, ...]:
        """Every well-typed ground action of the domain (the plan schema's enum)."""
        items: list[str] = []
        for action in self.actions.values():
            signature = self._signature([p.type for p in action.parameters])
            items += schemas.ground_items(action.name, signature)
        return schemas.bounded(items)


@register_proposer("llm")
class LlmProposer(Proposer):
    """Skeletons from an LLM (`ProposerConfig.llm`), for `ProposerConfig.instruction` or, when
    that is empty, the task's goal phrased as an instruction."""

    def __init__(self, config: ProposerConfig) -> None:
        super().__init__(config)
        #: how the client waits between tries (tests replace it to record the backoff)
        self.sleep: Callable[[float], None] = time.sleep

    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        settings = self.config.llm
        if settings is None:
            raise ProposerError(
                "no endpoint configured (--llm-base-url and --llm-model, or OPENAI_BASE_URL and "
                "P2P_LLM_MODEL)"
            )
        vocabulary = Vocabulary(task)
        n = settings.candidates
        # Blocking is described only when the scene has it (the −Feasibility ablation has none).
        blocking = any(f.predicate == "blocking" for f in task.initial_state().facts)
        scene = prompts.describe_scene(task, include_blocking=blocking)
        instruction = self.config.instruction.strip() or prompts.describe_goal(task.goal())

        try:
            reply = client.chat(
                settings,
                prompts.goal_messages(instruction, scene, n, blocking),
                self.transcript,
                self.sleep,
                self.config.deadline,
                # a goal names each object at most in a relation and a state
                schemas.AnswerSchema("goals", vocabulary.goal_items(), n, 2 * len(task.objects())),
            )
            predicted = answers.parse_goals(reply)
        except client.LlmCallError as error:
            raise ProposerError(f"goal prediction: {error}") from None
        except answers.AnswerError as error:
            raise ProposerError(f"goal prediction: {UNREADABLE}: {error}") from None
        goals: list[tuple[int, Goal]] = []
        for i, items in enumerate(predicted, start=1):
            if i > n:
                self.drop(f"goal {i}: {list(items)}", f"more than the {n} goals asked for")
                continue
            try:
                goals.append((i, vocabulary.goal(items)))
            except ValueError as error:
                self.drop(f"goal {i}: {list(items)}", str(error))
        if not goals:
            return  # every goal dropped (with its reason): nothing to plan for

        try:
            reply = client.chat(
                settings,
                prompts.plan_messages(instruction, scene, [g for _, g in goals], n, blocking),
                self.transcript,
                self.sleep,
                self.config.deadline,
                schemas.AnswerSchema(
                    "plans", vocabulary.action_items(), len(goals), self.config.depth
                ),
            )
            plans = answers.parse_plans(reply)
        except client.LlmCallError as error:
            raise ProposerError(f"task planning: {error}") from None
        except answers.AnswerError as error:
            raise ProposerError(f"task planning: {UNREADABLE}: {error}") from None
        for j, items in enumerate(plans):
            if j >= len(goals):
                self.drop(
                    f"plan {j + 1}: {list(items)}",
                    f"no goal at index {j + 1} ({len(goals)} goals were given)",
                )
                continue
            i, goal = goals[j]
            candidate = f"candidate {i}: {list(items)}"
            try:
                skeleton = vocabulary.skeleton(items)
            except ValueError as error:
                self.drop(candidate, str(error))
                continue
            reason = self.invalid(skeleton, bindings, transitions)
            if reason:
                self.drop(candidate, reason)
                continue
            yield Proposal(skeleton, self.name, f"candidate {i}", goal=goal)
