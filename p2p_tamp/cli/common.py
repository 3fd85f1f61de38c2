"""What every `p2p` command shares: exit codes, the parser that exits 2, one-JSON-object output."""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from p2p_tamp.language.endpoint import LlmSettings
    from p2p_tamp.training.heads import HeadTrainConfig

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT = 0, 1, 2


class Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        print(f"p2p: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def emit(args: argparse.Namespace, payload: dict[str, Any], human: str) -> None:
    """`--json`: exactly one JSON object on stdout; otherwise the human-readable text."""
    if args.json:
        print(json.dumps(payload, indent=None, sort_keys=True, ensure_ascii=False))
    else:
        print(human)


def positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def non_negative(text: str) -> float:
    value = float(text)
    if not value >= 0:  # NaN too
        raise argparse.ArgumentTypeError(f"must be at least 0, got {text}")
    return value


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


def non_negative_int(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be at least 0, got {text}")
    return value


def add_judging_arguments(parser: argparse.ArgumentParser) -> None:
    """--constraints, --prefer and --extents, as `p2p plan` and `p2p evaluate` share them."""
    from p2p_tamp.optimise.problem import CHECKERS, EXTENTS
    from p2p_tamp.planner.plan import PREFERENCES

    parser.add_argument(
        "--constraints",
        choices=CHECKERS,
        default="geometric",
        help="how placements' collisions are judged: geometric (the predicted footprints' gap "
        "against --clearance), learned (the paper's: the checkpoint's interpenetration decoder, "
        "p2p train-interpenetration, between the placed object and the others after the step, "
        "against its calibrated threshold), both",
    )
    parser.add_argument(
        "--prefer",
        choices=PREFERENCES,
        default="first",
        help="which skeleton is planned: first (the paper's: the first whose score passes "
        "ε_s), room (of the --skeletons each proposer offers, the one whose placements leave "
        "the most room to the other objects and the region's edges; slower: it optimises them "
        "all)",
    )
    parser.add_argument(
        "--extents",
        choices=EXTENTS,
        default="crop",
        help="where the optimiser takes objects' extents (footprints, surface fits) from: cloud "
        "(each cloud's own box), learned (the checkpoint's extent decoder, p2p train-extent: "
        "the object's box read from its encoded cloud, for masks as a segmenter gives them), "
        "crop (the default: learned, and before the model reads the clouds each movable "
        "object's is cut to that box, or stretched to fill it, and each support surface's cut "
        "to its map box: what a dilated mask took in of the table, the wall or a neighbour, and "
        "what an eroded one left out; an eroded shelf board's becomes its top face from the map)",
    )


def add_head_arguments(
    parser: argparse.ArgumentParser, epochs: int, hidden: tuple[int, ...]
) -> None:
    """--epochs, --lr, --hidden, --seed, --threads and --json of the commands that train a
    checkpoint's side decoders (`training.heads`), with these defaults."""
    parser.add_argument("--epochs", type=positive_int, default=epochs)
    parser.add_argument("--lr", type=positive, default=1e-3)
    parser.add_argument(
        "--hidden", type=positive_int, nargs="+", default=list(hidden), help="layer widths"
    )
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch CPU threads (0: torch's default)"
    )
    parser.add_argument("--json", action="store_true", help="one JSON object on stdout")


def head_config(args: argparse.Namespace) -> HeadTrainConfig:
    """The `add_head_arguments` as a training config; sets torch's threads when given."""
    import torch

    from p2p_tamp.training.heads import HeadTrainConfig

    if args.threads:
        torch.set_num_threads(args.threads)
    return HeadTrainConfig(
        epochs=args.epochs, lr=args.lr, seed=args.seed, hidden=tuple(args.hidden)
    )


def add_llm_arguments(parser: argparse.ArgumentParser) -> None:
    """The llm proposer's endpoint flags (environment variables fill what is not given)."""
    group = parser.add_argument_group("llm proposer (any OpenAI-compatible chat endpoint)")
    group.add_argument("--llm-base-url", help="e.g. http://127.0.0.1:8000/v1 (OPENAI_BASE_URL)")
    group.add_argument("--llm-model", help="model name (P2P_LLM_MODEL or OPENAI_MODEL)")
    group.add_argument("--llm-key", help="API key (OPENAI_API_KEY; local servers take any)")
    group.add_argument("--llm-timeout", type=positive, default=60.0, help="seconds per call")
    group.add_argument("--llm-retries", type=int, default=3, help="on 429, 5xx and timeouts")
    group.add_argument("--candidates", type=positive_int, default=5, help="task plans asked, N")
    group.add_argument("--temperature", type=float, default=0.0)
    group.add_argument(
        "--llm-output",
        choices=("auto", "json_schema", "json_object", "text"),
        default="auto",
        help="constrain answers to the problem's JSON schema as response_format json_schema "
        "(OpenAI, vLLM, llama.cpp) or json_object (llama-cpp-python), or free text; auto: the "
        "first the endpoint accepts, remembered for the run",
    )


def llm_settings(args: argparse.Namespace) -> LlmSettings:
    """The endpoint from the flags and environment; EndpointNotConfigured (exit 2) if none."""
    from p2p_tamp.language.endpoint import LlmSettings

    return LlmSettings.from_env(
        args.llm_base_url,
        args.llm_model,
        args.llm_key,
        timeout=args.llm_timeout,
        retries=args.llm_retries,
        candidates=args.candidates,
        temperature=args.temperature,
        seed=args.seed,
        output=args.llm_output,
    )
