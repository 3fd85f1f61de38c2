"""`p2p sweep`: plan and execute every shipped test problem of a family and size (the audit of
the planner on the catalogue; the paper's experiment suites build on it)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from p2p_tamp.cli.common import EXIT_OK, emit, positive, positive_int
from p2p_tamp.data.problems import FAMILY_SIZES
from p2p_tamp.planner.methods import method_names
from p2p_tamp.proposers import fallback_chain, proposer_names
from p2p_tamp.shipped import MODELS, test_problems


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    sw = sub.add_parser("sweep")
    sw.add_argument("--family", required=True, choices=sorted(FAMILY_SIZES))
    sw.add_argument("--objects", type=positive_int, required=True, help="movable objects")
    sw.add_argument(
        "--problems", help="catalogue folder (default: problems/test here, else the shipped one)"
    )
    sw.add_argument(
        "--domain", help="domain file (default: domains/<name>.pddl beside or above each problem)"
    )
    sw.add_argument("--method", choices=method_names(), default="points2plans")
    sw.add_argument("--proposer", choices=proposer_names(), default="pddl")
    sw.add_argument(
        "--model-dir",
        default=str(MODELS),
        help="folder of the checkpoints (default: the shipped ones)",
    )
    sw.add_argument("--samples", type=positive_int, default=256)
    sw.add_argument("--iterations", type=positive_int, default=4)
    sw.add_argument("--timeout", type=positive, default=120.0)
    sw.add_argument("--limit", type=positive_int, help="only the first N problems")
    sw.add_argument("--workers", type=positive_int, default=2)
    sw.add_argument("--seed", type=int, default=0)
    sw.add_argument("--out", help="write the full result as JSON here")
    sw.add_argument("--json", action="store_true", help="one JSON object on stdout")
    sw.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys

    from p2p_tamp.evaluation.sweep import sweep
    from p2p_tamp.optimise.cem import CemConfig
    from p2p_tamp.planner.plan import PlannerConfig

    folder = Path(args.problems if args.problems is not None else test_problems()) / args.family
    paths = sorted(
        folder.glob(f"{args.family}-{args.objects}-*.pddl"),
        key=lambda p: int(p.stem.rsplit("-", 1)[1]),
    )
    if args.limit:
        paths = paths[: args.limit]
    if not paths:
        raise ValueError(f"{folder}: no {args.family}-{args.objects}-*.pddl problems")
    config = PlannerConfig(
        method=args.method,
        proposers=fallback_chain(args.proposer),
        cem=CemConfig(samples=args.samples, iterations=args.iterations),
        timeout=args.timeout,
        seed=args.seed,
    )
    stream = None if args.json else sys.stderr
    result = sweep(paths, config, args.model_dir, args.workers, stream, args.domain)
    payload = {"status": "ok", "family": args.family, "objects": args.objects, **result.to_dict()}
    if args.out:
        Path(args.out).write_text(json.dumps(payload, indent=1, sort_keys=True))
    lines = [
        f"{args.family}-{args.objects} with {args.method} ({args.proposer}): "
        f"{sum(t.success for t in result.trials)}/{len(result.trials)} succeeded "
        f"({100 * result.success_rate:.0f} %), median planning "
        f"{payload['median_plan_seconds']} s",
        "outcomes: " + ", ".join(f"{k} {v}" for k, v in sorted(result.reasons.items())),
    ]
    emit(args, payload, "\n".join(lines))
    return EXIT_OK
