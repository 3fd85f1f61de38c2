"""Property test: pddlgym (our TransitionModel) and unified-planning's simulator agree on which
actions are applicable, and on successor states, along random walks through reachable states."""

from pathlib import Path

import numpy as np
import pytest
from unified_planning.shortcuts import SequentialSimulator

from p2p_tamp.symbolic.pddl import PddlTask, load_task
from p2p_tamp.symbolic.records import Fact, GroundAction, SymbolicState
from p2p_tamp.symbolic.successors import TransitionModel
from tests.conftest import KITCHEN, PROBLEMS

# A target behind three objects, two of which also block another; an item in a bowl that blocks
# an object behind it; a closed drawer; packing; a train drawer problem.
KITCHEN_PROBLEMS = [
    PROBLEMS / "test" / name
    for name in (
        "retrieval/retrieval-4-0.pddl",
        "multi-retrieval/multi-retrieval-3-1.pddl",
        "drawer/drawer-1-1.pddl",
        "packing/packing-3-0.pddl",
    )
] + [PROBLEMS / "train" / "drawer" / "drawer-2-0.pddl"]


def _up_applicable(sim: SequentialSimulator, state: object) -> set[GroundAction]:
    actions = set()
    for action, params in sim.get_applicable_actions(state):
        args = tuple(str(p) for p in params)
        if len(set(args)) == len(args):  # pddlgym never grounds repeated arguments
            actions.add(GroundAction(action.name, args))
    return actions


def _up_holds(task: PddlTask, sim_state: object, fact: Fact) -> bool:
    problem = task.problem
    fluent = problem.fluent(fact.predicate)
    expr = fluent(*(problem.object(a) for a in fact.args))
    return bool(sim_state.get_value(expr).bool_constant_value())  # type: ignore[attr-defined]


def _random_walk_agrees(task: PddlTask, seed: int, steps: int) -> int:
    rng = np.random.default_rng(seed)
    checked = 0
    with TransitionModel(task) as model, SequentialSimulator(task.problem) as sim:
        state: SymbolicState = model.initial_state()
        sim_state = sim.get_initial_state()
        for _ in range(steps):
            ours = set(model.applicable(state))
            theirs = _up_applicable(sim, sim_state)
            assert ours == theirs, f"in {sorted(state.facts)}"
            checked += 1
            if not ours:
                break
            action = sorted(ours)[rng.integers(len(ours))]
            previous = state
            state = model.successor(state, action)
            sim_state = sim.apply(sim_state, task.action_instance(action))
            # every fact pddlgym holds is true in UP; every fact it dropped is false in UP
            for fact in state.facts:
                assert _up_holds(task, sim_state, fact), (action, fact)
            for fact in previous.facts - state.facts:
                assert not _up_holds(task, sim_state, fact), (action, fact)
    return checked


@pytest.mark.parametrize("path", KITCHEN_PROBLEMS, ids=lambda p: p.stem)
def test_kitchen_libraries_agree_on_random_walks(path: Path) -> None:
    task = load_task(KITCHEN, path)
    checked = sum(_random_walk_agrees(task, seed, steps=12) for seed in range(4))
    assert checked >= 8


def test_ipc_libraries_agree_on_random_walks(ipc_task_files: tuple[Path, Path]) -> None:
    if "logistics" in ipc_task_files[0].name:
        # unified-planning 1.3.0's grounder (inside SequentialSimulator) crashes on this untyped
        # domain's static predicates (list.remove in grounder.py); pddlgym alone handles it, see
        # test_transition_model_runs_on_logistics.
        pytest.skip("unified-planning 1.3.0 simulator cannot ground logistics-strips")
    task = load_task(*ipc_task_files)
    assert sum(_random_walk_agrees(task, seed, steps=10) for seed in range(3)) >= 6


def test_successor_follows_the_kitchen_semantics() -> None:
    task = load_task(KITCHEN, PROBLEMS / "test" / "retrieval" / "retrieval-3-1.pddl")
    with TransitionModel(task) as model:
        state = model.initial_state()
        # box_1 is blocked by both cups, which block nothing else: only the cups can be picked
        blocking = {f.args for f in state.facts if f.predicate == "blocking"}
        assert blocking == {("cup_1", "box_1"), ("cup_2", "box_1")}
        assert {a.args[0] for a in model.applicable(state)} == {"cup_1", "cup_2"}
        state = model.successor(state, GroundAction("pick", ("cup_1", "shelf_low")))
        assert Fact("holding", ("cup_1",)) in state.facts
        assert Fact("blocking", ("cup_1", "box_1")) not in state.facts
        assert Fact("blocking", ("cup_2", "box_1")) in state.facts
        # holding cup_1: the only moves are putting it down somewhere (place, or toss into bin_1)
        held = model.applicable(state)
        assert {a.args[0] for a in held} == {"cup_1"}
        assert {a.name for a in held} == {"place", "toss"}
        with pytest.raises(ValueError):
            model.successor(state, GroundAction("pick", ("cup_2", "shelf_low")))


def test_transition_model_runs_on_logistics() -> None:
    from tests.conftest import IPC_DOMAINS, pddlgym_pddl_dir

    domain, problem = IPC_DOMAINS["logistics"]
    task = load_task(pddlgym_pddl_dir() / domain, problem)
    with TransitionModel(task) as model:
        assert not model.grounded
        state = model.initial_state()
        actions = model.applicable(state)
        # at start: 2 trucks can drive within their city (1 move each) and the airplane can fly
        assert GroundAction("drive-truck", ("t0", "l00", "l01", "c0")) in {
            GroundAction(a.name.lower(), a.args) for a in actions
        }
        load = next(a for a in actions if a.name.lower() == "fly-airplane")
        after = model.successor(state, load)
        assert Fact("at", ("a0", load.args[2])) in after.facts


def _grounded_replay(
    model: TransitionModel, actions: tuple[GroundAction, ...]
) -> tuple[str, object]:
    state = model.initial_state()
    for t, action in enumerate(actions):
        try:
            state = model.successor(state, action)
        except ValueError as error:
            return f"step {t + 1}: {error}", None
    return "", state


@pytest.mark.parametrize("path", KITCHEN_PROBLEMS, ids=lambda p: p.stem)
def test_replay_gives_the_grounded_models_states(path: Path) -> None:
    """`replay` (unified-planning's simulator, lifted) against pddlgym's successors, on random
    walks and on those walks' actions shuffled (mostly inapplicable somewhere)."""
    task = load_task(KITCHEN, path)
    rng = np.random.default_rng(0)
    with TransitionModel(task) as model:
        sequences = []
        for _ in range(3):
            state, walk = model.initial_state(), []
            for _ in range(8):
                options = model.applicable(state)
                if not options:
                    break
                walk.append(options[rng.integers(len(options))])
                state = model.successor(state, walk[-1])
            sequences += [tuple(walk), tuple(rng.permutation(np.array(walk, dtype=object)))]
        failed = 0
        for actions in sequences:
            expected = _grounded_replay(model, actions)
            assert model.replay(actions) == expected, actions
            failed += expected[1] is None
    assert failed >= 1  # the shuffles reach the inapplicable branch


def test_replay_names_the_first_inapplicable_step() -> None:
    task = load_task(KITCHEN, PROBLEMS / "test" / "retrieval" / "retrieval-3-1.pddl")
    with TransitionModel(task) as model:
        reason, state = model.replay(
            (
                GroundAction("pick", ("cup_1", "shelf_low")),
                GroundAction("pick", ("cup_2", "shelf_low")),
            )
        )
        assert (reason, state) == ("step 2: pick(cup_2, shelf_low) is not applicable", None)
        reason, state = model.replay((GroundAction("pick", ("cup_1", "shelf_low")),))
        assert reason == "" and state is not None and Fact("holding", ("cup_1",)) in state.facts
        assert not model.built  # the grounded pddlgym model was not needed
