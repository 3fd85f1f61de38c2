"""Running `p2p` commands as a user would, cheaply: one driver process imports the CLI's
modules once and runs each command as `python -m p2p_tamp.cli` would (runpy, `__main__`) in a
fork of its own, with its own stdout, stderr and exit status, one after the other. Importing the
library (torch above all) takes most of a small `p2p` call's time on a 2-core machine.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tests.conftest import PROBLEMS

ROOT = PROBLEMS.parent

_DRIVER = r"""
import importlib, json, os, runpy, sys, traceback
jobs, folder, preload = json.loads(sys.argv[1]), sys.argv[2], json.loads(sys.argv[3])
# The CLI imports a command's module only when it runs, so what the commands load is named here
# and imported once, before the forks.
for module in ["p2p_tamp.cli", *preload]:
    importlib.import_module(module)
for i, argv in enumerate(jobs):
    pid = os.fork()
    if pid == 0:
        out = os.open(f"{folder}/{i}.out", os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        err = os.open(f"{folder}/{i}.err", os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
        os.dup2(out, 1)
        os.dup2(err, 2)
        sys.argv = ["p2p", *argv]
        code = 0
        try:  # what `python -m p2p_tamp.cli ARGV` does, exit status included
            runpy.run_module("p2p_tamp.cli", run_name="__main__", alter_sys=True)
        except SystemExit as stop:
            if stop.code is None or isinstance(stop.code, int):
                code = stop.code or 0
            else:
                print(stop.code, file=sys.stderr)
                code = 1
        except BaseException:
            traceback.print_exc()
            code = 1
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    _, status = os.waitpid(pid, 0)
    print(os.waitstatus_to_exitcode(status), flush=True)
"""

#: what `plan` and `detect` load when they run
PLANNING: tuple[str, ...] = (
    "p2p_tamp.cli.plan",
    "p2p_tamp.cli.detect",
    "p2p_tamp.planner.episode",
    "p2p_tamp.planner.plan",
    "p2p_tamp.language.goals",
)
#: what `generate`, `train`, `train-extent` and `eval-model` load when they run
PIPELINE: tuple[str, ...] = (
    "p2p_tamp.cli.generate",
    "p2p_tamp.cli.train",
    "p2p_tamp.cli.train_extent",
    "p2p_tamp.cli.eval_model",
    "p2p_tamp.data.generate",
    "p2p_tamp.training.trainer",
    "p2p_tamp.training.extent",
    "p2p_tamp.evaluation.model_eval",
)
#: variables that would configure the llm proposer; cleared so the tests see none
LLM_ENVIRONMENT = ("OPENAI_BASE_URL", "OPENAI_API_KEY", "OPENAI_MODEL", "P2P_LLM_MODEL")


@dataclass(frozen=True)
class Run:
    returncode: int
    stdout: str
    stderr: str


def p2p(*args: str, timeout: float = 300) -> Run:
    """One command in a process of its own, exactly as a user runs it."""
    out = subprocess.run(
        [sys.executable, "-m", "p2p_tamp.cli", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )
    return Run(out.returncode, out.stdout, out.stderr)


def p2p_many(
    commands: Sequence[Sequence[str]],
    folder: Path,
    preload: Sequence[str] = PLANNING,
    timeout: float = 600,
) -> list[Run]:
    """Each command in turn as `python -m p2p_tamp.cli COMMAND`, one import of `preload`
    shared by all (see above)."""
    folder.mkdir(parents=True, exist_ok=True)
    driver = subprocess.run(
        [sys.executable, "-c", _DRIVER, json.dumps([list(c) for c in commands]), str(folder),
         json.dumps(list(preload))],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
        env={k: v for k, v in os.environ.items() if k not in LLM_ENVIRONMENT},
    )  # fmt: skip
    assert driver.returncode == 0, driver.stderr
    codes = [int(line) for line in driver.stdout.split()]
    assert len(codes) == len(commands), driver.stderr
    return [
        Run(code, (folder / f"{i}.out").read_text(), (folder / f"{i}.err").read_text())
        for i, code in enumerate(codes)
    ]
