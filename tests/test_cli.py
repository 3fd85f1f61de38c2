"""The `p2p` command end to end, as a user runs it: exit codes, one-line errors, --json."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import KITCHEN, PROBLEMS


def p2p(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "p2p_tamp.cli", *args], capture_output=True, text=True, timeout=120
    )


def test_check_domain_prints_types_predicates_actions_bindings() -> None:
    out = p2p("check-domain", str(KITCHEN), str(PROBLEMS / "test" / "drawer" / "drawer-1-1.pddl"))
    assert out.returncode == 0, out.stderr
    for word in (
        "types:",
        "predicates:",
        "blocking(",
        "actions:",
        "pick(",
        "bindings:",
        "pick_and_place",
    ):
        assert word in out.stdout
    assert out.stderr == ""


def test_check_domain_json() -> None:
    out = p2p("check-domain", str(KITCHEN), "--json")
    payload = json.loads(out.stdout)
    assert payload["status"] == "ok"
    assert set(payload["actions"]) == {"pick", "place", "toss", "open", "close"}
    assert payload["bindings"]["open"].startswith("open")


def test_solve_symbolic_json_plan_validates() -> None:
    problem = PROBLEMS / "test" / "retrieval" / "retrieval-3-1.pddl"  # box_1 behind two cups
    out = p2p("solve-symbolic", str(KITCHEN), str(problem), "--json")
    assert out.returncode == 0, out.stderr
    payload = json.loads(out.stdout)
    assert payload["status"] == "solved" and payload["valid"] is True
    assert payload["plan"][-1] == "place(box_1, table)"


def test_solve_symbolic_human_output() -> None:
    # cylinder_1 in a closed drawer
    args = ("solve-symbolic", str(KITCHEN), str(PROBLEMS / "test" / "drawer" / "drawer-1-1.pddl"))
    out = p2p(*args, "--planner", "pyperplan")
    assert out.returncode == 0
    assert "validation: valid" in out.stdout and "open(drawer_1)" in out.stdout


def test_infeasible_exits_1(tmp_path: Path) -> None:
    problem = tmp_path / "stuck.pddl"
    problem.write_text(
        "(define (problem stuck) (:domain kitchen) (:objects a b - movable s t - fixed)\n"
        "(:init (hand-empty) (on a s) (on b s) (blocking a b) (blocking b a))\n"
        "(:goal (and (on a t))))\n"
    )
    out = p2p("solve-symbolic", str(KITCHEN), str(problem), "--json")
    assert out.returncode == 1
    assert json.loads(out.stdout)["status"] == "infeasible"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (("solve-symbolic", str(KITCHEN), "missing.pddl"), "missing.pddl: file not found"),
        (("check-domain", "nope.pddl"), "nope.pddl: file not found"),
        (("solve-symbolic", str(KITCHEN), str(KITCHEN)), str(KITCHEN)),
        (("solve-symbolic", str(KITCHEN), "x.pddl", "--timeout", "-1"), "must be positive"),
        (("solve-symbolic", str(KITCHEN), "x.pddl", "--planner", "lama"), "invalid choice"),
        (
            (
                "make-problems",
                "--task",
                "retrieval",
                "--objects",
                "3",
                "--out",
                "x",
                "--shelf-depth",
                "0.2",
                "0.24",
            ),
            "for --task packing only, not retrieval",
        ),
        (
            (
                "make-problems",
                "--task",
                "packing",
                "--objects",
                "3",
                "--out",
                "x",
                "--packing-fill",
                "0.7",
                "0.6",
            ),
            "packing_fill: need 0 < low ≤ high < 1",
        ),
    ],
)
def test_bad_input_exits_2_with_one_line_and_no_traceback(
    args: tuple[str, ...], needle: str
) -> None:
    out = p2p(*args)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    error_lines = [line for line in out.stderr.splitlines() if line.startswith("p2p: error:")]
    assert len(error_lines) == 1 and needle in error_lines[0]


def test_bad_bindings_exit_2(tmp_path: Path) -> None:
    domain = tmp_path / "kitchen.pddl"
    domain.write_text(KITCHEN.read_text())
    (tmp_path / "kitchen.bindings.toml").write_text(
        '[actions.fly]\nprimitive = "open"\nobject = "d"\n'
    )
    out = p2p("check-domain", str(domain))
    assert out.returncode == 2
    assert "kitchen.bindings.toml:1: actions.fly: unknown action" in out.stderr


def test_every_command_module_registers_the_command_it_is_listed_under() -> None:
    from p2p_tamp.cli import COMMANDS, build_parser

    parser = build_parser()
    registered = next(a for a in parser._actions if a.dest == "command").choices
    assert registered is not None and list(registered) == list(COMMANDS)
    for name in COMMANDS:
        alone = next(a for a in build_parser(name)._actions if a.dest == "command").choices
        assert alone is not None and list(alone) == [name]


def test_a_light_command_and_the_listing_start_without_torch_or_the_planners() -> None:
    script = (
        "import sys; from p2p_tamp.cli import build_parser; build_parser('goal'); build_parser(); "
        "print(' '.join(m for m in ('torch', 'pybullet', 'pddlgym', 'openai') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == ""


def test_unknown_command_lists_every_command() -> None:
    out = p2p("fly")
    assert out.returncode == 2
    assert "invalid choice: 'fly'" in out.stderr and "evaluate" in out.stderr
