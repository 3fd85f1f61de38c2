"""`p2p eval-model`."""

from __future__ import annotations

import argparse
import json
from typing import Any

from p2p_tamp.cli.common import EXIT_OK, emit, non_negative_int
from p2p_tamp.rollout.strategies import rollout_strategies


def add(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    ev = sub.add_parser("eval-model")
    ev.add_argument("--model", required=True, help="checkpoint directory")
    ev.add_argument(
        "--data",
        required=True,
        action="append",
        help="transitions or trajectories dataset (repeatable)",
    )
    ev.add_argument(
        "--rollout", nargs="+", default=["hybrid", "latent"], choices=rollout_strategies()
    )
    ev.add_argument(
        "--threads", type=non_negative_int, default=0, help="torch CPU threads (0: torch's default)"
    )
    ev.add_argument(
        "--calibrate", help="held-out transitions: fit per-predicate thresholds first, store them"
    )
    ev.add_argument(
        "--scale-scores",
        action="append",
        default=[],
        metavar="DATA",
        help="held-out transitions (repeatable, fitted together): fit the Platt scaling of the "
        "probabilities the planner's goal score multiplies, store it in config.json",
    )
    ev.add_argument(
        "--crop",
        action="store_true",
        help="cut every movable object's cloud to the box the checkpoint's extent decoder reads "
        "from it first, as p2p plan --extents crop does (single-step transitions only)",
    )
    ev.add_argument(
        "--card", action="store_true", help="write MODEL_CARD.md + eval.json beside the weights"
    )
    ev.add_argument(
        "--train-data", help="training set, for the card when the checkpoint does not record it"
    )
    ev.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ev.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from p2p_tamp.data.shards import read_dataset, read_manifest
    from p2p_tamp.evaluation.model_eval import evaluate_horizons, evaluate_single_step
    from p2p_tamp.model.checkpoint import load_checkpoint
    from p2p_tamp.training.dataset import load_transitions

    if args.threads:
        import torch

        torch.set_num_threads(args.threads)
    loaded = load_checkpoint(args.model)
    if args.calibrate:
        from p2p_tamp.training.calibration import calibrate_thresholds, store_thresholds

        calibrated = calibrate_thresholds(loaded.model, load_transitions(args.calibrate))
        store_thresholds(args.model, calibrated)
        loaded = load_checkpoint(args.model)
    if args.scale_scores:
        from p2p_tamp.training.calibration import calibrate_scaling, store_scaling

        sets = [load_transitions(d) for d in args.scale_scores]
        store_scaling(args.model, calibrate_scaling(loaded.model, sets))
        loaded = load_checkpoint(args.model)
    thresholds = loaded.config.thresholds or None
    report: dict[str, Any] = {"status": "ok", "model": args.model, "variant": loaded.model.variant}
    crop = None
    if args.crop:
        import numpy as np

        from p2p_tamp.evaluation.model_eval import crop_transitions
        from p2p_tamp.model.extent import load_extent_decoder

        crop = load_extent_decoder(args.model, loaded.model.config.feature_dim)
        report["crop"] = True
    lines = [f"{args.model} ({loaded.model.variant})"]
    for directory in args.data:
        if read_manifest(directory).kind == "transitions":
            data = load_transitions(directory)
            if crop is not None:
                data = crop_transitions(loaded.model, crop, data, np.random.default_rng(0))
            single = evaluate_single_step(loaded.model, data, thresholds=thresholds)
            report.setdefault("single_step", {})[directory] = single
            pose = single["pose_error_cm"]["moved_object"]
            lines.append(
                f"single step on {directory} ({single['transitions']} transitions): "
                + ", ".join(f"{g} F1 {v:.3f}" for g, v in single["current"]["per_group"].items())
                + "; predicted t+1: "
                + ", ".join(f"{g} F1 {v:.3f}" for g, v in single["predicted"]["per_group"].items())
                + f"; moved-object pose error median {pose['median']:.2f} cm"
                + _commanded_note(single["pose_error_cm"]["commanded_offset"])
            )
        else:
            if crop is not None:
                raise ValueError(f"{directory}: --crop takes single-step transitions only")
            _, arrays = read_dataset(directory)
            horizons = evaluate_horizons(loaded.model, arrays, strategies=args.rollout)
            report.setdefault("multi_step", {})[directory] = horizons
            for strategy in args.rollout:
                lines.append(
                    f"{strategy} rollout on {directory} ({horizons['trajectories']} trajectories):"
                )
                lines += [
                    f"  h={h['h']}: position error median {h['position_error_cm_median']:.2f} cm, "
                    f"spatial+feasibility F1 {h['f1_spatial_feasibility']:.3f}"
                    for h in horizons[strategy]
                ]
    if args.card:
        from pathlib import Path

        from p2p_tamp.evaluation.model_card import EVAL_FILE, model_card

        command = "p2p " + " ".join(args.argv)
        card = Path(args.model) / "MODEL_CARD.md"
        card.write_text(model_card(args.model, report, command, args.train_data))
        (Path(args.model) / EVAL_FILE).write_text(json.dumps(report, indent=1, sort_keys=True))
        lines.append(f"wrote {card}")
    emit(args, report, "\n".join(lines))
    return EXIT_OK


def _commanded_note(stats: dict[str, Any]) -> str:
    if not stats["count"]:
        return ""
    return f" (commanded displacement, no model: {stats['median']:.2f} cm)"
