"""What every `p2p` command shares: exit codes, the parser that exits 2, one-JSON-object output."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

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


def positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value
