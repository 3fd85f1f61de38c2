"""`p2p generate`."""

from __future__ import annotations

import argparse
import sys

from p2p_tamp.cli.common import EXIT_OK, emit
from p2p_tamp.data.generate import TASK_CHOICES
from p2p_tamp.data.policy import PRIMITIVE_WEIGHTS


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    gen = sub.add_parser("generate")
    gen.add_argument(
        "--task",
        default="mixed",
        choices=TASK_CHOICES,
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
    gen.add_argument(
        "--probes",
        type=int,
        default=0,
        metavar="P",
        help="a placements dataset: P pick-and-place probes per observed state, each labelled "
        "with how deep the objects interpenetrate right after it (for p2p "
        "train-interpenetration); --transitions counts the probes",
    )
    gen.add_argument(
        "--weight",
        action="append",
        default=[],
        metavar="PRIMITIVE=W",
        help="override a primitive's weight in the random policy, e.g. --weight open=0.4 "
        "(repeatable; defaults: "
        + ", ".join(f"{k}={v}" for k, v in PRIMITIVE_WEIGHTS.items())
        + ")",
    )
    gen.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="make the shards on a Ray cluster instead of --workers: 'local', 'auto' "
        "(RAY_ADDRESS) or the head's host:port (needs the cluster extra)",
    )
    gen.add_argument("--json", action="store_true", help="one JSON object on stdout")
    gen.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.data.generate import GenerateConfig, generate
    from p2p_tamp.vocabulary import PENETRATION_TOLERANCE

    config = GenerateConfig(
        task=args.task,
        transitions=args.transitions,
        workers=args.workers,
        seed=args.seed,
        shard_size=args.shard_size,
        horizon=args.horizon,
        mask_kernel=args.mask_kernel,
        depth_noise_std=args.depth_noise,
        probes=args.probes,
        primitive_weights=tuple(_weight(text) for text in args.weight),
    )
    manifest = generate(
        config,
        args.out,
        resume=args.resume,
        stream=None if args.json else sys.stderr,
        ray=args.ray,
    )
    dropped = {
        k: sum(s.stats.get(k, 0) for s in manifest.shards)
        for k in ("attempted", "slipped", "hidden", "unstable", "interpenetrating")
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
    if config.probes:
        human = (
            f"{args.out}: {manifest.written} placements in {len(manifest.shards)} shards "
            f"({dropped['interpenetrating']} interpenetrate by more than "
            f"{PENETRATION_TOLERANCE * 1000:.0f} mm; {dropped['hidden']} states dropped with a "
            "hidden segment)"
        )
    emit(args, payload, human)
    return EXIT_OK


def _weight(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        if not sep:
            raise ValueError
        return name.strip(), float(value)
    except ValueError:
        raise ValueError(f"--weight: expected PRIMITIVE=W, got {text!r}") from None
