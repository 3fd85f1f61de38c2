"""Installed like any package: the wheel (not an editable install) in a fresh environment finds
the shipped domain, checkpoints and test catalogue from any working directory."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import PROBLEMS, ROOT


def run(*command: str | Path, cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess[str]:
    # without PYTHONPATH: a checkout on it would be imported instead of the wheel
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run(
        [str(c) for c in command], capture_output=True, text=True, cwd=cwd, timeout=timeout, env=env
    )
    assert done.returncode == 0, f"{command}: {done.stderr[-2000:]}"
    return done


@pytest.mark.slow
@pytest.mark.sim
def test_the_wheel_plans_a_shipped_problem_from_another_folder(tmp_path: Path) -> None:
    run(sys.executable, "-m", "pip", "wheel", ROOT, "--no-deps", "-q", "-w", "dist", cwd=tmp_path)
    (wheel,) = (tmp_path / "dist").glob("p2p_tamp-*.whl")
    # The dependencies are this environment's (a fresh one would download torch and the
    # rest); the package itself is the wheel's, installed into the new environment.
    run(sys.executable, "-m", "venv", "--system-site-packages", "env", cwd=tmp_path)
    python = tmp_path / "env" / "bin" / "python"
    run(python, "-m", "pip", "install", "--no-deps", "-q", wheel, cwd=tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for name in ("packing-1-0.pddl", "packing-1-0.scene.json"):
        shutil.copy(PROBLEMS / "test" / "packing" / name, elsewhere)
    where = run(
        python,
        "-c",
        "import p2p_tamp, p2p_tamp.shipped as s; print(p2p_tamp.__file__); "
        "print(sorted(p.name for p in s.MODELS.iterdir())); print(s.test_problems()); "
        "print(sorted(p.name for p in (s.MODELS / 'delta').glob('extent.*'))); "
        "print(sorted(p.name for p in (s.MODELS / 'delta').glob('interpenetration.*')))",
        cwd=elsewhere,
    ).stdout.splitlines()
    site = tmp_path / "env" / "lib"
    assert Path(where[0]).is_relative_to(site), where  # the wheel's copy, not the checkout
    assert where[1] == "['absolute', 'delta', 'erd', 'pairwise']"
    assert Path(where[2]).is_relative_to(site) and Path(where[2], "packing").is_dir()
    assert where[3] == "['extent.json', 'extent.pt']"  # --extents learned works installed
    assert where[4] == "['interpenetration.json', 'interpenetration.pt']"  # --constraints learned
    p2p = tmp_path / "env" / "bin" / "p2p"
    planned = run(p2p, "plan", "packing-1-0.pddl", "--execute", "--json", cwd=elsewhere)
    payload = json.loads(planned.stdout)
    assert payload["status"] == "solved" and payload["execution"]["success"], payload
    assert payload["plan"]["method"] == "points2plans"


def test_reports_name_the_shipped_checkpoints_by_the_repository_name(tmp_path: Path) -> None:
    """However the shipped folder is reached (the package's link, the checkout's folder), a
    report names it `learned_models`; another folder as given."""
    from p2p_tamp.shipped import MODELS, models_name

    assert models_name(MODELS) == models_name(ROOT / "learned_models") == "learned_models"
    assert models_name(str(MODELS)) == "learned_models"
    assert models_name(tmp_path) == str(tmp_path)
