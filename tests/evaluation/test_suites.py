"""`p2p evaluate`: suite definitions, the shared success reading, and a tiny suite run end to end
(run, interrupt, resume: the same results.json modulo the documented wall-clock fields)."""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import pytest

from p2p_tamp.cli import evaluate
from p2p_tamp.cli.common import Parser
from p2p_tamp.data.problems import SPLIT_SEEDS, generate_problems, load_problem_scene
from p2p_tamp.evaluation.report import comparable, read_results
from p2p_tamp.evaluation.runner import (
    RUN_FILE,
    TRIALS_FILE,
    PlannerSettings,
    check_run_settings,
    read_trials,
    run_trials,
)
from p2p_tamp.evaluation.suites import (
    PACKING_METHODS,
    PLANNER_SKELETONS,
    SEARCH_SKELETONS,
    SHIPPED,
    Cell,
    SuiteOptions,
    check_suite,
    scenes_used,
    skeleton_budget,
    suite_names,
    trial_specs,
)
from p2p_tamp.evaluation.sweep import classify
from p2p_tamp.planner.episode import Episode
from p2p_tamp.planner.execution import check
from p2p_tamp.planner.plan import Planner, PlannerConfig
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.planner.records import PlanResult, PlanStatus, StageSeconds, StepOutcome
from p2p_tamp.sim.generate import GENERALIZATION_SHIFTS
from p2p_tamp.sim.robot import SimRobot
from p2p_tamp.symbolic.records import Goal
from tests.conftest import PROBLEMS, ROOT

TEST_PROBLEMS = PROBLEMS / "test"


def _parse(argv: list[str]) -> argparse.Namespace:
    parser = Parser(prog="p2p")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    evaluate.add(sub)
    args = parser.parse_args(["evaluate", *argv])
    args.argv = ["evaluate", *argv]
    return args


def test_every_method_sees_the_same_scenes_and_seeds(tmp_path: Path) -> None:
    options = SuiteOptions(trials=22, objects=(2, 3))
    specs = trial_specs("packing", options, TEST_PROBLEMS, tmp_path)
    assert len(specs) == len(PACKING_METHODS) * 2 * 22
    by_scene: dict[tuple[int, int], set[tuple[str, int]]] = {}
    for spec in specs:
        by_scene.setdefault((spec.cell.objects, spec.index), set()).add((spec.scene, spec.seed))
    assert all(len(v) == 1 for v in by_scene.values())  # one scene, one seed per (size, k)
    # Shipped for k < 20, generated under the run folder beyond.
    assert specs[0].scene == str(TEST_PROBLEMS / "packing" / "packing-2-0.pddl")
    assert [s.index for s in specs] == sorted(s.index for s in specs)
    late = [s for s in specs if s.index >= SHIPPED]
    assert late and all(s.scene.startswith(str(tmp_path / "scenes" / "packing")) for s in late)
    rows = scenes_used(specs)
    assert [(r["objects"], r["shipped"], r["generated"]) for r in rows] == [(2, 20, 2), (3, 20, 2)]
    # The seeds depend on the suite seed, not on the method.
    other = trial_specs(
        "packing", SuiteOptions(trials=1, objects=(2,), seed=1), TEST_PROBLEMS, tmp_path
    )
    assert other[0].seed != specs[0].seed


@pytest.mark.sim
def test_extra_scenes_continue_the_test_split_sequence(tmp_path: Path) -> None:
    """start=k draws problem k of the test split's sequence: k = 3 is the shipped packing-2-3,
    so k ≥ 20 are the held-out scenes after the shipped ones; a negative start is refused."""
    (made,) = generate_problems("packing", 2, SPLIT_SEEDS["test"], 1, tmp_path, start=3)
    shipped = TEST_PROBLEMS / "packing" / "packing-2-3"
    assert made.name == "packing-2-3" and made.index == 3
    assert made.pddl_path.read_text() == shipped.with_suffix(".pddl").read_text()
    assert made.scene_path.read_text() == Path(f"{shipped}.scene.json").read_text()
    with pytest.raises(ValueError, match="start"):
        generate_problems("packing", 2, SPLIT_SEEDS["test"], 1, tmp_path, start=-1)


def test_restrictions_and_suite_names(tmp_path: Path) -> None:
    options = SuiteOptions(trials=1, methods=("greedy", "oracle"), objects=(1,))
    cells = {s.cell for s in trial_specs("packing", options, TEST_PROBLEMS, tmp_path)}
    assert {c.method for c in cells} == {"greedy", "oracle"} and {c.objects for c in cells} == {1}
    feasibility = trial_specs(
        "feasibility", SuiteOptions(trials=1, objects=(2,)), TEST_PROBLEMS, tmp_path
    )
    assert {s.cell.feasibility_facts for s in feasibility} == {True, False}
    assert all(s.check_skeleton and s.cell.proposers == ("pddl",) for s in feasibility)
    proposers = trial_specs("proposers", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path)
    assert {s.cell.proposer for s in proposers} == {"pddl", "enumerate"}  # no llm endpoint
    sizes = {(s.cell.family, s.cell.objects) for s in proposers if s.cell.proposer == "enumerate"}
    assert {n for family, n in sizes if family == "packing"} == set(range(1, 7))
    closed = trial_specs("closed-loop", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path)
    assert {(s.cell.family, s.cell.objects, s.cell.closed_loop) for s in closed} == {
        (f, 4, c) for f in ("packing", "retrieval") for c in (False, True)
    }
    memory = trial_specs("memory", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path)
    assert {(s.cell.family, s.cell.objects, s.cell.occlusion) for s in memory} == {
        ("drawer", n, o) for n in (2, 3) for o in ("remember", "re-observe")
    }
    noise = {s.cell for s in trial_specs("noise", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path)}
    assert {(c.method, c.family, c.objects, c.mask_kernel, c.clean_masks) for c in noise} == {
        (m, "packing", 4, k, clean)
        for m in ("points2plans", "points2plans-delta")
        for k in (0, 5, 10)
        for clean in (False, True)
    }
    assert {
        "points2plans|pddl|packing-4|mask-kernel=5,chain=pddl+enumerate",
        "points2plans|pddl|packing-4|mask-kernel=5,clean-masks,chain=pddl+enumerate",
    } <= {c.key for c in noise}
    # --mask-kernels and --masks keep part of the noise suite, with the same cells' keys
    part = SuiteOptions(trials=1, methods=("points2plans",), kernels=(5, 10), masks=("given",))
    kept = {s.cell for s in trial_specs("noise", part, TEST_PROBLEMS, tmp_path)}
    assert {(c.mask_kernel, c.clean_masks) for c in kept} == {(5, False), (10, False)}
    assert kept < noise
    with pytest.raises(ValueError, match="restrict the noise suite"):
        trial_specs("packing", SuiteOptions(kernels=(5,)), TEST_PROBLEMS, tmp_path)
    with pytest.raises(ValueError, match="no cells left"):
        trial_specs("packing", SuiteOptions(objects=(7,)), TEST_PROBLEMS, tmp_path)
    with pytest.raises(ValueError, match="unknown suite"):
        check_suite("packin")
    cell = Cell("points2plans", "pddl", ("pddl",), "retrieval", 3, feasibility_facts=False)
    assert Cell.from_dict(json.loads(json.dumps(cell.to_dict()))) == cell
    assert cell.key == "points2plans|pddl|retrieval-3|no-feasibility-facts"


def test_every_suite_of_the_issue_is_built() -> None:
    assert set(suite_names()) == {
        "packing", "horizon", "proposers", "feasibility", "generalization", "noise",
        "retrieval", "memory", "closed-loop",
    }  # fmt: skip


def test_the_proposers_suite_lets_each_proposer_search_until_the_timeout() -> None:
    assert skeleton_budget("proposers", None) == SEARCH_SKELETONS
    assert skeleton_budget("packing", None) == skeleton_budget("horizon", None) == 4
    assert PlannerConfig().skeletons == PLANNER_SKELETONS
    assert skeleton_budget("proposers", 7) == skeleton_budget("packing", 7) == 7
    with pytest.raises(ValueError, match="unknown suite"):
        skeleton_budget("proposer", None)


def test_the_workers_share_planner_outcomes_except_where_planning_is_timed(
    tmp_path: Path,
) -> None:
    from p2p_tamp.evaluation.runner import PlannerSettings, planner_config

    def cache(*argv: str) -> str | None:
        args = _parse(["--out", str(tmp_path), *argv])
        return evaluate.planner_settings(args, tmp_path, None).plan_cache

    assert cache("--suite", "packing") == str(tmp_path / evaluate.PLAN_CACHE)
    assert cache("--suite", "retrieval") == str(tmp_path / evaluate.PLAN_CACHE)
    assert cache("--suite", "proposers") is None
    assert cache("--suite", "packing", "--no-plan-cache") is None
    spec = trial_specs("packing", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path)[0]
    config = planner_config(spec, PlannerSettings(plan_cache=str(tmp_path / "cache")))
    assert config.proposer.plan_cache == tmp_path / "cache"
    assert planner_config(spec, PlannerSettings()).proposer.plan_cache is None


def test_enumerate_searches_in_the_retrieval_suite() -> None:
    """Retrieval's enumerate cells get the search budget whatever the run's; pddl keeps it."""
    from p2p_tamp.evaluation.runner import PlannerSettings, planner_config

    specs = trial_specs("retrieval", SuiteOptions(trials=1), TEST_PROBLEMS, Path("unused"))
    budgets = {
        (s.cell.proposer, planner_config(s, PlannerSettings(skeletons=3)).skeletons) for s in specs
    }
    assert budgets == {("pddl", 3), ("enumerate", SEARCH_SKELETONS)}
    assert {s.cell.key for s in specs if s.cell.search} == {
        f"points2plans|enumerate|{task}|search"
        for task in ("retrieval-4", "multi-retrieval-4", "drawer-3")
    }


@pytest.mark.slow
@pytest.mark.sim
def test_enumerate_reaches_a_retrieval_goal_within_the_planners_budget() -> None:
    """retrieval-2-0 needs 4 actions; enumerate offers the goal-reaching sequences first
    (before, it offered the depth-2 sequences first and needed the search budget)."""
    path = TEST_PROBLEMS / "retrieval" / "retrieval-2-0.pddl"
    problem = load_planning_problem(path)
    with SimRobot(load_problem_scene(path)) as robot:
        observation = robot.observe()
    config = PlannerConfig(proposers=("enumerate",), skeletons=PLANNER_SKELETONS, seed=0)
    result = Planner(config, ROOT / "learned_models").plan(problem, observation)
    assert result.status is PlanStatus.SOLVED, result.message
    assert all(a.reaches_goal for a in result.attempts)
    assert len(result.plan) == 2  # two pick-and-places: the blocker, then the target


@pytest.mark.sim
def test_success_reading_of_hand_made_final_states() -> None:
    """One reading of an episode (sweep.classify over execute.check), as both commands count."""
    path = TEST_PROBLEMS / "packing" / "packing-1-0.pddl"
    problem, scene = load_planning_problem(path), load_problem_scene(path)
    name = scene.objects[0].name
    met = problem.with_goal(Goal.of(sorted(problem.true_geometric_facts())[:1]))
    solved = PlanResult(
        PlanStatus.SOLVED, problem.name, "greedy", (), (), 1.0, "pddl", (), (), (), StageSeconds()
    )

    def step(penetration: float = 0.0, fell: tuple[str, ...] = ()) -> StepOutcome:
        return StepOutcome("s", name, None, (0.0, 0.0, 0.0), None, penetration, fell, True)

    cases = {
        "goal met": (met, (step(),), (True, "")),
        "goal missed": (problem, (step(),), (False, "prediction")),
        "interpenetration": (met, (step(0.02),), (False, "execution")),
        "fallen": (met, (step(fell=(name,)),), (False, "execution")),
        "fallen, then placed again": (met, (step(fell=(name,)), step()), (True, "")),
    }
    with SimRobot(scene) as robot:  # the true final state is the scene as it stands
        for case, (goal_problem, steps, (success, failure)) in cases.items():
            execution = check(robot, goal_problem, steps)
            got = classify(Episode(solved, (), execution))
            assert (got[0], got[2]) == (success, failure), case
    for status, failure in (
        (PlanStatus.NO_SKELETON, "proposer"),
        (PlanStatus.INFEASIBLE, "optimiser"),
        (PlanStatus.TIMEOUT, "optimiser"),
    ):
        unplanned = Episode(replace(solved, status=status), (), None)
        assert classify(unplanned) == (False, status.value, failure)


def test_run_settings_must_match(tmp_path: Path) -> None:
    check_run_settings(tmp_path, {"suite": "packing", "seed": 0})
    check_run_settings(tmp_path, {"suite": "packing", "seed": 0})  # the same: resumes
    with pytest.raises(ValueError, match="seed: 0 → 1"):
        check_run_settings(tmp_path, {"suite": "packing", "seed": 1})


def test_a_line_cut_by_a_kill_is_ignored(tmp_path: Path) -> None:
    path = tmp_path / TRIALS_FILE
    path.write_text('{"suite": "packing", "cell": {"method"')
    assert read_trials(path) == {}


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The tiny packing suite run uninterrupted through the command, one spawned worker."""
    out = tmp_path_factory.mktemp("evaluate") / "tiny"
    args = _parse([*_TINY, "--workers", "1", "--out", str(out)])
    assert evaluate.run(args) == 0
    return out


_TINY = [
    "--suite", "packing", "--trials", "1", "--objects", "1",
    "--limit-methods", "greedy", "oracle", "--threads", "1",
    "--problems", str(TEST_PROBLEMS), "--model-dir", str(ROOT / "learned_models"),
]  # fmt: skip


@pytest.mark.slow
@pytest.mark.sim
def test_tiny_suite_end_to_end(tiny_run: Path) -> None:
    results = read_results(tiny_run)
    assert results["suite"] == "packing"
    assert [c["method"] for c in results["cells"]] == ["greedy", "oracle"]
    trials = results["trials"]
    assert len(trials) == 2 and len({(t["scene"], t["seed"]) for t in trials}) == 1
    for trial in trials:
        assert trial["status"] in {"solved", "infeasible", "timeout", "no-skeleton"}
        assert trial["success"] == (trial["failure"] == "")
        stages = {"perception", "proposing", "optimising", "total", "replanning"}
        assert set(trial["seconds"]) == stages
        assert trial["seconds"]["replanning"] == 0.0 and trial["replans"] == 0
    for cell in results["cells"]:
        low, high = cell["wilson95"]
        assert 0 <= low <= cell["success_rate"] <= high <= 1
    report = (tiny_run / "report.md").read_text()
    assert "p2p evaluate --suite packing" in report and "CPUs" in report
    assert (tiny_run / "packing.png").read_bytes()[:4] == b"\x89PNG"
    assert len((tiny_run / TRIALS_FILE).read_text().splitlines()) == 2
    assert json.loads((tiny_run / RUN_FILE).read_text())["suite"] == "packing"
    assert list((tiny_run / evaluate.PLAN_CACHE).glob("*.json"))  # the planner's outcomes


@pytest.mark.slow
@pytest.mark.sim
def test_interrupted_run_resumes_to_the_same_results(tiny_run: Path, tmp_path: Path) -> None:
    out = tmp_path / "resumed"
    specs = trial_specs(
        "packing", SuiteOptions(1, 0, ("greedy", "oracle"), (1,)), TEST_PROBLEMS, out
    )
    settings = PlannerSettings(str(ROOT / "learned_models"))
    # A run stopped after one trial (in this process), with the line a kill was writing.
    first = run_trials(specs, out, settings, workers=0, threads=1, stream=None, stop_after=1)
    assert first.ran == 1 and first.stopped
    with (out / TRIALS_FILE).open("a") as sink:
        sink.write('{"suite": "packing", "cell": ')
    # Let the command write run.json as the uninterrupted run did, then resume through it.
    (out / RUN_FILE).write_text((tiny_run / RUN_FILE).read_text())
    assert evaluate.run(_parse([*_TINY, "--workers", "0", "--out", str(out)])) == 0
    resumed = read_results(out)
    assert (resumed["run"]["ran"], resumed["run"]["reused"]) == (1, 1)
    assert comparable(resumed) == comparable(read_results(tiny_run))
    # Finished: a third invocation runs nothing and writes the same results.
    assert evaluate.run(_parse([*_TINY, "--workers", "0", "--out", str(out)])) == 0
    again = read_results(out)
    assert again["run"]["ran"] == 0 and comparable(again) == comparable(resumed)


@pytest.mark.slow
@pytest.mark.sim
def test_a_trial_past_the_shipped_scenes_draws_its_scene(tmp_path: Path) -> None:
    """Trial k = 20 needs a scene the catalogue does not ship: it is drawn into the run folder
    (once: a second run finds it) and planned with the kitchen domain."""
    options = SuiteOptions(trials=SHIPPED + 1, methods=("greedy",), objects=(1,))
    spec = trial_specs("packing", options, TEST_PROBLEMS, tmp_path)[-1]
    assert spec.index == SHIPPED
    settings = PlannerSettings(str(ROOT / "learned_models"))
    done = run_trials([spec], tmp_path, settings, workers=0, threads=1, stream=None)
    (record,) = done.records
    assert done.scenes_made == 1 and record.scene == spec.scene and Path(spec.scene).exists()
    assert record.status != "exception", record.error
    assert "index: 20" in Path(spec.scene).read_text() and "seed: 1" in Path(spec.scene).read_text()
    again = run_trials([spec], tmp_path, settings, workers=0, threads=1, stream=None)
    assert (again.ran, again.reused, again.scenes_made) == (0, 1, 0)


@pytest.mark.sim
def test_a_shifted_trial_draws_its_own_scene_under_the_shift(tmp_path: Path) -> None:
    """Generalization cells plan scene k of the test split redrawn under their shift, in their
    own folder, even for k < 20 (the shipped scene k is the unshifted one)."""
    specs = trial_specs("generalization", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path)
    assert {s.cell.shift for s in specs} == set(GENERALIZATION_SHIFTS)
    assert {s.cell.method for s in specs} == {"points2plans", "points2plans-delta"}
    views = next(s for s in specs if s.cell.shift == "views")
    assert not views.shipped and views.scene == str(
        tmp_path / "scenes" / "packing-views" / "packing-4-0.pddl"
    )
    settings = PlannerSettings(str(ROOT / "learned_models"), samples=32, iterations=1)
    done = run_trials([views], tmp_path, settings, workers=0, threads=1, stream=None)
    (record,) = done.records
    assert done.scenes_made == 1 and record.status != "exception", record.error
    shifted = json.loads(Path(views.scene).with_suffix(".scene.json").read_text())
    shipped = json.loads((TEST_PROBLEMS / "packing" / "packing-4-0.scene.json").read_text())
    assert shifted["objects"] == shipped["objects"] and shifted["camera"] != shipped["camera"]
    rows = scenes_used(specs)
    assert {(r["family"], r["shipped"], r["generated"]) for r in rows} == {
        (f"packing ({shift})", 0, 1) for shift in GENERALIZATION_SHIFTS
    }


def test_the_generalization_report_says_what_each_shift_changes(tmp_path: Path) -> None:
    """Each shifted family's scene row names the SceneShift fields it sets, and the report
    shows them with the note that the furniture comes from the map."""
    from p2p_tamp.evaluation.report import MAP_NOTE, report_markdown

    specs = trial_specs("generalization", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path)
    changes = {r["family"]: r["changes"] for r in scenes_used(specs)}
    assert changes["packing (views)"] == "camera_azimuth=30.0, camera_elevation=42.0"
    assert changes["packing (sizes)"] == "size_scale=1.3"
    assert len(changes) == len(GENERALIZATION_SHIFTS)
    unshifted = scenes_used(trial_specs("noise", SuiteOptions(trials=1), TEST_PROBLEMS, tmp_path))
    assert all("changes" not in r for r in unshifted)
    results = {
        "suite": "generalization",
        "run": {"command": "p2p evaluate --suite generalization"},
        "settings": {},
        "cells": [],
        "scenes": scenes_used(specs),
    }
    text = report_markdown(results)
    assert "| packing (views)-4 | `camera_azimuth=30.0, camera_elevation=42.0` |" in text
    assert MAP_NOTE in text


@pytest.mark.slow
@pytest.mark.sim
def test_report_only_writes_a_partial_report_of_a_stopped_run(
    tiny_run: Path, tmp_path: Path
) -> None:
    out = tmp_path / "stopped"
    specs = trial_specs(
        "packing", SuiteOptions(1, 0, ("greedy", "oracle"), (1,)), TEST_PROBLEMS, out
    )
    settings = PlannerSettings(str(ROOT / "learned_models"))
    run_trials(specs, out, settings, workers=0, threads=1, stream=None, stop_after=1)
    (out / RUN_FILE).write_text((tiny_run / RUN_FILE).read_text())
    args = _parse([*_TINY, "--workers", "2", "--out", str(out), "--report-only"])
    assert evaluate.run(args) == 0
    partial = read_results(out)
    assert len(partial["trials"]) == 1 and partial["run"]["planned"] == 2
    assert "--report-only" not in partial["run"]["command"]
    report = (out / "report.md").read_text()
    assert "partial run: 1 of 2 trials finished" in report and "on 2 workers" in report
    # A finished run's own results.json is only redrawn: its run record stays.
    finished = read_results(tiny_run)
    args = _parse([*_TINY, "--workers", "1", "--out", str(tiny_run), "--report-only"])
    assert evaluate.run(args) == 0
    assert read_results(tiny_run) == finished
    assert "partial run" not in (tiny_run / "report.md").read_text()


def test_an_interrupt_stops_the_run_with_the_finished_trials(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Ctrl-C in the second trial (in this process): the first is kept, the rest never run."""
    from p2p_tamp.evaluation import runner

    specs = trial_specs(
        "packing", SuiteOptions(2, 0, ("greedy", "oracle"), (1,)), TEST_PROBLEMS, tmp_path
    )
    started: list[str] = []

    def fake_run_one(spec: runner.TrialSpec, settings: PlannerSettings) -> runner.TrialRecord:
        started.append(spec.key)
        if len(started) == 2:
            raise KeyboardInterrupt
        return runner.TrialRecord(
            suite=spec.suite, cell=spec.cell, scene=spec.scene, index=spec.index,
            seed=spec.seed, status="solved", success=True, failure="", reason="success",
            score=1.0, steps=1, replans=0, proposer_used="pddl", seconds={}, wall_seconds=0.1,
        )  # fmt: skip

    monkeypatch.setattr(runner, "run_one", fake_run_one)
    monkeypatch.setattr(runner, "missing_scenes", lambda specs: [])
    progress = run_trials(specs, tmp_path, PlannerSettings(), workers=0, threads=1, stream=None)
    assert progress.interrupted and progress.stopped
    assert [r.key for r in progress.records] == started[:1] and len(specs) == 4
    assert list(read_trials(tmp_path / TRIALS_FILE)) == started[:1]


def test_an_interrupt_while_the_pool_waits_terminates_its_workers() -> None:
    """A second interrupt while close_pool waits for a running job: the worker is terminated
    and close_pool returns, instead of leaving the interpreter waiting for it at exit."""
    import multiprocessing
    import signal
    import time
    from concurrent.futures import ProcessPoolExecutor

    from p2p_tamp.evaluation.runner import close_pool

    pool = ProcessPoolExecutor(1, multiprocessing.get_context("spawn"))
    job = pool.submit(time.sleep, 120)
    while not job.running():
        time.sleep(0.05)
    workers = list(pool._processes.values())

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    signal.setitimer(signal.ITIMER_REAL, 1.0)
    try:
        close_pool(pool, abandon=False)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    from multiprocessing.connection import wait as wait_ready

    # The sentinel is ready once the worker has exited (is_alive() can race the pool's thread).
    assert wait_ready([worker.sentinel for worker in workers], 0) == [w.sentinel for w in workers]


@pytest.mark.slow
@pytest.mark.sim
def test_sigterm_stops_a_run_and_writes_the_partial_report(tmp_path: Path) -> None:
    """The command with one worker: SIGTERM once the first trial is written; the running one
    finishes and is kept, the others do not start, and the partial report is written."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "run"
    argv = [*_TINY, "--trials", "2", "--workers", "1", "--out", str(out)]
    command = subprocess.Popen(
        [sys.executable, "-m", "p2p_tamp.cli", "evaluate", *argv],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    trials = out / TRIALS_FILE
    deadline = time.monotonic() + 240
    while not (trials.exists() and trials.read_text().count("\n") >= 1):
        assert command.poll() is None and time.monotonic() < deadline
        time.sleep(0.2)
    os.kill(command.pid, signal.SIGTERM)
    _, stderr = command.communicate(timeout=240)
    assert command.returncode == 130, stderr
    results = read_results(out)
    finished = len(results["trials"])
    assert 1 <= finished < 4 and results["run"]["planned"] == 4
    assert finished == len(read_trials(trials))
    assert f"partial run: {finished} of 4 trials finished" in (out / "report.md").read_text()
    assert "stopping:" in stderr
