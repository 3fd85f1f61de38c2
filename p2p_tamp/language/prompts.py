"""The LLM proposer's prompts (Points2Plans appendix, "LLM Prompt Details"): the goal-prediction
and the task-planning system prompts, the paper's in-context examples as few-shot user/assistant
pairs, and a task's scene and goal written the way the prompts expect.

Two calls, as in the authors' release: goals first ("Goals: List[List[str]]"), then plans for
those goals ("Plans: List[List[str]]"), one plan per goal at the same index.

Where the text departs from the paper's, and why:

- Actions add Toss(a, b): our kitchen domain puts objects into a bin only by tossing.
- Preconditions add the release's later "CANNOT Pick an object if it is blocked" and what the
  domain enforces anyway (nothing on the picked object, closed drawers, nothing placed on a
  movable object except a container), so that fewer of the model's plans are dropped.
- Relationships add Blocking(a, b), the release's vocabulary. When the scene has no Blocking fact
  (e.g. the Points2Plans−Feasibility ablation strips them) the Blocking line, its precondition and
  the example that uses it are left out, so the model is not told about what it cannot see.
- The in-context examples name objects as identifiers (object_1, kitchen_table), as our objects
  are named, and close every fact: the paper's "On(object 1, shelf" typos would teach the model
  to write them (the answer parser accepts them all the same). The fourth example's goals are
  corrected to those its plans reach (the paper prints On(object 1, shelf), where it starts).
  The paper's retrieval template (with Blocking) is added as a fifth example.
- Each prompt asks for at most N goals (`LlmSettings.candidates`), one plan per goal.
- The Predicates line lists the paper's vocabulary only (On, Inside, Blocking, Opened, Closed):
  hand-empty, container and holding are bookkeeping of our domain, not things the paper's robot
  perceives. The robot always starts with an empty hand; placing into a container gives Inside.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Final

from p2p_tamp.proposers.base import Message
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.records import Fact, Goal

#: Our predicate names → the paper's, in the order the Predicates line lists them.
PAPER_PREDICATES: Final = {
    "on": "On",
    "inside": "Inside",
    "blocking": "Blocking",
    "opened": "Opened",
    "closed": "Closed",
}

_INTRO: Final = """\
Definitions:
- Symbolic states and symbolic goals are defined as a set of predicates expressed over specific \
objects.
- The term 'predicate' refers to an object state (e.g., Opened(cabinet)) or a relationship among \
objects (e.g., On(cup, shelf)).{plans}

The robot can perceive the following information about the environment:
- The objects in the environment
- The states of individual objects
- The relationships among objects

The robot can detect the following states of individual objects:
- Opened(a): Object a is opened
- Closed(a): Object a is closed

The robot can detect the following relationships among objects:
- On(a, b): Object a is on object b
- Inside(a, b): Object a is in object b{blocking}
"""

_BLOCKING: Final = (
    "\n- Blocking(a, b): Object a blocks object b (b cannot be picked while a is where it is)"
)


def _intro(blocking: bool, plans: bool) -> str:
    plan_line = (
        "\n- A task plan is a sequence of actions that the robot can execute (e.g., "
        "Pick(cup, table), Place(cup, shelf))"
        if plans
        else ""
    )
    return _INTRO.format(plans=plan_line, blocking=_BLOCKING if blocking else "")


def goal_system_prompt(candidates: int, blocking: bool) -> str:
    """The paper's goal-prediction prompt, asking for at most `candidates` goals."""
    return (
        "I am the reasoning system of a mobile manipulator robot operating in a household "
        "environment. Given 1) an instruction from a human user and 2) the current symbolic state "
        "of the environment, I will predict a set of possible symbolic goals that the robot could "
        "achieve to fulfill the user's instruction.\n\n"
        + _intro(blocking, plans=False)
        + "\nThere may be multiple symbolic goals that fulfill the user's instruction. Therefore, "
        "I will format my output in the following form:\n\n"
        "Goals: List[List[str]]\n\n"
        "Rules:\n"
        "- I will output a set of symbolic goals as a list of lists after 'Goals:'. Each nested "
        "list represents one goal\n"
        "- I will not output all possible symbolic goals, but the most likely goals that fulfill "
        "the user's instruction\n"
        "- If there are multiple symbolic goals that fulfill the instruction, I will output the "
        "simplest goals first\n"
        f"- I will output at most {candidates} goals\n"
        "- Goals only use On, Inside, Opened and Closed, over the objects in the environment\n"
    )


def plan_system_prompt(candidates: int, blocking: bool) -> str:
    """The paper's task-planning prompt (with Toss and the domain's preconditions)."""
    blocked = "- The robot CANNOT Pick an object if it is blocked\n" if blocking else ""
    return (
        "I am the task planning system of a mobile manipulator robot operating in a household "
        "environment. Given 1) an instruction from a human user, 2) the current symbolic state of "
        "the environment, and 3) a set of possible symbolic goals that the robot could achieve to "
        "fulfill the user's instruction, I will predict a set of task plans that the robot should "
        "execute to satisfy the symbolic goals.\n\n"
        + _intro(blocking, plans=True)
        + "\nThe robot can execute the following actions:\n"
        "- Pick(a, b): The robot picks object a from object b\n"
        "- Place(a, b): The robot places object a on or in object b\n"
        "- Toss(a, b): The robot tosses object a into the bin b\n"
        "- Open(a): The robot opens object a\n"
        "- Close(a): The robot closes object a\n\n"
        "Action preconditions:\n"
        "- If the robot is already holding an object, it CANNOT Pick, Open, or Close another "
        "object\n"
        "- The robot CAN ONLY Place or Toss an object that it is already holding\n"
        + blocked
        + "- The robot CANNOT Pick an object that has another object on it\n"
        "- The robot CANNOT Pick an object from, or Place an object in, a closed object\n"
        "- Nothing is placed on a movable object except a container; placing an object in a "
        "container (a drawer, a bowl) makes it Inside the container\n"
        "- An object goes into a bin only by Toss\n\n"
        "There may be multiple symbolic goals that fulfill the user's instruction. Therefore, I "
        "will format my output in the following form:\n\n"
        "Plans: List[List[str]]\n\n"
        "Rules:\n"
        "- I will output a set of task plans as a list of lists after 'Plans:'. Each nested list "
        "represents one task plan\n"
        "- I will output one task plan for each symbolic goal. Hence, each goal and its "
        "corresponding plan will be located at the same index in the 'Goals' and 'Plans' lists\n"
        f"- I will output at most {candidates} task plans\n"
        "- I will only output task plans that are feasible with respect to the defined action "
        "preconditions.\n"
    )


@dataclass(frozen=True)
class Example:
    """One in-context example; `goals` and `plans` are the answers' literals as written."""

    instruction: str
    objects: tuple[str, ...]
    predicates: tuple[str, ...]
    goals: str
    plans: str
    blocking: bool = False  # uses Blocking: left out when the scene has none


#: The paper's in-context examples (see the module docstring for what was changed).
EXAMPLES: Final = (
    Example(
        "Put object_1 on the sink.",
        ("object_1", "sink", "kitchen_table"),
        ("On(object_1, kitchen_table)",),
        "['On(object_1, sink)']",
        "['Pick(object_1, kitchen_table)', 'Place(object_1, sink)']",
    ),
    Example(
        "Get me object_1 from the drawer. I'm in the bedroom. Don't leave the drawer open.",
        ("object_1", "object_2", "drawer", "closet", "bed"),
        (
            "Inside(object_1, drawer)",
            "Inside(object_2, closet)",
            "Closed(drawer)",
            "Closed(closet)",
        ),
        "['On(object_1, bed)', 'Closed(drawer)']",
        "['Open(drawer)', 'Pick(object_1, drawer)', 'Place(object_1, bed)', 'Close(drawer)']",
    ),
    Example(
        "Bring me object_2. I'm sitting on the reading chair by the coffee table.",
        ("object_1", "object_2", "bookshelf", "reading_chair", "coffee_table"),
        ("On(object_1, object_2)", "On(object_2, bookshelf)"),
        "[['On(object_2, coffee_table)'], ['On(object_2, reading_chair)']]",
        "[['Pick(object_1, object_2)', 'Place(object_1, bookshelf)', 'Pick(object_2, bookshelf)', "
        "'Place(object_2, coffee_table)'], ['Pick(object_1, object_2)', "
        "'Place(object_1, bookshelf)', 'Pick(object_2, bookshelf)', "
        "'Place(object_2, reading_chair)']]",
    ),
    Example(
        "Please retrieve object_1.",
        ("object_1", "object_2", "shelf", "ground"),
        ("On(object_1, shelf)", "On(object_2, shelf)"),
        "[['On(object_1, ground)'], ['On(object_1, ground)', 'On(object_2, ground)']]",
        "[['Pick(object_1, shelf)', 'Place(object_1, ground)'], ['Pick(object_2, shelf)', "
        "'Place(object_2, ground)', 'Pick(object_1, shelf)', 'Place(object_1, ground)']]",
    ),
    Example(
        "Retrieve object_1.",
        ("object_1", "object_2", "object_3", "object_4", "ground", "shelf"),
        (
            "On(object_1, shelf)",
            "On(object_2, shelf)",
            "On(object_3, shelf)",
            "On(object_4, shelf)",
            "Blocking(object_3, object_4)",
            "Blocking(object_3, object_1)",
            "Blocking(object_2, object_1)",
            "Blocking(object_4, object_1)",
        ),
        "['On(object_2, ground)', 'On(object_3, ground)', 'On(object_4, ground)', "
        "'On(object_1, ground)']",
        "['Pick(object_3, shelf)', 'Place(object_3, ground)', 'Pick(object_2, shelf)', "
        "'Place(object_2, ground)', 'Pick(object_4, shelf)', 'Place(object_4, ground)', "
        "'Pick(object_1, shelf)', 'Place(object_1, ground)']",
        blocking=True,
    ),
)


def paper_fact(fact: Fact) -> str:
    """A fact in the prompts' style, e.g. On(cup_1, shelf_low)."""
    name = PAPER_PREDICATES.get(fact.predicate, fact.predicate)
    return f"{name}({', '.join(fact.args)})"


def _scene_lines(objects: Sequence[str], predicates: Sequence[str]) -> str:
    return f"Objects: {list(objects)!r}\nPredicates: {list(predicates)!r}"


def describe_scene(task: PddlTask, include_blocking: bool) -> str:
    """The "Objects: [...]" and "Predicates: [...]" lines of `task`'s (detected) initial state:
    every object in declaration order, and the facts of the paper's vocabulary (On, Inside,
    Opened, Closed facts, Blocking ones if `include_blocking`) grouped in that order."""
    order = list(PAPER_PREDICATES)
    facts = sorted(
        (
            f
            for f in task.initial_state().facts
            if f.predicate in PAPER_PREDICATES and (include_blocking or f.predicate != "blocking")
        ),
        key=lambda f: (order.index(f.predicate), f.args),
    )
    return _scene_lines(list(task.objects()), [paper_fact(f) for f in facts])


def _names(items: Sequence[str]) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def describe_goal(goal: Goal) -> str:
    """The goal as an instruction, for tasks that come without one: "Put cup_1 and mug_1 on
    shelf_low.", "Bring cup_1 to the table and close drawer_1."."""
    moved: dict[tuple[str, str], list[str]] = {}
    states: list[str] = []
    for fact in sorted(goal.facts):
        if fact.predicate in ("on", "inside") and len(fact.args) == 2:
            moved.setdefault((fact.predicate, fact.args[1]), []).append(fact.args[0])
        elif fact.predicate == "opened" and len(fact.args) == 1:
            states.append(f"open {fact.args[0]}")
        elif fact.predicate == "closed" and len(fact.args) == 1:
            states.append(f"close {fact.args[0]}")
        else:
            states.append(f"make {paper_fact(fact)} true")
    clauses = []
    for (predicate, target), objects in sorted(moved.items()):
        if predicate == "on" and target == "table":
            clauses.append(f"bring {_names(objects)} to the table")
        else:
            clauses.append(f"put {_names(objects)} {'on' if predicate == 'on' else 'in'} {target}")
    clauses += states
    if not clauses:
        return "Leave everything as it is."
    text = _names(clauses)
    return text[0].upper() + text[1:] + "."


def _query(instruction: str, scene: str, goals: str | None = None) -> str:
    lines = [f"Instructions: {instruction}", scene]
    if goals is not None:
        lines.append(f"Goals: {goals}")
    return "\n".join(lines)


def _examples(blocking: bool) -> Iterable[Example]:
    return (e for e in EXAMPLES if blocking or not e.blocking)


def goal_messages(instruction: str, scene: str, candidates: int, blocking: bool) -> list[Message]:
    """The goal call: system prompt, the examples as user/assistant pairs, then the task."""
    messages = [Message("system", goal_system_prompt(candidates, blocking))]
    for example in _examples(blocking):
        messages.append(
            Message(
                "user",
                _query(example.instruction, _scene_lines(example.objects, example.predicates)),
            )
        )
        messages.append(Message("assistant", f"Goals: {example.goals}"))
    messages.append(Message("user", _query(instruction, scene)))
    return messages


def goals_literal(goals: Sequence[Goal]) -> str:
    """Goals as the list of lists the plan call shows, e.g. [['On(mug_1, shelf_low)']]."""
    return repr([[paper_fact(f) for f in sorted(goal.facts)] for goal in goals])


def plan_messages(
    instruction: str, scene: str, goals: Sequence[Goal], candidates: int, blocking: bool
) -> list[Message]:
    """The plan call: as the goal call, each query followed by its goals."""
    messages = [Message("system", plan_system_prompt(candidates, blocking))]
    for example in _examples(blocking):
        scene_lines = _scene_lines(example.objects, example.predicates)
        messages.append(Message("user", _query(example.instruction, scene_lines, example.goals)))
        messages.append(Message("assistant", f"Plans: {example.plans}"))
    messages.append(Message("user", _query(instruction, scene, goals_literal(goals))))
    return messages
