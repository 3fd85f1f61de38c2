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
    mk.add_argument(
        "--packing-fill",
        nargs=2,
        type=float,
        metavar=("LOW", "HIGH"),
        help="packing: the share of the shelf the objects' footprints cover, drawn in this "
        "range (training and the shipped catalogue: 0.35 0.5; higher is tighter)",
    )
    mk.add_argument(
        "--shelf-depth",
        nargs=2,
        type=float,
        metavar=("LOW", "HIGH"),
        help="packing: the low shelf's depth (m), drawn in this range (training: 0.28 0.36)",
    )
    mk.add_argument(
        "--image-size",
        type=int,
        metavar="PIXELS",
        help="packing: the camera's image width and height (training and the shipped catalogue: "
        "256; the noise suite's mask kernels are in these pixels)",
    )
    mk.add_argument("--out", required=True, help="output directory")
    mk.add_argument("--json", action="store_true", help="one JSON object on stdout")
    mk.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.data.problems import make_problems
    from p2p_tamp.sim.generate import IMAGE_SIZE, PACKING_FILL, SceneShift

    shift = None
    if any(v is not None for v in (args.packing_fill, args.shelf_depth, args.image_size)):
        if args.task != "packing":
            raise ValueError(
                "--packing-fill, --shelf-depth, --image-size: for --task packing only, "
                f"not {args.task}"
            )
        shift = SceneShift(
            shelf_depth=None if args.shelf_depth is None else tuple(args.shelf_depth),
            packing_fill=PACKING_FILL if args.packing_fill is None else tuple(args.packing_fill),
            image_size=IMAGE_SIZE if args.image_size is None else args.image_size,
        )
    paths = make_problems(args.task, args.objects, args.seed, args.count, args.out, shift)
    payload = {"status": "ok", "problems": [str(p) for p in paths]}
    emit(
        args,
        payload,
        "\n".join(f"wrote {p} (+ {p.with_suffix('.scene.json').name})" for p in paths),
    )
    return EXIT_OK
