"""`p2p compare-runs A B`: two `p2p evaluate` output folders, trial by trial: how many trials
reached the same outcome, and the time per stage summed over the trials both finished. Exits 1
when an outcome differs."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_NO_PLAN, EXIT_OK, emit

#: Differing trials listed by name in the text output.
_SHOWN = 10


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    cmp = sub.add_parser("compare-runs")
    cmp.add_argument("first", help="a `p2p evaluate --out` folder (its trials.jsonl)")
    cmp.add_argument("second", help="another one, usually the same command")
    cmp.add_argument(
        "--workers", type=int, default=2, help="for the hours line: trial time / workers"
    )
    cmp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    cmp.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.evaluation.compare import OUTCOME, WALL, compare_runs

    if args.workers < 1:
        raise ValueError(f"--workers must be at least 1, got {args.workers}")
    result = compare_runs(args.first, args.second)
    a, b = result.seconds
    same = len(result.common) - len(result.differing)
    lines = [
        f"{len(result.common)} trials in both ({len(result.only_first)} only in the first, "
        f"{len(result.only_second)} only in the second); {same} with the same "
        + ", ".join(OUTCOME),
    ]
    lines += [f"  differs: {key}" for key in result.differing[:_SHOWN]]
    if len(result.differing) > _SHOWN:
        lines.append(f"  … and {len(result.differing) - _SHOWN} more (--json lists them all)")
    lines.append(f"{'seconds summed over them':<26}{'first':>10}{'second':>10}{'ratio':>8}")
    for stage in sorted(a.keys() | b.keys()):
        x, y = a.get(stage, 0.0), b.get(stage, 0.0)
        ratio = f"{y / x:.3f}" if x > 0 else "-"
        lines.append(f"  {stage:<24}{x:>10.0f}{y:>10.0f}{ratio:>8}")
    hours = [s.get(WALL, 0.0) / args.workers / 3600 for s in (a, b)]
    lines.append(f"trial time on {args.workers} workers: {hours[0]:.2f} h and {hours[1]:.2f} h")
    emit(args, {"status": "ok", "workers": args.workers, **result.to_dict()}, "\n".join(lines))
    return EXIT_OK if not result.differing else EXIT_NO_PLAN
