"""The extent decoder: it starts as the cloud's box, learns boxes that stray points do not grow,
and is stored and refused as a checkpoint's part is."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from p2p_tamp.model.checkpoint import CheckpointError
from p2p_tamp.model.extent import (
    EXTENT_CONFIG,
    ExtentConfig,
    ExtentDecoder,
    load_extent_decoder,
    save_extent_decoder,
)
from p2p_tamp.training.extent import (
    ExtentSamples,
    corner_errors,
    train_extent,
)
from p2p_tamp.training.heads import HeadTrainConfig

FEATURES = 8


def noisy_samples(n: int, seed: int) -> ExtentSamples:
    """n boxes of 4–12 cm sides; each cloud fills its box, and half of them also hold 12 stray
    points 5–15 cm behind it (+y), as a dilated mask takes in the wall behind an object."""
    rng = np.random.default_rng(seed)
    centre = rng.uniform(-0.3, 0.3, (n, 3))
    half = rng.uniform(0.02, 0.06, (n, 3))
    points = rng.uniform(-1, 1, (n, 128, 3)) * half[:, None] + centre[:, None]
    stray = rng.random(n) < 0.5
    behind = centre[:, None] + rng.uniform(-1, 1, (n, 12, 3)) * half[:, None]
    behind[..., 1] = (centre[:, 1] + half[:, 1])[:, None] + rng.uniform(0.05, 0.15, (n, 12))
    points[stray, :12] = behind[stray]
    as_float = [torch.as_tensor(a, dtype=torch.float32) for a in (centre - half, centre + half)]
    return ExtentSamples(
        torch.zeros(n, FEATURES), torch.as_tensor(points, dtype=torch.float32), *as_float
    )


def test_an_untrained_decoder_gives_the_clouds_own_box() -> None:
    samples = noisy_samples(20, seed=0)
    decoder = ExtentDecoder(ExtentConfig(FEATURES))
    low, high = decoder(samples.features, samples.points)
    assert torch.allclose(low, samples.points.amin(1), atol=1e-6)
    assert torch.allclose(high, samples.points.amax(1), atol=1e-6)


def test_training_learns_boxes_that_stray_points_do_not_grow() -> None:
    config = HeadTrainConfig(epochs=30, batch_size=64, lr=3e-3, seed=0)
    val = noisy_samples(300, seed=2)
    decoder, report = train_extent(FEATURES, noisy_samples(1500, seed=1), {"val": val}, config)
    cloud, learned = corner_errors(None, val), corner_errors(decoder, val)
    errors = report["median_corner_error_cm"]["val"]
    assert errors["decoder"] == pytest.approx(float(learned.median()) * 100, abs=1e-3)
    # the stray points cost the cloud's box ~1.7 cm a corner on average (10 cm on one of six)
    assert float(cloud.mean()) > 0.01
    assert float(learned.mean()) < float(cloud.mean()) / 2
    assert report["loss"][-1] < report["loss"][0]


def test_saved_decoders_load_and_wrong_ones_are_refused(tmp_path: Path) -> None:
    decoder = ExtentDecoder(ExtentConfig(FEATURES))
    with torch.no_grad():
        decoder.net[-1].bias.fill_(0.01)
    save_extent_decoder(decoder, tmp_path, {"command": "test"})
    assert json.loads((tmp_path / EXTENT_CONFIG).read_text())["training"] == {"command": "test"}
    loaded = load_extent_decoder(tmp_path, FEATURES)
    samples = noisy_samples(4, seed=3)
    for a, b in zip(
        decoder(samples.features, samples.points),
        loaded(samples.features, samples.points),
        strict=True,
    ):
        assert torch.equal(a, b)
    with pytest.raises(CheckpointError, match="features of size 8"):
        load_extent_decoder(tmp_path, 16)
    with pytest.raises(CheckpointError, match="p2p train-extent"):
        load_extent_decoder(tmp_path / "elsewhere", FEATURES)


def test_bad_training_settings_name_themselves() -> None:
    with pytest.raises(ValueError, match="epochs"):
        HeadTrainConfig(epochs=0)
