import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import torch

from p2p_tamp.model.checkpoint import (
    CONFIG_FILE,
    METRICS_FILE,
    TRAINING_STATE_FILE,
    WEIGHTS_FILE,
    CheckpointError,
    load_checkpoint,
)
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.synthetic import synthetic_arrays
from p2p_tamp.training.trainer import (
    TrainConfig,
    encode_dataset,
    resolve_device,
    shuffled_slots,
    train,
)


def _data(n: int, seed: int) -> TransitionBatch:
    return TransitionBatch.from_numpy(synthetic_arrays(n, 3, np.random.default_rng(seed)))


def _config(epochs: int) -> TrainConfig:
    return TrainConfig(
        model=ModelConfig.small(),
        epochs=epochs,
        batch_size=4,
        learning_rate=1e-3,
        storage="float32",
        progress=False,
    )


def test_train_writes_checkpoint_and_resume_is_exact(tmp_path: Path) -> None:
    data, val = _data(8, 0), _data(4, 1)
    straight = train(_config(2), data, tmp_path / "a", val)
    for name in (WEIGHTS_FILE, CONFIG_FILE, METRICS_FILE, TRAINING_STATE_FILE):
        assert (tmp_path / "a" / name).exists()
    metrics = json.loads((tmp_path / "a" / METRICS_FILE).read_text())
    assert len(metrics["history"]) == 2
    assert set(metrics["final"]["validation"]["f1_current"]) >= {"left", "blocking_inside"}
    train(_config(1), data, tmp_path / "b", val)
    resumed = train(_config(2), data, tmp_path / "b", val)
    assert [h["epoch"] for h in resumed.history] == [1, 2]
    for (name, a), b in zip(
        straight.model.state_dict().items(), resumed.model.state_dict().values(), strict=True
    ):
        assert torch.equal(a, b), name
    loaded = load_checkpoint(tmp_path / "b", variant="delta")
    assert torch.equal(
        loaded.model.pose_decoder.net[0].weight, resumed.model.pose_decoder.net[0].weight
    )


def test_resume_with_a_different_config_is_refused(tmp_path: Path) -> None:
    data = _data(4, 0)
    train(_config(1), data, tmp_path)
    changed = TrainConfig(**{**_config(2).__dict__, "learning_rate": 5e-4})
    with pytest.raises(CheckpointError, match="learning_rate"):
        train(changed, data, tmp_path)


def test_shuffled_slots_are_distinct_and_seeded() -> None:
    a = shuffled_slots(16, 5, 8, torch.Generator().manual_seed(0))
    b = shuffled_slots(16, 5, 8, torch.Generator().manual_seed(0))
    assert torch.equal(a, b)
    assert all(len(set(row.tolist())) == 5 for row in a)
    assert int(a.max()) < 8 and len({tuple(r) for r in a.tolist()}) > 1


def test_device_choice() -> None:
    assert resolve_device("cpu").type == "cpu"
    with pytest.raises(ValueError, match="unknown device"):
        resolve_device("tpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="CUDA is not available"):
            resolve_device("cuda")


def test_learning_rate_is_constant_then_cosine_annealed_to_zero() -> None:
    config = TrainConfig(learning_rate=1e-3, epochs=4, lr_decay_epochs=2)
    rates = [config.learning_rate_at(step, 10) for step in range(40)]
    assert rates[:20] == [1e-3] * 20
    assert rates[30] == pytest.approx(5e-4)
    assert all(a > b for a, b in itertools.pairwise(rates[20:]))
    assert 0.0 < rates[-1] < 1e-5
    constant = TrainConfig(learning_rate=1e-3, epochs=4)
    assert {constant.learning_rate_at(step, 10) for step in range(40)} == {1e-3}
    with pytest.raises(ValueError, match="lr_decay_epochs"):
        TrainConfig(epochs=2, lr_decay_epochs=3)


def test_resume_may_extend_the_run_with_an_annealed_tail(tmp_path: Path) -> None:
    data = _data(8, 0)
    train(_config(1), data, tmp_path / "resumed")
    annealed = TrainConfig(**{**_config(3).__dict__, "lr_decay_epochs": 2})
    result = train(annealed, data, tmp_path / "resumed")
    straight = train(annealed, data, tmp_path / "straight")
    for name, a in straight.model.state_dict().items():
        assert torch.equal(a, result.model.state_dict()[name]), name
    rates = [h["final_learning_rate"] for h in result.history]
    # Epoch 1 ran at the constant rate; epochs 2-3 (2 steps each) anneal over 4 steps, and an
    # epoch records the rate of its last step: step 1 and step 3 of the 4.
    assert rates[0] == 1e-3
    assert rates[1] == pytest.approx(5e-4 * (1 + math.cos(math.pi / 4)))
    assert rates[2] == pytest.approx(5e-4 * (1 + math.cos(3 * math.pi / 4)))


def test_fine_tuning_starts_from_the_checkpoint_weights(tmp_path: Path) -> None:
    data = _data(8, 0)
    first = train(_config(1), data, tmp_path / "a")
    # A learning rate too small to move the weights: the run ends where the checkpoint was.
    tuned_config = TrainConfig(
        **{**_config(1).__dict__, "learning_rate": 1e-12, "seed": 7, "init": str(tmp_path / "a")}
    )
    tuned = train(tuned_config, data, tmp_path / "b")
    fresh = train(TrainConfig(**{**tuned_config.__dict__, "init": ""}), data, tmp_path / "c")
    start, end, fresh_end = (list(r.model.state_dict().values()) for r in (first, tuned, fresh))
    assert all(torch.allclose(a, b, atol=1e-6) for a, b in zip(start, end, strict=True))
    # Without --init the same run ends at its own random initialisation.
    assert not all(torch.allclose(a, c, atol=1e-6) for a, c in zip(start, fresh_end, strict=True))
    origin = json.loads((tmp_path / "b" / CONFIG_FILE).read_text())["extra"]["init"]
    assert origin["directory"] == str(tmp_path / "a") and len(origin["history"]) == 1
    assert origin["train"]["seed"] == 0


def test_fine_tuning_from_another_model_config_is_refused(tmp_path: Path) -> None:
    train(_config(1), _data(4, 0), tmp_path / "a")
    other = TrainConfig(
        **{**_config(1).__dict__, "model": ModelConfig(), "init": str(tmp_path / "a")}
    )
    with pytest.raises(CheckpointError, match="incompatible model config"):
        train(other, _data(4, 0), tmp_path / "b")


def test_frozen_encoder_run_trains_all_but_the_encoder(tmp_path: Path) -> None:
    data, val = _data(8, 0), _data(4, 1)
    first = train(_config(1), data, tmp_path / "a")
    frozen_config = TrainConfig(
        **{**_config(2).__dict__, "init": str(tmp_path / "a"), "freeze_encoder": True}
    )
    tuned = train(frozen_config, data, tmp_path / "b", val)
    before, after = first.model.state_dict(), tuned.model.state_dict()
    moved = {name for name, value in after.items() if not torch.equal(value, before[name])}
    assert not {name for name in moved if name.split(".")[0] == "encoder"}
    # (a primitive the tiny set never uses keeps its action encoder: no gradient reaches it)
    trained = {"dynamics", "pose_decoder", "relation_decoder", "slot_embedding"}
    assert {name.split(".")[0] for name in moved} == trained
    assert "validation" in tuned.history[-1]
    # The cached features are the encoder's own: the same run resumed from epoch 1 re-encodes
    # and ends bit-for-bit where the straight run did.
    train(TrainConfig(**{**frozen_config.__dict__, "epochs": 1}), data, tmp_path / "c", val)
    resumed = train(frozen_config, data, tmp_path / "c", val)
    for name, value in after.items():
        assert torch.equal(value, resumed.model.state_dict()[name]), name


def test_encode_dataset_matches_the_models_encoding() -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    data = _data(5, 0)
    features_t, features_t1 = encode_dataset(model, data, 2, torch.device("cpu"))
    dim = model.config.feature_dim
    # Batches of 2 against one of 5: GEMM blocking follows the batch size, so float rounding
    # differs (seen: 4e-7 on features up to 2.2 on an AMD EPYC host).
    with torch.no_grad():
        expected_t = model.encode(data.points_t, data.mask)[..., :dim]
        expected_t1 = model.encode(data.points_t1, data.mask)[..., :dim]
        assert torch.allclose(features_t, expected_t, atol=1e-6)
        assert torch.allclose(features_t1, expected_t1, atol=1e-6)


def test_freezing_the_encoder_needs_a_checkpoint_to_start_from() -> None:
    with pytest.raises(ValueError, match="freeze_encoder: needs init"):
        TrainConfig(freeze_encoder=True)
