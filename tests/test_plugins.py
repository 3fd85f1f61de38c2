"""Extensions from other packages: the example proposer of docs/writing-a-proposer.md, installed
as a package of its own (metadata written here, no network), plans through `p2p plan`; broken
plugins are named in one line and the built-ins keep working."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import PROBLEMS, ROOT

PAGE = ROOT / "docs" / "writing-a-proposer.md"


def install(site: Path, name: str, module: str, code: str, points: str) -> None:
    """A package `name` with one module and its entry points, as pip would leave it."""
    (site / f"{module}.py").write_text(code)
    info = site / f"{module}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(points)


def p2p(site: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(site)}
    return subprocess.run(
        [sys.executable, "-m", "p2p_tamp", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=site,
        timeout=300,
    )


@pytest.mark.slow
@pytest.mark.sim
def test_the_documented_proposer_installed_from_its_own_package_plans(tmp_path: Path) -> None:
    page = PAGE.read_text()
    code = re.search(r"```python\n(.*?)```", page, re.S)
    assert code is not None
    assert len(code.group(1).splitlines()) <= 32  # the page promises a short example
    install(
        tmp_path,
        "my-proposers",
        "my_proposers",
        code.group(1),
        "[p2p_tamp.proposers]\nbfs = my_proposers:BreadthFirst\n",
    )
    install(tmp_path, "broken-plugin", "broken", "import no_such_module\n",
            "[p2p_tamp.proposers]\nbroken = broken:Nothing\n")  # fmt: skip
    install(tmp_path, "greedy-thief", "thief", "from p2p_tamp.proposers.pddl import PddlProposer\n",
            "[p2p_tamp.proposers]\npddl = thief:PddlProposer\n")  # fmt: skip
    helped = p2p(tmp_path, "plan", "--help")
    assert helped.returncode == 0 and "bfs" in helped.stdout and "broken" not in helped.stdout
    problem = str(PROBLEMS / "test" / "packing" / "packing-2-0.pddl")
    run = p2p(tmp_path, "plan", problem, "--proposer", "bfs", "--samples", "64", "--json")
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result["status"] == "solved" and result["plan"]["proposer"] == "bfs"
    assert result["plan"]["attempts"][0]["note"] == "depth 4"
    assert run.stderr.strip().splitlines() == [
        "p2p: warning: proposer plugin 'broken' (broken:Nothing, from broken-plugin): "
        "No module named 'no_such_module'; skipped",
        "p2p: warning: proposer plugin 'pddl' (thief:PddlProposer, from greedy-thief): "
        "proposer 'pddl' is already registered; skipped",
    ]
    builtin = p2p(tmp_path, "plan", problem, "--samples", "64", "--json")  # pddl: the built-in
    assert builtin.returncode == 0 and json.loads(builtin.stdout)["plan"]["proposer"] == "pddl"


SUITE_PLUGIN = """
from p2p_tamp.evaluation.suites import Cell, Suite

def _cells(options):
    return [Cell("points2plans", "pddl", ("pddl",), "packing", 1)]

TINY = Suite("tiny", "one packing cell", _cells)
"""


@pytest.mark.slow
@pytest.mark.sim
def test_a_suite_from_another_package_runs_through_p2p_evaluate(tmp_path: Path) -> None:
    install(
        tmp_path,
        "my-suites",
        "my_suites",
        SUITE_PLUGIN,
        "[p2p_tamp.suites]\ntiny = my_suites:TINY\n",
    )
    install(tmp_path, "wrong-suite", "wrong", "NOT_A_SUITE = 3\n",
            "[p2p_tamp.suites]\nwrong = wrong:NOT_A_SUITE\n")  # fmt: skip
    helped = p2p(tmp_path, "evaluate", "--help")
    assert helped.returncode == 0 and "tiny" in helped.stdout and "wrong" not in helped.stdout
    out = tmp_path / "run"
    run = p2p(tmp_path, "evaluate", "--suite", "tiny", "--trials", "1", "--workers", "0",
              "--samples", "64", "--out", str(out), "--json")  # fmt: skip
    assert run.returncode == 0, run.stderr
    trials = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert [t["cell"]["family"] + "-" + str(t["cell"]["objects"]) for t in trials] == ["packing-1"]
    assert "suite plugin 'wrong' (wrong:NOT_A_SUITE, from wrong-suite): 3 is not a" in run.stderr
