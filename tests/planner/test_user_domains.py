"""A domain written elsewhere, with a bookkeeping predicate of its own: planned from the
simulator's observation and executed, its goal checked with the facts no camera shows as the
plan's effects left them; a goal its preconditions make unreachable ends with a status."""

from __future__ import annotations

from pathlib import Path

import pytest

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.language.endpoint import LlmSettings
from p2p_tamp.optimise.cem import CemConfig
from p2p_tamp.planner import Planner, PlannerConfig, PlanStatus, load_planning_problem
from p2p_tamp.planner.episode import run_episode
from p2p_tamp.proposers.base import ProposerConfig
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.symbolic.records import Fact
from tests.conftest import PROBLEMS
from tests.language.loopback import Loopback, Reply

pytestmark = [pytest.mark.usefixtures("one_torch_thread"), pytest.mark.sim]

SCENE = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"  # mug_1 on the table
DOMAIN = """(define (domain shelving)
  (:requirements :typing :equality :disjunctive-preconditions :negative-preconditions)
  (:types movable fixed - object)
  (:constants table - fixed)
  (:predicates (on ?a - movable ?b - object) (allowed ?a - movable ?b - object)
               (stored ?a - movable))
  (:action move
    :parameters (?a - movable ?from - object ?to - object)
    :precondition (and (on ?a ?from) (not (= ?from ?to)) (or (allowed ?a ?to) (= ?to table)))
    :effect (and (not (on ?a ?from)) (on ?a ?to) (stored ?a))))
"""
BINDINGS = """[actions.move]
primitive = "pick_and_place"
object = "a"
target = "to"
parameters.x = { low = -0.25, high = 0.25, unit = "m", frame = "target" }
parameters.y = { low = -0.25, high = 0.25, unit = "m", frame = "target" }
"""


def problem_file(folder: Path, init: str) -> Path:
    (folder / "shelving.pddl").write_text(DOMAIN)
    (folder / "shelving.bindings.toml").write_text(BINDINGS)
    path = folder / "task.pddl"
    path.write_text(
        "(define (problem shelve) (:domain shelving)\n"
        "  (:objects mug_1 - movable shelf_low shelf_high - fixed)\n"
        f"  (:init (on mug_1 table) {init})\n"
        "  (:goal (and (on mug_1 shelf_low) (stored mug_1))))\n"
    )
    return path


@pytest.mark.slow
def test_a_bookkeeping_goal_follows_the_plan_and_the_execution_meets_it(tmp_path: Path) -> None:
    path = problem_file(tmp_path, "(allowed mug_1 shelf_low)")
    problem = load_planning_problem(path, tmp_path / "shelving.pddl")
    planner = Planner(PlannerConfig(cem=CemConfig(samples=64, iterations=2, elites=8)))
    with SimRobot(load_problem_scene(SCENE)) as robot:
        episode = run_episode(planner, problem, robot, execute_plan=True)
    plan = episode.plan
    assert plan.status is PlanStatus.SOLVED, plan.message
    assert [(s.primitive, s.object, s.target) for s in plan.plan] == [
        ("pick_and_place", "mug_1", "shelf_low")
    ]
    assert Fact("stored", ("mug_1",)) in plan.tracked[-1]  # tracked symbolically
    assert Fact("stored", ("mug_1",)) not in problem.static_facts()
    assert episode.execution is not None and episode.execution.success, episode.execution
    assert Fact("stored", ("mug_1",)) in episode.execution.final_facts


def test_a_goal_the_preconditions_make_unreachable_ends_with_a_status(tmp_path: Path) -> None:
    path = problem_file(tmp_path, "")
    problem = load_planning_problem(path, tmp_path / "shelving.pddl")
    planner = Planner(PlannerConfig(cem=CemConfig(samples=32, iterations=1, elites=4)))
    with SimRobot(load_problem_scene(SCENE)) as robot:
        result = planner.plan(problem, robot.observe())
    assert result.status in (PlanStatus.NO_SKELETON, PlanStatus.INFEASIBLE)
    assert result.message and result.plan == ()


#: User-style domains: one action bound to pick_and_place, each with another PDDL construct in
#: its precondition or effect; `allowed`-like static facts make the second goal unreachable.
#: name → (requirements, predicates, precondition, effect, init of the solvable problem, of the
#: unsolvable one, goal)
CONSTRUCTS = {
    "equality-disjunction": (
        ":equality :disjunctive-preconditions",
        "(allowed ?a - movable ?b - object)",
        "(and (on ?a ?from) (not (= ?from ?to)) (or (allowed ?a ?to) (= ?to table)))",
        "(and (not (on ?a ?from)) (on ?a ?to))",
        "(allowed mug_1 shelf_low)",
        "",
        "(on mug_1 shelf_low)",
    ),
    "implication": (
        ":disjunctive-preconditions",
        "(fragile ?a - movable) (soft ?b - object)",
        "(and (on ?a ?from) (imply (fragile ?a) (soft ?to)))",
        "(and (not (on ?a ?from)) (on ?a ?to))",
        "(fragile mug_1) (soft shelf_low)",
        "(fragile mug_1)",  # without it the implication holds whatever the target
        "(on mug_1 shelf_low)",
    ),
    "universal": (
        ":universal-preconditions",
        "(open-for ?a - movable ?b - object)",
        "(and (on ?a ?from) (forall (?c - movable) (open-for ?c ?to)))",
        "(and (not (on ?a ?from)) (on ?a ?to))",
        "(open-for mug_1 shelf_low)",
        "",
        "(on mug_1 shelf_low)",
    ),
    "existential": (
        ":existential-preconditions",
        "(reaches ?k - key ?b - object)",
        "(and (on ?a ?from) (exists (?k - key) (reaches ?k ?to)))",
        "(and (not (on ?a ?from)) (on ?a ?to))",
        "(reaches key_1 shelf_low)",
        "",
        "(on mug_1 shelf_low)",
    ),
    "conditional": (
        ":conditional-effects",
        "(fragile ?a - movable) (cushioned ?a - movable)",
        "(on ?a ?from)",
        "(and (not (on ?a ?from)) (on ?a ?to) (when (fragile ?a) (cushioned ?a)))",
        "(fragile mug_1)",
        "",
        "(and (on mug_1 shelf_low) (cushioned mug_1))",
    ),
}


def construct_problem(folder: Path, name: str, solvable: bool) -> Path:
    requirements, predicates, precondition, effect, init, blocked, goal = CONSTRUCTS[name]
    (folder / "user.pddl").write_text(
        f"(define (domain user) (:requirements :typing :negative-preconditions {requirements})\n"
        "  (:types movable fixed key - object) (:constants table - fixed)\n"
        f"  (:predicates (on ?a - movable ?b - object) {predicates})\n"
        "  (:action move :parameters (?a - movable ?from - object ?to - object)\n"
        f"    :precondition {precondition}\n    :effect {effect}))\n"
    )
    (folder / "user.bindings.toml").write_text(BINDINGS)
    path = folder / f"{name}-{'solvable' if solvable else 'unsolvable'}.pddl"
    path.write_text(
        f"(define (problem {path.stem}) (:domain user)\n"
        "  (:objects mug_1 - movable shelf_low shelf_high - fixed key_1 - key)\n"
        f"  (:init (on mug_1 table) {init if solvable else blocked})\n"
        f"  (:goal (and {goal})))\n"
    )
    return path


@pytest.mark.slow
@pytest.mark.parametrize("first", ["pddl", "enumerate", "llm"])
def test_user_domains_plan_or_end_with_a_status_whichever_proposer_is_first(
    first: str, tmp_path: Path
) -> None:
    from p2p_tamp.proposers import fallback_chain

    # the llm first: a real endpoint on loopback whose model answers nothing usable, so the chain
    # goes on to pddl and enumerate
    server = Loopback(default=Reply("I am not sure what you mean."))
    llm = LlmSettings(server.url, "scripted", retries=0)
    config = PlannerConfig(
        proposers=fallback_chain(first),
        cem=CemConfig(samples=32, iterations=1, elites=4),
        proposer=ProposerConfig(llm=llm),
    )
    planner = Planner(config)
    with SimRobot(load_problem_scene(SCENE)) as robot:
        observation = robot.observe()
    outcomes, messages = {}, {}
    with server:
        for name in CONSTRUCTS:
            for solvable in (True, False):
                path = construct_problem(tmp_path, name, solvable)
                problem = load_planning_problem(path, tmp_path / "user.pddl")
                result = planner.plan(problem, observation)
                outcomes[path.stem], messages[path.stem] = result.status, result.message
                assert result.message or result.status is PlanStatus.SOLVED, path.stem
    assert bool(server.requests) == (first == "llm")
    solved = {k for k, v in outcomes.items() if v is PlanStatus.SOLVED}
    expected = {f"{name}-solvable" for name in CONSTRUCTS}
    if first == "enumerate":
        # pddlgym cannot take this conditional effect: enumerate says so, in one line, and
        # there is no proposer after it in its chain
        expected.discard("conditional-solvable")
        assert messages["conditional-solvable"] == (
            "enumerate proposer failed: cannot handle this task: AssertionError: Duplicate "
            "variables in predicates not supported."
        )
    assert solved == expected, outcomes
