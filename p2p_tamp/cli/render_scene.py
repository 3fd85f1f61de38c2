"""`p2p render-scene`."""

from __future__ import annotations

import argparse

from p2p_tamp.cli.common import EXIT_OK, emit


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    rs = sub.add_parser("render-scene")
    rs.add_argument("problem", help="a problem .pddl (scene beside it) or a .scene.json")
    rs.add_argument("--out", required=True, help="PNG file to write")
    rs.add_argument("--seed", type=int, default=0, help="farthest-point-sampling seed")
    rs.add_argument("--json", action="store_true", help="one JSON object on stdout")
    rs.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.evaluation.pictures import render_scene_picture

    out = render_scene_picture(args.problem, args.out, seed=args.seed)
    emit(args, {"status": "ok", "picture": str(out)}, f"wrote {out}")
    return EXIT_OK
