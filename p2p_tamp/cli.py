"""The `p2p` command: a thin layer that parses flags, calls the library and prints the result.

Exit codes: 0 success, 1 no plan (infeasible, timeout), 2 bad input (file, PDDL, bindings, flags).
`--json` prints exactly one JSON object on stdout.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from typing import Any

from p2p_tamp.allocator import keep_freed_memory

EXIT_OK, EXIT_NO_PLAN, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        print(f"p2p: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def _emit(args: argparse.Namespace, payload: dict[str, Any], human: str) -> None:
    if args.json:
        print(json.dumps(payload, indent=None, sort_keys=True, ensure_ascii=False))
    else:
        print(human)


def _cmd_check_domain(args: argparse.Namespace) -> int:
    from p2p_tamp.symbolic.summary import summarize

    summary = summarize(args.domain, args.problem)
    lines = [f"domain {summary.domain}: ok"]
    lines.append("types: " + ", ".join(f"{t} < {p}" if p else t for t, p in summary.types.items()))
    lines.append("predicates:")
    lines += [f"  {name}({', '.join(params)})" for name, params in summary.predicates.items()]
    lines.append("actions:")
    lines += [f"  {name}({', '.join(params)})" for name, params in summary.actions.items()]
    if summary.bindings is not None:
        lines.append("bindings:")
        lines += [f"  {name} -> {text}" for name, text in summary.bindings.items()]
    else:
        lines.append("bindings: none (no .bindings.toml beside the domain)")
    if summary.problem is not None:
        p = summary.problem
        lines.append(
            f"problem {p['name']}: ok, {len(p['objects'])} objects, {len(p['init'])} init facts"
        )
        lines.append("  goal: " + " ∧ ".join(p["goal"]))
    _emit(args, {"status": "ok", **summary.to_dict()}, "\n".join(lines))
    return EXIT_OK


def _cmd_solve_symbolic(args: argparse.Namespace) -> int:
    from p2p_tamp.symbolic.pddl import load_task
    from p2p_tamp.symbolic.planning import solve
    from p2p_tamp.symbolic.records import PlanStatus

    task = load_task(args.domain, args.problem)
    result = solve(task, args.planner, args.timeout)
    plan = [str(a) for a in result.skeleton.actions] if result.skeleton else None
    payload = {
        "status": result.status.value,
        "planner": result.planner,
        "problem": task.name,
        "plan": plan,
        "valid": result.valid,
        "seconds": round(result.seconds, 4),
        "message": result.message,
    }
    human = [f"{task.name}: {result.status.value} by {result.planner} in {result.seconds:.2f} s"]
    if plan is not None:
        human += [f"  {i + 1:2d}. {a}" for i, a in enumerate(plan)]
        human.append(f"validation: {'valid' if result.valid else 'INVALID ' + result.message}")
    elif result.message:
        human.append(f"  {result.message}")
    _emit(args, payload, "\n".join(human))
    if result.status == PlanStatus.SOLVED:
        return EXIT_OK if result.valid else EXIT_NO_PLAN
    return EXIT_BAD_INPUT if result.status == PlanStatus.ERROR else EXIT_NO_PLAN


def _cmd_generate(args: argparse.Namespace) -> int:
    from p2p_tamp.data.generate import GenerateConfig, generate

    config = GenerateConfig(
        task=args.task,
        transitions=args.transitions,
        workers=args.workers,
        seed=args.seed,
        shard_size=args.shard_size,
        horizon=args.horizon,
        mask_kernel=args.mask_kernel,
        depth_noise_std=args.depth_noise,
    )
    manifest = generate(
        config, args.out, resume=args.resume, stream=None if args.json else sys.stderr
    )
    dropped = {
        k: sum(s.stats.get(k, 0) for s in manifest.shards)
        for k in ("attempted", "slipped", "hidden", "unstable")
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
    _emit(args, payload, human)
    return EXIT_OK


def _cmd_bench(args: argparse.Namespace) -> int:
    from p2p_tamp.bench import BENCHMARKS

    result = BENCHMARKS[args.what](args)
    _emit(args, {"status": "ok", "benchmark": args.what, **result.to_dict()}, result.describe())
    return EXIT_OK


def _commanded_note(stats: dict[str, Any]) -> str:
    if not stats["count"]:
        return ""
    return f" (commanded displacement, no model: {stats['median']:.2f} cm)"


def _cmd_train(args: argparse.Namespace) -> int:
    from pathlib import Path

    from p2p_tamp.model.checkpoint import TRAINING_STATE_FILE, read_config
    from p2p_tamp.model.config import ModelConfig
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
        data=str(args.data),
        init=str(args.init or ""),
        freeze_encoder=args.freeze_encoder,
    )
    data = load_transitions(args.data, skip_corrupt=args.skip_corrupt)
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
    _emit(
        args,
        payload,
        f"{result.out_dir}: {len(result.history)} epochs, final train loss {loss:.4f}",
    )
    return EXIT_OK


def _cmd_eval_model(args: argparse.Namespace) -> int:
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
    thresholds = loaded.config.thresholds or None
    report: dict[str, Any] = {"status": "ok", "model": args.model, "variant": loaded.model.variant}
    lines = [f"{args.model} ({loaded.model.variant})"]
    for directory in args.data:
        if read_manifest(directory).kind == "transitions":
            single = evaluate_single_step(
                loaded.model, load_transitions(directory), thresholds=thresholds
            )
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
    _emit(args, report, "\n".join(lines))
    return EXIT_OK


def _cmd_make_problems(args: argparse.Namespace) -> int:
    from p2p_tamp.data.problems import make_problems

    paths = make_problems(args.task, args.objects, args.seed, args.count, args.out)
    payload = {"status": "ok", "problems": [str(p) for p in paths]}
    _emit(
        args,
        payload,
        "\n".join(f"wrote {p} (+ {p.with_suffix('.scene.json').name})" for p in paths),
    )
    return EXIT_OK


def _cmd_render_scene(args: argparse.Namespace) -> int:
    from p2p_tamp.evaluation.pictures import render_scene_picture

    out = render_scene_picture(args.problem, args.out, seed=args.seed)
    _emit(args, {"status": "ok", "picture": str(out)}, f"wrote {out}")
    return EXIT_OK


def _cmd_plot_horizons(args: argparse.Namespace) -> int:
    from collections import Counter

    from p2p_tamp.evaluation.horizon_plot import plot_horizons, read_report

    labelled = [read_report(path) for path in args.reports]
    twice = [label for label, n in Counter(label for label, _ in labelled).items() if n > 1]
    if twice:
        raise ValueError(f"reports share a label (checkpoint directory name): {', '.join(twice)}")
    reports = dict(labelled)
    out = plot_horizons(reports, args.out)
    _emit(
        args,
        {"status": "ok", "picture": str(out), "models": list(reports)},
        f"wrote {out} ({', '.join(reports)})",
    )
    return EXIT_OK


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="p2p", description="Points2Plans planner: symbolic–geometric TAMP.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    check = sub.add_parser("check-domain", help="parse a domain (and problem), print its contents")
    check.add_argument("domain")
    check.add_argument("problem", nargs="?")
    check.add_argument("--json", action="store_true", help="one JSON object on stdout")
    check.set_defaults(func=_cmd_check_domain)

    solve = sub.add_parser("solve-symbolic", help="plan with a symbolic planner and validate")
    solve.add_argument("domain")
    solve.add_argument("problem")
    solve.add_argument("--planner", choices=("fast-downward", "pyperplan"), default="fast-downward")
    solve.add_argument("--timeout", type=_positive, default=60.0, help="seconds (default 60)")
    solve.add_argument("--json", action="store_true", help="one JSON object on stdout")
    solve.set_defaults(func=_cmd_solve_symbolic)

    mk = sub.add_parser("make-problems", help="make scene-backed benchmark problems (PDDL + scene)")
    mk.add_argument(
        "--task", required=True, choices=("packing", "retrieval", "multi-retrieval", "drawer")
    )
    mk.add_argument("--objects", type=int, required=True, help="movable objects per scene")
    mk.add_argument("--seed", type=int, default=0, help="1 reproduces the shipped test split")
    mk.add_argument("--count", type=int, default=1)
    mk.add_argument("--out", required=True, help="output directory")
    mk.add_argument("--json", action="store_true", help="one JSON object on stdout")
    mk.set_defaults(func=_cmd_make_problems)

    rs = sub.add_parser("render-scene", help="picture: camera image beside the segmented clouds")
    rs.add_argument("problem", help="a problem .pddl (scene beside it) or a .scene.json")
    rs.add_argument("--out", required=True, help="PNG file to write")
    rs.add_argument("--seed", type=int, default=0, help="farthest-point-sampling seed")
    rs.add_argument("--json", action="store_true", help="one JSON object on stdout")
    rs.set_defaults(func=_cmd_render_scene)

    gen = sub.add_parser(
        "generate", help="generate a single-step transition (or trajectory) dataset"
    )
    gen.add_argument(
        "--task",
        default="mixed",
        choices=("packing", "retrieval", "multi-retrieval", "drawer", "mixed"),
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
    gen.add_argument("--json", action="store_true", help="one JSON object on stdout")
    gen.set_defaults(func=_cmd_generate)

    tr = sub.add_parser("train", help="train a relational dynamics model on generated transitions")
    tr.add_argument("--data", required=True, help="dataset directory from p2p generate")
    tr.add_argument("--val", help="held-out dataset directory, evaluated every epoch")
    tr.add_argument("--variant", default="delta", choices=("delta", "absolute", "erd", "pairwise"))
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
        type=int,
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
    tr.set_defaults(func=_cmd_train)

    ev = sub.add_parser("eval-model", help="single-step and horizon accuracy of a checkpoint")
    ev.add_argument("--model", required=True, help="checkpoint directory")
    ev.add_argument(
        "--data",
        required=True,
        action="append",
        help="transitions or trajectories dataset (repeatable)",
    )
    ev.add_argument(
        "--rollout", nargs="+", default=["hybrid", "latent"], choices=("hybrid", "latent")
    )
    ev.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    ev.add_argument(
        "--calibrate", help="held-out transitions: fit per-predicate thresholds first, store them"
    )
    ev.add_argument(
        "--card", action="store_true", help="write MODEL_CARD.md + eval.json beside the weights"
    )
    ev.add_argument(
        "--train-data", help="training set, for the card when the checkpoint does not record it"
    )
    ev.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ev.set_defaults(func=_cmd_eval_model)

    ph = sub.add_parser(
        "plot-horizons", help="picture: position error and F1 per horizon, from eval-model reports"
    )
    ph.add_argument(
        "reports", nargs="+", help="checkpoint directories (their eval.json) or report files"
    )
    ph.add_argument("--out", required=True, help="PNG file to write")
    ph.add_argument("--json", action="store_true", help="one JSON object on stdout")
    ph.set_defaults(func=_cmd_plot_horizons)

    bench = sub.add_parser("bench", help="measure a speed target and print the figure")
    bench.add_argument("what", choices=("datagen", "encoder"))
    bench.add_argument("--workers", type=int, default=2, help="datagen: worker processes")
    bench.add_argument("--transitions", type=int, default=400, help="datagen: transitions to time")
    bench.add_argument("--batch", type=int, default=512, help="encoder: clouds per forward")
    bench.add_argument("--repeats", type=int, default=10, help="encoder: timed forwards (median)")
    bench.add_argument("--json", action="store_true", help="one JSON object on stdout")
    bench.set_defaults(func=_cmd_bench)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    # Tensors freed between encoder chunks are reused instead of page-faulted back in.
    keep_freed_memory()
    try:
        code: int = args.func(args)
    except (ValueError, OSError) as error:
        # Every input error of the library is a ValueError subclass naming the file / key at
        # fault (PddlError, BindingsError, SceneError, ShardError, CheckpointError, config
        # checks); OSError covers unreadable or unwritable paths.
        if getattr(args, "json", False):
            print(json.dumps({"status": "bad-input", "error": str(error)}))
        print(f"p2p: error: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("p2p: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":
    sys.exit(main())
