"""The `p2p` command: a thin layer that parses flags, calls the library and prints the result.

One module per command, each with `add(subparsers)` and `run(args) -> exit code`. Exit codes: 0
success, 1 no plan (infeasible, timeout, execution failed), 2 bad input (file, PDDL, bindings,
scene, checkpoint, flags). `--json` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import importlib
import json
import sys
from collections.abc import Sequence
from typing import Final

from p2p_tamp.allocator import keep_freed_memory
from p2p_tamp.cli.common import EXIT_BAD_INPUT, Parser
from p2p_tamp.registry import plugin_errors

#: command → (its module in p2p_tamp.cli, its one-line summary), in the order `p2p --help` lists
#: them. Only the module of the command being run is imported: the others' dependencies (torch,
#: PyBullet, the planners, openai) would cost seconds of start-up that the command does not need,
#: and `p2p --help` (or an unknown command) lists the summaries without importing any.
COMMANDS: Final[dict[str, tuple[str, str]]] = {
    "check-domain": ("check_domain", "parse a domain (and problem), print its contents"),
    "solve-symbolic": ("solve_symbolic", "plan with a symbolic planner and validate"),
    "make-problems": ("make_problems", "make scene-backed benchmark problems (PDDL + scene)"),
    "render-scene": ("render_scene", "picture: camera image beside the segmented clouds"),
    "generate": (
        "generate",
        "generate a single-step transition (or trajectory, or placement probe) dataset",
    ),
    "train": ("train", "train a relational dynamics model on generated transitions"),
    "train-extent": (
        "train_extent",
        "train a checkpoint's extent decoder (boxes from noisy clouds), its encoder frozen",
    ),
    "train-interpenetration": (
        "train_interpenetration",
        "train a checkpoint's interpenetration decoder (the learned checker), the model frozen",
    ),
    "eval-model": ("eval_model", "single-step and horizon accuracy of a checkpoint"),
    "plot-horizons": (
        "plot_horizons",
        "picture: position error and F1 per horizon, from eval-model reports",
    ),
    "detect": ("detect", "detected facts with probabilities, against the :init"),
    "goal": ("goal", "read a goal in plain words as PDDL (no LLM)"),
    "propose": ("propose", "list a proposer's skeletons for a problem"),
    "observe": ("observe", "write a scene's observation as files (observation.npz, map.json)"),
    "plan": ("plan", "plan from point clouds: a scene's or an observation's (and execute it)"),
    "view": ("view", "(re)write the interactive 3D view of a plan from its plan.json"),
    "sweep": ("sweep", "plan + execute a family's test problems, count outcomes"),
    "evaluate": (
        "evaluate",
        "run an experiment suite (plan + execute), write results, report, plots",
    ),
    "compare-runs": (
        "compare_runs",
        "two evaluate runs trial by trial: the same outcomes? time per stage",
    ),
    "bench": ("bench", "measure a speed target and print the figure"),
}


def build_parser(command: str | None = None) -> Parser:
    """The parser of `command` alone, or a listing of every command (their summaries, none of
    their arguments)."""
    parser = Parser(prog="p2p", description="Points2Plans planner: symbolic–geometric TAMP.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    for name, (module, summary) in COMMANDS.items():
        if command == name:
            importlib.import_module(f"p2p_tamp.cli.{module}").add(sub)
        elif command is None:
            sub.add_parser(name, help=summary)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    words = list(sys.argv[1:] if argv is None else argv)
    command = next((w for w in words if not w.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    for error in plugin_errors():  # a broken plugin of another package: said, then skipped
        print(f"p2p: warning: {error}", file=sys.stderr)
    args = parser.parse_args(words)
    args.argv = words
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
