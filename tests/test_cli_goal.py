"""`p2p goal`: a goal in plain words as the PDDL goal over a problem's objects, and the held-out
score of a phrasing file; run in-process through `p2p_tamp.cli.main`."""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import pytest

from p2p_tamp.cli import main
from p2p_tamp.symbolic.pddl import load_task
from tests.conftest import KITCHEN, PROBLEMS

# mug_1 (purple), mug_2 (blue), cup_1 (grey) on the table; goal: all three on shelf_low.
PACKING = PROBLEMS / "test" / "packing" / "packing-3-0.pddl"
# cylinder_1 in drawer_1; goal: it on the table, the drawer closed.
DRAWER = PROBLEMS / "test" / "drawer" / "drawer-1-0.pddl"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def own_goal(path: Path) -> list[str]:
    return [f.pddl() for f in sorted(load_task(KITCHEN, path).goal().facts)]


@pytest.mark.parametrize(
    ("path", "text"),
    [
        (PACKING, "move the two mugs and the cup onto the lowest shelf"),
        (DRAWER, "fetch the cylinder out of the drawer and shut the drawer afterwards"),
    ],
)
def test_goal_json_is_the_problems_own_goal(
    capsys: pytest.CaptureFixture[str], path: Path, text: str
) -> None:
    code, out, err = run(capsys, "goal", str(path), text, "--json")
    assert code == 0 and err == ""
    assert json.loads(out) == {
        "status": "ok",
        "problem": path.stem,
        "goal": own_goal(path),
    }
    assert out.count("\n") == 1  # one JSON object, one line


def test_goal_human_output(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(
        capsys, "goal", str(PACKING), "move the two mugs and the cup onto the lowest shelf"
    )
    assert code == 0
    assert out == "(:goal (and " + " ".join(own_goal(PACKING)) + "))\n"


def test_another_goal_over_the_problems_objects(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "goal", str(PACKING), "put the grey cup on the high shelf", "--json")
    assert code == 0
    assert json.loads(out)["goal"] == ["(on cup_1 shelf_high)"]


@pytest.mark.parametrize("json_flag", [False, True])
def test_unreadable_text_exits_2_with_one_error_line(
    capsys: pytest.CaptureFixture[str], json_flag: bool
) -> None:
    argv = ["goal", str(PACKING), "paint the cup red", *(["--json"] if json_flag else [])]
    code, out, err = run(capsys, *argv)
    assert code == 2
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith("p2p: error: ")
    assert "paint the cup red" in lines[0] and "accepted forms" in lines[0]
    if json_flag:
        payload = json.loads(out)
        assert payload["status"] == "bad-input"
        assert payload["error"] == lines[0].removeprefix("p2p: error: ")
    else:
        assert out == ""


def test_an_unknown_object_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "goal", str(PACKING), "put the bowl on the low shelf")
    assert code == 2 and out == ""
    assert len(err.splitlines()) == 1 and err.startswith("p2p: error: ")


def test_goal_without_text_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "goal", str(PACKING))
    assert code == 2
    assert err == "p2p: error: p2p goal needs PROBLEM and TEXT (or --heldout FILE)\n"


# ----------------------------------------------------------------------------- --heldout
ENTRIES = [
    {
        "problem": "test/packing/packing-3-0.pddl",
        "text": "move the two mugs and the cup onto the lowest shelf",
        "goal": ["(on cup_1 shelf_low)", "(on mug_1 shelf_low)", "(on mug_2 shelf_low)"],
    },
    {
        "problem": "test/drawer/drawer-1-0.pddl",
        "text": "fetch the cylinder out of the drawer and shut the drawer afterwards",
        "goal": ["(closed drawer_1)", "(on cylinder_1 table)"],
    },
]
MISS = {
    "problem": "test/packing/packing-3-0.pddl",
    "text": "put the grey cup on the high shelf",
    "goal": ["(on cup_1 shelf_low)"],
}


def phrasings(tmp_path: Path, entries: Sequence[object]) -> str:
    path = tmp_path / "phrasings.json"
    path.write_text(json.dumps(entries))
    return str(path)


def test_heldout_all_read_right_exits_0(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)  # problem paths resolve against the repository's problems/
    code, out, err = run(capsys, "goal", "--heldout", phrasings(tmp_path, ENTRIES))
    assert (code, err) == (0, "")
    assert out == "2/2 phrasings read as the expected goal\n"


def test_heldout_with_a_miss_exits_1_and_lists_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    path = phrasings(tmp_path, [*ENTRIES, MISS])
    code, out, _ = run(capsys, "goal", "--heldout", path)
    assert code == 1
    lines = out.splitlines()
    assert lines[0] == "2/3 phrasings read as the expected goal"
    assert lines[1:] == [
        "  test/packing/packing-3-0.pddl: 'put the grey cup on the high shelf': "
        "expected on(cup_1, shelf_low), got on(cup_1, shelf_high)"
    ]
    code, out, _ = run(capsys, "goal", "--heldout", path, "--json")
    assert code == 1
    payload = json.loads(out)
    assert (payload["status"], payload["total"], payload["correct"]) == ("ok", 3, 2)
    assert payload["misses"] == [
        {
            "text": MISS["text"],
            "problem": MISS["problem"],
            "expected": "on(cup_1, shelf_low)",
            "got": "on(cup_1, shelf_high)",
            "error": "",
        }
    ]


def test_heldout_unreadable_phrasing_is_a_miss_with_its_error(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    unreadable = {**MISS, "text": "paint the cup red"}
    code, out, _ = run(capsys, "goal", "--heldout", phrasings(tmp_path, [unreadable]), "--json")
    assert code == 1
    (miss,) = json.loads(out)["misses"]
    assert miss["got"] is None and "accepted forms" in miss["error"]


def test_heldout_file_missing_exits_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    code, out, err = run(capsys, "goal", "--heldout", str(tmp_path / "none.json"))
    assert code == 2 and out == ""
    assert err.startswith("p2p: error: ") and "none.json" in err


def test_the_tests_do_not_use_the_heldout_phrasings() -> None:
    heldout = json.loads((PROBLEMS / "goal_phrasings.json").read_text())
    source = Path(__file__).read_text().lower()
    assert not [e["text"] for e in heldout if e["text"].lower() in source]
