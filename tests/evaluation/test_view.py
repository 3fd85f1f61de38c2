"""The plan's 3D page: the points it carries are the observation's and the rollout's to float32
precision, through plan.json and `p2p view`; and, in a real browser (headless Chromium), it
loads without a JavaScript error, draws, and its own step control changes what it draws."""

from __future__ import annotations

import io
import json
import os
import re
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.cli import main
from p2p_tamp.evaluation.view import ViewData, view_data
from tests.conftest import PROBLEMS, ROOT

pytestmark = [pytest.mark.slow, pytest.mark.sim, pytest.mark.usefixtures("one_torch_thread")]

PROBLEM = PROBLEMS / "test" / "packing" / "packing-2-0.pddl"
SCREENSHOT = ROOT / "docs" / "view.png"  # the README's, rewritten with P2P_VIEW_SCREENSHOT=1


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    out = tmp_path_factory.mktemp("plan")
    code = main(["plan", str(PROBLEM), "--execute", "--samples", "64", "--out", str(out)])
    assert code == 0
    yield out


def embedded(page: str, name: str) -> object:
    found = re.search(rf"const {name} = (.*?);\n", page)
    assert found is not None
    return json.loads(found.group(1))


def test_the_page_carries_the_observation_and_the_rollout(planned: Path) -> None:
    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.optimise.cem import CemConfig
    from p2p_tamp.planner import Planner, PlannerConfig, load_planning_problem
    from p2p_tamp.planner.episode import run_episode
    from p2p_tamp.sim.robot import SimRobot

    planner = Planner(PlannerConfig(cem=CemConfig(samples=64, iterations=4, elites=16)))
    with SimRobot(load_problem_scene(PROBLEM)) as robot:
        episode = run_episode(planner, load_planning_problem(PROBLEM), robot, execute_plan=True)
        scene_map = robot.scene_map()
    result, execution = episode.plan, episode.execution
    stored = ViewData.from_dict(
        json.loads(json.dumps(view_data(result, execution, scene_map).to_dict()))
    )
    seen = [n for n, p in zip(result.names, result.present, strict=True) if p]
    assert list(stored.observed) == seen and stored.boxes == scene_map.boxes
    for i, name in enumerate(result.names):
        if name in stored.observed:
            np.testing.assert_array_equal(stored.observed[name], result.initial_points[i])
    assert len(stored.steps) == len(result.plan) == 2
    for step, predicted in zip(stored.steps, result.predicted, strict=True):
        for name, points in stored.observed.items():
            shift = np.float32(predicted.displacements.get(name, (0.0, 0.0, 0.0)))
            np.testing.assert_array_equal(step.predicted[name], points + shift)
        assert step.score == predicted.score
    assert execution is not None and stored.steps[-1].error == execution.steps[-1].error
    # plan.json → `p2p view` → the page's figure: the same float32 values
    assert main(["view", str(planned)]) == 0
    page = (planned / "plan.html").read_text()
    view = ViewData.from_dict(json.loads((planned / "plan.json").read_text())["view"])
    figure = embedded(page, "figure")
    assert isinstance(figure, dict)
    observed = {t["hovertext"]: t for t in figure["data"] if t["name"].endswith("(observed)")}
    for name, points in view.observed.items():
        got = np.float32([observed[name][a] for a in "xyz"]).T
        np.testing.assert_array_equal(got, points)
    last = figure["frames"][-1]["data"]
    moved = [t["hovertext"] for t in figure["data"] if t["name"].endswith("(predicted)")]
    assert moved and set(moved) <= set(view.observed)
    for name, trace in zip(moved, last[: len(moved)], strict=True):
        got = np.float32([trace[a] for a in "xyz"]).T
        np.testing.assert_array_equal(got, view.steps[-1].predicted[name])
    assert all(name in page for name in view.observed)
    assert os.path.getsize(planned / "plan.html") < 5_000_000


def test_p2p_view_names_what_is_wrong(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["view", str(tmp_path)]) == 2
    assert "no plan.json in it" in capsys.readouterr().err
    (tmp_path / "plan.json").write_text('{"status": "solved"}')
    assert main(["view", str(tmp_path)]) == 2
    assert "no 'view' in it" in capsys.readouterr().err


def chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.mark.skipif(chromium() is None, reason="no chromium (.ci/run installs Debian's)")
def test_the_page_in_a_real_browser(planned: Path) -> None:
    from PIL import Image
    from playwright.sync_api import sync_playwright

    page_file = planned / "plan.html"
    names = list(
        ViewData.from_dict(json.loads((planned / "plan.json").read_text())["view"]).observed
    )
    errors: list[str] = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(
            executable_path=chromium(),
            args=["--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader"],
        )
        page = browser.new_page(viewport={"width": 1200, "height": 800})
        page.on("pageerror", lambda error: errors.append(str(error)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.goto(page_file.as_uri())
        page.wait_for_function("window.planReady === true", timeout=120_000)
        plot = page.locator("#plan")
        first = plot.screenshot()
        page.focus("#step")
        page.keyboard.press("End")  # the page's own step control, to the last step
        page.wait_for_function(
            "document.getElementById('label').textContent.startsWith('after step 2')"
        )
        page.wait_for_timeout(1000)
        last = plot.screenshot()
        if os.environ.get("P2P_VIEW_SCREENSHOT"):
            page.screenshot(path=str(SCREENSHOT))
        text = page.content()
        browser.close()
    assert errors == []
    assert all(name in text for name in names)
    a = np.asarray(Image.open(io.BytesIO(first)).convert("L"), np.int16)
    b = np.asarray(Image.open(io.BytesIO(last)).convert("L"), np.int16)
    assert (a < 200).mean() > 0.01, "the 3D canvas drew nothing"
    assert (np.abs(a - b) > 30).mean() > 0.0005, "moving to the last step changed nothing"


def test_evaluate_writes_a_page_per_failed_trial(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A timeout too short to plan fails the trial: its page is written and the report links it."""
    code = main(["evaluate", "--suite", "packing", "--limit-methods", "points2plans", "--objects",
                 "1", "--trials", "1", "--workers", "0", "--timeout", "0.01", "--views", "failed",
                 "--out", str(tmp_path), "--json"])  # fmt: skip
    capsys.readouterr()
    assert code == 0
    (trial,) = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert not trial["success"] and trial["view"].startswith("views/")
    page = (tmp_path / trial["view"]).read_text()
    assert "packing-1-0: plan" in page and "mug_1" in page
    assert f"]({trial['view']})" in (tmp_path / "report.md").read_text()
