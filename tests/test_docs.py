"""The READMEs, the docs and the committed reports: every relative link resolves, and no machine
path is named."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import MACHINE_PATH, ROOT

DOCS = [
    ROOT / "README.md",
    ROOT / "docs" / "results" / "README.md",
    ROOT / "docs" / "planning-history.md",
    ROOT / "docs" / "writing-a-proposer.md",
    ROOT / "learned_models" / "README.md",
    *sorted((ROOT / "docs" / "results").glob("*/report.md")),
]
_LINK = re.compile(r"\]\(([^)\s]+)\)")


def relative_links(text: str) -> list[str]:
    """Link targets of a Markdown text that point into the repository (no URL, no anchor-only)."""
    targets = (m.group(1).split("#")[0] for m in _LINK.finditer(text))
    return [t for t in targets if t and "://" not in t and not t.startswith("mailto:")]


def test_relative_links_finds_only_repository_targets() -> None:
    text = "[a](docs/x.md) [b](https://example.org/y) [c](#section) [d](../e.png#top)"
    assert relative_links(text) == ["docs/x.md", "../e.png"]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(doc: Path) -> None:
    text = doc.read_text()
    missing = [t for t in relative_links(text) if not (doc.parent / t).exists()]
    assert not missing, f"{doc.relative_to(ROOT)} links to missing files: {missing}"
    assert not MACHINE_PATH.search(text), f"{doc.relative_to(ROOT)} names a machine path"


def readme_block(after: str) -> str:
    """The first ```python block of the README after the line `after`."""
    text = (ROOT / "README.md").read_text()
    start = text.index("```python\n", text.index(after)) + len("```python\n")
    return text[start : text.index("```", start)]


@pytest.mark.slow
@pytest.mark.sim
def test_the_readme_observation_example_plans(tmp_path: Path) -> None:
    """The example plans from files written by `p2p observe` (here: the same call in Python),
    run in a folder of its own holding a copy of packing-4-0 as task.pddl."""
    import subprocess
    import sys

    from p2p_tamp.data.problems import load_problem_scene
    from p2p_tamp.perception.observation import save_observation
    from p2p_tamp.sim.robot import SimRobot

    with SimRobot(load_problem_scene(ROOT / "problems/test/packing/packing-4-0.pddl")) as robot:
        save_observation(robot.observe_clouds(), tmp_path / "obs")
    (tmp_path / "task.pddl").write_text(
        (ROOT / "problems/test/packing/packing-4-0.pddl").read_text()
    )
    code = readme_block("From Python, in three lines, on a task file of your own")
    assert len([line for line in code.splitlines() if line.strip()]) == 3
    check = "\nassert result.status.value == 'solved', result.message\nprint(len(result.plan))\n"
    run = subprocess.run(
        [sys.executable, "-c", code + check], capture_output=True, text=True, cwd=tmp_path
    )
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "4"  # four pick-and-places onto the shelf
