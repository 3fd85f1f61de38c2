"""The whole path with the llm proposer first: point clouds → detected facts → the prompts (to a
real HTTP endpoint on 127.0.0.1 with scripted answers) → validation → CEM over the shipped
model → a plan; and the planner's fallback to pddl when the endpoint keeps failing."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest
import torch

import p2p_tamp.proposers.llm  # noqa: F401  (registers "llm")
from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.language.endpoint import LlmSettings
from p2p_tamp.optimise.cem import CemConfig
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.planner.records import PlanResult, PlanStatus
from p2p_tamp.proposers.base import ProposerConfig
from p2p_tamp.sim.robot import SimRobot
from tests.conftest import PROBLEMS
from tests.language.loopback import Loopback, Reply

PACKING = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"  # mug_1: table -> shelf_low
MODELS = PROBLEMS.parent / "learned_models"

pytestmark = [pytest.mark.slow, pytest.mark.sim]


@pytest.fixture(scope="module", autouse=True)
def _one_thread() -> Iterator[None]:
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # the machine's cores are shared
    yield
    torch.set_num_threads(threads)


def plan_with(settings: LlmSettings) -> PlanResult:
    config = PlannerConfig(
        proposers=("llm", "pddl", "enumerate"),
        proposer=ProposerConfig(llm=settings),
        skeletons=2,
        cem=CemConfig(samples=64, iterations=2, elites=8),
    )
    problem = load_planning_problem(PACKING)
    with SimRobot(load_problem_scene(PACKING)) as robot:
        return Planner(config, MODELS).plan(problem, robot.observe())


def test_the_llm_plan_is_optimised_and_returned() -> None:
    with Loopback(
        [
            Reply("Goals: [['On(mug_1, shelf_low)']]"),
            Reply("Plans: [['Pick(mug_1, table)', 'Place(mug_1, shelf_low)']]"),
        ]
    ) as server:
        result = plan_with(LlmSettings(server.url, "scripted", retries=0, timeout=10.0))
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.proposer == "llm"
    assert [(s.primitive, s.object, s.target) for s in result.plan] == [
        ("pick_and_place", "mug_1", "shelf_low")
    ]
    assert result.attempts[0].proposer == "llm" and result.attempts[0].note == "candidate 1"
    # the prompts saw the detected state: the mug on the table
    first = server.requests[0]["messages"][-1]["content"]
    assert "'On(mug_1, table)'" in first and "Instructions: Put mug_1 on shelf_low." in first
    log = result.proposer_log
    assert log.fallbacks == () and log.dropped == ()
    roles = [m.role for m in log.transcript]
    assert roles.count("assistant") >= 2 and roles[0] == "system" and "error" not in roles
    assert log.transcript[-1].content.startswith("Plans: ")


def test_a_failing_endpoint_falls_back_to_pddl() -> None:
    with Loopback(default=Reply(status=500)) as server:
        result = plan_with(LlmSettings(server.url, "scripted", retries=1, backoff=0.0))
    assert len(server.requests) == 2  # one try and one retry, then the planner moved on
    assert result.status is PlanStatus.SOLVED, result.message
    assert result.proposer == "pddl"
    assert [(s.primitive, s.object, s.target) for s in result.plan] == [
        ("pick_and_place", "mug_1", "shelf_low")
    ]
    assert [str(f) for f in result.proposer_log.fallbacks] == [
        "the llm proposer failed: goal prediction: http 500 after 2 tries; fell back to pddl"
    ]
    errors = [m.content for m in result.proposer_log.transcript if m.role == "error"]
    assert errors == [
        "try 1/2: http 500: scripted http 500",
        "try 2/2: http 500: scripted http 500",
    ]


def test_an_endpoint_that_never_answers_leaves_the_fallback_its_time() -> None:
    """The llm proposer's calls and retries keep within its share of the planning timeout (a
    third of it, first of three proposers): the pddl proposer then plans, and the call returns
    within the timeout."""
    config = PlannerConfig(
        proposers=("llm", "pddl", "enumerate"),
        skeletons=2,
        cem=CemConfig(samples=64, iterations=2, elites=8),
        timeout=15.0,
    )
    problem = load_planning_problem(PACKING)
    with SimRobot(load_problem_scene(PACKING)) as robot:
        observation = robot.observe()
    with Loopback(default=Reply("never sent", delay=600.0)) as server:
        llm = LlmSettings(server.url, "silent", retries=3, timeout=60.0, backoff=0.0)
        planner = Planner(replace(config, proposer=ProposerConfig(llm=llm)), MODELS)
        start = time.monotonic()
        result = planner.plan(problem, observation)
        seconds = time.monotonic() - start
    assert result.status is PlanStatus.SOLVED and result.proposer == "pddl", result.message
    assert seconds < 15.0, seconds
    (fallback,) = result.proposer_log.fallbacks
    assert (fallback.proposer, fallback.next) == ("llm", "pddl")
    assert fallback.reason.startswith("failed: goal prediction:") and "timed out" in fallback.reason


def test_a_fallback_is_never_silent(capsys: pytest.CaptureFixture[str]) -> None:
    """Every goal the model predicts is dropped by validation: the plan comes from pddl, and
    stderr and --json say that the llm proposer gave none, and why."""
    from p2p_tamp.cli import main

    with Loopback(default=Reply("Goals: [['Blocking(mug_1, shelf_low)']]")) as server:
        args = ["--llm-base-url", server.url, "--llm-model", "scripted", "--llm-retries", "0"]
        code = main(["plan", str(PACKING), "--proposer", "llm", "--samples", "64", "--json", *args])
    printed = capsys.readouterr()
    assert code == 0
    payload = json.loads(printed.out)
    assert payload["plan"]["proposer"] == "pddl"
    reason = (
        "offered no skeleton (1 candidate dropped; the first, goal 1: ['Blocking(mug_1, "
        "shelf_low)']: Blocking(mug_1, shelf_low): 'blocking' is not a goal predicate; goals "
        "use on, inside, opened, closed)"
    )
    assert payload["fallbacks"] == [{"proposer": "llm", "reason": reason, "next": "pddl"}]
    assert f"p2p plan: warning: the llm proposer {reason}; fell back to pddl" in printed.err


def test_evaluate_names_the_endpoint_and_records_each_trials_fallbacks(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from p2p_tamp.cli import main

    with Loopback(default=Reply("I would rather not.")) as server:
        code = main(["evaluate", "--suite", "retrieval", "--limit-proposers", "llm", "--objects",
                     "3", "--trials", "1", "--workers", "0", "--samples", "64", "--out",
                     str(tmp_path), "--llm-base-url", server.url, "--llm-model", "scripted",
                     "--llm-retries", "0", "--json"])  # fmt: skip
    capsys.readouterr()
    assert code == 0
    report = (tmp_path / "report.md").read_text()
    assert f"llm: model 'scripted' at {server.url}, which lists scripted (owned by loopback)" in (
        report
    )
    trials = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert {t["cell"]["family"] for t in trials} == {"retrieval", "multi-retrieval", "drawer"}
    for trial in trials:
        assert trial["proposer_used"] in ("pddl", "")
        assert trial["fallbacks"][0] == (
            "the llm proposer failed: goal prediction: unreadable answer: no 'Goals:' list in the "
            "answer; fell back to pddl"
        )
