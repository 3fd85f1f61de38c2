"""`p2p train-interpenetration`."""

from __future__ import annotations

import argparse
import sys

from p2p_tamp.cli.common import EXIT_OK, add_head_arguments, emit, head_config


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
    add_head_arguments(ti, epochs=30, hidden=(256, 128))
    ti.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from p2p_tamp.model.checkpoint import load_checkpoint
    from p2p_tamp.model.interpenetration import save_interpenetration_decoder
    from p2p_tamp.training.interpenetration import placement_samples, train_interpenetration

    config = head_config(args)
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
