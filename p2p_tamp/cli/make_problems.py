"""`p2p make-problems`."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_OK, emit
from p2p_tamp.data.problems import FAMILY_SIZES


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    mk = sub.add_parser("make-problems")
    mk.add_argument("--task", required=True, choices=sorted(FAMILY_SIZES))
    mk.add_argument("--objects", type=int, required=True, help="movable objects per scene")
    mk.add_argument("--seed", type=int, default=0, help="1 reproduces the shipped test split")
    mk.add_argument("--count", type=int, default=1)
    mk.add_argument("--out", required=True, help="output directory")
    mk.add_argument("--json", action="store_true", help="one JSON object on stdout")
    mk.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.data.problems import make_problems

    paths = make_problems(args.task, args.objects, args.seed, args.count, args.out)
    payload = {"status": "ok", "problems": [str(p) for p in paths]}
    emit(
        args,
        payload,
        "\n".join(f"wrote {p} (+ {p.with_suffix('.scene.json').name})" for p in paths),
    )
    return EXIT_OK
