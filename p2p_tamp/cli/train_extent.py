"""`p2p train-extent`."""

from __future__ import annotations

import argparse
import sys

from p2p_tamp.cli.common import EXIT_OK, add_head_arguments, emit, head_config


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    te = sub.add_parser("train-extent")
    te.add_argument("--model", required=True, help="checkpoint directory (its encoder is used)")
    te.add_argument(
        "--data", required=True, action="append", help="transitions with exact boxes (repeatable)"
    )
    te.add_argument(
        "--val", action="append", default=[], help="held-out transitions, reported (repeatable)"
    )
    te.add_argument(
        "--out", help="where extent.pt and extent.json go (default: the checkpoint directory)"
    )
    add_head_arguments(te, epochs=40, hidden=(128, 128))
    te.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from p2p_tamp.model.checkpoint import load_checkpoint
    from p2p_tamp.model.extent import save_extent_decoder
    from p2p_tamp.training.extent import extent_samples, train_extent

    config = head_config(args)
    model = load_checkpoint(args.model).model
    stream = None if args.json else sys.stderr
    train = extent_samples(model, args.data, stream)
    val = {d: extent_samples(model, [d], stream) for d in args.val}
    decoder, report = train_extent(model.config.feature_dim, train, val, config, stream)
    if stream:
        stream.write("\n")
    out = Path(args.out or args.model)
    out.mkdir(parents=True, exist_ok=True)
    command = "p2p train-extent " + " ".join(a for a in args.argv if a != "train-extent")
    save_extent_decoder(decoder, out, {"command": command, "data": list(args.data), **report})
    lines = [
        f"extent decoder of {args.model} -> {out} ({report['samples']} clouds, "
        f"{report['seconds']} s)"
    ]
    for name, errors in report["median_corner_error_cm"].items():
        tail = report["p90_corner_error_cm"][name]
        lines.append(
            f"{name}: corner error median / 90th percentile {errors['cloud']:.2f} / "
            f"{tail['cloud']:.2f} cm from the cloud's box, {errors['decoder']:.2f} / "
            f"{tail['decoder']:.2f} cm from the decoder ({errors['objects']} clouds)"
        )
    emit(args, {"status": "ok", "out": str(out), **report}, "\n".join(lines))
    return EXIT_OK
