"""`p2p evaluate`'s outputs: Wilson intervals, results.json summaries, report.md and the plots,
from the small results fixture and from hand-made trial records."""

from __future__ import annotations

import json
import struct
from dataclasses import replace
from pathlib import Path

import pytest

from p2p_tamp.evaluation.report import (
    PAPER,
    build_results,
    comparable,
    read_results,
    summarise,
    wilson,
    write_report,
)
from p2p_tamp.evaluation.runner import TrialRecord
from p2p_tamp.evaluation.suites import Cell

FIXTURE = Path(__file__).resolve().parents[1] / "fixtures" / "evaluation" / "results-small.json"


def _png_size(path: Path) -> tuple[int, int]:
    header = path.read_bytes()[:24]
    assert header[:8] == b"\x89PNG\r\n\x1a\n"
    width, height = struct.unpack(">II", header[16:24])
    return width, height


@pytest.mark.parametrize(
    ("successes", "trials", "low", "high"),
    [
        # Known values (Wilson 1927; e.g. Newcombe 1998, Table I; scipy's binomtest 'wilson').
        (0, 10, 0.0, 0.2775),
        (5, 10, 0.2366, 0.7634),
        (10, 10, 0.7225, 1.0),
        (81, 100, 0.7222, 0.8749),
        (15, 148, 0.0624, 0.1605),
        (1, 1, 0.2065, 1.0),
    ],
)
def test_wilson_interval_known_values(successes: int, trials: int, low: float, high: float) -> None:
    got = wilson(successes, trials)
    assert got == pytest.approx((low, high), abs=6e-5)


def test_wilson_edges() -> None:
    assert wilson(0, 0) == (0.0, 1.0)
    with pytest.raises(ValueError, match="successes"):
        wilson(3, 2)


def _record(cell: Cell, k: int, failure: str, total: float, judged: bool = True) -> TrialRecord:
    return TrialRecord(
        suite="feasibility",
        cell=cell,
        scene=f"problems/test/{cell.family}/{cell.family}-{cell.objects}-{k}.pddl",
        index=k,
        seed=k,
        status="solved" if failure in ("", "prediction", "execution") else "infeasible",
        success=failure == "",
        failure=failure,
        reason=failure or "success",
        score=1.0,
        steps=2,
        replans=0,
        proposer_used="pddl",
        seconds={"perception": 0.5, "proposing": 1.0, "optimising": total - 1.5, "total": total},
        wall_seconds=total + 1.0,
        skeleton="pick(a, b)" if judged else None,
        skeleton_correct=not failure if judged else None,
    )


def test_summary_counts_failures_and_task_plans() -> None:
    cell = Cell("points2plans", "pddl", ("pddl",), "retrieval", 3, feasibility_facts=False)
    trials = [
        _record(cell, 0, "", 4.0),
        _record(cell, 1, "optimiser", 8.0),
        _record(cell, 2, "optimiser", 6.0),
        _record(cell, 3, "execution", 5.0),
    ]
    summary = summarise(cell, trials)
    assert (summary["trials"], summary["successes"], summary["success_rate"]) == (4, 1, 0.25)
    assert summary["wilson95"] == [round(v, 4) for v in wilson(1, 4)]
    assert summary["failures"] == {"optimiser": 2, "execution": 1}
    assert summary["median_plan_seconds"] == 5.5
    assert (summary["skeleton_correct"], summary["skeleton_judged"]) == (1, 4)
    assert summary["options"] == "no-feasibility-facts"
    assert summary["fell_back"] == 0


def test_a_trial_keeps_its_fallbacks_through_trials_jsonl() -> None:
    cell = Cell("points2plans", "llm", ("llm", "pddl"), "packing", 1)
    moved = "the llm proposer offered no skeleton; fell back to pddl"
    record = replace(_record(cell, 0, "", 4.0), fallbacks=(moved,))
    again = TrialRecord.from_dict(json.loads(json.dumps(record.to_dict())))
    assert again == record and summarise(cell, [record, again])["fell_back"] == 2
    older = {k: v for k, v in record.to_dict().items() if k != "fallbacks"}  # before the field
    assert TrialRecord.from_dict(older).fallbacks == ()


def test_the_proposers_table_counts_timeouts(tmp_path: Path) -> None:
    cell = Cell("points2plans", "enumerate", ("enumerate",), "retrieval", 4)
    timed_out = replace(_record(cell, 2, "optimiser", 120.0), status="timeout")
    first = _record(cell, 0, "", 4.0)
    # planning time counts the replans: 4 s for the first plan, 10 s after looking inside
    looked = replace(first, seconds={**first.seconds, "replanning": 10.0}, replans=1)
    trials = [looked, _record(cell, 1, "", 6.0), timed_out]
    summary = summarise(cell, trials)
    assert summary["timeouts"] == 1 and summary["median_plan_seconds"] == 14.0
    results = build_results(
        "proposers", trials, settings={"suite": "proposers", "timeout": 120.0}, run={}
    )
    report, _ = write_report(results, tmp_path)
    assert "| points2plans, enumerate, retrieval | 14.00 (2/3 ok, 1 timed out) |" in (
        report.read_text()
    )


def test_fixture_summaries_follow_from_its_trials() -> None:
    """The fixture's cells are what build_results computes from its trials (it stays current)."""
    results = read_results(FIXTURE)
    records = [TrialRecord.from_dict(t) for t in results["trials"]]
    rebuilt = build_results(
        results["suite"],
        records,
        settings=results["settings"],
        run=results["run"],
        scenes=results["scenes"],
        notes=results["notes"],
    )
    assert rebuilt == results
    # Wall-clock fields are what may differ between an interrupted and an uninterrupted run.
    slower = json.loads(json.dumps(results))
    slower["run"]["elapsed_seconds"] = 9999
    slower["trials"][0]["seconds"]["total"] += 1
    slower["trials"][0]["wall_seconds"] += 1
    slower["cells"][0]["median_plan_seconds"] = 99
    assert comparable(slower) == comparable(results)
    slower["trials"][0]["success"] = not slower["trials"][0]["success"]
    assert comparable(slower) != comparable(results)


def test_report_and_plot_from_the_fixture(tmp_path: Path) -> None:
    results = read_results(FIXTURE)
    report, plots = write_report(results, tmp_path)
    text = report.read_text()
    assert results["run"]["command"] in text
    assert "2026-12-16 12:00 UTC" in text and "2 CPUs" in text
    assert "| points2plans | pddl | packing-3 |" in text
    assert "2/4 = 50 % | 15–85 %" in text  # points2plans, 3 objects: Wilson 95 %
    assert "9 of 36 trials failed" in text
    assert "prediction wrong 4" in text and "overlap or fall 2" in text
    assert "optimiser found nothing 3" in text
    assert f"points2plans {100 * PAPER['packing']['points2plans']:.0f} %" in text
    assert "![packing](packing.png)" in text
    assert [p.name for p in plots] == ["packing.png"]
    assert _png_size(plots[0]) == (700, 420)
    assert "trials per commit" not in text and "partial run" not in text


def test_the_report_says_when_a_run_is_partial_or_of_several_commits() -> None:
    from p2p_tamp.evaluation.report import report_markdown

    results = read_results(FIXTURE)
    trials = results["trials"]
    for i, trial in enumerate(trials):
        trial["commit"] = "abc1234" if i % 3 else ""
    results["run"]["planned"] = len(trials) + 12
    text = report_markdown(results)
    assert f"partial run: {len(trials)} of {len(trials) + 12} trials finished" in text
    counted = sum(1 for i in range(len(trials)) if i % 3)
    assert f"`abc1234` {counted}" in text
    assert f"not recorded (before commits were) {len(trials) - counted}" in text
    assert "symbolic planner" not in text
    results["run"]["plan_cache"] = True
    assert "this invocation's trials shared its outcomes" in report_markdown(results)


def test_plots_of_the_other_suites(tmp_path: Path) -> None:
    """Proposers (time against size, log scale), feasibility (success and task plans),
    retrieval and closed loop (grouped bars), from hand-made records."""
    cells = {
        "proposers": [
            Cell("points2plans", p, (p,), f, n)
            for p in ("pddl", "enumerate")
            for f, sizes in (("retrieval", (2, 3)), ("drawer", (1, 2)))
            for n in sizes
        ],
        "feasibility": [
            Cell("points2plans", "pddl", ("pddl",), "retrieval", n, feasibility_facts=facts)
            for n in (2, 3)
            for facts in (True, False)
        ],
        "retrieval": [
            Cell("points2plans", p, chain, f, 4)
            for p, chain in (("pddl", ("pddl", "enumerate")), ("enumerate", ("enumerate",)))
            for f in ("retrieval", "multi-retrieval")
        ],
        "closed-loop": [
            Cell("points2plans", "pddl", ("pddl", "enumerate"), f, 4, closed_loop=c)
            for f in ("packing", "retrieval")
            for c in (False, True)
        ],
        "noise": [
            Cell(m, "pddl", ("pddl", "enumerate"), "packing", 4, mask_kernel=k)
            for m in ("points2plans", "points2plans-delta")
            for k in (0, 5, 10)
        ],
        "memory": [
            Cell("points2plans", "pddl", ("pddl", "enumerate"), "drawer", n, occlusion=o)
            for n in (2, 3)
            for o in ("remember", "re-observe")
        ],
        "generalization": [
            Cell(m, "pddl", ("pddl", "enumerate"), "packing", 4, shift=shift)
            for m in ("points2plans", "points2plans-delta")
            for shift in ("sizes", "views")
        ],
    }
    for suite, suite_cells in cells.items():
        records = [
            _record(
                cell, k, "" if (k + i) % 3 else "optimiser", 2.0 + i + k, suite == "feasibility"
            )
            for i, cell in enumerate(suite_cells)
            for k in range(3)
        ]
        results = build_results(
            suite, records, settings={"suite": suite}, run={"command": f"p2p evaluate {suite}"}
        )
        out = tmp_path / suite
        report, plots = write_report(results, out)
        assert [p.name for p in plots] == [f"{suite}.png"]
        width, height = _png_size(plots[0])
        assert height == 420 and width in (700, 1100)
        text = report.read_text()
        assert f"p2p evaluate: {suite}" in text
        assert ("task plan correct" in text) == (suite == "feasibility")
        # the noise table puts the paper's figure beside ours: 2 of 3 trials succeed here
        assert ("| points2plans, packing-4 | 67 % (21–94 %) / 81 % |" in text) == (suite == "noise")
