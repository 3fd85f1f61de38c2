"""Results of `p2p evaluate`: success rates with 95 % Wilson intervals per cell, `results.json`,
`report.md` and PNG plots laid out like the paper's results figure.

`results.json` holds every trial (sorted by key), per cell its counts, rate, interval, failure
reasons and timings, and under "run" how it was made (command, date, machine, wall time, trials
reused from an earlier invocation). `comparable(results)` is what must be equal between an
interrupted-then-resumed run and an uninterrupted one: everything but "run" and the wall-clock
fields (WALL_CLOCK: per-stage planning seconds, trial wall time, their medians and means).

Plots use matplotlib's object API on the Agg canvas (no pyplot), so they work headless.
"""

from __future__ import annotations

import json
import math
import statistics
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Final

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from p2p_tamp.evaluation.runner import EXCEPTION, TrialRecord
from p2p_tamp.evaluation.suites import PACKING_METHODS, Cell

SCHEMA: Final = 1
RESULTS_FILE: Final = "results.json"
REPORT_FILE: Final = "report.md"
#: z of a two-sided 95 % interval.
Z95: Final = 1.959963984540054
#: Failure categories in the order the tables show them.
FAILURE_COLUMNS: Final = ("proposer", "optimiser", "prediction", "execution", "error", EXCEPTION)
FAILURE_NAMES: Final = {
    "proposer": "no skeleton",
    "optimiser": "optimiser found nothing",
    "prediction": "prediction wrong",
    "execution": "overlap or fall",
    "error": "planner error",
    EXCEPTION: "exception",
}
#: Fields that measure wall-clock time or the moment of writing: not part of `comparable`.
WALL_CLOCK: Final = frozenset(
    {
        "seconds",
        "wall_seconds",
        "median_plan_seconds",
        "median_proposing_seconds",
        "plan_seconds_quartiles",
        "mean_wall_seconds",
        "run",
    }
)
#: The paper's own numbers for our suites, where its text gives them. Figure a's curves are in
#: the figure only; the appendix's noise table gives constrained packing in simulation without
#: noise (100 trials per approach, object count not stated).
PAPER: Final[dict[str, dict[str, float]]] = {
    "packing": {"points2plans": 0.81, "points2plans-delta": 0.69},
}
#: The appendix table "Robustness to Noisy Segmentation Masks": success per mask kernel (0 none,
#: 5 small, 10 large), constrained packing in simulation, 100 trials each.
PAPER_NOISE: Final[dict[str, dict[int, float]]] = {
    "points2plans": {0: 0.81, 5: 0.78, 10: 0.73},
    "points2plans-delta": {0: 0.69, 5: 0.67, 10: 0.39},
}
#: The appendix table "Generalization to Unseen Scenarios" (constrained packing in simulation,
#: 100 trials each), by our shift names.
PAPER_GENERALIZATION: Final[dict[str, dict[str, float]]] = {
    "points2plans": {
        "sizes": 0.58,
        "views": 0.61,
        "environments": 0.50,
        "shapes": 0.58,
        "poses": 0.69,
    },
    "points2plans-delta": {
        "sizes": 0.33,
        "views": 0.42,
        "environments": 0.33,
        "shapes": 0.49,
        "poses": 0.51,
    },
}
_APPENDIX_NOTE: Final = (
    "Paper: the appendix tables (constrained packing in simulation, 100 trials per cell, object "
    "count not stated; their baseline column is drawn beside points2plans-delta). Its shapes "
    "were YCB objects, ours pybullet_data meshes."
)
MAP_NOTE: Final = (
    "The furniture is known to the planner from the scene's map, in every suite: the bin's "
    "centre, the table's support facts and each shelf's board (its placement region; a shelf "
    "cloud that leaves more than a fifth of its board uncovered is completed with points on "
    "the board). The objects are seen only through the camera."
)
PAPER_NOTE: Final = (
    "paper: appendix table 'Robustness to Noisy Segmentation Masks', row 'No Noise' "
    "(constrained packing in simulation, 100 trials; the object count is not stated, so drawn "
    "as a level line); figure a's own values are given only in the figure"
)


def wilson(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (95 % by default); (0, 1) for none."""
    if trials < 0 or not 0 <= successes <= trials:
        raise ValueError(f"wilson: need 0 ≤ successes ≤ trials, got {successes}/{trials}")
    if trials == 0:
        return 0.0, 1.0
    p = successes / trials
    z2 = z * z
    denominator = 1 + z2 / trials
    centre = (p + z2 / (2 * trials)) / denominator
    half = z * math.sqrt(p * (1 - p) / trials + z2 / (4 * trials * trials)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def _median(values: Sequence[float]) -> float | None:
    return round(statistics.median(values), 3) if values else None


def summarise(cell: Cell, trials: Sequence[TrialRecord]) -> dict[str, Any]:
    """Counts, rate, 95 % Wilson interval, failures per category and timings of one cell."""
    n = len(trials)
    successes = sum(t.success for t in trials)
    low, high = wilson(successes, n)
    # planning time of the whole episode: the first plan and every replan (trials recorded
    # before "replanning" was have only the first)
    plan_times = sorted(
        t.seconds.get("total", 0.0) + t.seconds.get("replanning", 0.0) for t in trials if t.seconds
    )
    proposing = [t.seconds.get("proposing", 0.0) for t in trials if t.seconds]
    failures = Counter(t.failure for t in trials if not t.success)
    summary: dict[str, Any] = {
        **cell.to_dict(),
        "key": cell.key,
        "options": cell.options,
        "trials": n,
        "successes": successes,
        "success_rate": round(successes / n, 4) if n else None,
        "wilson95": [round(low, 4), round(high, 4)],
        "failures": {k: failures[k] for k in FAILURE_COLUMNS if failures[k]},
        "timeouts": sum(t.status == "timeout" for t in trials),
        "median_steps": _median([t.steps for t in trials if t.status == "solved"]),
        "median_plan_seconds": _median(plan_times),
        "median_proposing_seconds": _median(proposing),
        "plan_seconds_quartiles": _quartiles(plan_times),
        "mean_wall_seconds": round(statistics.fmean(t.wall_seconds for t in trials), 3)
        if trials
        else None,
        "errors": sorted({t.error for t in trials if t.error}),
        # trials whose first plan came from a proposer after the cell's first, or from none
        "fell_back": sum(bool(t.fallbacks) for t in trials),
    }
    judged = [t for t in trials if t.skeleton_correct is not None]
    if judged:
        correct = sum(bool(t.skeleton_correct) for t in judged)
        low, high = wilson(correct, len(judged))
        summary["skeleton_correct"] = correct
        summary["skeleton_judged"] = len(judged)
        summary["skeleton_rate"] = round(correct / len(judged), 4)
        summary["skeleton_wilson95"] = [round(low, 4), round(high, 4)]
    return summary


def _quartiles(values: Sequence[float]) -> list[float] | None:
    if not values:
        return None
    if len(values) == 1:
        return [round(values[0], 3)] * 2
    q = statistics.quantiles(values, n=4, method="inclusive")
    return [round(q[0], 3), round(q[2], 3)]


def build_results(
    suite: str,
    records: Sequence[TrialRecord],
    *,
    settings: Mapping[str, Any],
    run: Mapping[str, Any],
    scenes: Sequence[Mapping[str, Any]] = (),
    notes: Sequence[str] = (),
) -> dict[str, Any]:
    """The results.json payload: every trial sorted by key, one summary per cell (in cell
    order). run: command, created, machine, elapsed_seconds, reused, ran (not compared)."""
    ordered = sorted(records, key=lambda r: r.key)
    cells: dict[Cell, list[TrialRecord]] = {}
    for record in ordered:
        cells.setdefault(record.cell, []).append(record)
    return {
        "schema": SCHEMA,
        "suite": suite,
        "run": dict(run),
        "settings": dict(settings),
        "notes": list(notes),
        "scenes": [dict(s) for s in scenes],
        "cells": [summarise(cell, trials) for cell, trials in sorted(cells.items(), key=_order)],
        "trials": [r.to_dict() for r in ordered],
    }


def _order(item: tuple[Cell, Any]) -> tuple[Any, ...]:
    """Cells in the paper's method order, then by the rest of the cell."""
    cell = item[0]
    rank = PACKING_METHODS.index(cell.method) if cell.method in PACKING_METHODS else 99
    return (rank, cell)


def comparable(value: Any) -> Any:
    """`value` (a results payload) without the WALL_CLOCK fields, at any depth."""
    if isinstance(value, dict):
        return {k: comparable(v) for k, v in value.items() if k not in WALL_CLOCK}
    if isinstance(value, list):
        return [comparable(v) for v in value]
    return value


def write_results(results: Mapping[str, Any], out: Path | str) -> Path:
    path = Path(out) / RESULTS_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(results, indent=1, sort_keys=True, ensure_ascii=False) + "\n")
    tmp.replace(path)
    return path


def read_results(path: Path | str) -> dict[str, Any]:
    """A results.json (or the folder holding one); ValueError naming the file if it is not."""
    path = Path(path)
    file = path / RESULTS_FILE if path.is_dir() else path
    try:
        data = json.loads(file.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{file}: not JSON ({error})") from None
    if not isinstance(data, dict) or "suite" not in data:
        raise ValueError(f"{file}: not a p2p evaluate results file (no 'suite')")
    return data


# --- report.md -------------------------------------------------------------------------------


def _pct(rate: float | None) -> str:
    return "–" if rate is None else f"{100 * rate:.0f} %"


def _interval(values: Sequence[float]) -> str:
    return f"{100 * values[0]:.0f}–{100 * values[1]:.0f} %"


def _seconds(value: float | None) -> str:
    return "–" if value is None else f"{value:.2f}"


def _time_text(cell: Mapping[str, Any]) -> str:
    """A proposers-table entry: median planning time, successes and timeouts."""
    text = f"{_seconds(cell['median_plan_seconds'])} ({cell['successes']}/{cell['trials']} ok"
    timeouts = cell.get("timeouts", 0)  # results.json files older than this field lack it
    return text + (f", {timeouts} timed out)" if timeouts else ")")


def _header(results: Mapping[str, Any], title: str) -> list[str]:
    run = results.get("run", {})
    machine = run.get("machine", {})
    reused = run.get("reused", 0)
    lines = [
        f"# {title}",
        "",
        f"- command: `{run.get('command', '')}`",
        f"- date: {run.get('created', '')}",
        f"- machine: {machine.get('cpu_count', '?')} CPUs (`os.cpu_count()`), "
        f"{machine.get('platform', '?')}, Python {machine.get('python', '?')}"
        + (f", commit `{machine['commit']}`" if machine.get("commit") else ""),
    ]
    if "elapsed_seconds" in run:
        lines.append(
            f"- wall time: {run['elapsed_seconds']:.0f} s"
            + (
                f" (this invocation, which ran {run.get('ran', 0)} trials and reused {reused} "
                "finished by an earlier one)"
                if reused
                else ""
            )
        )
    else:
        lines.append("- wall time: not recorded (written by `--report-only` from trials.jsonl)")
    trial_seconds = sum(t.get("wall_seconds", 0.0) for t in results.get("trials", []))
    if trial_seconds:
        workers = run.get("workers") or 1
        lines.append(
            f"- trial time: {trial_seconds / 3600:.2f} h summed over the trials' wall times"
            + (
                f", ≈ {trial_seconds / 3600 / workers:.2f} h on {workers} workers"
                if workers > 1
                else ""
            )
            + " (across every invocation that ran them)"
        )
    if run.get("ray"):
        nodes = run.get("nodes", {})
        lines.append(
            f"- Ray cluster `{run['ray']}`: trials per node "
            + (", ".join(f"{n} {c}" for n, c in nodes.items()) or "none")
        )
    commits = Counter(t.get("commit", "") for t in results.get("trials", []))
    if len(commits) > 1:
        lines.append(
            "- code: the run was resumed after the code changed; trials per commit: "
            + ", ".join(
                f"`{c}` {n}" if c else f"not recorded (before commits were) {n}"
                for c, n in sorted(commits.items())
            )
        )
    finished, planned = len(results.get("trials", [])), run.get("planned")
    if planned is not None and finished < planned:
        lines.append(
            f"- **partial run: {finished} of {planned} trials finished** (the run was stopped; "
            "the same command continues it)"
        )
    if run.get("plan_cache"):
        lines.append(
            "- symbolic planner: this invocation's trials shared its outcomes (`plan-cache/`; "
            "the planner is deterministic, so a trial that finds its call there gets the same "
            "plan and records only the lookup as proposing time)"
        )
    settings = results.get("settings", {})
    if settings:
        lines.append("- settings: " + ", ".join(f"{k} {v}" for k, v in sorted(settings.items())))
    lines += [f"- note: {note}" for note in results.get("notes", [])]
    return [*lines, ""]


def _cell_table(cells: Sequence[Mapping[str, Any]], skeletons: bool) -> list[str]:
    head = ["method", "proposer", "task", "options", "success", "95 % Wilson"]
    if skeletons:
        head += ["task plan correct", "95 % Wilson"]
    head += [FAILURE_NAMES[k] for k in FAILURE_COLUMNS]
    head += ["median planning s", "median proposing s", "median steps", "mean trial s"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in cells:
        row = [
            c["method"],
            c["proposer"],
            f"{c['family']}-{c['objects']}",
            c["options"] or "–",
            f"{c['successes']}/{c['trials']} = {_pct(c['success_rate'])}",
            _interval(c["wilson95"]),
        ]
        if skeletons:
            if "skeleton_rate" in c:
                row += [
                    f"{c['skeleton_correct']}/{c['skeleton_judged']} = {_pct(c['skeleton_rate'])}",
                    _interval(c["skeleton_wilson95"]),
                ]
            else:
                row += ["–", "–"]
        row += [str(c["failures"].get(k, 0)) for k in FAILURE_COLUMNS]
        row += [
            _seconds(c["median_plan_seconds"]),
            _seconds(c["median_proposing_seconds"]),
            "–" if c["median_steps"] is None else f"{c['median_steps']:g}",
            _seconds(c["mean_wall_seconds"]),
        ]
        lines.append("| " + " | ".join(row) + " |")
    return lines


def _rate_text(c: Mapping[str, Any]) -> str:
    return f"{_pct(c['success_rate'])} ({_interval(c['wilson95'])})"


def _pivot(cells: Sequence[Mapping[str, Any]], title: str, value: Any) -> list[str]:
    """Rows: method and proposer (and family); columns: object counts; `value(cell)` in each."""
    sizes = sorted({c["objects"] for c in cells})
    rows: dict[str, dict[int, str]] = {}
    for c in cells:
        label = f"{c['method']}, {c['proposer']}, {c['family']}" + (
            f" ({c['options']})" if c["options"] and not c["options"].startswith("chain") else ""
        )
        rows.setdefault(label, {})[c["objects"]] = value(c)
    lines = [
        f"## {title}",
        "",
        "| method, proposer, family | " + " | ".join(f"{n}" for n in sizes) + " |",
        "|---|" + "---|" * len(sizes),
    ]
    for label, by_size in rows.items():
        lines.append(f"| {label} | " + " | ".join(by_size.get(n, "–") for n in sizes) + " |")
    return [*lines, ""]


def _appendix_table(
    cells: Sequence[Mapping[str, Any]],
    column: str,
    paper: Mapping[str, Mapping[Any, float]],
    title: str,
    note: str,
) -> list[str]:
    """Success per method (rows) and the cells' `column` value (columns), ours / the paper's."""
    values = list(dict.fromkeys(c[column] for c in cells))
    lines = [
        f"## {title} (ours / paper)",
        "",
        "| method, task | " + " | ".join(f"{column.replace('_', ' ')} {v}" for v in values) + " |",
        "|---|" + "---|" * len(values),
    ]
    rows: dict[str, dict[Any, str]] = {}
    for c in cells:
        theirs = paper.get(c["method"], {}).get(c[column])
        shown = _rate_text(c) + (f" / {_pct(theirs)}" if theirs is not None else "")
        label = f"{c['method']}, {c['family']}-{c['objects']}"
        if c.get("clean_masks"):
            label += ", masks cleaned"
        rows.setdefault(label, {})[c[column]] = shown
    for label, by_value in rows.items():
        lines.append(f"| {label} | " + " | ".join(by_value.get(v, "–") for v in values) + " |")
    return [*lines, "", note, ""]


def _scene_table(scenes: Sequence[Mapping[str, Any]]) -> list[str]:
    if not scenes:
        return []
    lines = [
        "## Scenes",
        "",
        "Trial k of a size plans `<family>-<n>-<k>`: the shipped test problem for k < 20, else "
        "one drawn from the test split's seed sequence (`generate_problems(family, n, 1, 1, "
        "folder, start=k)`), never the training split's. Every cell of a size sees the same "
        "scenes and planner seeds.",
        "",
        "| task | shipped | generated | k | folders |",
        "|---|---|---|---|---|",
    ]
    for s in scenes:
        lo, hi = s["indices"]
        folders = ", ".join(f"`{f}`" for f in s["folders"])
        lines.append(
            f"| {s['family']}-{s['objects']} | {s['shipped']} | {s['generated']} | "
            f"{lo}–{hi} | {folders} |"
        )
    lines.append("")
    changes = [s for s in scenes if s.get("changes")]
    if changes:
        lines += [
            "What each shift changes from the training scenes: the fields of "
            "`sim.generate.SceneShift` it sets (its docstring gives the training values); "
            "everything else is drawn as in training, with the same random draws.",
            "",
            "| task | changes |",
            "|---|---|",
            *(f"| {s['family']}-{s['objects']} | `{s['changes']}` |" for s in changes),
            "",
            MAP_NOTE,
            "",
        ]
    return lines


def _failure_totals(results: Mapping[str, Any]) -> list[str]:
    totals: Counter[str] = Counter()
    for c in results["cells"]:
        totals.update(c["failures"])
    trials = sum(c["trials"] for c in results["cells"])
    failed = sum(totals.values())
    lines = [
        "## Failure reasons",
        "",
        f"{failed} of {trials} trials failed: "
        + (
            ", ".join(f"{FAILURE_NAMES[k]} {totals[k]}" for k in FAILURE_COLUMNS if totals[k])
            or "none"
        )
        + ". No skeleton: no proposer found a task plan; optimiser found nothing: every "
        "skeleton infeasible or the planner's timeout; prediction wrong: the plan executed "
        "cleanly but the goal does not hold in the true final state; overlap or fall: a "
        "primitive left two objects interpenetrating by more than 5 mm, or an object fell. A "
        "primitive puts the object at its commanded pose, so an overlap means the plan placed "
        "it where another object stands, which the model's prediction (or, for greedy, the "
        "observed clouds) had judged free: it is the planner's error, not the robot's.",
        "",
    ]
    errors = sorted({e for c in results["cells"] for e in c.get("errors", [])})
    if errors:
        lines += ["Exceptions (retried on resume):", ""]
        lines += [f"- `{e}`" for e in errors[:10]]
        lines.append("")
    return lines


def report_markdown(results: Mapping[str, Any], plots: Sequence[str] = ()) -> str:
    """report.md for a results payload (trial suites and the horizon suite)."""
    suite = results["suite"]
    if suite == "horizon":
        return _horizon_markdown(results, plots)
    lines = _header(results, f"p2p evaluate: {suite}")
    cells = results["cells"]
    skeletons = any("skeleton_rate" in c for c in cells)
    if suite == "packing":
        lines += _pivot(cells, "Success by number of objects", _rate_text)
    if suite == "proposers":
        lines += _pivot(
            cells,
            "Median planning time (s) by number of objects, over all trials (a trial that timed "
            "out counts with its time at the timeout)",
            _time_text,
        )
    if suite == "noise":
        lines += _appendix_table(
            cells, "mask_kernel", PAPER_NOISE, "Success by segmentation-mask noise", _APPENDIX_NOTE
        )
    if suite == "generalization":
        lines += _appendix_table(
            cells, "shift", PAPER_GENERALIZATION, "Success by scene shift", _APPENDIX_NOTE
        )
    lines += ["## Success per cell", ""]
    lines += _cell_table(cells, skeletons)
    lines.append("")
    if suite in PAPER:
        lines += [
            "Paper: "
            + ", ".join(f"{m} {100 * v:.0f} %" for m, v in PAPER[suite].items())
            + f" ({PAPER_NOTE}).",
            "",
        ]
    lines += _failure_totals(results)
    pages = [t for t in results.get("trials", []) if t.get("view")]
    if pages:  # --views failed
        lines += ["## Failed trials, each as an interactive 3D page", ""]
        lines += [f"- [{t['key']}]({t['view']}): {t['reason']}" for t in pages]
        lines.append("")
    lines += [f"![{Path(p).stem}]({Path(p).name})" for p in plots]
    if plots:
        lines.append("")
    lines += _scene_table(results.get("scenes", []))
    walls = [t["wall_seconds"] for t in results.get("trials", [])]
    if walls:
        lines += [
            "## Time per trial",
            "",
            f"{len(walls)} trials, wall time per trial (load, plan, execute) median "
            f"{statistics.median(walls):.1f} s, mean {statistics.fmean(walls):.1f} s, max "
            f"{max(walls):.1f} s (each in one worker).",
            "",
        ]
    return "\n".join(lines)


def _horizon_markdown(results: Mapping[str, Any], plots: Sequence[str]) -> str:
    lines = _header(results, "p2p evaluate: horizon")
    for title, key in (("This run", "reports"), ("Shipped checkpoints' eval.json", "shipped")):
        reports = results.get(key) or {}
        if not reports:
            continue
        lines += [f"## {title}", ""]
        for label, report in reports.items():
            source = report.get("source", "")
            lines += [
                f"### {label}: {report.get('trajectories', '?')} trajectories of "
                f"{report.get('horizon', '?')} steps" + (f" ({source})" if source else ""),
                "",
                "| h | hybrid error cm (median) | hybrid F1 | latent error cm (median) | "
                "latent F1 |",
                "|---|---|---|---|---|",
            ]
            hybrid = {r["h"]: r for r in report.get("hybrid", [])}
            latent = {r["h"]: r for r in report.get("latent", [])}
            for h in sorted(set(hybrid) | set(latent)):
                cols = []
                for rows in (hybrid, latent):
                    row = rows.get(h)
                    cols += (
                        [
                            f"{row['position_error_cm_median']:.2f}",
                            f"{row['f1_spatial_feasibility']:.3f}",
                        ]
                        if row
                        else ["–", "–"]
                    )
                lines.append(f"| {h} | " + " | ".join(cols) + " |")
            lines.append("")
    lines += [f"![{Path(p).stem}]({Path(p).name})" for p in plots]
    return "\n".join(lines) + "\n"


# --- plots -----------------------------------------------------------------------------------


def _figure(panels: int, width: float = 5.5) -> tuple[Figure, list[Axes]]:
    figure = Figure(figsize=(width * panels, 4.2), dpi=100)
    FigureCanvasAgg(figure)
    axes = figure.subplots(1, panels, squeeze=False)[0]
    return figure, list(axes)


def _save(figure: Figure, path: Path) -> Path:
    figure.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path)
    return path


def _errorbar(c: Mapping[str, Any], rate: str = "success_rate", ci: str = "wilson95") -> tuple:
    value = 100 * (c[rate] or 0.0)
    return value, (value - 100 * c[ci][0], 100 * c[ci][1] - value)


def _method_colours(methods: Sequence[str]) -> dict[str, str]:
    known = {m: f"C{i}" for i, m in enumerate(PACKING_METHODS)}
    extra = [m for m in methods if m not in known]
    known.update({m: f"C{len(PACKING_METHODS) + i}" for i, m in enumerate(extra)})
    return known


def plot_packing(results: Mapping[str, Any], path: Path) -> Path:
    """Figure a: success (%) against objects, one line per method with 95 % Wilson bars; the
    paper's level lines where its text gives a number."""
    figure, (ax,) = _figure(1, 7.0)
    cells = results["cells"]
    methods = list(dict.fromkeys(c["method"] for c in cells))
    colours = _method_colours(methods)
    dodge = 0.18 / max(1, len(methods) - 1)
    for i, method in enumerate(methods):
        rows = sorted((c for c in cells if c["method"] == method), key=lambda c: c["objects"])
        values = [_errorbar(c) for c in rows]
        shift = (i - (len(methods) - 1) / 2) * dodge  # bars side by side, not on top
        ax.errorbar(
            [c["objects"] + shift for c in rows],
            [v for v, _ in values],
            yerr=[[e[0] for _, e in values], [e[1] for _, e in values]],
            marker="o",
            capsize=3,
            c=colours[method],
            label=method,
        )
    for method, paper in PAPER["packing"].items():
        colour = colours.get(method, "grey")
        ax.axhline(100 * paper, ls=":", c=colour, lw=1.2)
        ax.annotate(
            f"paper {method} {100 * paper:.0f} % (object count not stated)",
            (0.01, 100 * paper),
            xycoords=("axes fraction", "data"),
            fontsize="x-small",
            color=colour,
            va="bottom",
        )
    sizes = sorted({c["objects"] for c in cells})
    ax.set(
        xlabel="number of objects",
        ylabel="success rate (%)",
        title="constrained packing (95 % Wilson intervals)",
        ylim=(-3, 103),
        xticks=sizes,
        xlim=(min(sizes) - 0.5, max(sizes) + 0.5),
    )
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="lower left")
    return _save(figure, path)


def plot_proposers(results: Mapping[str, Any], path: Path) -> Path:
    """Figure e: median planning time (log scale, quartile bars) against objects, one panel per
    family, one line per proposer (dashed: the proposer's own share of the first plan)."""
    cells = results["cells"]
    order = ("retrieval", "multi-retrieval", "drawer", "packing")
    families = sorted({c["family"] for c in cells}, key=order.index)
    figure, axes = _figure(len(families))
    for ax, family in zip(axes, families, strict=True):
        rows = [c for c in cells if c["family"] == family]
        for i, proposer in enumerate(dict.fromkeys(c["proposer"] for c in rows)):
            mine = sorted(
                (c for c in rows if c["proposer"] == proposer), key=lambda c: c["objects"]
            )
            mine = [c for c in mine if c["median_plan_seconds"] is not None]
            if not mine:
                continue
            x = [c["objects"] for c in mine]
            y = [max(c["median_plan_seconds"], 1e-3) for c in mine]
            quart = [c["plan_seconds_quartiles"] or [v, v] for c, v in zip(mine, y, strict=True)]
            ax.errorbar(
                x,
                y,
                yerr=[
                    [max(0.0, v - q[0]) for v, q in zip(y, quart, strict=True)],
                    [max(0.0, q[1] - v) for v, q in zip(y, quart, strict=True)],
                ],
                marker="o",
                capsize=3,
                c=f"C{i}",
                label=f"{proposer}: planning",
            )
            ax.plot(
                x,
                [max(c["median_proposing_seconds"] or 0.0, 1e-3) for c in mine],
                "x--",
                c=f"C{i}",
                label=f"{proposer}: proposing (first plan)",
            )
        timeout = results.get("settings", {}).get("timeout")
        if timeout:
            ax.axhline(timeout, ls=":", c="grey", label=f"timeout ({timeout:g} s)")
        ax.set_yscale("log")
        ax.set(
            xlabel="number of objects" + (" (blockers + 1)" if family == "retrieval" else ""),
            ylabel="planning time (s, log)",
            title=f"{family}: planning time (median, quartiles; all trials)",
        )
        ax.set_xticks(sorted({c["objects"] for c in rows}))
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize="small")
    return _save(figure, path)


def _bars(
    ax: Axes,
    groups: Sequence[str],
    series: Mapping[str, Sequence[Mapping[str, Any] | None]],
    rate: str = "success_rate",
    ci: str = "wilson95",
) -> None:
    width = 0.8 / max(1, len(series))
    for i, (label, cells) in enumerate(series.items()):
        xs, ys, lows, highs = [], [], [], []
        for j, c in enumerate(cells):
            if c is None or c.get(rate) is None:
                continue
            value, (low, high) = _errorbar(c, rate, ci)
            xs.append(j + (i - (len(series) - 1) / 2) * width)
            ys.append(value)
            lows.append(low)
            highs.append(high)
        ax.bar(xs, ys, width, yerr=[lows, highs], capsize=3, label=label, color=f"C{i}")
    ax.set_xticks(range(len(groups)), groups)
    ax.set(ylim=(0, 105))
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize="small")


def _grid(
    cells: Sequence[Mapping[str, Any]], group: Any, series: Any
) -> tuple[list[str], dict[str, list[Mapping[str, Any] | None]]]:
    groups = list(dict.fromkeys(group(c) for c in cells))
    labels = list(dict.fromkeys(series(c) for c in cells))
    table: dict[str, list[Mapping[str, Any] | None]] = {s: [None] * len(groups) for s in labels}
    for c in cells:
        table[series(c)][groups.index(group(c))] = c
    return groups, table


def plot_categories(results: Mapping[str, Any], path: Path) -> Path:
    """Grouped bars with 95 % Wilson intervals: feasibility (success and task-plan correctness
    with / without Blocking facts, figure f), retrieval (per family and proposer), closed loop
    (open against closed per family)."""
    suite, cells = results["suite"], results["cells"]

    def task(c: Mapping[str, Any]) -> str:
        return f"{c['family']}-{c['objects']}"

    if suite == "feasibility":
        figure, (left, right) = _figure(2)

        def variant(c: Mapping[str, Any]) -> str:
            facts = "with Blocking" if c["feasibility_facts"] else "without Blocking"
            return f"{c['proposer']}, {facts}"

        groups, table = _grid(cells, task, variant)
        _bars(left, groups, table)
        left.set(ylabel="success rate (%)", title="success")
        _bars(right, groups, table, "skeleton_rate", "skeleton_wilson95")
        right.set(ylabel="correct task plans (%)", title="task-plan correctness (true :init)")
        return _save(figure, path)
    figure, (ax,) = _figure(1, 7.0)
    if suite == "closed-loop":
        groups, table = _grid(
            cells, task, lambda c: "closed loop" if c["closed_loop"] else "open loop"
        )
        title = "open against closed loop"
    elif suite == "noise":
        groups, table = _grid(
            cells,
            lambda c: c["method"] + ("\nmasks cleaned" if c.get("clean_masks") else ""),
            lambda c: f"mask kernel {c['mask_kernel']}",
        )
        title = "constrained packing under segmentation-mask noise"
    elif suite == "memory":
        groups, table = _grid(cells, task, lambda c: c["occlusion"])
        title = "occluded drawer retrieval: memory against re-observing"
    elif suite == "generalization":
        groups, table = _grid(cells, lambda c: c["shift"], lambda c: c["method"])
        title = "constrained packing in unseen scenarios"
    else:
        groups, table = _grid(cells, task, lambda c: " → ".join(c["proposers"]))
        title = f"{suite}: success per proposer"
    _bars(ax, groups, table)
    ax.set(ylabel="success rate (%)", title=title)
    return _save(figure, path)


def plot_results(results: Mapping[str, Any], out: Path | str) -> list[Path]:
    """The suite's PNG figures under `out` (the horizon suite's come from its command)."""
    out = Path(out)
    suite = results["suite"]
    if not results.get("cells"):
        return []
    if suite == "packing":
        return [plot_packing(results, out / "packing.png")]
    if suite == "proposers":
        return [plot_proposers(results, out / "proposers.png")]
    return [plot_categories(results, out / f"{suite}.png")]


def write_report(results: Mapping[str, Any], out: Path | str) -> tuple[Path, list[Path]]:
    """report.md and the plots of `results` under `out`."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if results["suite"] == "horizon":
        plots = [out / p for p in results.get("plots", [])]
    else:
        plots = plot_results(results, out)
    path = out / REPORT_FILE
    path.write_text(report_markdown(results, [str(p) for p in plots]))
    return path, plots
