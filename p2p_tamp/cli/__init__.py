"""The `p2p` command: a thin layer that parses flags, calls the library and prints the result.

One module per command, each with `add(subparsers)` and `run(args) -> exit code`. Exit codes: 0
success, 1 no plan (infeasible, timeout, execution failed), 2 bad input (file, PDDL, bindings,
scene, checkpoint, flags). `--json` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence

from p2p_tamp.allocator import keep_freed_memory
from p2p_tamp.cli import (
    bench,
    check_domain,
    detect,
    eval_model,
    evaluate,
    generate,
    goal,
    make_problems,
    plan,
    plot_horizons,
    propose,
    render_scene,
    solve_symbolic,
    sweep,
    train,
)
from p2p_tamp.cli.common import EXIT_BAD_INPUT, Parser

COMMANDS = (
    check_domain,
    solve_symbolic,
    make_problems,
    render_scene,
    generate,
    train,
    eval_model,
    plot_horizons,
    detect,
    goal,
    propose,
    plan,
    sweep,
    evaluate,
    bench,
)


def build_parser() -> Parser:
    parser = Parser(prog="p2p", description="Points2Plans planner: symbolic–geometric TAMP.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for command in COMMANDS:
        command.add(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    # Tensors freed between encoder chunks are reused instead of page-faulted back in.
    keep_freed_memory()
    try:
        code: int = args.func(args)
    except (ValueError, OSError) as error:
        # Every input error of the library is a ValueError subclass naming the file / key at
        # fault (PddlError, BindingsError, SceneError, ShardError, CheckpointError, config
        # checks); OSError covers unreadable or unwritable paths.
        # One line, whatever the message (the goal reader lists its accepted forms).
        text = "; ".join(line.strip() for line in str(error).splitlines() if line.strip())
        if getattr(args, "json", False):
            print(json.dumps({"status": "bad-input", "error": text}))
        print(f"p2p: error: {text}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("p2p: interrupted", file=sys.stderr)
        return 130
    return code
