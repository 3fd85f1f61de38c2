"""The plain-text goal parser on real shipped problems: each family's phrasings give the problem's
own PDDL goal; other goals the domain can express; the errors (unknown, ambiguous, unreadable,
empty, inexpressible). No simulator: problems are only loaded."""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import pytest

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.language.goals import (
    ACCEPTED_FORMS,
    GoalTextError,
    SceneVocabulary,
    heldout_accuracy,
    nearest_colours,
    parse_goal,
    scene_locations,
)
from p2p_tamp.planner.problem import PlanningProblem, load_planning_problem
from p2p_tamp.sim.scene import Scene
from p2p_tamp.symbolic.records import Fact, Goal
from tests.conftest import PROBLEMS


@cache
def problem(name: str) -> PlanningProblem:
    family = name.rsplit("-", 2)[0]
    return load_planning_problem(PROBLEMS / "test" / family / f"{name}.pddl")


@cache
def scene(name: str) -> Scene:
    family = name.rsplit("-", 2)[0]
    return load_problem_scene(PROBLEMS / "test" / family / f"{name}.pddl")


@cache
def vocabulary(name: str) -> SceneVocabulary:
    return SceneVocabulary.from_problem(problem(name), scene(name))


def goal(name: str, text: str) -> Goal:
    parsed = parse_goal(text, vocabulary(name))
    assert_valid(name, parsed)
    return parsed


def assert_valid(name: str, parsed: Goal) -> None:
    """Every fact is one the domain can make true: movable arguments movable, "on" onto a
    surface, "inside" into a container, drawer states of drawers."""
    p = problem(name)
    types = p.task.objects()
    containers = {f.args[0] for f in p.static_facts() if f.predicate == "container"}
    for fact in parsed.facts:
        if fact.predicate in ("opened", "closed"):
            assert types[fact.args[0]] == "drawer", fact
        elif fact.predicate == "inside":
            assert types[fact.args[0]] == "movable" and fact.args[1] in containers, fact
        else:
            assert fact.predicate == "on", fact
            assert types[fact.args[0]] == "movable" and types[fact.args[1]] == "fixed", fact


def error(name: str, text: str) -> GoalTextError:
    with pytest.raises(GoalTextError) as caught:
        parse_goal(text, vocabulary(name))
    return caught.value


def facts(*texts: str) -> Goal:
    return Goal.of(Fact.parse(t) for t in texts)


# ----------------------------------------------------------------------------- benchmark goals
# packing-3-0: mug_1 (purple), mug_2 (blue), cup_1 (grey), all on the table.
# packing-6-0: box_1, box_2, box_3, cup_1, cup_2, cylinder_1.
PACKING = [
    ("packing-3-0", "put everything on the low shelf"),
    ("packing-3-0", "Put the mugs and the cup onto the bottom shelf."),
    ("packing-3-0", "pack all objects on the lower shelf"),
    ("packing-3-0", "move mug_1, mug_2 and cup_1 to the lowest shelf"),
    ("packing-3-0", "put mug 1, mug #2 and cup number 1 on the bottom shelf"),
    ("packing-3-0", "Put the purple mug, the blue mug and the grey cup on the shelf, please!"),
    ("packing-3-0", "All of the objects should end up on the shelf at the bottom."),
    ("packing-3-0", "Put the cup on the low shelf, then both mugs."),
    ("packing-3-0", "shelve all the things"),
    ("packing-3-0", "the cup and the two mugs go on the bottom shelf"),
    ("packing-3-0", "place every item except the cup on the bottom shelf and the cup there too"),
    ("packing-3-0", "I would like you to put the cup on the low shelf and the mugs as well"),
    ("packing-6-0", "put all the cups, the three boxes and the cylinder object on the low shelf"),
    ("packing-6-0", "Could you move everything onto the lower shelf?"),
    ("packing-6-0", "Put the cups on the bottom shelf. Put the boxes there too; finally the rest."),
    ("packing-1-0", "put the mug up on the bottom shelf"),
]
# retrieval-3-0: cup_1 (blue) at the back, behind box_1 and cylinder_1 (green).
# retrieval-5-0: cylinder_1 (dark grey) at the back; cylinder_2, cup_1, cup_2, mesh_1 in front.
RETRIEVAL = [
    ("retrieval-3-0", "get me the cup behind the box and the cylinder"),
    ("retrieval-3-0", "bring me cup_1"),
    ("retrieval-3-0", "fetch the cup"),
    ("retrieval-3-0", "retrieve the blue cup at the back"),
    ("retrieval-3-0", "hand me the cup from the bottom shelf"),
    ("retrieval-3-0", "Grab the cup that is blocked by the box, please."),
    ("retrieval-3-0", "put the cup on the table"),
    ("retrieval-5-0", "bring me the cylinder at the very back"),
    ("retrieval-5-0", "get the grey cylinder"),
    ("retrieval-5-0", "fetch the cylinder behind the cups"),
    ("retrieval-5-0", "pass me cylinder_1"),
    ("retrieval-5-0", "take the cylinder hidden behind the other objects off the shelf"),
]
# multi-retrieval-4-0: cylinder_1 in bowl_1, cylinder_2 and cylinder_3 beside it.
# multi-retrieval-6-0: box_1 in bowl_1; box_2, box_3, mug_1, mug_2 on the shelf.
MULTI_RETRIEVAL = [
    ("multi-retrieval-4-0", "take the cylinder out of the bowl"),
    ("multi-retrieval-4-0", "get the cylinder in the bowl"),
    ("multi-retrieval-4-0", "remove the cylinder from inside the bowl"),
    ("multi-retrieval-4-0", "empty the bowl"),
    ("multi-retrieval-4-0", "Bring me the cylinder that is in the bowl, and put it on the table."),
    ("multi-retrieval-6-0", "take the boxes out of the bowl"),
    ("multi-retrieval-6-0", "get the box out of the bowl"),
    ("multi-retrieval-6-0", "pick up the box sitting in the bowl"),
]
# drawer-3-0: cup_1 (pink) in drawer_1; cup_2 and box_1 on the table.
# drawer-6-0: cylinder_1 in drawer_1, five more objects on the table.
# drawer-2-0: box_1 in drawer_1, cup_1 on the table.
DRAWER = [
    ("drawer-3-0", "get the cup out of the drawer and close the drawer"),
    ("drawer-3-0", "take the cup from the drawer, then shut it"),
    ("drawer-3-0", "bring me the cup from the drawer and don't leave the drawer open"),
    ("drawer-3-0", "Retrieve the pink cup; make sure the drawer is shut."),
    ("drawer-3-0", "take the cup that is in the drawer out, close the drawer"),
    ("drawer-3-0", "Before anything else get cup_1. Then close the drawer."),
    ("drawer-6-0", "fetch the cylinder from the drawer and push the drawer shut"),
    ("drawer-6-0", "take the cylinder out of the drawer with the drawer closed at the end"),
    (
        "drawer-6-0",
        "First, grab the cylinder in the drawer. After that, the drawer should be closed.",
    ),
    ("drawer-2-0", "get the box out of the drawer, and the drawer closed"),
    ("drawer-1-0", "bring the cylinder over to the table and close the drawer behind you"),
]


@pytest.mark.parametrize(("name", "text"), PACKING + RETRIEVAL + MULTI_RETRIEVAL + DRAWER)
def test_phrasing_gives_the_problems_goal(name: str, text: str) -> None:
    assert goal(name, text) == problem(name).task.goal()


def test_every_family_is_covered() -> None:
    families = {n.rsplit("-", 2)[0] for n, _ in PACKING + RETRIEVAL + MULTI_RETRIEVAL + DRAWER}
    assert families == {"packing", "retrieval", "multi-retrieval", "drawer"}


# ----------------------------------------------------------------------------- other goals
@pytest.mark.parametrize(
    ("name", "text", "expected"),
    [
        ("drawer-1-0", "open the drawer", ["(opened drawer_1)"]),
        ("drawer-1-0", "leave the drawer open", ["(opened drawer_1)"]),
        (
            "drawer-1-0",
            "take the cylinder out but leave the drawer open",
            ["(on cylinder_1 table)", "(opened drawer_1)"],
        ),
        ("drawer-1-0", "put the cylinder in the bin", ["(inside cylinder_1 bin_1)"]),
        ("drawer-1-0", "throw away the cylinder", ["(inside cylinder_1 bin_1)"]),
        ("drawer-1-0", "get rid of the cylinder", ["(inside cylinder_1 bin_1)"]),
        # fetched, then explicitly binned: the explicit place replaces the table
        (
            "drawer-3-0",
            "take the cup out of the drawer and toss it into the trash can",
            ["(inside cup_1 bin_1)"],
        ),
        ("drawer-3-0", "put the grey cup in the drawer", ["(inside cup_2 drawer_1)"]),
        ("multi-retrieval-6-0", "put the blue mug in the bowl", ["(inside mug_1 bowl_1)"]),
        # "everything" leaves out the place itself
        (
            "multi-retrieval-6-0",
            "put everything in the bowl",
            [f"(inside {n} bowl_1)" for n in ("box_1", "box_2", "box_3", "mug_1", "mug_2")],
        ),
        ("packing-3-0", "put cup_1 on the upper shelf", ["(on cup_1 shelf_high)"]),
        (
            "packing-3-0",
            "put the cup in the bin and the mugs on the high shelf",
            ["(inside cup_1 bin_1)", "(on mug_1 shelf_high)", "(on mug_2 shelf_high)"],
        ),
        ("packing-3-0", "put the biggest mug on the top shelf", ["(on mug_1 shelf_high)"]),
        ("packing-3-0", "the mug on the right goes in the bin", ["(inside mug_2 bin_1)"]),
    ],
)
def test_other_goals_the_domain_can_express(name: str, text: str, expected: list[str]) -> None:
    assert goal(name, text) == facts(*expected)


def test_the_shelf_is_the_lowest_shelf() -> None:
    assert goal("packing-3-0", "put the cup on the shelf") == facts("(on cup_1 shelf_low)")
    assert goal("packing-3-0", "put the cup in the cupboard") == facts("(on cup_1 shelf_low)")
    assert goal("packing-3-0", "put the cup onto the top shelf of the cupboard") == facts(
        "(on cup_1 shelf_high)"
    )
    words = vocabulary("packing-3-0").ref("shelf_low").words
    assert "shelf" in words and "shelf" not in vocabulary("packing-3-0").ref("shelf_high").words


def test_fetching_delivers_to_the_table() -> None:
    assert goal("retrieval-3-0", "bring me the cup") == facts("(on cup_1 table)")
    assert goal("retrieval-3-0", "the cup, please") == facts("(on cup_1 table)")


def test_ordering_words_only_join_clauses() -> None:
    first = goal("drawer-3-0", "first close the drawer, then bring me the pink cup")
    assert first == goal("drawer-3-0", "bring me the pink cup and close the drawer")
    assert first == problem("drawer-3-0").task.goal()


def test_a_colour_falls_back_to_the_second_nearest_name() -> None:
    v = vocabulary("packing-3-0")
    assert (v.ref("mug_1").colour, v.ref("mug_2").colour) == ("purple", "blue")
    assert v.ref("mug_2").second_colour == "grey"  # and no mug is nearest to grey
    assert goal("packing-3-0", "put the grey mug in the bin") == facts("(inside mug_2 bin_1)")


@pytest.mark.parametrize(
    ("rgb", "name"),
    [
        ((0.9, 0.1, 0.1), "red"),
        ((1.0, 0.5, 0.0), "orange"),
        ((0.95, 0.9, 0.1), "yellow"),
        ((0.1, 0.7, 0.1), "green"),
        ((0.1, 0.2, 0.9), "blue"),
        ((0.45, 0.7, 0.95), "blue"),  # sky blue, not grey
        ((0.5, 0.1, 0.6), "purple"),
        ((1.0, 0.6, 0.75), "pink"),
        ((0.4, 0.22, 0.05), "brown"),
        ((0.9, 0.85, 0.65), "beige"),
        ((1.0, 1.0, 1.0), "white"),
        ((0.5, 0.5, 0.5), "grey"),
        ((0.02, 0.02, 0.02), "black"),
    ],
)
def test_nearest_colour(rgb: tuple[float, float, float], name: str) -> None:
    assert nearest_colours(rgb)[0] == name


@pytest.mark.parametrize(
    "name", ["packing-6-0", "retrieval-5-0", "multi-retrieval-6-0", "drawer-6-0", "drawer-2-0"]
)
def test_scene_locations_agree_with_the_init(name: str) -> None:
    p = problem(name)
    init = {
        f.args[0]: f.args[1]
        for f in p.task.initial_state().facts
        if f.predicate in ("on", "inside")
    }
    containers = {f.args[0] for f in p.static_facts() if f.predicate == "container"}
    assert scene_locations(scene(name), containers) == init


def test_parsing_is_deterministic() -> None:
    text = "take the box out of the drawer, then shut it"
    assert {parse_goal(text, vocabulary("drawer-2-0")) for _ in range(3)} == {
        facts("(on box_1 table)", "(closed drawer_1)")
    }


# ----------------------------------------------------------------------------- errors
def test_unknown_object_names_the_phrase_and_the_scene() -> None:
    e = error("retrieval-3-0", "bring me cup_7")
    assert "cup_7" in str(e) and "matches no object" in str(e)
    assert set(e.candidates) == {"cup_1", "box_1", "cylinder_1"}
    e = error("packing-3-0", "put the bowl on the low shelf")
    assert '"the bowl"' in str(e) and "mug_1" in str(e)


def test_ambiguous_reference_names_the_candidates() -> None:
    e = error("packing-3-0", "put the mug on the low shelf")
    assert e.phrase == "the mug" and e.candidates == ("mug_1", "mug_2")
    assert "ambiguous" in str(e) and "mug_1" in str(e) and "mug_2" in str(e)
    e = error("retrieval-5-0", "hand me the cylinder")
    assert set(e.candidates) == {"cylinder_1", "cylinder_2"}


def test_count_that_does_not_match() -> None:
    e = error("multi-retrieval-6-0", "bring me the three mugs")
    assert "says 3 but matches 2" in str(e) and e.candidates == ("mug_1", "mug_2")


@pytest.mark.parametrize("text", ["paint the cup red", "juggle the mugs", "the cup is pretty"])
def test_unreadable_text_lists_the_accepted_forms(text: str) -> None:
    e = error("packing-3-0", text)
    assert "accepted forms" in str(e) and all(form in str(e) for form in ACCEPTED_FORMS)


@pytest.mark.parametrize("text", ["", "   ", "?!", " . , "])
def test_empty_text(text: str) -> None:
    assert "empty" in str(error("packing-3-0", text))


@pytest.mark.parametrize(
    "text",
    [
        "don't put anything on the high shelf",
        "never touch the mug",
        "nothing should be left on the table",
        "put the cup on the shelf and do not move the mugs",
        "keep the cup away from the bin",
    ],
)
def test_negation_the_domain_cannot_express(text: str) -> None:
    assert "conjunctions of facts" in str(error("packing-3-0", text))


def test_do_not_close_suggests_an_end_state() -> None:
    assert "leave the drawer open" in str(error("drawer-1-0", "do not close the drawer"))


@pytest.mark.parametrize(
    ("name", "text", "needle"),
    [
        ("packing-3-0", "put the cup on the low shelf, then put it on the high shelf", "both"),
        ("drawer-1-0", "open the drawer and close the drawer", "both"),
        ("multi-retrieval-6-0", "put box_2 on mug_1", "not a surface"),
        ("multi-retrieval-6-0", "put the bowl in the bowl", "itself"),
        ("multi-retrieval-6-0", "close the bowl", "only a drawer"),
        ("packing-3-0", "close the drawer", "only a drawer"),
        ("packing-3-0", "bring me the table", "fixed part"),
        ("packing-3-0", "fetch the cup or the mugs", 'no "or"'),
        ("packing-3-0", "put the cup", "does not say where"),
    ],
)
def test_goals_that_cannot_be(name: str, text: str, needle: str) -> None:
    assert needle in str(error(name, text))


# ----------------------------------------------------------------------------- held-out set
def test_heldout_accuracy_on_a_small_file(tmp_path: Path) -> None:
    entries = [
        {"problem": "test/packing/packing-1-0.pddl", "text": "shelve the mug",
         "goal": ["(on mug_1 shelf_low)"]},
        {"problem": "test/packing/packing-1-0.pddl", "text": "put the mug on the top shelf",
         "goal": ["(on mug_1 shelf_low)"]},
        {"problem": "test/packing/packing-1-0.pddl", "text": "paint the mug",
         "goal": ["(on mug_1 shelf_low)"]},
    ]  # fmt: skip
    path = tmp_path / "phrasings.json"
    path.write_text(json.dumps(entries))
    report = heldout_accuracy(path, PROBLEMS / "test")
    assert (report.total, report.correct) == (3, 1)
    wrong, unreadable = report.failures
    assert wrong.got == facts("(on mug_1 shelf_high)") and wrong.error == ""
    assert wrong.expected == facts("(on mug_1 shelf_low)")
    assert unreadable.got is None and "accepted forms" in unreadable.error
    assert unreadable.problem == "test/packing/packing-1-0.pddl"


def test_tests_do_not_use_the_heldout_phrasings() -> None:
    heldout = json.loads((PROBLEMS / "goal_phrasings.json").read_text())
    source = Path(__file__).read_text().lower()
    assert len(heldout) >= 50
    assert not [e["text"] for e in heldout if e["text"].lower() in source]
