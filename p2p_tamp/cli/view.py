"""`p2p view DIR`: (re)write DIR/plan.html, the interactive 3D view, from DIR/plan.json (as
`p2p plan --out DIR` wrote it), without planning again."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from p2p_tamp.cli.common import EXIT_OK, emit


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    vi = sub.add_parser("view")
    vi.add_argument("folder", help="a folder p2p plan --out wrote (plan.json in it)")
    vi.add_argument("--json", action="store_true", help="one JSON object on stdout")
    vi.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.evaluation.view import ViewData, write_page

    source = Path(args.folder) / "plan.json"
    if not source.is_file():
        raise ValueError(f"{args.folder}: no plan.json in it (p2p plan --out FOLDER writes one)")
    try:
        stored = json.loads(source.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{source}: not JSON ({error})") from None
    if not isinstance(stored, dict) or "view" not in stored:
        raise ValueError(f"{source}: no 'view' in it (written by an older p2p plan --out?)")
    try:
        view = ViewData.from_dict(stored["view"])
    except (KeyError, TypeError, ValueError) as error:
        raise ValueError(f"{source}: 'view' is damaged ({type(error).__name__}: {error})") from None
    path = write_page(view, Path(args.folder) / "plan.html")
    size = path.stat().st_size
    emit(args, {"status": "ok", "page": str(path), "bytes": size}, str(path))
    return EXIT_OK
