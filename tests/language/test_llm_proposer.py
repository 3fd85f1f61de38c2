"""The llm proposer against a real OpenAI-compatible HTTP server on 127.0.0.1 (tests/language/
loopback.py) with scripted replies, on shipped problems: prompts, goal and plan validation, the
mapping onto the kitchen domain, timeouts, retries and backoff.

Precondition validity of what is yielded is checked with unified-planning's plan validator,
independently of the pddlgym transition model the proposer uses.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import pytest

import p2p_tamp.proposers.llm  # noqa: F401  (registers "llm")
from p2p_tamp.language.endpoint import LlmSettings
from p2p_tamp.language.prompts import (
    describe_goal,
    describe_scene,
    goal_system_prompt,
    plan_system_prompt,
)
from p2p_tamp.proposers.base import (
    Proposal,
    ProposerConfig,
    ProposerError,
    build_proposer,
    proposer_names,
)
from p2p_tamp.proposers.llm import LlmProposer
from p2p_tamp.symbolic.pddl import PddlTask
from p2p_tamp.symbolic.planning import validate
from p2p_tamp.symbolic.records import Fact, Goal, GroundAction, Skeleton
from tests.conftest import PROBLEMS, Transitions, task_and_bindings
from tests.language.loopback import Loopback, Reply

RETRIEVAL_2 = PROBLEMS / "test" / "retrieval" / "retrieval-2-0.pddl"  # box_1 blocks cylinder_1
PACKING_1 = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"  # mug_1: table -> shelf_low
DRAWER_1 = PROBLEMS / "test" / "drawer" / "drawer-1-0.pddl"  # cylinder_1 in the open drawer_1

RETRIEVE = (
    "Pick(box_1, shelf_low)",
    "Place(box_1, shelf_high)",
    "Pick(cylinder_1, shelf_low)",
    "Place(cylinder_1, table)",
)


def settings_for(server: Loopback, **options: float | int | None) -> LlmSettings:
    values: dict[str, float | int | None] = {"retries": 0, "backoff": 0.0, "timeout": 10.0}
    values.update(options)
    return LlmSettings(server.url, "scripted", **values)  # type: ignore[arg-type]


def goals(*goal_lists: Sequence[str]) -> Reply:
    return Reply(f"Goals: {[list(g) for g in goal_lists]!r}")


def plans(*plan_lists: Sequence[str]) -> Reply:
    return Reply(f"Plans: {[list(p) for p in plan_lists]!r}")


class Run:
    """One proposer run: what it yielded, dropped, exchanged and slept."""

    def __init__(
        self,
        problem: Path,
        transitions_for: Transitions,
        settings: LlmSettings | None,
        instruction: str = "",
    ) -> None:
        proposer = build_proposer("llm", ProposerConfig(instruction=instruction, llm=settings))
        assert isinstance(proposer, LlmProposer)
        self.proposer = proposer
        self.sleeps: list[float] = []
        proposer.sleep = self.sleeps.append
        self.task, bindings = task_and_bindings(problem)
        self.proposals: list[Proposal] = []
        self.seconds = time.perf_counter()
        try:
            for proposal in proposer.propose(self.task, bindings, transitions_for(problem)):
                self.proposals.append(proposal)
        finally:
            self.seconds = time.perf_counter() - self.seconds

    @property
    def reasons(self) -> list[str]:
        return [d.reason for d in self.proposer.dropped]


def skeleton(*actions: str) -> Skeleton:
    return Skeleton(tuple(GroundAction.parse(a) for a in actions))


def preconditions_hold(task: PddlTask, plan: Skeleton) -> bool:
    problem = task.problem.clone()
    problem.clear_goals()
    return validate(replace(task, problem=problem), plan)[0]


def fact(text: str) -> Fact:
    return Fact.parse(text)


# ----------------------------------------------------------------------------- the good path
def test_registered_as_llm() -> None:
    assert "llm" in proposer_names()
    assert build_proposer("llm", ProposerConfig()).name == "llm"


def test_a_good_plan_is_yielded_with_its_goal(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(goals(["On(cylinder_1, table)"]), plans(RETRIEVE))
    run = Run(RETRIEVAL_2, transitions_for, settings_for(server))
    (proposal,) = run.proposals
    assert proposal.skeleton == skeleton(*RETRIEVE)
    assert (proposal.proposer, proposal.note) == ("llm", "candidate 1")
    assert proposal.goal == Goal.of([fact("on(cylinder_1, table)")])
    assert proposal.reaches_goal
    assert preconditions_hold(run.task, proposal.skeleton)
    assert validate(run.task, proposal.skeleton)[0]  # it reaches the task's goal too
    assert run.proposer.dropped == []

    # two calls: goals, then plans for those goals; the prompts as the paper's
    first, second = server.requests
    assert server.paths == ["/v1/chat/completions"] * 2
    assert first["model"] == "scripted" and first["n"] == 1
    assert first["messages"][0]["role"] == "system"
    assert "Goals: List[List[str]]" in first["messages"][0]["content"]
    assert "Plans: List[List[str]]" in second["messages"][0]["content"]
    query = first["messages"][-1]["content"]
    assert query.splitlines() == [
        "Instructions: Bring cylinder_1 to the table.",
        "Objects: ['cylinder_1', 'box_1', 'shelf_low', 'shelf_high', 'table', 'bin_1']",
        "Predicates: ['On(box_1, shelf_low)', 'On(cylinder_1, shelf_low)', "
        "'Blocking(box_1, cylinder_1)']",
    ]
    assert second["messages"][-1]["content"] == query + "\nGoals: [['On(cylinder_1, table)']]"
    # the few-shot examples are user/assistant pairs between the system prompt and the query
    roles = [m["role"] for m in first["messages"]]
    assert roles[0] == "system" and roles[-1] == "user"
    assert roles[1:-1] == ["user", "assistant"] * ((len(roles) - 2) // 2)
    assert all(m["content"].startswith("Goals: ") for m in first["messages"][2:-1:2])
    assert all(m["content"].startswith("Plans: ") for m in second["messages"][2:-1:2])

    # the transcript: every message sent and both replies
    transcript = run.proposer.transcript
    assert [m.role for m in transcript] == [*roles, "assistant", *roles, "assistant"]
    assert transcript[len(roles)].content.startswith("Goals: ")
    assert transcript[-1].content.startswith("Plans: ")


def test_temperature_and_seed_are_passed_through(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(goals(["On(mug_1, shelf_low)"]), Reply("Plans: []"))
    with pytest.raises(ProposerError):
        Run(PACKING_1, transitions_for, settings_for(server, temperature=0.7, seed=42))
    server.script(goals(["On(mug_1, shelf_low)"]), Reply("Plans: []"))
    with pytest.raises(ProposerError):
        Run(PACKING_1, transitions_for, settings_for(server, seed=None))
    sent = [(r["temperature"], r.get("seed", "absent")) for r in server.requests]
    assert sent == [(0.7, 42), (0.7, 42), (0.0, "absent"), (0.0, "absent")]


def test_the_users_instruction_is_sent_verbatim(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(goals(["On(mug_1, shelf_low)"]), plans(["Pick(mug_1, table)"]))
    Run(PACKING_1, transitions_for, settings_for(server), instruction="Tidy up the mug, please.")
    assert server.requests[0]["messages"][-1]["content"].startswith(
        "Instructions: Tidy up the mug, please.\n"
    )


def test_several_candidates_in_the_models_order(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(
        goals(["On(cylinder_1, table)"], ["On(cylinder_1, table)", "On(box_1, table)"]),
        plans(
            RETRIEVE,
            [
                "Pick(box_1, shelf_low)",
                "Place(box_1, table)",
                "Pick(cylinder_1, shelf_low)",
                "Place(cylinder_1, table)",
            ],
        ),
    )
    run = Run(RETRIEVAL_2, transitions_for, settings_for(server, candidates=2))
    assert [p.note for p in run.proposals] == ["candidate 1", "candidate 2"]
    assert run.proposals[1].goal == Goal.of(
        [fact("on(cylinder_1, table)"), fact("on(box_1, table)")]
    )
    assert "at most 2 goals" in server.requests[0]["messages"][0]["content"]


def test_place_into_the_bin_becomes_toss_and_on_a_container_inside(
    server: Loopback, transitions_for: Transitions
) -> None:
    # "On(mug_1, bin_1)" means inside in our domain; the model's Place into a bin is a toss
    server.script(
        goals(["On(mug_1, bin_1)"]),
        Reply("Plans: [['PICK(mug_1, table)', 'place(mug_1, bin_1)']]"),
    )
    run = Run(PACKING_1, transitions_for, settings_for(server), instruction="Throw away mug_1.")
    (proposal,) = run.proposals
    assert proposal.skeleton == skeleton("pick(mug_1, table)", "toss(mug_1, bin_1)")
    assert proposal.goal == Goal.of([fact("inside(mug_1, bin_1)")])
    assert proposal.reaches_goal and preconditions_hold(run.task, proposal.skeleton)
    assert "Goals: [['Inside(mug_1, bin_1)']]" in server.requests[1]["messages"][-1]["content"]


def test_pddl_style_and_line_style_answers(server: Loopback, transitions_for: Transitions) -> None:
    server.script(
        Reply("```\nGoals: ['(on mug_1 shelf_low)']\n```"),
        Reply("Here is the plan:\n1. (pick mug_1 table)\n2. (place mug_1 shelf_low)\n"),
    )
    run = Run(PACKING_1, transitions_for, settings_for(server))
    (proposal,) = run.proposals
    assert proposal.skeleton == skeleton("pick(mug_1, table)", "place(mug_1, shelf_low)")
    assert proposal.goal == Goal.of([fact("on(mug_1, shelf_low)")])


def test_open_and_close_a_drawer(server: Loopback, transitions_for: Transitions) -> None:
    server.script(
        goals(["On(cylinder_1, table)", "Closed(drawer_1)"]),
        plans(
            [
                "Pick(cylinder_1, drawer_1)",
                "Place(cylinder_1, table)",
                "Close(drawer_1)",
            ]
        ),
    )
    run = Run(DRAWER_1, transitions_for, settings_for(server))
    (proposal,) = run.proposals
    assert proposal.reaches_goal and validate(run.task, proposal.skeleton)[0]


# ----------------------------------------------------------------------------- dropped candidates
def test_a_plan_that_picks_the_blocked_object_first_is_dropped(
    server: Loopback, transitions_for: Transitions
) -> None:
    blocked_first = (
        "Pick(cylinder_1, shelf_low)",
        "Place(cylinder_1, table)",
        "Pick(box_1, shelf_low)",
        "Place(box_1, shelf_high)",
    )
    server.script(
        goals(["On(cylinder_1, table)"], ["On(cylinder_1, table)", "On(box_1, shelf_high)"]),
        plans(blocked_first, RETRIEVE),
    )
    run = Run(RETRIEVAL_2, transitions_for, settings_for(server))
    task = run.task
    assert not preconditions_hold(task, skeleton(*blocked_first))
    (proposal,) = run.proposals
    assert proposal.skeleton == skeleton(*RETRIEVE) and proposal.note == "candidate 2"
    ((dropped),) = run.proposer.dropped
    assert dropped.candidate.startswith("candidate 1: ") and dropped.proposer == "llm"
    assert dropped.reason == "step 1: pick(cylinder_1, shelf_low) is not applicable"


def test_unknown_objects_are_dropped_with_the_reason(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(
        goals(["On(ghost_1, table)"], ["On(cylinder_1, table)"]),
        plans(
            [
                "Pick(box_1, shelf_low)",
                "Place(box_1, counter)",
                "Pick(cylinder_1, shelf_low)",
                "Place(cylinder_1, table)",
            ]
        ),
    )
    run = Run(RETRIEVAL_2, transitions_for, settings_for(server))
    assert run.proposals == []
    assert run.reasons == [
        "On(ghost_1, table): unknown object 'ghost_1'",
        "place(box_1, counter): unknown object 'counter'",
    ]
    # only the valid goal was asked to be planned for
    assert server.requests[1]["messages"][-1]["content"].endswith(
        "Goals: [['On(cylinder_1, table)']]"
    )


@pytest.mark.parametrize(
    ("goal", "reason"),
    [
        ("Blocking(box_1, cylinder_1)", "'blocking' is not a goal predicate"),
        ("Holding(cylinder_1)", "'holding' is not a goal predicate"),
        ("Near(cylinder_1, table)", "'near' is not a goal predicate"),
        ("On(cylinder_1)", "on takes 2 arguments, got 1"),
        ("On(table, shelf_low)", "table is a fixed, not a movable"),
        ("On(cylinder_1, (table))", "cannot read"),
    ],
)
def test_invalid_goals_are_dropped_and_never_planned_for(
    goal: str, reason: str, server: Loopback, transitions_for: Transitions
) -> None:
    server.script(goals([goal]))
    run = Run(RETRIEVAL_2, transitions_for, settings_for(server))
    assert run.proposals == []
    ((dropped),) = run.proposer.dropped
    assert dropped.candidate.startswith("goal 1: ") and reason in dropped.reason
    assert len(server.requests) == 1  # no valid goal: no plan call


@pytest.mark.parametrize(
    ("plan", "reason"),
    [
        (["Fly(box_1)"], "fly(box_1): unknown action 'fly'; known: pick, place, toss"),
        (["Pick(box_1)", "Place(box_1, table)"], "pick takes 2 arguments, got 1"),
        (["Open(table)"], "open(table): table is a fixed, not a drawer"),
        (["Pick(box_1, shelf_low)"], "ends the plan without a place/toss"),
        (["Pick(box_1, table)", "Place(box_1, shelf_high)"], "step 1: pick(box_1, table) is not"),
        ([], "empty plan"),
    ],
)
def test_invalid_plans_are_dropped_with_the_reason(
    plan: list[str], reason: str, server: Loopback, transitions_for: Transitions
) -> None:
    server.script(goals(["On(cylinder_1, table)"]), plans(plan))
    run = Run(RETRIEVAL_2, transitions_for, settings_for(server))
    assert run.proposals == []
    ((dropped),) = run.proposer.dropped
    assert reason in dropped.reason, dropped


def test_plans_beyond_the_goals_and_goals_beyond_n_are_dropped(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(
        goals(["On(mug_1, shelf_low)"], ["On(mug_1, shelf_high)"]),
        plans(
            ["Pick(mug_1, table)", "Place(mug_1, shelf_low)"],
            ["Pick(mug_1, table)", "Place(mug_1, shelf_high)"],
        ),
    )
    run = Run(PACKING_1, transitions_for, settings_for(server, candidates=1))
    assert [p.skeleton for p in run.proposals] == [
        skeleton("pick(mug_1, table)", "place(mug_1, shelf_low)")
    ]
    assert run.reasons == [
        "more than the 1 goals asked for",
        "no goal at index 2 (1 goals were given)",
    ]


# ----------------------------------------------------------------------------- failures
@pytest.mark.parametrize(
    ("replies", "reason"),
    [
        (
            [Reply("I would rather not.")],
            "goal prediction: unreadable answer: no 'Goals:' list in the answer",
        ),
        (
            [Reply("Goals: [['On(mug_1, shelf_low)'")],
            "goal prediction: unreadable answer: the list after 'Goals:'",
        ),
        (
            [goals(["On(mug_1, shelf_low)"]), Reply("Plans: [[1]]")],
            "task planning: unreadable answer: item 1 of the list after 'Plans:' is not a list of "
            "strings",
        ),
        ([Reply(raw="<html>teapot</html>")], "goal prediction: the reply is not a chat completion"),
        ([Reply(status=401)], "goal prediction: http 401: scripted http 401"),
    ],
)
def test_malformed_answers_and_bad_replies_raise_proposer_error(
    replies: list[Reply], reason: str, server: Loopback, transitions_for: Transitions
) -> None:
    server.script(*replies)
    with pytest.raises(ProposerError, match="^" + reason.replace("[", r"\[").replace("(", r"\(")):
        Run(PACKING_1, transitions_for, settings_for(server, retries=3))
    assert len(server.requests) == len(replies)  # none of these is retried


def test_no_endpoint_raises_proposer_error(transitions_for: Transitions) -> None:
    with pytest.raises(ProposerError, match="no endpoint configured"):
        Run(PACKING_1, transitions_for, None)


def test_a_slow_reply_times_out_is_retried_then_fails(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.script(Reply(goals(["On(mug_1, shelf_low)"]).content, delay=2.0))
    server.default = Reply(goals(["On(mug_1, shelf_low)"]).content, delay=2.0)
    with pytest.raises(ProposerError, match=r"timed out after 0\.5 s \(2 tries\)"):
        Run(PACKING_1, transitions_for, settings_for(server, timeout=0.5, retries=1))
    assert len(server.requests) == 2
    start = time.perf_counter()
    proposer = build_proposer("llm", ProposerConfig(llm=settings_for(server, timeout=0.5)))
    task, bindings = task_and_bindings(PACKING_1)
    with pytest.raises(ProposerError):
        next(proposer.propose(task, bindings, transitions_for(PACKING_1)))
    assert time.perf_counter() - start < 1.9  # the client gave up, it did not wait 2 s
    errors = [m.content for m in proposer.transcript if m.role == "error"]
    assert errors == ["try 1/1: timed out after 0.5 s"]


def test_429_then_success_after_one_backoff(server: Loopback, transitions_for: Transitions) -> None:
    server.script(
        Reply(status=429),
        goals(["On(mug_1, shelf_low)"]),
        plans(["Pick(mug_1, table)", "Place(mug_1, shelf_low)"]),
    )
    run = Run(PACKING_1, transitions_for, settings_for(server, retries=2, backoff=0.25))
    assert len(run.proposals) == 1
    assert run.sleeps == [0.25]
    assert len(server.requests) == 3
    errors = [m.content for m in run.proposer.transcript if m.role == "error"]
    assert errors == ["try 1/3: http 429: scripted http 429"]


def test_500_every_time_fails_after_retries_plus_one_calls(
    server: Loopback, transitions_for: Transitions
) -> None:
    server.default = Reply(status=500)
    with pytest.raises(ProposerError, match=r"^goal prediction: http 500 after 4 tries$"):
        Run(PACKING_1, transitions_for, settings_for(server, retries=3, backoff=0.5))
    assert len(server.requests) == 4
    # a fresh run to read the proposer's record (the one above raised out of the constructor)
    proposer = build_proposer("llm", ProposerConfig(llm=settings_for(server, retries=3, backoff=1)))
    assert isinstance(proposer, LlmProposer)
    sleeps: list[float] = []
    proposer.sleep = sleeps.append
    task, bindings = task_and_bindings(PACKING_1)
    with pytest.raises(ProposerError):
        list(proposer.propose(task, bindings, transitions_for(PACKING_1)))
    assert sleeps == [1.0, 2.0, 4.0]
    assert [m.content for m in proposer.transcript if m.role == "error"] == [
        f"try {k}/4: http 500: scripted http 500" for k in range(1, 5)
    ]


def test_unreachable_endpoint_raises_proposer_error(transitions_for: Transitions) -> None:
    with Loopback() as closed:
        url = closed.url  # a port nobody listens on once the server has stopped
    settings = LlmSettings(url, "scripted", retries=1, backoff=0.0, timeout=5.0)
    with pytest.raises(ProposerError, match=r"cannot reach .* \(2 tries\)"):
        Run(PACKING_1, transitions_for, settings)


# ----------------------------------------------------------------------------- prompts
def test_describe_goal_phrases_an_instruction() -> None:
    assert (
        describe_goal(Goal.of([fact("on(cup_1, shelf_low)"), fact("on(mug_1, shelf_low)")]))
        == "Put cup_1 and mug_1 on shelf_low."
    )
    assert (
        describe_goal(Goal.of([fact("on(cup_1, table)"), fact("closed(drawer_1)")]))
        == "Bring cup_1 to the table and close drawer_1."
    )
    assert (
        describe_goal(Goal.of([fact("inside(a, bin_1)"), fact("on(b, shelf)"), fact("opened(d)")]))
        == "Put a in bin_1, put b on shelf and open d."
    )


def test_describe_scene_lists_the_papers_vocabulary_only() -> None:
    task, _ = task_and_bindings(RETRIEVAL_2)
    assert describe_scene(task, include_blocking=False) == (
        "Objects: ['cylinder_1', 'box_1', 'shelf_low', 'shelf_high', 'table', 'bin_1']\n"
        "Predicates: ['On(box_1, shelf_low)', 'On(cylinder_1, shelf_low)']"
    )
    drawer, _ = task_and_bindings(DRAWER_1)
    assert describe_scene(drawer, include_blocking=True).splitlines()[1] == (
        "Predicates: ['Inside(cylinder_1, drawer_1)', 'Opened(drawer_1)']"
    )


def test_blocking_is_described_only_when_the_scene_has_it(
    server: Loopback, transitions_for: Transitions
) -> None:
    for prompt in (goal_system_prompt, plan_system_prompt):
        assert "Blocking(a, b)" in prompt(3, blocking=True)
        assert "Blocking" not in prompt(3, blocking=False)
    assert "CANNOT Pick an object if it is blocked" in plan_system_prompt(3, blocking=True)
    text = plan_system_prompt(3, blocking=False)
    assert "Toss(a, b)" in text and "except a container" in text
    server.script(goals(["On(mug_1, shelf_low)"]), plans(["Pick(mug_1, table)"]))
    Run(PACKING_1, transitions_for, settings_for(server))  # packing: no Blocking fact
    sent = " ".join(m["content"] for r in server.requests for m in r["messages"])
    assert "Blocking" not in sent
