"""`p2p compare-runs`: two evaluate folders compared trial by trial."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from p2p_tamp.cli import main
from p2p_tamp.evaluation.compare import compare_runs
from p2p_tamp.evaluation.runner import TRIALS_FILE, TrialRecord
from p2p_tamp.evaluation.suites import Cell
from tests.evaluation.test_report import _record

CELL = Cell("points2plans", "pddl", ("pddl",), "retrieval", 3)


def _write(folder: Path, trials: list[TrialRecord]) -> Path:
    folder.mkdir()
    lines = [json.dumps(t.to_dict()) for t in trials]
    (folder / TRIALS_FILE).write_text("\n".join(lines) + "\n")
    return folder


@pytest.fixture
def runs(tmp_path: Path) -> tuple[Path, Path]:
    """Two runs of trials 0–2 and 0–3: trial 1's score differs, trial 3 is only in the second,
    and the second run's trials are faster (optimising 2.5 → 1.5 s)."""
    first = [_record(CELL, k, "", 4.0) for k in range(3)]
    second = [replace(_record(CELL, k, "", 3.0), score=0.5 if k == 1 else 1.0) for k in range(4)]
    return _write(tmp_path / "a", first), _write(tmp_path / "b", second)


def test_compare_counts_outcomes_and_sums_the_common_trials(runs: tuple[Path, Path]) -> None:
    result = compare_runs(*runs)
    key = _record(CELL, 1, "", 4.0).key
    assert len(result.common) == 3 and result.only_first == ()
    assert result.only_second == (_record(CELL, 3, "", 3.0).key,)
    assert result.differing == (key,)
    a, b = result.seconds
    assert a["optimising"] == pytest.approx(7.5) and b["optimising"] == pytest.approx(4.5)
    assert a["wall"] == pytest.approx(15.0) and b["wall"] == pytest.approx(12.0)  # 3 of 4 trials


def test_cli_text_json_and_exit_codes(
    runs: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    first, second = runs
    assert main(["compare-runs", str(first), str(second), "--workers", "1"]) == 1  # one differs
    text = capsys.readouterr().out
    assert "3 trials in both (0 only in the first, 1 only in the second); 2 with the same" in text
    assert "differs: " + _record(CELL, 1, "", 4.0).key in text
    assert "optimising" in text and "0.600" in text  # 4.5 / 7.5
    assert main(["compare-runs", str(first), str(first), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["same_outcome"] == 3 and payload["differing"] == []
    assert main(["compare-runs", str(first), str(tmp_path / "missing")]) == 2
    assert "no trials.jsonl" in capsys.readouterr().err
