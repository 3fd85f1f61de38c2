"""The `p2p` command: a thin layer that parses flags, calls the library and prints the result.

Exit codes: 0 success, 1 no plan (infeasible, timeout), 2 bad input (file, PDDL, bindings, flags).
`--json` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from typing import Any

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        print(f"p2p: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _emit(args: argparse.Namespace, payload: dict[str, Any], human: str) -> None:
    if args.json:
        print(json.dumps(payload, indent=None, sort_keys=True, ensure_ascii=False))
    else:
        print(human)


def _cmd_check_domain(args: argparse.Namespace) -> int:
    from p2p_tamp.symbolic.summary import summarize

    summary = summarize(args.domain, args.problem)
    lines = [f"domain {summary.domain}: ok"]
    lines.append("types: " + ", ".join(f"{t} < {p}" if p else t for t, p in summary.types.items()))
    lines.append("predicates:")
    lines += [f"  {name}({', '.join(params)})" for name, params in summary.predicates.items()]
    lines.append("actions:")
    lines += [f"  {name}({', '.join(params)})" for name, params in summary.actions.items()]
    if summary.bindings is not None:
        lines.append("bindings:")
        lines += [f"  {name} -> {text}" for name, text in summary.bindings.items()]
    else:
        lines.append("bindings: none (no .bindings.toml beside the domain)")
    if summary.problem is not None:
        p = summary.problem
        lines.append(
            f"problem {p['name']}: ok, {len(p['objects'])} objects, {len(p['init'])} init facts"
        )
        lines.append("  goal: " + " ∧ ".join(p["goal"]))
    _emit(args, {"status": "ok", **summary.to_dict()}, "\n".join(lines))
    return EXIT_OK


def _cmd_solve_symbolic(args: argparse.Namespace) -> int:
    from p2p_tamp.symbolic.pddl import load_task
    from p2p_tamp.symbolic.planning import solve
    from p2p_tamp.symbolic.records import PlanStatus

    task = load_task(args.domain, args.problem)
    result = solve(task, args.planner, args.timeout)
    plan = [str(a) for a in result.skeleton.actions] if result.skeleton else None
    payload = {
        "status": result.status.value,
        "planner": result.planner,
        "problem": task.name,
        "plan": plan,
        "valid": result.valid,
        "seconds": round(result.seconds, 4),
        "message": result.message,
    }
    human = [f"{task.name}: {result.status.value} by {result.planner} in {result.seconds:.2f} s"]
    if plan is not None:
        human += [f"  {i + 1:2d}. {a}" for i, a in enumerate(plan)]
        human.append(f"validation: {'valid' if result.valid else 'INVALID ' + result.message}")
    elif result.message:
        human.append(f"  {result.message}")
    _emit(args, payload, "\n".join(human))
    if result.status == PlanStatus.SOLVED:
        return EXIT_OK if result.valid else EXIT_NO_PLAN
    return EXIT_BAD_INPUT if result.status == PlanStatus.ERROR else EXIT_NO_PLAN


def _cmd_generate(args: argparse.Namespace) -> int:
    from p2p_tamp.data.generate import GenerateConfig, generate

    config = GenerateConfig(
        task=args.task,
        transitions=args.transitions,
        workers=args.workers,
        seed=args.seed,
        shard_size=args.shard_size,
        horizon=args.horizon,
        mask_kernel=args.mask_kernel,
        depth_noise_std=args.depth_noise,
    )
    manifest = generate(
        config, args.out, resume=args.resume, stream=None if args.json else sys.stderr
    )
    dropped = {
        k: sum(s.stats.get(k, 0) for s in manifest.shards)
        for k in ("attempted", "slipped", "hidden", "unstable")
    }
    payload = {
        "status": "ok" if manifest.complete else "incomplete",
        "out": str(args.out),
        "kind": manifest.kind,
        "written": manifest.written,
        "shards": len(manifest.shards),
        **dropped,
    }
    human = (
        f"{args.out}: {manifest.written} {manifest.kind} in {len(manifest.shards)} shards "
        f"({dropped['attempted']} primitives executed; dropped {dropped['slipped']} that slipped, "
        f"{dropped['hidden']} with a hidden segment; {dropped['unstable']} kept were unstable)"
    )
    _emit(args, payload, human)
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from p2p_tamp.bench import BENCHMARKS

    result = BENCHMARKS[args.what](args)
    _emit(args, {"status": "ok", "benchmark": args.what, **result.to_dict()}, result.describe())
    return EXIT_OK


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="p2p", description="Points2Plans planner: symbolic–geometric TAMP.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    check = sub.add_parser("check-domain", help="parse a domain (and problem), print its contents")
    check.add_argument("domain")
    check.add_argument("problem", nargs="?")
    check.add_argument("--json", action="store_true", help="one JSON object on stdout")
    check.set_defaults(func=_cmd_check_domain)

    solve = sub.add_parser("solve-symbolic", help="plan with a symbolic planner and validate")
    solve.add_argument("domain")
    solve.add_argument("problem")
    solve.add_argument("--planner", choices=("fast-downward", "pyperplan"), default="fast-downward")
    solve.add_argument("--timeout", type=_positive, default=60.0, help="seconds (default 60)")
    solve.add_argument("--json", action="store_true", help="one JSON object on stdout")
    solve.set_defaults(func=_cmd_solve_symbolic)

    gen = sub.add_parser(
        "generate", help="generate a single-step transition (or trajectory) dataset"
    )
    gen.add_argument(
        "--task",
        default="mixed",
        choices=("packing", "retrieval", "multi-retrieval", "drawer", "mixed"),
    )
    gen.add_argument("--transitions", type=int, required=True, help="records to generate")
    gen.add_argument("--workers", type=int, default=2)
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--out", required=True, help="dataset directory (manifest + shards)")
    gen.add_argument("--resume", action="store_true", help="continue a killed run in --out")
    gen.add_argument("--shard-size", type=int, default=200)
    gen.add_argument(
        "--horizon", type=int, default=0, help="0: single steps; H: H-step trajectories"
    )
    gen.add_argument(
        "--mask-kernel", type=int, default=0, choices=(0, 5, 10), help="segmentation noise (px)"
    )
    gen.add_argument("--depth-noise", type=float, default=0.0, help="depth noise std (m)")
    gen.add_argument("--json", action="store_true", help="one JSON object on stdout")
    gen.set_defaults(func=_cmd_generate)

    bench = sub.add_parser("bench", help="measure a speed target and print the figure")
    bench.add_argument("what", choices=("datagen", "encoder"))
    bench.add_argument("--workers", type=int, default=2, help="datagen: worker processes")
    bench.add_argument("--transitions", type=int, default=400, help="datagen: transitions to time")
    bench.add_argument("--batch", type=int, default=512, help="encoder: clouds per forward")
    bench.add_argument("--repeats", type=int, default=10, help="encoder: timed forwards (median)")
    bench.add_argument("--json", action="store_true", help="one JSON object on stdout")
    bench.set_defaults(func=_cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    from p2p_tamp.data.shards import ShardError
    from p2p_tamp.sim.scene import SceneError
    from p2p_tamp.symbolic.bindings import BindingsError
    from p2p_tamp.symbolic.pddl import PddlError

    args = build_parser().parse_args(argv)
    try:
        code: int = args.func(args)
    except (PddlError, BindingsError, SceneError, ShardError, ValueError) as error:
        if getattr(args, "json", False):
            print(json.dumps({"status": "bad-input", "error": str(error)}))
        print(f"p2p: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("p2p: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
