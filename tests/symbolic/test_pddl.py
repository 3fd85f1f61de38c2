from pathlib import Path

import pytest

from p2p_tamp.data.problems import FAMILY_SIZES, regenerate_pddl, scene_path_for
from p2p_tamp.symbolic.pddl import PddlError, load_task, parse_domain
from p2p_tamp.symbolic.planning import PLANNERS, solve, validate
from p2p_tamp.symbolic.records import Fact, GroundAction, PlanStatus
from tests.conftest import KITCHEN, PROBLEMS, pddlgym_pddl_dir

SHIPPED_PROBLEMS = sorted(PROBLEMS.glob("*/*/*.pddl"))
# Parsing costs ~0.1 s a problem: the quick loop parses every train problem and the first test
# problem of each family and size; the slow planning test loads every test problem.
PARSE_SAMPLE = sorted(PROBLEMS.glob("train/*/*.pddl")) + sorted(PROBLEMS.glob("test/*/*-0.pddl"))
FAMILIES = tuple(FAMILY_SIZES)
# Two test problems per family, spread over the sizes, for the regeneration check.
REGENERATION_SAMPLE = [
    PROBLEMS / "test" / family / f"{family}-{sizes[i]}-{k}.pddl"
    for family, sizes in FAMILY_SIZES.items()
    for i, k in ((0, 3), (-1, 17))
]


def test_problems_are_shipped_in_separate_splits() -> None:
    for split in ("train", "test"):
        for family in FAMILIES:
            assert list((PROBLEMS / split / family).glob(f"{family}-*.pddl")), (split, family)
    assert not list(PROBLEMS.glob("*/*.pddl")), "problems live in per-family folders"


@pytest.mark.parametrize("path", PARSE_SAMPLE, ids=lambda p: f"{p.parts[-3]}/{p.stem}")
def test_every_shipped_problem_parses(path: Path) -> None:
    task = load_task(KITCHEN, path)
    state = task.initial_state()
    assert Fact("hand-empty") in state.facts
    assert task.goal().facts, "every benchmark problem has a goal"
    objects = task.objects()
    for fact in state.facts | task.goal().facts:
        assert all(arg in objects for arg in fact.args)


def test_every_shipped_problem_has_its_scene_beside_it() -> None:
    assert len(SHIPPED_PROBLEMS) > 400
    missing = [p for p in SHIPPED_PROBLEMS if not scene_path_for(p).is_file()]
    assert not missing


@pytest.mark.sim
@pytest.mark.parametrize("path", REGENERATION_SAMPLE, ids=lambda p: p.stem)
def test_committed_problems_match_their_scenes(path: Path) -> None:
    # The PDDL on disk is exactly what the scene's true geometry gives.
    assert regenerate_pddl(path) == path.read_text()


def test_ipc_domains_of_others_parse(ipc_task_files: tuple[Path, Path]) -> None:
    domain, problem = ipc_task_files
    task = load_task(domain, problem)
    assert task.initial_state().facts
    assert task.goal().facts


def _problem(tmp_path: Path, body: str) -> Path:
    path = tmp_path / "bad.pddl"
    path.write_text(body)
    return path


BAD_PROBLEMS = {
    "syntax": (
        "(define (problem x) (:domain kitchen) (:objects a - movable\n(:init (hand-empty))\n(:goal (holding a)))",
        1,
        "syntax error",
    ),
    "unknown predicate": (
        "(define (problem x) (:domain kitchen) (:objects a - movable)\n(:init (hand-empty)\n (flying a))\n(:goal (holding a)))",
        3,
        "flying",
    ),
    "wrong arity": (
        "(define (problem x) (:domain kitchen) (:objects a - movable)\n(:init (hand-empty)\n (holding a a))\n(:goal (holding a)))",
        3,
        "arity",
    ),
    "undefined object": (
        "(define (problem x) (:domain kitchen) (:objects a - movable)\n(:init (hand-empty)\n (holding b))\n(:goal (holding a)))",
        3,
        "undefined object",
    ),
    "unknown type": (
        "(define (problem x) (:domain kitchen)\n(:objects a - robot)\n(:init (hand-empty))\n(:goal (hand-empty)))",
        2,
        "robot",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD_PROBLEMS))
def test_bad_problem_names_file_and_line(tmp_path: Path, case: str) -> None:
    body, line, word = BAD_PROBLEMS[case]
    path = _problem(tmp_path, body)
    with pytest.raises(PddlError) as info:
        load_task(KITCHEN, path)
    assert info.value.path == path
    assert info.value.line == line
    assert word in str(info.value)
    assert str(info.value).startswith(f"{path}:{line}: ")
    assert "\n" not in str(info.value)


def test_bad_domain_is_blamed_on_the_domain_file(tmp_path: Path) -> None:
    domain = tmp_path / "broken.pddl"
    domain.write_text(KITCHEN.read_text().replace("(holding ?a)", "(holding ?a ?a)", 1))
    with pytest.raises(PddlError) as info:
        load_task(domain, SHIPPED_PROBLEMS[0])
    assert info.value.path == domain
    assert (
        info.value.line is not None
        and "holding" in domain.read_text().splitlines()[info.value.line - 1]
    )


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(PddlError, match="file not found"):
        parse_domain(tmp_path / "nope.pddl")
    with pytest.raises(PddlError, match="file not found"):
        load_task(KITCHEN, tmp_path / "nope.pddl")


def test_file_that_is_not_text(tmp_path: Path) -> None:
    path = tmp_path / "binary.pddl"
    path.write_bytes(b"(define (problem x)\n (:domain kitchen)\xff)")
    with pytest.raises(PddlError) as info:
        load_task(KITCHEN, path)
    assert str(info.value) == f"{path}:2: not UTF-8 text: byte 0xff"


def test_action_instance_checks_names_and_arity() -> None:
    task = load_task(KITCHEN, PROBLEMS / "test" / "retrieval" / "retrieval-2-0.pddl")
    assert task.action_instance(GroundAction("pick", ("box_1", "shelf_low"))).action.name == "pick"
    with pytest.raises(ValueError, match="unknown action"):
        task.action_instance(GroundAction("fly", ("box_1",)))
    with pytest.raises(ValueError, match="takes 2 arguments"):
        task.action_instance(GroundAction("pick", ("box_1",)))
    with pytest.raises(ValueError, match="unknown object"):
        task.action_instance(GroundAction("pick", ("mug_9", "shelf_low")))


@pytest.mark.parametrize(
    ("text", "fact"),
    [
        ("On(cup_1, shelf)", Fact("on", ("cup_1", "shelf"))),
        ("(on cup_1 shelf)", Fact("on", ("cup_1", "shelf"))),
        ("Closed(drawer)", Fact("closed", ("drawer",))),
        ("hand-empty", Fact("hand-empty")),
    ],
)
def test_fact_parse(text: str, fact: Fact) -> None:
    assert Fact.parse(text) == fact
    assert Fact.parse(fact.pddl()) == fact


# pddlgym's own blocks and hanoi: a predicate per action, named as the action (blocks also has an
# object `robot` of type `robot`). Fast Downward solves them as they are; so must we.
SHARED_NAME_DOMAINS = {"blocks": "blocks/problem1.pddl", "hanoi": "hanoi/problem0.pddl"}


@pytest.mark.parametrize("name", sorted(SHARED_NAME_DOMAINS))
@pytest.mark.parametrize("planner", PLANNERS)
def test_names_shared_across_kinds_are_accepted(name: str, planner: str) -> None:
    base = pddlgym_pddl_dir()
    task = load_task(base / f"{name}.pddl", base / SHARED_NAME_DOMAINS[name])
    actions = {a.name for a in task.problem.actions}
    predicates = {f.name for f in task.problem.fluents}
    assert actions & predicates, "the files share names between actions and predicates"
    assert any(f.predicate in actions for f in task.initial_state().facts)
    result = solve(task, planner, timeout=60)
    assert result.status is PlanStatus.SOLVED and result.valid, result.message
    assert result.skeleton is not None
    # Plans use the files' action names.
    assert {a.name for a in result.skeleton.actions} <= actions
    assert validate(task, result.skeleton) == (True, "")


def test_names_within_one_kind_must_still_be_unique(tmp_path: Path) -> None:
    path = _problem(
        tmp_path,
        "(define (problem x) (:domain kitchen)\n(:objects a - movable\n a - fixed)\n"
        "(:init (hand-empty))\n(:goal (hand-empty)))",
    )
    with pytest.raises(PddlError, match="already defined"):
        load_task(KITCHEN, path)


def test_problem_for_another_domain_names_both_and_the_line(tmp_path: Path) -> None:
    path = _problem(
        tmp_path,
        "; (:domain kitchen) in a comment does not count\n(define (problem x)\n"
        "  (:domain blocks)\n(:objects a - movable)\n(:init (hand-empty))\n(:goal (holding a)))",
    )
    with pytest.raises(PddlError) as info:
        load_task(KITCHEN, path)
    assert info.value.line == 3
    assert str(info.value) == (
        f"{path}:3: problem is for domain 'blocks', but kitchen.pddl defines domain 'kitchen'"
    )


def test_domain_names_compare_as_pddl_does(tmp_path: Path) -> None:
    shipped = PROBLEMS / "test" / "retrieval" / "retrieval-2-0.pddl"
    path = _problem(tmp_path, shipped.read_text().replace("(:domain kitchen)", "(:domain KITCHEN)"))
    assert load_task(KITCHEN, path).goal() == load_task(KITCHEN, shipped).goal()


KNOWN = (
    "known predicates: on, inside, blocking, opened, closed, container, holding, hidden, hand-empty"
)


@pytest.mark.parametrize(
    ("init", "name", "line"),
    [("(hand-emtpy)", "hand-emtpy", 2), ("(hand-empty)\n (holdng a)", "holdng", 3)],
    ids=["nullary", "with arguments"],
)
def test_misspelt_predicate_in_init_is_an_unknown_predicate(
    tmp_path: Path, init: str, name: str, line: int
) -> None:
    path = _problem(
        tmp_path,
        f"(define (problem x) (:domain kitchen) (:objects a - movable)\n(:init {init})\n"
        "(:goal (holding a)))",
    )
    with pytest.raises(PddlError) as info:
        load_task(KITCHEN, path)
    assert str(info.value) == f"{path}:{line}: unknown predicate {name!r}; {KNOWN}"


def test_undefined_object_is_still_an_undefined_object(tmp_path: Path) -> None:
    path = _problem(
        tmp_path,
        "(define (problem x) (:domain kitchen) (:objects a - movable)\n(:init (hand-empty)\n"
        " (holding b))\n(:goal (holding a)))",
    )
    with pytest.raises(PddlError, match="undefined object or variable b") as info:
        load_task(KITCHEN, path)
    assert info.value.line == 3
