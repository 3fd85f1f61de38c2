"""`p2p train-extent`."""

from __future__ import annotations

import argparse
import sys

from p2p_tamp.cli.common import EXIT_OK, emit, non_negative_int, positive_int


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
    te.add_argument("--epochs", type=positive_int, default=40)
    te.add_argument("--lr", type=float, default=1e-3)
    te.add_argument(
        "--hidden", type=positive_int, nargs="+", default=[128, 128], help="layer widths"
    )
    te.add_argument("--seed", type=int, default=0)
    te.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch CPU threads (0: torch's default)"
    )
    te.add_argument("--json", action="store_true", help="one JSON object on stdout")
    te.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import torch

    from p2p_tamp.model.checkpoint import load_checkpoint
    from p2p_tamp.model.extent import save_extent_decoder
    from p2p_tamp.training.extent import extent_samples, train_extent
    from p2p_tamp.training.heads import HeadTrainConfig

    if args.threads:
        torch.set_num_threads(args.threads)
    config = HeadTrainConfig(
        epochs=args.epochs, lr=args.lr, seed=args.seed, hidden=tuple(args.hidden)
    )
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
