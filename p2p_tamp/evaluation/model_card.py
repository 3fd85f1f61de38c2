"""A checkpoint's model card (MODEL_CARD.md beside its weights), built from its config, metrics
and an `eval-model` report, so every figure in it comes from a command that can be rerun."""

from __future__ import annotations

import json
import operator
from collections.abc import Callable
from pathlib import Path
from typing import Any

from p2p_tamp.data.shards import read_manifest
from p2p_tamp.vocabulary import PREDICATES, PRIMITIVES

#: The eval-model report written beside a checkpoint's weights and MODEL_CARD.md.
EVAL_FILE = "eval.json"

# The report's t+1 tables, each also split into the moved object's and the other objects' parts.
_SPLIT_TABLES = (
    ("predicted", "predicted for t+1"),
    ("detected_t1", "detected on the t+1 clouds"),
    ("persistence", "no model: relations at t kept for t+1"),
)
_SPLIT_PARTS = (
    ("_moved_object", "the moved object's relations"),
    ("_other_objects", "the other objects' relations"),
)
# Bounds on what improving the moved object's prediction alone can reach.
_BOUND_TABLES = (
    (
        "predicted_moved_as_detected_t1",
        "bound: predicted, the moved object's relations as detected on the t+1 clouds",
    ),
    ("predicted_moved_exact", "bound: predicted, the moved object's relations exact"),
)

# The targets, checked against the report (delta model; reported for every variant):
# (text, measured value from (single-step report, multi-step report), comparison, bound).
# Single-step F1 is the dynamics' prediction D_r(z'_{t+1}) against the t+1 labels, not the
# detection D_r(E(o_t)) (that one is in the table above, and easier).
_TARGETS: tuple[
    tuple[str, Callable[[Any, Any], float], Callable[[float, float], bool], float], ...
] = (
    (
        "single-step spatial F1 (predicted for t+1) ≥ 0.95",
        lambda s, h: s["predicted"]["per_group"]["spatial"],
        operator.ge,
        0.95,
    ),
    (
        "single-step feasibility F1 (predicted for t+1) ≥ 0.95",
        lambda s, h: s["predicted"]["per_group"]["feasibility"],
        operator.ge,
        0.95,
    ),
    (
        "median pose error (moved object) ≤ 1.0 cm",
        lambda s, h: s["pose_error_cm"]["moved_object"]["median"],
        operator.le,
        1.0,
    ),
    (
        "hybrid H=6 median position error ≤ 2.5 cm",
        lambda s, h: h["hybrid"][5]["position_error_cm_median"],
        operator.le,
        2.5,
    ),
    (
        "hybrid H=6 F1 ≥ 0.90",
        lambda s, h: h["hybrid"][5]["f1_spatial_feasibility"],
        operator.ge,
        0.90,
    ),
)


_TRAINING_MINUTES = 90  # the shipped delta model's training budget on the 2-core machine


def _schedule(train: dict[str, Any]) -> str:
    decay = int(train.get("lr_decay_epochs", 0))
    return f" (cosine-annealed to 0 over the last {decay} epochs)" if decay else " (constant)"


def shown_path(path: str | Path) -> str:
    """``path`` as a card prints it, never absolute (a card must not name the machine it was made
    on): relative to the working directory when inside it (commands run from the repository),
    else only its last part. Relative paths are shown as given."""
    given = Path(path)
    if not given.is_absolute():
        return str(path)
    try:
        return str(given.relative_to(Path.cwd())) or "."
    except ValueError:
        return given.name or str(path)


def _shown_command(command: str) -> str:
    """``command`` with each absolute path argument (``/x`` or ``--flag=/x``) as :func:`shown_path`."""
    words = []
    for word in command.split(" "):
        flag, equals, value = word.rpartition("=")
        if equals and value.startswith("/"):
            words.append(f"{flag}={shown_path(value)}")
        else:
            words.append(shown_path(word) if word.startswith("/") else word)
    return " ".join(words)


def _data_line(directory: str) -> str:
    m = read_manifest(directory)
    settings = m.settings
    horizon = f" --horizon {settings['horizon']}" if settings.get("horizon") else ""
    weights = "".join(
        f" --weight {name}={value}" for name, value in settings.get("primitive_weights", {}).items()
    )
    shown = shown_path(directory)
    return (
        f"`{shown}`: {m.written} {m.kind} (task {m.task}, seed {m.seed}), made by "
        f"`p2p generate --task {m.task} --transitions {m.transitions} --seed {m.seed} "
        f"--shard-size {m.shard_size}{horizon}{weights} --out {shown}`"
    )


def _run_minutes(history: list[dict[str, Any]]) -> float:
    """A run's training wall time: its epochs and its one encoding pass, validation excluded."""
    return sum(h.get("train_seconds", 0.0) + h.get("encode_seconds", 0.0) for h in history) / 60


def _run_lines(
    train: dict[str, Any], history: list[dict[str, Any]], data_dir: str | None
) -> list[str]:
    """Data, schedule and wall time of one training run."""
    lines = []
    # A run's data may be gone (an earlier run's): name it without its manifest then.
    for directory in data_dir.split(", ") if data_dir else ():
        described = (
            _data_line(directory) if Path(directory).is_dir() else f"`{shown_path(directory)}`"
        )
        lines.append(f"- data: {described}")
    lines.append(
        f"- {len(history)} epoch(s), {history[-1]['step'] if history else 0} steps of batch "
        f"{train.get('batch_size')}, Adam lr {train.get('learning_rate')}{_schedule(train)}, "
        f"seed {train.get('seed')}, device {train.get('device')}"
    )
    if train.get("freeze_encoder"):
        lines.append(
            "- encoder frozen (`--freeze-encoder`): dynamics, decoders and slot embedding trained "
            "on the clouds' features, encoded once"
        )
    weight = train.get("loss", {}).get("moved_pair_weight", 1.0)
    if weight != 1.0:
        lines.append(
            f"- the moved object's relations weigh {weight:g}× the others' in L_fp "
            f"(`--moved-weight {weight:g}`)"
        )
    # Present whenever a run encoded its clouds up front, even when that took under 0.05 s.
    encoding = [h["encode_seconds"] for h in history if "encode_seconds" in h]
    if any("train_seconds" in h for h in history):
        note = f"; encoding the clouds took {sum(encoding) / 60:.1f} min of it" if encoding else ""
        lines.append(
            f"- wall time: {_run_minutes(history):.1f} min of training (validation excluded{note})"
        )
    if history and "train_loss" in history[-1]:
        loss = history[-1]["train_loss"]
        lines.append("- final train loss: " + ", ".join(f"{k} {v:.3f}" for k, v in loss.items()))
    return lines


def _origins(config: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs a fine-tuned checkpoint started from, earliest first: each run's record (its
    `train` config, `history` and the `directory` its weights were in when the next run began)."""
    chain = []
    origin = config.get("extra", {}).get("init")
    while origin is not None:
        chain.append(origin)
        origin = origin.get("init")
    return chain[::-1]


def _training_minutes(config: dict[str, Any], history: list[dict[str, Any]]) -> float:
    """Training wall time of the checkpoint's run and every run it started from."""
    runs = [run.get("history", []) for run in _origins(config)] + [history]
    return sum(_run_minutes(run) for run in runs)


def _training_lines(
    config: dict[str, Any], history: list[dict[str, Any]], train_data: str | None, total: float
) -> list[str]:
    """Every run that made the checkpoint, numbered when there were several, and their `total`
    wall time (minutes)."""
    train = config.get("extra", {}).get("train", {})
    earlier = _origins(config)
    if not earlier:
        return _run_lines(train, history, train.get("data") or train_data)
    lines = [
        f"{len(earlier) + 1} runs, each starting from the weights the one before ended with "
        "(a fresh optimiser and schedule each time).",
    ]
    for number, run in enumerate(earlier, 1):
        lines += ["", f"Run {number} (its weights were then in `{shown_path(run['directory'])}`):"]
        run_train = run.get("train", {})
        lines += _run_lines(run_train, run.get("history", []), run_train.get("data"))
    lines += ["", f"Run {len(earlier) + 1}, this checkpoint:"]
    lines += _run_lines(train, history, train.get("data") or train_data)
    lines += ["", f"Training wall time over all {len(earlier) + 1} runs: {total:.1f} min.", ""]
    return lines


def model_card(
    directory: Path | str, report: dict[str, Any], command: str, train_data: str | None = None
) -> str:
    """Markdown model card for the checkpoint in `directory` given its eval-model `report`;
    `train_data` names the training set when the checkpoint's config does not record it. Paths
    are printed as :func:`shown_path` gives them, in the `command` too."""
    directory = Path(directory)
    config = json.loads((directory / "config.json").read_text())
    metrics = json.loads((directory / "metrics.json").read_text())
    history = metrics.get("history", [])
    size_mb = (directory / "weights.pt").stat().st_size / 1e6
    lines = [f"# `{config['variant']}` relational dynamics model", ""]
    lines.append("## Training")
    minutes = _training_minutes(config, history)
    lines += _training_lines(config, history, train_data, minutes)
    lines.append(f"Weights: {config['storage']} storage, {size_mb:.1f} MB.")
    lines += ["", "## Evaluation", "", f"`{_shown_command(command)}`", ""]
    singles = report.get("single_step", {})
    for data, single in singles.items():
        lines.append(f"Single step on {_data_line(data)}:")
        lines.append("")
        lines.append("| relations | unary F1 | spatial F1 | feasibility F1 |")
        lines.append("|---|---|---|---|")
        rows = [("current", "detected at t")]
        for name, label in _SPLIT_TABLES:
            rows.append((name, label))
            rows += [(name + suffix, f"… of which {part}") for suffix, part in _SPLIT_PARTS]
        rows += _BOUND_TABLES
        for which, label in rows:
            if which not in single:  # reports written before the split or the bounds
                continue
            g = single[which]["per_group"]
            lines.append(
                f"| {label} | {g['unary']:.3f} | {g['spatial']:.3f} | {g['feasibility']:.3f} |"
            )
        pose = single["pose_error_cm"]
        lines.append("")
        lines.append(
            f"Pose error |δp − Δp|: moved object median {pose['moved_object']['median']:.2f} cm "
            f"(mean {pose['moved_object']['mean']:.2f}, p90 {pose['moved_object']['p90']:.2f}); "
            f"all objects median {pose['all_objects']['median']:.2f} cm."
        )
        by_primitive = pose["moved_object_by_primitive"]
        lines.append(
            "Moved object by primitive (median cm, transitions): "
            + ", ".join(
                f"{name} {by_primitive[name]['median']:.2f} ({by_primitive[name]['count']})"
                for name in PRIMITIVES
                if name in by_primitive
            )
            + "."
        )
        commanded = pose["commanded_offset"]
        if commanded["count"]:
            lines.append(
                f"Reference without a model: taking a pick-and-place/-toss's commanded displacement "
                f"(target minus the moved cloud's centre) as δp gives a median of "
                f"{commanded['median']:.2f} cm (p90 {commanded['p90']:.2f}) on those "
                f"{commanded['count']} transitions."
            )
        per = single["current"]["per_predicate"]
        lines.append("")
        lines.append(
            # Vocabulary order: the card reads the same from memory or from eval.json.
            "Per predicate (detected at t): "
            + ", ".join(f"{name} {per[name]:.2f}" for name in PREDICATES if name in per)
        )
        lines.append("")
    horizons = report.get("multi_step", {})
    for data, h in horizons.items():
        lines.append(
            f"Multi step on {_data_line(data)} (position error: movable objects, xy, median):"
        )
        lines.append("")
        strategies = [s for s in ("hybrid", "latent") if s in h]
        lines.append("| h | " + " | ".join(f"{s} error (cm) | {s} F1" for s in strategies) + " |")
        lines.append("|---" * (1 + 2 * len(strategies)) + "|")
        for i in range(h["horizon"]):
            cells = []
            for s in strategies:
                row = h[s][i]
                cells += [
                    f"{row['position_error_cm_median']:.2f}",
                    f"{row['f1_spatial_feasibility']:.3f}",
                ]
            lines.append(f"| {i + 1} | " + " | ".join(cells) + " |")
        lines.append("")
    if singles:
        single = next(iter(singles.values()))
        multi = next(iter(horizons.values())) if horizons else {}
        lines.append("## Targets (issue 4, for the delta model)")
        lines.append("")
        for text, measured, compare, bound in _TARGETS:
            try:
                value = measured(single, multi)
            except (KeyError, IndexError):
                lines.append(f"- {text}: not measured")
                continue
            verdict = "met" if compare(value, bound) else "**missed**"
            lines.append(f"- {text}: {verdict} ({value:.3f})")
        verdict = "met" if minutes <= _TRAINING_MINUTES else "**missed**"
        lines.append(
            f"- trained in ≤ {_TRAINING_MINUTES} min wall time, all runs: {verdict} ({minutes:.1f})"
        )
    return "\n".join(lines) + "\n"
