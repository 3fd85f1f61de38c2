"""Training loop for the RD model on single-step transitions.

Data: one `TransitionBatch` holding the whole (pre-tensorised) training set; each step slices a
random index batch out of it, so loading costs no per-sample Python work.

out_dir receives the shipped checkpoint (weights.pt, config.json, metrics.json; see
`checkpoint.py`) and training_state.pt (optimizer, epoch, RNG states, float32 weights) for resume.
"""

from __future__ import annotations

import dataclasses
import json
import math
import sys
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import torch
from torch import Tensor

from p2p_tamp.files import atomic_write
from p2p_tamp.model.checkpoint import (
    CONFIG_FILE,
    METRICS_FILE,
    TRAINING_STATE_FILE,
    CheckpointError,
    load_checkpoint,
    read_config,
    save_checkpoint,
)
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.metrics import PredicateCounts, f1_scores, merge_counts, predicate_counts
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.progress import ProgressBar
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.losses import LossConfig, compute_losses


@dataclass(frozen=True)
class TrainConfig:
    """Everything a training run depends on (saved in config.json under extra.train)."""

    variant: str = "delta"
    model: ModelConfig = field(default_factory=ModelConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    learning_rate: float = 1e-4
    # Cosine-anneal the learning rate to zero over the last lr_decay_epochs epochs (0: constant).
    lr_decay_epochs: int = 0
    batch_size: int = 32
    epochs: int = 10
    seed: int = 0
    device: str = "cpu"
    validate_every: int = 1  # epochs
    checkpoint_every: int = 1  # epochs
    shuffle_slots: bool = True
    storage: str = "int8"
    progress: bool = True
    data: str = ""  # the training dataset directory, recorded for the model card
    # Fine-tuning: the checkpoint directory whose weights the run starts from ("" = random init).
    # Same variant and ModelConfig; the optimiser and the schedule start afresh.
    init: str = ""
    # Keep the init checkpoint's encoder as it is and train the rest (dynamics, decoders, slot
    # embedding). Every cloud is then encoded once, before the first epoch, so an epoch costs
    # seconds instead of minutes: the encoder is nearly all of a training step's time.
    freeze_encoder: bool = False

    def __post_init__(self) -> None:
        for key in ("batch_size", "epochs", "validate_every", "checkpoint_every"):
            if getattr(self, key) < 1:
                raise ValueError(f"{key}: must be at least 1, got {getattr(self, key)}")
        if not self.learning_rate > 0:
            raise ValueError(f"learning_rate: must be positive, got {self.learning_rate}")
        if self.freeze_encoder and not self.init:
            raise ValueError("freeze_encoder: needs init, the checkpoint whose encoder is kept")
        if not 0 <= self.lr_decay_epochs <= self.epochs:
            raise ValueError(
                f"lr_decay_epochs: must be in 0..epochs ({self.epochs}), got {self.lr_decay_epochs}"
            )

    def learning_rate_at(self, step: int, steps_per_epoch: int) -> float:
        """The learning rate of optimiser step `step` (0-based): constant, then the cosine decay.

        A pure function of the step, so a resumed run follows the same schedule.
        """
        decay_steps = self.lr_decay_epochs * steps_per_epoch
        into = step - (self.epochs * steps_per_epoch - decay_steps)
        if decay_steps == 0 or into < 0:
            return self.learning_rate
        return self.learning_rate * 0.5 * (1.0 + math.cos(math.pi * into / decay_steps))

    def to_dict(self) -> dict[str, Any]:
        data = dataclasses.asdict(self)
        data["model"] = self.model.to_dict()
        data["loss"] = self.loss.to_dict()
        return data

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> TrainConfig:
        values = dict(data)
        values["model"] = ModelConfig.from_dict(values["model"])
        values["loss"] = LossConfig.from_dict(values["loss"])
        return cls(**values)


@dataclass(frozen=True)
class TrainResult:
    model: RDModel
    history: list[dict[str, Any]]
    out_dir: Path


def resolve_device(name: str) -> torch.device:
    """'cpu' or 'cuda'; cuda only when asked and available."""
    if name == "cpu":
        return torch.device("cpu")
    if name == "cuda":
        if not torch.cuda.is_available():
            raise ValueError("device 'cuda' requested but CUDA is not available")
        return torch.device("cuda")
    raise ValueError(f"unknown device {name!r}; use 'cpu' or 'cuda'")


def shuffled_slots(
    batch_size: int, num_objects: int, max_objects: int, generator: torch.Generator
) -> Tensor:
    """Random distinct slot ids per scene: (B, M) long, a random permutation of 0..max−1 cut to M.

    As in the authors' training, this keeps the dynamics from tying an object to a slot index.
    """
    keys = torch.rand(batch_size, max_objects, generator=generator)
    return keys.argsort(dim=1)[:, :num_objects]


def encode_dataset(
    model: RDModel,
    data: TransitionBatch,
    batch_size: int,
    device: torch.device,
    stream: TextIO | None = None,
) -> tuple[Tensor, Tensor]:
    """The encoder's features of every cloud in `data`, at t and at t+1: (N, M, feature_dim)
    each, on `device`, zero for absent objects (`RDModel.encode_features` of every scene)."""
    n, m = data.mask.shape
    out_t = torch.zeros(n, m, model.config.feature_dim, device=device)
    out_t1 = torch.zeros_like(out_t)
    steps = math.ceil(n / batch_size)
    progress = ProgressBar(steps, "encoding clouds", stream)
    with torch.inference_mode():
        for i in range(steps):
            rows = torch.arange(i * batch_size, min((i + 1) * batch_size, n))
            batch = data.index(rows).to(device)
            rows = rows.to(device)
            for points, out in ((batch.points_t, out_t), (batch.points_t1, out_t1)):
                out[rows] = model.encode_features(points, batch.mask)
            progress.update(i + 1)
    return out_t, out_t1


def _slice(features: tuple[Tensor, Tensor] | None, rows: Tensor) -> tuple[Tensor, Tensor] | None:
    return None if features is None else (features[0][rows], features[1][rows])


def evaluate(
    model: RDModel,
    data: TransitionBatch,
    loss_config: LossConfig,
    batch_size: int,
    device: torch.device,
    thresholds: Mapping[str, float] | None = None,
    features: tuple[Tensor, Tensor] | None = None,
) -> dict[str, Any]:
    """Mean losses, per-predicate F1 (current: D_r(E(o_t)); predicted: D_r(z'_{t+1})) and mean
    pose errors (cm) of the moved object and of all objects over `data`, with slot ids 0..M−1.
    features: `encode_dataset` of `data`, to skip encoding (a frozen encoder)."""
    was_training = model.training
    model.eval()
    sums: dict[str, float] = {}
    current: dict[str, PredicateCounts] = {}
    predicted: dict[str, PredicateCounts] = {}
    pose_error_sum, moved_error_sum, object_count = 0.0, 0.0, 0
    with torch.inference_mode():
        for start in range(0, len(data), batch_size):
            rows = torch.arange(start, min(start + batch_size, len(data)))
            batch = data.index(rows).to(device)
            terms, out = compute_losses(
                model, batch, loss_config, features=_slice(features, rows.to(device))
            )
            for name, value in terms.as_floats().items():
                sums[name] = sums.get(name, 0.0) + value * len(batch)
            labels_t = (batch.unary_t, batch.spatial_t, batch.feasibility_t)
            labels_t1 = (batch.unary_t1, batch.spatial_t1, batch.feasibility_t1)
            current = merge_counts(
                current,
                predicate_counts(out.logits_t.probabilities(), *labels_t, batch.mask, thresholds),
            )
            predicted = merge_counts(
                predicted,
                predicate_counts(
                    out.logits_pred.probabilities(), *labels_t1, batch.mask, thresholds
                ),
            )
            dp = out.step.dp
            target = (batch.positions_t1 - batch.positions_t)[..., : dp.shape[-1]]
            error = torch.linalg.vector_norm(dp - target, dim=-1)
            pose_error_sum += float((error * batch.mask).sum())
            moved_error_sum += float(error[torch.arange(len(batch)), batch.moved].sum())
            object_count += int(batch.mask.sum())
    model.train(was_training)
    n = max(len(data), 1)
    return {
        "loss": {k: v / n for k, v in sums.items()},
        "f1_current": f1_scores(current),
        "f1_predicted": f1_scores(predicted),
        # Means (cm); the moved object's is the honest one, as most objects never move.
        "pose_error_cm": {
            "moved_object": 100.0 * moved_error_sum / n,
            "all_objects": 100.0 * pose_error_sum / max(object_count, 1),
        },
    }


def _rng_state(generator: torch.Generator, device: torch.device) -> dict[str, Tensor]:
    state = {"generator": generator.get_state(), "torch": torch.get_rng_state()}
    if device.type == "cuda":
        state["cuda"] = torch.cuda.get_rng_state(device)
    return state


def _save_training_state(
    path: Path,
    model: RDModel,
    optimizer: torch.optim.Optimizer,
    epoch: int,
    step: int,
    generator: torch.Generator,
    device: torch.device,
    history: list[dict[str, Any]],
) -> None:
    state = {
        "model": {k: v.detach().cpu().clone() for k, v in model.state_dict().items()},
        "optimizer": optimizer.state_dict(),
        "epoch": epoch,
        "step": step,
        "rng": _rng_state(generator, device),
        "history": history,
    }
    atomic_write(path, lambda handle: torch.save(state, handle))


def train(
    config: TrainConfig,
    dataset: TransitionBatch,
    out_dir: str | Path,
    validation: TransitionBatch | None = None,
    resume: bool = True,
    stream: TextIO | None = sys.stderr,
) -> TrainResult:
    """Train `config.variant` on `dataset`; checkpoint to out_dir; resume if a state is there.

    With `config.init` the weights start from that checkpoint (fine-tuning), which must hold the
    same variant and ModelConfig; its training record is kept in the new config.json.
    Resuming requires the same TrainConfig as the interrupted run, except `epochs` and
    `lr_decay_epochs` (train longer, annealing at the end), and continues bit-for-bit: weights,
    optimizer, epoch and RNG states. Each epoch's record holds the learning rate it ended on.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    device = resolve_device(config.device)
    if len(dataset) == 0:
        raise ValueError("empty training dataset")
    torch.manual_seed(config.seed)
    generator = torch.Generator().manual_seed(config.seed)
    model = RDModel(config.model, config.variant).to(device)
    if config.freeze_encoder:
        model.encoder.requires_grad_(False)
    trained = [p for p in model.parameters() if p.requires_grad]
    optimizer = torch.optim.Adam(trained, lr=config.learning_rate)
    history: list[dict[str, Any]] = []
    start_epoch, step = 0, 0
    state_path = out / TRAINING_STATE_FILE
    resuming = resume and state_path.exists()
    origin = _origin(Path(config.init)) if config.init else None
    if config.init and not resuming:  # a resumed run restores its own weights below
        start = load_checkpoint(config.init, variant=config.variant, expected_config=config.model)
        model.load_state_dict(start.model.state_dict())
    if resuming:
        _check_resumable(out, config)
        state = torch.load(state_path, map_location="cpu", weights_only=True)
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        start_epoch, step, history = int(state["epoch"]), int(state["step"]), list(state["history"])
        generator.set_state(state["rng"]["generator"])
        torch.set_rng_state(state["rng"]["torch"])
        if device.type == "cuda" and "cuda" in state["rng"]:
            torch.cuda.set_rng_state(state["rng"]["cuda"], device)

    steps_per_epoch = math.ceil(len(dataset) / config.batch_size)
    m = dataset.num_objects
    features = val_features = None
    encode_seconds = 0.0
    if config.freeze_encoder and start_epoch < config.epochs:
        encode_start = time.perf_counter()
        bar = stream if config.progress else None
        features = encode_dataset(model, dataset, 256, device, bar)
        encode_seconds = time.perf_counter() - encode_start
        if validation is not None:
            val_features = encode_dataset(model, validation, 256, device, bar)
    for epoch in range(start_epoch, config.epochs):
        epoch_start = time.perf_counter()
        model.train()
        progress = ProgressBar(
            steps_per_epoch,
            f"epoch {epoch + 1}/{config.epochs}",
            stream if config.progress else None,
        )
        order = torch.randperm(len(dataset), generator=generator)
        sums: dict[str, float] = {}
        for i in range(steps_per_epoch):
            rows = order[i * config.batch_size : (i + 1) * config.batch_size]
            batch = dataset.index(rows).to(device)
            slots = (
                shuffled_slots(len(rows), m, config.model.max_objects, generator).to(device)
                if config.shuffle_slots
                else None
            )
            terms, _ = compute_losses(
                model, batch, config.loss, slots, _slice(features, rows.to(device))
            )
            optimizer.zero_grad(set_to_none=True)
            terms.total.backward()
            learning_rate = config.learning_rate_at(step, steps_per_epoch)
            for group in optimizer.param_groups:
                group["lr"] = learning_rate
            optimizer.step()
            step += 1
            for name, value in terms.as_floats().items():
                sums[name] = sums.get(name, 0.0) + value
            progress.update(i + 1, f"loss {sums['total'] / (i + 1):.4f}")
        record: dict[str, Any] = {
            "epoch": epoch + 1,
            "step": step,
            "train_loss": {k: v / steps_per_epoch for k, v in sums.items()},
            "train_seconds": round(time.perf_counter() - epoch_start, 1),
            "final_learning_rate": learning_rate,
        }
        if encode_seconds:  # the run's one pass over the training clouds, before this epoch
            record["encode_seconds"], encode_seconds = round(encode_seconds, 1), 0.0
        last = epoch + 1 == config.epochs
        if validation is not None and ((epoch + 1) % config.validate_every == 0 or last):
            record["validation"] = evaluate(
                model,
                validation,
                config.loss,
                config.batch_size,
                device,
                features=val_features,
            )
        history.append(record)
        if (epoch + 1) % config.checkpoint_every == 0 or last:
            _write_checkpoint(out, model, config, history, origin)
            _save_training_state(
                state_path, model, optimizer, epoch + 1, step, generator, device, history
            )
    if not history or start_epoch >= config.epochs:
        _write_checkpoint(out, model, config, history, origin)
    return TrainResult(model=model, history=history, out_dir=out)


def _origin(directory: Path) -> dict[str, Any]:
    """What a fine-tuning run started from: the checkpoint's training record (its own origin
    included, if it was fine-tuned too) and epoch history, kept for the model card."""
    extra = read_config(directory).extra
    history = json.loads((directory / METRICS_FILE).read_text()).get("history", [])
    return {"directory": str(directory), **extra, "history": history}


def _write_checkpoint(
    out: Path,
    model: RDModel,
    config: TrainConfig,
    history: list[dict[str, Any]],
    origin: dict[str, Any] | None,
) -> None:
    metrics = {"history": history, "final": history[-1] if history else {}}
    extra: dict[str, Any] = {"train": config.to_dict()}
    if origin is not None:
        extra["init"] = origin
    save_checkpoint(model, out, storage=config.storage, metrics=metrics, extra=extra)


def _check_resumable(out: Path, config: TrainConfig) -> None:
    if not (out / CONFIG_FILE).exists():
        raise CheckpointError(f"{out} has a training state but no {CONFIG_FILE}")
    stored = read_config(out).extra.get("train")
    if stored is None:
        raise CheckpointError(f"{out}/{CONFIG_FILE} has no training config to resume from")
    # The schedule may grow (train longer, anneal at the end); the history records each epoch's
    # learning rate. progress and the data path are informational.
    ignored = ("epochs", "lr_decay_epochs", "progress", "data")
    previous = {k: v for k, v in stored.items() if k not in ignored}
    # Through JSON, as stored, so tuples compare equal to the lists they became.
    current = {
        k: v for k, v in json.loads(json.dumps(config.to_dict())).items() if k not in ignored
    }
    if previous != current:
        differing = sorted(k for k in current if previous.get(k) != current[k])
        raise CheckpointError(
            f"cannot resume in {out}: training config differs in {', '.join(differing)}"
        )


__all__ = [
    "TrainConfig",
    "TrainResult",
    "encode_dataset",
    "evaluate",
    "resolve_device",
    "shuffled_slots",
    "train",
]
