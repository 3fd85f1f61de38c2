"""Task-plan proposers: the registry, the pddl and enumerate proposers, the shared protocol checks.

Precondition validity is checked with unified-planning's plan validator on the task with its goal
removed (`preconditions_hold`), independently of the pddlgym transition model the proposers use.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator, Sequence
from dataclasses import replace
from pathlib import Path

import pytest

from p2p_tamp.proposers import (
    Proposal,
    Proposer,
    ProposerConfig,
    build_proposer,
    proposer_names,
    register_proposer,
)
from p2p_tamp.proposers import base as proposer_base
from p2p_tamp.proposers.base import ProposerError
from p2p_tamp.proposers.enumerate import count_sequences
from p2p_tamp.symbolic.bindings import Bindings
from p2p_tamp.symbolic.pddl import PddlTask, load_task
from p2p_tamp.symbolic.planning import validate
from p2p_tamp.symbolic.records import Fact, GroundAction, Skeleton, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel
from tests.conftest import KITCHEN, PROBLEMS, Transitions, task_and_bindings

RETRIEVAL_2 = PROBLEMS / "test" / "retrieval" / "retrieval-2-0.pddl"  # box_1 blocks cylinder_1
RETRIEVAL_3 = PROBLEMS / "test" / "retrieval" / "retrieval-3-1.pddl"  # cup_1, cup_2 block box_1
PACKING_1 = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"  # mug_1: table -> shelf_low
PACKING_3 = PROBLEMS / "test" / "packing" / "packing-3-0.pddl"  # three objects -> shelf_low


def preconditions_hold(task: PddlTask, skeleton: Skeleton) -> bool:
    """Every action's preconditions hold in turn from the :init (the goal is not checked)."""
    problem = task.problem.clone()
    problem.clear_goals()
    return validate(replace(task, problem=problem), skeleton)[0]


def reaches_goal(task: PddlTask, skeleton: Skeleton) -> bool:
    return validate(task, skeleton)[0]


def A(text: str) -> GroundAction:
    return GroundAction.parse(text)


def skeleton(*actions: str) -> Skeleton:
    return Skeleton(tuple(A(a) for a in actions))


@pytest.fixture
def registry(monkeypatch: pytest.MonkeyPatch) -> dict[str, type[Proposer]]:
    """A private copy of the proposer registry: what a test registers is gone afterwards."""
    copy = dict(proposer_base.PROPOSERS._entries)
    monkeypatch.setattr(proposer_base.PROPOSERS, "_entries", copy)
    return copy


# ----------------------------------------------------------------------------- registry
def test_registry_knows_pddl_and_enumerate() -> None:
    assert {"pddl", "enumerate"} <= set(proposer_names())
    assert build_proposer("enumerate", ProposerConfig()).name == "enumerate"
    assert build_proposer("pddl", ProposerConfig()).name == "pddl"


def test_unknown_proposer_lists_the_known_ones() -> None:
    with pytest.raises(ValueError, match="unknown proposer 'nope'; known: ") as error:
        build_proposer("nope", ProposerConfig())
    assert all(name in str(error.value) for name in ("pddl", "enumerate", "llm"))


def test_duplicate_registration_raises(registry: dict[str, type[Proposer]]) -> None:
    class Again(Proposer):
        def _propose(
            self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
        ) -> Iterator[Proposal]:
            yield from ()

    with pytest.raises(ValueError, match="proposer 'pddl' is already registered"):
        register_proposer("pddl")(Again)
    assert registry["pddl"] is not Again
    register_proposer("test-again")(Again)
    assert "test-again" in proposer_names() and Again.name == "test-again"
    with pytest.raises(ValueError, match="already registered"):
        register_proposer("test-again")(Again)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [({"depth": 0}, "depth: must be at least 1"), ({"timeout": 0.0}, "timeout: must be positive")],
)
def test_proposer_config_validation(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ValueError, match=message):
        ProposerConfig(**kwargs)  # type: ignore[arg-type]


# ----------------------------------------------------------------------------- pddl proposer
def _pddl_proposals(
    problem: Path, n: int, transitions: TransitionModel
) -> tuple[PddlTask, list[Proposal]]:
    task, bindings = task_and_bindings(problem)
    proposer = build_proposer("pddl", ProposerConfig(timeout=60))
    return task, list(itertools.islice(proposer.propose(task, bindings, transitions), n))


def _check_pddl_proposals(task: PddlTask, proposals: list[Proposal]) -> list[Skeleton]:
    """The checks every pddl run passes; returns the precondition-valid skeletons."""
    skeletons = [p.skeleton for p in proposals]
    assert len(set(skeletons)) == len(skeletons), "a skeleton was proposed twice"
    assert reaches_goal(task, skeletons[0]), f"the planner's plan {skeletons[0]} misses the goal"
    assert proposals[0].note == "planner" and all(p.proposer == "pddl" for p in proposals)
    valid = [s for s in skeletons if preconditions_hold(task, s)]
    assert len(valid) >= 3, f"fewer than 3 precondition-valid skeletons: {valid}"
    return valid


@pytest.mark.slow
def test_pddl_proposer_packing_three_objects(transitions_for: Transitions) -> None:
    # the plan and its reorderings: three independent pick-and-places, all orders valid
    task, proposals = _pddl_proposals(PACKING_3, 4, transitions_for(PACKING_3))
    assert _check_pddl_proposals(task, proposals) == [p.skeleton for p in proposals]
    assert all(p.reaches_goal and reaches_goal(task, p.skeleton) for p in proposals)


def test_a_validated_planner_plan_is_not_replayed() -> None:
    """The planner's plan comes validated: it reaches the goal without a replay; asking for the
    next one replays the plan's reorderings, with the lifted simulator, never building the
    grounded pddlgym model."""
    task, bindings = task_and_bindings(RETRIEVAL_2)
    with TransitionModel(task) as transitions:
        replayed: list[int] = []
        replay = transitions.replay

        def counted(actions: Sequence[GroundAction]) -> tuple[str, SymbolicState | None]:
            replayed.append(len(actions))
            return replay(actions)

        transitions.replay = counted  # type: ignore[method-assign]
        proposals = build_proposer("pddl", ProposerConfig(timeout=60)).propose(
            task, bindings, transitions
        )
        first = next(proposals)
        assert first.validated and first.reaches_goal and reaches_goal(task, first.skeleton)
        assert replayed == []
        second = next(proposals)
        assert replayed  # retrieval-2-0's reorderings were replayed (and dropped)
        assert second.reaches_goal == reaches_goal(task, second.skeleton)
        assert not transitions.built


def test_the_pddl_proposer_reads_its_planner_calls_from_the_plan_cache(
    tmp_path: Path, planner_calls: list[str], transitions_for: Transitions
) -> None:
    """With a plan cache, a second run proposes the same skeletons without a planner call."""
    task, bindings = task_and_bindings(RETRIEVAL_2)
    calls = planner_calls
    config = ProposerConfig(timeout=60, plan_cache=tmp_path / "cache")
    runs, planned = [], []
    for _ in range(2):
        proposer = build_proposer("pddl", config)
        proposals = proposer.propose(task, bindings, transitions_for(RETRIEVAL_2))
        runs.append([(p.skeleton, p.note, p.validated) for p in itertools.islice(proposals, 6)])
        planned.append(len(calls))
    assert runs[0] == runs[1]
    assert planned[0] >= 3 and planned[1] == planned[0]  # the second run planned nothing
    assert len(list((tmp_path / "cache").glob("*.json"))) == planned[0]


@pytest.fixture(scope="module")
def retrieval_proposals(transitions_for: Transitions) -> tuple[PddlTask, list[Proposal]]:
    """The pddl proposals for retrieval-2-0, at most six: there are four (the plan, then three
    with one more of box_1's places banned; seven planner calls, three of them unsolvable)."""
    return _pddl_proposals(RETRIEVAL_2, 6, transitions_for(RETRIEVAL_2))


@pytest.mark.slow
def test_pddl_proposer_retrieval_two_objects(
    retrieval_proposals: tuple[PddlTask, list[Proposal]],
) -> None:
    # box_1 must move first; the planner's plan, then plans with one of its places forbidden
    task, proposals = retrieval_proposals
    valid = _check_pddl_proposals(task, proposals)
    assert all(reaches_goal(task, s) for s in valid)
    assert len({s.actions[1] for s in valid}) == len(valid)  # box_1 put somewhere else each time


@pytest.mark.slow
def test_pddl_proposer_yields_only_precondition_valid_skeletons(
    retrieval_proposals: tuple[PddlTask, list[Proposal]],
) -> None:
    task, proposals = retrieval_proposals
    invalid = [str(p.skeleton) for p in proposals if not preconditions_hold(task, p.skeleton)]
    assert not invalid, f"precondition-invalid skeletons proposed: {invalid}"
    assert [p.reaches_goal for p in proposals] == [
        reaches_goal(task, p.skeleton) for p in proposals
    ]


# ----------------------------------------------------------------------------- enumerate
def test_count_sequences_packing_one_object_by_hand(transitions_for: Transitions) -> None:
    """mug_1 on the table; surfaces shelf_low, shelf_high, table; bin_1.

    Depth 2: pick(mug_1, table) then place on one of the 3 surfaces or toss into the bin: 4
    sequences; placing it back on the table returns to the start state, so pruning leaves 3;
    one of them (place on shelf_low) reaches the goal. Odd depths end holding the mug: none.
    """
    task, _ = task_and_bindings(PACKING_1)
    counts = count_sequences(task, transitions_for(PACKING_1), 3)
    assert [(c.depth, c.unpruned, c.pruned, c.reaching_goal) for c in counts] == [
        (1, 0, 0, 0),
        (2, 4, 3, 1),
        (3, 0, 0, 0),
    ]


def test_count_sequences_pruning_never_adds(transitions_for: Transitions) -> None:
    task, _ = task_and_bindings(RETRIEVAL_2)
    counts = count_sequences(task, transitions_for(RETRIEVAL_2), 4)
    assert [c.depth for c in counts] == [1, 2, 3, 4]
    assert all(c.reaching_goal <= c.pruned <= c.unpruned for c in counts)
    assert any(c.pruned < c.unpruned for c in counts), "pruning removed nothing"
    # only box_1 can be picked first, so no two-step plan frees cylinder_1
    assert counts[1].reaching_goal == 0 and counts[3].reaching_goal > 0


@pytest.mark.slow
def test_enumerate_proposer_order_and_validity(transitions_for: Transitions) -> None:
    task, bindings = task_and_bindings(RETRIEVAL_2)
    transitions, depth = transitions_for(RETRIEVAL_2), 4
    counts = {c.depth: c for c in count_sequences(task, transitions, depth)}
    proposer = build_proposer("enumerate", ProposerConfig(depth=depth))
    proposals = list(proposer.propose(task, bindings, transitions))
    skeletons = [p.skeleton for p in proposals]
    assert len(set(skeletons)) == len(skeletons)
    lengths = [len(s) for s in skeletons]
    assert max(lengths) <= depth
    reaching = [reaches_goal(task, s) for s in skeletons]
    # every goal-reaching sequence first, across depths, then the others; each shortest first
    assert reaching == sorted(reaching, reverse=True)
    first = reaching.count(True)
    assert first and lengths[:first] == sorted(lengths[:first])
    assert lengths[first:] == sorted(lengths[first:])
    for d in set(lengths):
        at_depth = [r for r, n in zip(reaching, lengths, strict=True) if n == d]
        # the proposer yields exactly the pruned sequences count_sequences counts
        assert len(at_depth) == counts[d].pruned and sum(at_depth) == counts[d].reaching_goal
    invalid = [str(s) for s in skeletons if not preconditions_hold(task, s)]
    assert not invalid, f"precondition-invalid skeletons: {invalid}"
    # the note and the protocol's reaches_goal say which ones reach the goal
    assert [p.note.endswith("reaches the goal") for p in proposals] == reaching
    assert [p.reaches_goal for p in proposals] == reaching
    assert all(bindings.to_primitives(s) for s in skeletons)


# ----------------------------------------------------------------------------- protocol
class FixedProposer(Proposer):
    """Yields the skeletons in `CANDIDATES` as they are."""

    CANDIDATES: tuple[Skeleton, ...] = ()

    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        for candidate in self.CANDIDATES:
            yield Proposal(candidate, self.name, "fixed")


MOVE_CUP_1 = skeleton("pick(cup_1, shelf_low)", "place(cup_1, table)")


def _run_fixed(
    candidates: tuple[Skeleton, ...], transitions: TransitionModel, depth: int = 12
) -> list[Proposal]:
    """What the protocol lets through of `candidates` on retrieval-3-1."""

    class Fixed(FixedProposer):
        CANDIDATES = candidates

    register_proposer("test-fixed")(Fixed)
    task, bindings = task_and_bindings(RETRIEVAL_3)
    proposer = build_proposer("test-fixed", ProposerConfig(depth=depth))
    assert isinstance(proposer, Fixed)
    return list(proposer.propose(task, bindings, transitions))


def test_protocol_drops_unbindable_repeated_and_too_long_skeletons(
    registry: dict[str, type[Proposer]], transitions_for: Transitions
) -> None:
    too_long = skeleton(
        "pick(cup_1, shelf_low)",
        "place(cup_1, table)",
        "pick(cup_2, shelf_low)",
        "place(cup_2, table)",
    )
    kept = _run_fixed(
        (
            skeleton("pick(cup_1, shelf_low)"),  # a pick without its place
            skeleton("place(cup_1, table)"),  # a place without its pick
            skeleton("fly(cup_1)"),  # an action with no binding
            skeleton("pick(ghost_1, shelf_low)", "place(ghost_1, table)"),  # unknown object
            too_long,  # 4 actions > depth 2 (precondition-valid)
            MOVE_CUP_1,
            MOVE_CUP_1,  # twice
        ),
        transitions_for(RETRIEVAL_3),
        depth=2,
    )
    assert [p.skeleton for p in kept] == [MOVE_CUP_1]
    assert kept[0].proposer == "test-fixed" and kept[0].note == "fixed"
    task, _ = task_and_bindings(RETRIEVAL_3)
    assert preconditions_hold(task, too_long)  # dropped for its length only


def test_protocol_marks_the_skeletons_that_reach_the_goal(
    registry: dict[str, type[Proposer]], transitions_for: Transitions
) -> None:
    solve = skeleton(
        "pick(cup_1, shelf_low)",
        "place(cup_1, table)",
        "pick(cup_2, shelf_low)",
        "toss(cup_2, bin_1)",
        "pick(box_1, shelf_low)",
        "place(box_1, table)",
    )
    kept = _run_fixed((MOVE_CUP_1, solve), transitions_for(RETRIEVAL_3))
    assert [(p.skeleton, p.reaches_goal) for p in kept] == [(MOVE_CUP_1, False), (solve, True)]
    task, _ = task_and_bindings(RETRIEVAL_3)
    assert reaches_goal(task, solve) and not reaches_goal(task, MOVE_CUP_1)


def test_protocol_drops_precondition_invalid_skeletons(
    registry: dict[str, type[Proposer]], transitions_for: Transitions
) -> None:
    blocked = skeleton("pick(box_1, shelf_low)", "place(box_1, table)")  # both cups block box_1
    not_there = skeleton("pick(cup_1, table)", "place(cup_1, shelf_high)")  # cup_1 is on shelf_low
    task, _ = task_and_bindings(RETRIEVAL_3)
    assert not preconditions_hold(task, blocked) and not preconditions_hold(task, not_there)
    kept = _run_fixed((blocked, not_there, MOVE_CUP_1), transitions_for(RETRIEVAL_3))
    assert [p.skeleton for p in kept] == [MOVE_CUP_1]


@pytest.mark.parametrize(
    "action",
    ["pick(box_1, shelf_low)", "pick(cup_1, table)", "place(cup_1, table)"],
    ids=["blocked", "not-on-it", "not-held"],
)
def test_successor_rejects_inapplicable_kitchen_actions(
    action: str, transitions_for: Transitions
) -> None:
    transitions = transitions_for(RETRIEVAL_3)
    state = transitions.initial_state()
    assert A(action) not in transitions.applicable(state)
    with pytest.raises(ValueError, match="not applicable"):
        transitions.successor(state, A(action))


# ----------------------------------------------------------------------------- kitchen place
def test_kitchen_place_only_onto_surfaces_and_containers(tmp_path: Path) -> None:
    """Holding cup_1: place onto the shelf, the table or the bowl (a container); never onto
    box_1 (a movable object), itself or the bin (only toss goes into the bin)."""
    problem = tmp_path / "holding.pddl"
    problem.write_text(
        "(define (problem holding) (:domain kitchen)\n"
        " (:objects cup_1 box_1 bowl_1 - movable shelf_low table - fixed bin_1 - bin)\n"
        " (:init (hand-empty) (container bowl_1) (container bin_1)\n"
        "        (on cup_1 shelf_low) (on box_1 table) (on bowl_1 table))\n"
        " (:goal (and (on cup_1 table))))\n"
    )
    task = load_task(KITCHEN, problem)
    with TransitionModel(task) as transitions:
        state = transitions.successor(transitions.initial_state(), A("pick(cup_1, shelf_low)"))
        assert state.holds(Fact("holding", ("cup_1",)))
        applicable = set(transitions.applicable(state))
    assert applicable == {
        A("place(cup_1, shelf_low)"),
        A("place(cup_1, table)"),
        A("place(cup_1, bowl_1)"),
        A("toss(cup_1, bin_1)"),
    }


class CrashingProposer(Proposer):
    """Fails as pddlgym's inference does on some user domains."""

    def _propose(
        self, task: PddlTask, bindings: Bindings, transitions: TransitionModel
    ) -> Iterator[Proposal]:
        yield Proposal(MOVE_CUP_1, self.name, "first")
        raise AssertionError("Duplicate variables in predicates not supported")


def test_what_a_proposer_cannot_handle_is_a_proposer_error(
    registry: dict[str, type[Proposer]], transitions_for: Transitions
) -> None:
    register_proposer("test-crashing")(CrashingProposer)
    task, bindings = task_and_bindings(RETRIEVAL_3)
    proposals = build_proposer("test-crashing", ProposerConfig()).propose(
        task, bindings, transitions_for(RETRIEVAL_3)
    )
    assert next(proposals).skeleton == MOVE_CUP_1  # what came before the failure is kept
    with pytest.raises(ProposerError, match=r"cannot handle this task: AssertionError: Dupl"):
        next(proposals)
