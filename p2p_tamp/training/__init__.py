"""Training of the RD model: transition batches, losses, checkpoints and the trainer."""

from p2p_tamp.model.checkpoint import (
    CheckpointConfig,
    CheckpointError,
    LoadedCheckpoint,
    load_checkpoint,
    save_checkpoint,
)
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.losses import LossConfig, LossTerms, compute_losses
from p2p_tamp.training.trainer import TrainConfig, TrainResult, evaluate, train

__all__ = [
    "CheckpointConfig",
    "CheckpointError",
    "LoadedCheckpoint",
    "LossConfig",
    "LossTerms",
    "TrainConfig",
    "TrainResult",
    "TransitionBatch",
    "compute_losses",
    "evaluate",
    "load_checkpoint",
    "save_checkpoint",
    "train",
]
