"""`p2p train`."""

from __future__ import annotations

import argparse
import dataclasses

from p2p_tamp.cli.common import EXIT_OK, emit, non_negative_int
from p2p_tamp.model.dynamics import dynamics_variants


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    tr = sub.add_parser("train")
    tr.add_argument(
        "--data",
        required=True,
        action="append",
        help="dataset directory from p2p generate; repeat to train on several at once",
    )
    tr.add_argument("--val", help="held-out dataset directory, evaluated every epoch")
    tr.add_argument("--variant", default="delta", choices=dynamics_variants())
    tr.add_argument("--out", required=True, help="checkpoint directory, e.g. learned_models/delta")
    tr.add_argument("--epochs", type=int, default=10)
    tr.add_argument("--batch-size", type=int, default=32)
    tr.add_argument("--lr", type=float, default=1e-4)
    tr.add_argument(
        "--lr-decay-epochs",
        type=int,
        default=0,
        help="cosine-anneal the learning rate to zero over the last N epochs (default 0: constant)",
    )
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--device", default="cpu", choices=("cpu", "cuda"))
    tr.add_argument("--small", action="store_true", help="tiny model (smoke runs, tests)")
    tr.add_argument(
        "--dropout",
        type=float,
        help="transformer dropout (default 0; 0.1 is PyTorch's default and blurs the pose)",
    )
    tr.add_argument(
        "--skip-corrupt", action="store_true", help="skip unreadable shards with a warning"
    )
    tr.add_argument(
        "--threads",
        type=non_negative_int,
        default=0,
        help="torch CPU threads (0: torch's default); use 1 per "
        "run when runs share the cores, oversubscribed threads slow PyTorch down many times over",
    )
    tr.add_argument(
        "--resume", action="store_true", help="continue from the training state in --out"
    )
    tr.add_argument(
        "--init",
        metavar="CHECKPOINT",
        help="fine-tune: start from this checkpoint's weights (same variant; its model config is "
        "used) with a fresh optimiser and schedule",
    )
    tr.add_argument(
        "--freeze-encoder",
        action="store_true",
        help="with --init: keep the checkpoint's encoder and train the rest on its features, "
        "computed once before the first epoch (an epoch then takes seconds, not minutes)",
    )
    tr.add_argument(
        "--moved-weight",
        type=float,
        default=1.0,
        help="weight of the moved object's relations in the predicted-relation loss L_fp "
        "(default 1: the paper's plain mean)",
    )
    tr.add_argument("--json", action="store_true", help="one JSON object on stdout")
    tr.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from pathlib import Path

    from p2p_tamp.model.checkpoint import TRAINING_STATE_FILE, read_config
    from p2p_tamp.model.config import ModelConfig
    from p2p_tamp.training.batch import TransitionBatch
    from p2p_tamp.training.dataset import load_transitions
    from p2p_tamp.training.losses import LossConfig
    from p2p_tamp.training.trainer import TrainConfig, train

    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    state = Path(args.out) / TRAINING_STATE_FILE
    if args.resume and not state.exists():
        raise ValueError(f"{args.out}: no training state ({TRAINING_STATE_FILE}) to resume")
    if not args.resume and (state.exists() or (Path(args.out) / "weights.pt").exists()):
        raise ValueError(f"{args.out} already holds a model; pass --resume or choose another --out")
    if args.freeze_encoder and not args.init:
        raise ValueError("--freeze-encoder keeps a trained encoder: give it with --init")
    if args.init:
        if args.small:
            raise ValueError("--init takes the model config from the checkpoint; drop --small")
        model = read_config(args.init).model
    else:
        model = ModelConfig.small() if args.small else ModelConfig()
    if args.dropout is not None:
        model = dataclasses.replace(model, dropout=args.dropout)
    config = TrainConfig(
        variant=args.variant,
        model=model,
        loss=LossConfig(moved_pair_weight=args.moved_weight),
        learning_rate=args.lr,
        lr_decay_epochs=args.lr_decay_epochs,
        batch_size=args.batch_size,
        epochs=args.epochs,
        seed=args.seed,
        device=args.device,
        progress=not args.json,
        data=", ".join(args.data),
        init=str(args.init or ""),
        freeze_encoder=args.freeze_encoder,
    )
    data = TransitionBatch.concatenate(
        [load_transitions(d, skip_corrupt=args.skip_corrupt) for d in args.data]
    )
    validation = load_transitions(args.val, skip_corrupt=args.skip_corrupt) if args.val else None
    result = train(config, data, args.out, validation=validation, resume=args.resume)
    final = result.history[-1] if result.history else {}
    payload = {
        "status": "ok",
        "out": str(result.out_dir),
        "epochs": len(result.history),
        "final": final,
    }
    loss = final.get("train_loss", {}).get("total", float("nan"))
    emit(
        args,
        payload,
        f"{result.out_dir}: {len(result.history)} epochs, final train loss {loss:.4f}",
    )
    return EXIT_OK
