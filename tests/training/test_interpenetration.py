"""The interpenetration decoder (model.interpenetration) and its training: it learns overlap
that the clouds' boxes alone misjudge, keeps its threshold on disk, and its samples are the
pairs the learned checker judges."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch

from p2p_tamp.data.generate import GenerateConfig, generate_shard
from p2p_tamp.model.checkpoint import CheckpointError
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.extent import GEOMETRY_DIM as SHAPE_DIM
from p2p_tamp.model.interpenetration import (
    InterpenetrationConfig,
    InterpenetrationDecoder,
    load_interpenetration_decoder,
    pair_geometry,
    save_interpenetration_decoder,
)
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.training.heads import HeadTrainConfig
from p2p_tamp.training.interpenetration import (
    PlacementSamples,
    box_overlap,
    roll_probes,
    train_interpenetration,
)
from p2p_tamp.vocabulary import PENETRATION_TOLERANCE, UNARY_PREDICATES

DIM = 16


def dilated_pairs(n: int, seed: int) -> PlacementSamples:
    """n probes of two 6 cm cubes, object 0 placed near object 1 (offsets up to 9 cm per axis
    in x, y; level in z). The clouds' boxes are the cubes grown by 1 cm on every side, as a
    dilated mask grows them; the label is the cubes' own overlap beyond the tolerance."""
    g = torch.Generator().manual_seed(seed)
    offset = (torch.rand(n, 2, generator=g) * 2 - 1) * 0.09
    centre = torch.zeros(n, 2, 3)
    centre[:, 1, :2] = offset
    half = torch.full((n, 2, 3), 0.03)
    low, high = centre - half, centre + half
    depth = (0.06 - offset.abs()).amin(-1)  # the cubes' overlap along their shallower axis
    label = torch.zeros(n, 2, dtype=torch.bool)
    label[:, 1] = depth > PENETRATION_TOLERANCE
    pairs = torch.zeros(n, 2, dtype=torch.bool)
    pairs[:, 1] = True
    z = torch.zeros(n, 2, DIM)  # the latents say nothing here: the boxes must
    placed = torch.zeros(n, dtype=torch.long)
    shape = torch.zeros(n, 2, SHAPE_DIM)
    shape[..., :3] = 0.04  # the grown boxes' half-extents; the clouds' quantiles say nothing
    return PlacementSamples(z, shape, low - 0.01, high + 0.01, placed, pairs, label)


def test_the_decoder_learns_the_overlap_that_grown_boxes_overstate() -> None:
    train, val = dilated_pairs(3000, 0), dilated_pairs(1000, 1)
    config = HeadTrainConfig(epochs=40, lr=3e-3, hidden=(64, 64), seed=0)
    decoder, report = train_interpenetration(DIM, train, {"val": val}, config)
    held = report["held_out"]["val"]
    # the grown boxes call every pair within 2 cm of touching an overlap
    assert held["cloud_boxes"]["recall"] == 1.0 and held["cloud_boxes"]["precision"] < 0.7
    assert held["decoder"]["f1"] >= 0.9 > held["cloud_boxes"]["f1"]
    assert decoder.config.threshold == report["threshold"]
    assert report["positives"] == int(train.label.sum()) and report["pairs"] == 3000


def test_saved_decoders_load_with_their_threshold(tmp_path: Path) -> None:
    decoder = InterpenetrationDecoder(InterpenetrationConfig(DIM, (8,), threshold=0.35))
    save_interpenetration_decoder(decoder, tmp_path, {"note": "test"})
    loaded = load_interpenetration_decoder(tmp_path, DIM)
    assert loaded.config == decoder.config
    z, shape = torch.randn(3, 4, DIM), torch.randn(4, SHAPE_DIM)
    low = torch.rand(3, 4, 3)
    high = low + 0.05
    assert torch.equal(
        loaded.probability(z, 1, shape, low, high), decoder.probability(z, 1, shape, low, high)
    )
    with pytest.raises(CheckpointError, match="latents of size 16, the checkpoint's are 32"):
        load_interpenetration_decoder(tmp_path, 32)
    with pytest.raises(CheckpointError, match="p2p train-interpenetration --model"):
        load_interpenetration_decoder(tmp_path / "none", DIM)


def test_pair_geometry_gives_negative_gaps_where_boxes_overlap() -> None:
    low_a, high_a = torch.zeros(3), torch.full((3,), 0.1)
    low_b = torch.tensor([[0.05, 0.05, 0.0], [0.2, 0.0, 0.0]])
    shape_a, shape_b = torch.zeros(SHAPE_DIM), torch.ones(2, SHAPE_DIM)
    geometry = pair_geometry(shape_a, low_a, high_a, shape_b, low_b, low_b + 0.1)
    assert geometry.shape == (2, 2 * SHAPE_DIM + 6)
    gaps = geometry[:, -3:] * 0.1  # SCALE
    assert torch.allclose(gaps[0], torch.tensor([-0.05, -0.05, -0.1]))
    assert gaps[1, 0] == pytest.approx(0.1)


@pytest.mark.sim
def test_probes_become_the_pairs_the_checker_judges() -> None:
    arrays, _ = generate_shard(GenerateConfig(task="packing", probes=4, seed=2), 0, 16)
    model = RDModel(ModelConfig.small()).eval()
    samples = roll_probes(model, arrays, chunk=6)
    n = np.arange(16)
    assert samples.z.shape == (16, 8, model.config.latent_dim)
    movable = arrays["mask"] & (arrays["unary"][..., UNARY_PREDICATES.index("movable")] > 0.5)
    pairs = samples.pairs.numpy()
    assert not pairs[n, arrays["moved"]].any() and not (pairs & ~movable).any()
    assert not (samples.label & ~samples.pairs).any()
    overlap = arrays["overlap"][n, arrays["moved"]]
    np.testing.assert_array_equal(samples.label.numpy(), (overlap > PENETRATION_TOLERANCE) & pairs)
    # the placed cloud rests on its target's cloud after the step, as the hybrid rollout puts it
    top = arrays["points"][n, arrays["surface"], :, 2].max(-1)
    np.testing.assert_allclose(samples.low.numpy()[n, arrays["moved"], 2], top, atol=1e-5)
    assert box_overlap(samples).shape == (16, 8)
