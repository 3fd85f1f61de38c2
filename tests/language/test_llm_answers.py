"""Reading LLM answers as data: every answer style the parser tolerates, and the one-line
errors for those it cannot read. No network, no task."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from p2p_tamp.language.answers import (
    AnswerError,
    parse_goals,
    parse_lists,
    parse_plans,
    read_action,
    read_fact,
)
from p2p_tamp.symbolic.records import Fact, GroundAction

PLAN = ("Pick(cup_1, table)", "Place(cup_1, shelf_low)")


# ----------------------------------------------------------------------------- shapes
def test_list_of_lists_is_several_candidates() -> None:
    answer = "Goals: [['On(cup_1, shelf_low)'], ['On(cup_1, shelf_high)', 'Closed(drawer_1)']]"
    assert parse_goals(answer) == (
        ("On(cup_1, shelf_low)",),
        ("On(cup_1, shelf_high)", "Closed(drawer_1)"),
    )


def test_flat_list_is_one_candidate() -> None:
    # the paper's first in-context example answers a single goal and plan as flat lists
    assert parse_plans(f"Plans: {list(PLAN)!r}") == (PLAN,)
    assert parse_goals("Goals: ['On(a, b)', 'On(c, b)']") == (("On(a, b)", "On(c, b)"),)


def test_code_fences_and_prose_around_the_answer() -> None:
    answer = (
        "Sure! Here are the plans for the goals you gave [two of them]:\n\n"
        "```python\n"
        f"Plans: [{list(PLAN)!r}, ['Pick(cup_1, table)', 'Toss(cup_1, bin_1)']]\n"
        "```\n"
        "Each plan respects the preconditions."
    )
    assert parse_plans(answer) == (PLAN, ("Pick(cup_1, table)", "Toss(cup_1, bin_1)"))


def test_bold_label_and_json_quotes() -> None:
    answer = '**Plans:** [["Pick(cup_1, table)", "Place(cup_1, shelf_low)"]]'
    assert parse_plans(answer) == (PLAN,)


def test_the_label_picks_its_own_list() -> None:
    answer = "Goals: [['On(cup_1, shelf_low)']]\nPlans: [['Pick(cup_1, table)']]"
    assert parse_goals(answer) == (("On(cup_1, shelf_low)",),)
    assert parse_plans(answer) == (("Pick(cup_1, table)",),)


def test_a_bare_list_without_the_label() -> None:
    assert parse_plans(f"{list(PLAN)!r}") == (PLAN,)


def test_json_object_answer() -> None:
    answer = '{"goals": [["On(cup_1, shelf_low)"]], "plans": [["Pick(cup_1, table)"]]}'
    assert parse_plans(answer) == (("Pick(cup_1, table)",),)
    assert parse_goals(answer) == (("On(cup_1, shelf_low)",),)


def test_unquoted_calls_and_pddl_items() -> None:
    answer = "Plans: [[Pick(cup_1, table), Place(cup_1, shelf_low)], [(pick cup_1 table)]]"
    assert parse_plans(answer) == (PLAN, ("(pick cup_1 table)",))


def test_the_papers_fourth_example_as_printed() -> None:
    # a newline inside a quoted item, a trailing comma, missing closing parentheses
    answer = (
        "Goals: [['On(object_1, shelf)'], ['On(object_2, shelf)\n']]\n"
        "Plans: [\n  ['Pick(object_1, shelf)', 'Place(object_1, ground)'],\n"
        "  ['Pick(object_2, shelf)', 'Place(object_2, ground)', 'Pick(object_1, shelf)',\n"
        "   'Place(object_1, ground)',\n  ]\n]"
    )
    goals = parse_goals(answer)
    assert [[read_fact(f) for f in g] for g in goals] == [
        [Fact("on", ("object_1", "shelf"))],
        [Fact("on", ("object_2", "shelf"))],
    ]
    assert len(parse_plans(answer)[1]) == 4
    assert read_fact("On(object_1, shelf") == Fact("on", ("object_1", "shelf"))


def test_line_per_action_style() -> None:
    answer = (
        "Plans:\nPlan 1:\n1. Pick(cup_1, table)\n2. Place(cup_1, shelf_low)\n\n"
        "Plan 2:\n- (pick cup_1 table)\n- (toss cup_1 bin_1)\n"
    )
    assert parse_plans(answer) == (PLAN, ("(pick cup_1 table)", "(toss cup_1 bin_1)"))
    assert parse_goals("On(cup_1, shelf_low)\nClosed(drawer_1)") == (
        ("On(cup_1, shelf_low)", "Closed(drawer_1)"),
    )


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize(
    ("answer", "reason"),
    [
        ("", "empty answer, expected 'Plans: [...]'"),
        ("I am sorry, I cannot plan this.", "no 'Plans:' list in the answer"),
        ("Plans: none needed", "no list after 'Plans:'"),
        ("Plans: [['Pick(cup_1, table)', 'Place(cup_1, ", "never closes (answer cut off?)"),
        ("Plans: []", "the list after 'Plans:' is empty"),
        ("Plans: [['Pick(cup_1, table)'], 'Place(cup_1, shelf)']", "mixes strings and lists"),
        ("Plans: [[1, 2]]", "item 1 of the list after 'Plans:' is not a list of strings"),
        ("Plans: [[[ 'Pick(a, b)' ]]]", "item 1 of the list after 'Plans:' is not a list"),
        ("Plans: [Pick cup_1 table]", "is not a list literal"),
        ('{"goals": [["On(a, b)"]]}', "has no 'Plans' key"),
    ],
)
def test_malformed_answers_raise_a_one_line_reason(answer: str, reason: str) -> None:
    with pytest.raises(AnswerError, match=re.escape(reason)) as error:
        parse_plans(answer)
    assert "\n" not in str(error.value)
    assert isinstance(error.value, ValueError)


def test_code_in_an_answer_is_never_run(tmp_path: Path) -> None:
    target = tmp_path / "pwned"
    for answer in (
        f"Plans: [__import__('pathlib').Path({str(target)!r}).write_text('x')]",
        f"Plans: [[open({str(target)!r}, 'w').write('x')]]",
    ):
        with pytest.raises(AnswerError, match="not a list literal"):
            parse_plans(answer)
    # a call that is a single item is only a string (an action named open, unknown objects)
    (item,) = parse_plans(f"Plans: [open({str(target)!r}, 'w')]")[0]
    assert read_action(item).name == "open"
    assert not target.exists()


def test_too_long_answers_are_refused() -> None:
    with pytest.raises(AnswerError, match="more than"):
        parse_lists("Plans: [" + "'Pick(a, b)', " * 20_000 + "]", "Plans")


# ----------------------------------------------------------------------------- items
@pytest.mark.parametrize(
    "item",
    [
        "Pick(cup_1, table)",
        "pick(cup_1,table)",
        "PICK( cup_1 , table )",
        "(pick cup_1 table)",
        "pick cup_1 table",
        "'Pick(cup_1, table)'.",
        "Pick(cup_1, table",
        "(pick cup_1 table",
        "Pick('cup_1', 'table')",
    ],
)
def test_read_action_styles(item: str) -> None:
    assert read_action(item) == GroundAction("pick", ("cup_1", "table"))


@pytest.mark.parametrize(
    ("item", "fact"),
    [
        ("On(cup_1, shelf_low)", Fact("on", ("cup_1", "shelf_low"))),
        ("(inside cup_1 bin_1)", Fact("inside", ("cup_1", "bin_1"))),
        ("Closed(drawer_1)", Fact("closed", ("drawer_1",))),
        ("On(object_1, kitchen_table", Fact("on", ("object_1", "kitchen_table"))),
    ],
)
def test_read_fact_styles(item: str, fact: Fact) -> None:
    assert read_fact(item) == fact


@pytest.mark.parametrize("item", ["", "  ", "Pick((cup_1))", "not On(cup_1, table)", "Pick(a) b"])
def test_unreadable_items_raise_answer_error(item: str) -> None:
    with pytest.raises(AnswerError):
        read_action(item)
    with pytest.raises(AnswerError):
        read_fact(item)
