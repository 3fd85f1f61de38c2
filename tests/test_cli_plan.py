"""`p2p plan` and `p2p detect` as a user runs them: exit codes, one-line errors, --json, --out.

The bad-input cases run through one driver process (`tests.cli_driver.p2p_many`); the
successful `plan --execute` runs as a plain subprocess.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import pytest

from tests.cli_driver import Run, p2p, p2p_many
from tests.conftest import KITCHEN, PROBLEMS

ROOT = PROBLEMS.parent
PACKING = PROBLEMS / "test" / "packing" / "packing-1-0.pddl"  # mug_1: table -> shelf_low
DRAWER = PROBLEMS / "test" / "drawer" / "drawer-1-1.pddl"  # cylinder_1 shut in drawer_1


# ----------------------------------------------------------------------------- plan --execute
@dataclass(frozen=True)
class Executed:
    run: Run
    out: Path


@pytest.fixture(scope="module")
def executed(tmp_path_factory: pytest.TempPathFactory) -> Executed:
    out = tmp_path_factory.mktemp("plan-out") / "result"
    run = p2p("plan", str(PACKING), "--execute", "--json", "--threads", "1", "--out", str(out))
    return Executed(run, out)


@pytest.mark.slow
@pytest.mark.sim
def test_plan_execute_json_solves_and_succeeds(executed: Executed) -> None:
    run = executed.run
    assert run.returncode == 0, run.stderr
    assert len(run.stdout.strip().splitlines()) == 1  # exactly one JSON object
    payload = json.loads(run.stdout)
    assert payload["status"] == "solved"
    assert payload["plan"]["status"] == "solved" and payload["plan"]["problem"] == "packing-1-0"
    steps = payload["plan"]["plan"]
    assert [(s["primitive"], s["object"], s["target"]) for s in steps] == [
        ("pick_and_place", "mug_1", "shelf_low")
    ]
    assert payload["execution"]["success"] is True
    assert payload["execution"]["goal_missing"] == []
    assert ["on", ["mug_1", "shelf_low"]] in [
        [f["predicate"], f["args"]] for f in payload["execution"]["final_facts"]
    ]
    assert payload["replans"] == []


@pytest.mark.slow
@pytest.mark.sim
def test_plan_out_writes_plan_json_and_png(executed: Executed) -> None:
    assert executed.run.returncode == 0, executed.run.stderr
    payload = json.loads(executed.run.stdout)
    assert payload["out"] == str(executed.out)
    written = json.loads((executed.out / "plan.json").read_text())
    # plan.json is what --json printed, and the page's data (`p2p view` redraws from it)
    assert set(written["view"]["observed"]) == set(written["plan"]["names"])
    assert {k: v for k, v in written.items() if k != "view"} == {
        k: v for k, v in payload.items() if k != "out"
    }
    assert (executed.out / "plan.html").stat().st_size > 1_000_000
    png = (executed.out / "plan.png").read_bytes()
    assert png.startswith(b"\x89PNG\r\n\x1a\n") and len(png) > 1000


@pytest.mark.slow
@pytest.mark.sim
def test_plan_out_holds_the_detected_problem(executed: Executed) -> None:
    assert executed.run.returncode == 0, executed.run.stderr
    assert list(executed.out.glob("*.pddl")), sorted(p.name for p in executed.out.iterdir())


# ----------------------------------------------------------------------------- bad input
def _bad_inputs(tmp: Path) -> dict[str, tuple[list[str], str]]:
    """case -> (command, text the one error line must contain)."""
    alone = tmp / "alone" / "packing-1-0.pddl"  # without its scene file
    alone.parent.mkdir()
    shutil.copy(PACKING, alone)

    ghost = tmp / "ghost" / "packing-1-0.pddl"  # the goal names an object that does not exist
    ghost.parent.mkdir()
    text = PACKING.read_text()
    assert "(on mug_1 shelf_low)" in text
    ghost.write_text(text.replace("(on mug_1 shelf_low)", "(on ghost_1 shelf_low)"))
    shutil.copy(PACKING.with_name("packing-1-0.scene.json"), ghost.parent)

    outside = tmp / "outside" / "packing"  # a catalogue of a domain not shipped, none above
    outside.mkdir(parents=True)
    pantry = PACKING.read_text().replace("(:domain kitchen)", "(:domain pantry)")
    (outside / "packing-1-0.pddl").write_text(pantry)
    shutil.copy(PACKING.with_name("packing-1-0.scene.json"), outside)
    (tmp / "alone" / "pantry.pddl").write_text(pantry)
    elsewhere = tmp / "elsewhere"  # the pantry domain, not beside or above its problems
    elsewhere.mkdir()
    (elsewhere / "pantry.pddl").write_text(
        KITCHEN.read_text().replace("(domain kitchen)", "(domain pantry)")
    )
    shutil.copy(KITCHEN.with_name("kitchen.bindings.toml"), elsewhere / "pantry.bindings.toml")
    kitchen = tmp / "kitchen" / "packing"  # a kitchen catalogue with no domains/ above it
    kitchen.mkdir(parents=True)
    for name in ("packing-1-0.pddl", "packing-1-0.scene.json"):
        shutil.copy(PACKING.with_name(name), kitchen)

    models = tmp / "models"  # learned_models/ with a corrupt delta checkpoint
    (models / "delta").mkdir(parents=True)
    shutil.copy(ROOT / "learned_models" / "delta" / "config.json", models / "delta")
    (models / "delta" / "weights.pt").write_bytes(b"not a checkpoint\n" * 20)
    bare = tmp / "bare"  # learned_models/ with a delta checkpoint and no side decoders
    (bare / "delta").mkdir(parents=True)
    for name in ("config.json", "weights.pt"):
        shutil.copy(ROOT / "learned_models" / "delta" / name, bare / "delta")

    problem = str(PACKING)
    return {
        "unknown-method": (["plan", problem, "--method", "llm"], "invalid choice: 'llm'"),
        "unknown-proposer": (
            ["plan", problem, "--proposer", "nope"],
            "argument --proposer: invalid choice: 'nope'",
        ),
        "llm-without-endpoint": (
            ["plan", problem, "--proposer", "llm"],
            "the llm proposer needs a base URL (--llm-base-url or OPENAI_BASE_URL) and a model",
        ),
        "unparsable-goal-text": (["plan", problem, "--goal", "paint the mug red"], "paint"),
        "zero-samples": (["plan", problem, "--samples", "0"], "must be at least 1, got 0"),
        "missing-problem": (["plan", "missing.pddl"], "missing.pddl: file not found"),
        "no-scene": (
            ["plan", str(alone), "--domain", str(KITCHEN)],
            f"{alone.with_name('packing-1-0.scene.json')}: cannot read",
        ),
        "no-domain": (
            ["plan", str(alone.with_name("pantry.pddl"))],
            "no domains/pantry.pddl beside it or above, and no shipped domain 'pantry'",
        ),
        "negative-threads": (["plan", problem, "--threads", "-2"], "must be at least 0, got -2"),
        # 0 is allowed: with the extent decoder's true-size boxes no margin is needed
        "negative-clearance": (
            ["plan", problem, "--clearance", "-0.01"],
            "must be at least 0, got -0.01",
        ),
        "execute-an-observation": (
            ["plan", problem, "--observation", str(tmp), "--execute"],
            "--execute needs a simulator scene; --observation has nothing to execute on",
        ),
        "map-without-observation": (["plan", problem, "--map", "m.json"], "--map needs"),
        "missing-observation": (
            ["plan", problem, "--observation", str(tmp)],
            f"{tmp / 'observation.npz'}: not found",
        ),
        "corrupt-checkpoint": (
            ["plan", problem, "--model-dir", str(models)],
            f"{models / 'delta' / 'weights.pt'} is not a plain tensor file",
        ),
        "unknown-goal-object": (["plan", str(ghost), "--domain", str(KITCHEN)], "ghost_1"),
        # a checkpoint without an extent decoder, with the default extents (crop)
        "no-extent-decoder": (
            ["plan", problem, "--model-dir", str(bare)],
            "has no extent decoder (extent.json); train one with p2p train-extent --model "
            f"{bare / 'delta'}, or plan with --extents cloud",
        ),
        "no-interpenetration-decoder": (
            ["plan", problem, "--method", "points2plans-delta", "--constraints", "learned"],
            "has no interpenetration decoder (interpenetration.json), which --constraints "
            "learned and both read; train one with p2p train-interpenetration --model",
        ),
        "closed-loop-without-execute": (
            ["plan", problem, "--closed-loop"],
            "--closed-loop needs --execute",
        ),
        "detect-missing-problem": (["detect", "missing.pddl"], "missing.pddl: file not found"),
        "evaluate-no-domain": (
            _evaluate(outside.parent, tmp / "run-no-domain"),
            "every one of the 1 trials failed: "
            f"{outside / 'packing-1-0.pddl'}: no domains/pantry.pddl beside it or above",
        ),
        # raised in a sweep worker process and carried back whole
        "sweep-no-domain": (
            [*_sweep(outside.parent), "--workers", "1"],
            f"{outside / 'packing-1-0.pddl'}: no domains/pantry.pddl beside it or above",
        ),
    }


def _evaluate(problems: Path, out: Path) -> list[str]:
    return ["evaluate", "--suite", "packing", "--problems", str(problems), "--out", str(out),
            "--trials", "1", "--objects", "1", "--limit-methods", "greedy", "--workers", "0"]  # fmt: skip


def _sweep(problems: Path) -> list[str]:
    return ["sweep", "--family", "packing", "--objects", "1", "--problems", str(problems),
            "--method", "greedy"]  # fmt: skip


#: cases where argparse prints its usage before the error line
_USAGE_FIRST = {
    "unknown-method",
    "unknown-proposer",
    "zero-samples",
    "negative-threads",
    "negative-clearance",
}
#: cases where the progress bar of the trials that ran comes before it
_PROGRESS_FIRST = {"evaluate-no-domain"}


@dataclass(frozen=True)
class Batch:
    runs: dict[str, Run]
    needles: dict[str, str]


@pytest.fixture(scope="module")
def batch(tmp_path_factory: pytest.TempPathFactory) -> Batch:
    tmp = tmp_path_factory.mktemp("cli-inputs")
    cases = _bad_inputs(tmp)
    extra = {
        "json-bad-input": ["plan", "missing.pddl", "--json"],
        "detect-json": ["detect", str(DRAWER), "--json"],
        "help": ["plan", "--help"],
        "sweep-domain": [*_sweep(tmp / "kitchen"), "--domain", str(KITCHEN), "--json"],
        "sweep-shipped-domain": [*_sweep(tmp / "kitchen"), "--json"],
        "evaluate-domain": [
            *_evaluate(tmp / "outside", tmp / "run-domain"),
            "--domain",
            str(tmp / "elsewhere" / "pantry.pddl"),
            "--json",
        ],
    }
    names = [*cases, *extra]
    commands = [cases[n][0] for n in cases] + list(extra.values())
    runs = p2p_many(commands, tmp / "runs")
    return Batch(dict(zip(names, runs, strict=True)), {n: cases[n][1] for n in cases})


_CASES = (
    "unknown-method",
    "unknown-proposer",
    "zero-samples",
    "missing-problem",
    "no-scene",
    "no-domain",
    "corrupt-checkpoint",
    "unknown-goal-object",
    "no-extent-decoder",
    "closed-loop-without-execute",
    "detect-missing-problem",
    "llm-without-endpoint",
    "unparsable-goal-text",
    "sweep-no-domain",
    "negative-threads",
    "execute-an-observation",
    "map-without-observation",
    "missing-observation",
    "evaluate-no-domain",
)


@pytest.mark.slow
@pytest.mark.parametrize("case", _CASES)
def test_bad_input_exits_2_with_one_line_and_no_traceback(batch: Batch, case: str) -> None:
    run = batch.runs[case]
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    lines = run.stderr.splitlines()
    error_lines = [line for line in lines if line.startswith("p2p: error:")]
    assert len(error_lines) == 1, run.stderr
    assert batch.needles[case] in error_lines[0], error_lines[0]
    assert lines[-1] == error_lines[0]
    if case not in _USAGE_FIRST | _PROGRESS_FIRST:
        assert lines == error_lines, run.stderr  # one line, nothing else
    assert run.stdout == ""


@pytest.mark.slow
def test_plan_help_lists_the_registries_choices(batch: Batch) -> None:
    run = batch.runs["help"]  # also: the driver passes stdout and exit status 0 through
    assert run.returncode == 0 and run.stderr == ""
    assert run.stdout.startswith("usage: p2p plan")
    for word in ("--closed-loop", "--out", "points2plans-geo", "oracle", "enumerate"):
        assert word in run.stdout


@pytest.mark.slow
def test_bad_input_with_json_prints_one_json_object(batch: Batch) -> None:
    run = batch.runs["json-bad-input"]
    assert run.returncode == 2
    assert json.loads(run.stdout) == {
        "status": "bad-input",
        "error": "missing.pddl: file not found",
    }
    assert run.stderr.strip() == "p2p: error: missing.pddl: file not found"


@pytest.mark.slow
@pytest.mark.sim
def test_sweep_plans_a_catalogue_outside_the_repository_with_domain(batch: Batch) -> None:
    evaluated = batch.runs["evaluate-domain"]
    assert evaluated.returncode == 0, evaluated.stderr
    (cell,) = json.loads(evaluated.stdout)["cells"]
    assert (cell["trials"], cell["successes"]) == (1, 1)
    for case in ("sweep-domain", "sweep-shipped-domain"):
        run = batch.runs[case]
        assert run.returncode == 0, run.stderr
        result = json.loads(run.stdout)
        trials = [(t["problem"], t["reason"]) for t in result["per_problem"]]
        assert trials == [("packing-1-0", "success")], case


@pytest.mark.slow
@pytest.mark.sim
def test_detect_json(batch: Batch) -> None:
    run = batch.runs["detect-json"]
    assert run.returncode == 0, run.stderr
    payload = json.loads(run.stdout)
    assert payload["status"] == "ok" and payload["problem"] == "drawer-1-1"
    assert payload["model"] == "delta"
    assert {"facts", "missing", "spurious", "hidden", "precision", "recall"} <= set(payload)
    assert all(
        set(f) == {"fact", "probability"} and 0.0 < f["probability"] <= 1.0
        for f in payload["facts"]
    )
    # the drawer is shut: cylinder_1 cannot be seen, so its fact cannot be detected
    assert payload["hidden"] == ["cylinder_1"]
    assert "inside(cylinder_1, drawer_1)" in payload["missing"]
    # missing / spurious are the differences between the detected facts and the :init's
    init = {
        _call(line.strip())
        for line in DRAWER.read_text().split("(:init")[1].split("(:goal")[0].splitlines()
        if line.strip().startswith(("(on ", "(inside ", "(blocking ", "(opened ", "(closed "))
    }
    detected = {f["fact"] for f in payload["facts"]}
    assert set(payload["missing"]) == init - detected
    assert set(payload["spurious"]) == detected - init
    matched = len(init & detected)
    assert payload["recall"] == pytest.approx(matched / len(init))
    if detected:
        assert payload["precision"] == pytest.approx(matched / len(detected))


def _call(pddl: str) -> str:
    """ "(on a b)" -> "on(a, b)", as the facts are printed."""
    name, *args = pddl.strip("()").split()
    return f"{name}({', '.join(args)})"
