"""`p2p train-interpenetration`."""

from __future__ import annotations

import argparse
import sys

from p2p_tamp.cli.common import EXIT_OK, emit, non_negative_int, positive_int


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ti = sub.add_parser("train-interpenetration")
    ti.add_argument("--model", required=True, help="checkpoint directory (frozen, rolled out)")
    ti.add_argument(
        "--data",
        required=True,
        action="append",
        help="placement probes, p2p generate --probes (repeatable)",
    )
    ti.add_argument(
        "--val",
        action="append",
        default=[],
        help="held-out probes: the threshold is calibrated on them, pooled (repeatable)",
    )
    ti.add_argument(
        "--out",
        help="where interpenetration.pt and .json go (default: the checkpoint directory)",
    )
    ti.add_argument("--epochs", type=positive_int, default=30)
    ti.add_argument("--lr", type=float, default=1e-3)
    ti.add_argument(
        "--hidden", type=positive_int, nargs="+", default=[256, 128], help="layer widths"
    )
    ti.add_argument("--seed", type=int, default=0)
    ti.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch CPU threads (0: torch's default)"
    )
    ti.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ti.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    import torch

    from p2p_tamp.model.checkpoint import load_checkpoint
    from p2p_tamp.model.interpenetration import save_interpenetration_decoder
    from p2p_tamp.training.heads import HeadTrainConfig
    from p2p_tamp.training.interpenetration import placement_samples, train_interpenetration

    if args.threads:
        torch.set_num_threads(args.threads)
    config = HeadTrainConfig(
        epochs=args.epochs, lr=args.lr, seed=args.seed, hidden=tuple(args.hidden)
    )
    model = load_checkpoint(args.model).model
    stream = None if args.json else sys.stderr
    train = placement_samples(model, args.data, stream=stream)
    val = {d: placement_samples(model, [d], stream=stream) for d in args.val}
    decoder, report = train_interpenetration(model.config.latent_dim, train, val, config, stream)
    if stream:
        stream.write("\n")
    out = Path(args.out or args.model)
    out.mkdir(parents=True, exist_ok=True)
    command = "p2p " + " ".join(args.argv)
    save_interpenetration_decoder(
        decoder, out, {"command": command, "data": list(args.data), **report}
    )
    lines = [
        f"interpenetration decoder of {args.model} -> {out} ({report['probes']} probes, "
        f"{report['pairs']} pairs, {report['positives']} interpenetrating; {report['seconds']} "
        f"s; threshold {report['threshold']})"
    ]
    for name, held in report["held_out"].items():
        d, g = held["decoder"], held["cloud_boxes"]
        lines.append(
            f"{name}: precision / recall / F1 {d['precision']:.3f} / {d['recall']:.3f} / "
            f"{d['f1']:.3f} (the clouds' boxes overlapping: {g['precision']:.3f} / "
            f"{g['recall']:.3f} / {g['f1']:.3f}; {held['positives']} of {held['pairs']} pairs)"
        )
    emit(args, {"status": "ok", "out": str(out), **report}, "\n".join(lines))
    return EXIT_OK
