"""`p2p bench`."""

from __future__ import annotations

import argparse

from p2p_tamp.bench import BENCHMARKS
from p2p_tamp.cli.common import EXIT_OK, emit, non_negative_int


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    bench = sub.add_parser("bench")
    bench.add_argument("what", choices=sorted(BENCHMARKS))
    bench.add_argument("--workers", type=int, default=2, help="datagen: worker processes")
    bench.add_argument("--transitions", type=int, default=400, help="datagen: transitions to time")
    bench.add_argument("--batch", type=int, default=512, help="encoder: clouds per forward")
    bench.add_argument("--repeats", type=int, default=10, help="encoder: timed forwards (median)")
    bench.add_argument(
        "--problems",
        type=int,
        default=5,
        help="plan: packing-4 problems timed; cleaning: scenes per family; symbolic: problems "
        "per family and size; stopping: packing problems per size (5 and 6 objects); "
        "observations: problems per family; engine, view: packing-4 problems",
    )
    bench.add_argument("--samples", type=int, default=256, help="plan, engine, view: CEM samples K")
    bench.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch CPU threads (0: default)"
    )
    bench.add_argument("--json", action="store_true", help="one JSON object on stdout")
    bench.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.threads:
        import torch

        torch.set_num_threads(args.threads)

    result = BENCHMARKS[args.what](args)
    emit(args, {"status": "ok", "benchmark": args.what, **result.to_dict()}, result.describe())
    return EXIT_OK
