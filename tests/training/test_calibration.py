from pathlib import Path

import numpy as np
import torch

from p2p_tamp.evaluation.model_eval import evaluate_single_step
from p2p_tamp.model.checkpoint import load_checkpoint, save_checkpoint
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.calibration import GRID, calibrate_thresholds, store_thresholds
from p2p_tamp.training.synthetic import synthetic_arrays


def test_calibrated_thresholds_never_lower_f1_and_are_stored(tmp_path: Path) -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    data = TransitionBatch.from_numpy(synthetic_arrays(24, 4, np.random.default_rng(0)))
    thresholds = calibrate_thresholds(model, data, batch_size=8)
    assert set(thresholds) >= {"left", "inside", "blocking_behind", "movable"}
    assert all(t in GRID for t in thresholds.values())
    default = evaluate_single_step(model, data)["current"]["per_predicate"]
    tuned = evaluate_single_step(model, data, thresholds=thresholds)["current"]["per_predicate"]
    assert all(tuned[name] >= default[name] - 1e-9 for name in default)
    save_checkpoint(model, tmp_path, storage="float32")
    store_thresholds(tmp_path, thresholds)
    assert load_checkpoint(tmp_path).config.thresholds == thresholds
