"""The checkpoints in learned_models/ load (weights only) and beat a floor on fresh held-out data.

The held-out transitions are generated here with a seed no shipped dataset used (train 0, val 1,
trajectories 2, test 3), so the floor is measured on scenes the models never saw.
"""

import json
from pathlib import Path

import pytest
import torch

from p2p_tamp.data.generate import GenerateConfig, generate_shard
from p2p_tamp.evaluation.model_eval import evaluate_single_step
from p2p_tamp.model.checkpoint import load_checkpoint
from p2p_tamp.model.extent import load_extent_decoder
from p2p_tamp.model.interpenetration import load_interpenetration_decoder
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.training.batch import TransitionBatch

ROOT = Path(__file__).resolve().parents[1] / "learned_models"
SHIPPED = sorted(p.parent for p in ROOT.glob("*/weights.pt"))
HELD_OUT_SEED = 99
#: Every shipped model on these 48 transitions (calibrated thresholds): spatial F1 detected at t
#: (measured 0.988) and predicted for t+1 (0.959–0.969), moved-object median pose error
#: (0.58–0.72 cm).
SPATIAL_F1_FLOOR = 0.9
PREDICTED_SPATIAL_F1_FLOOR = 0.9
MOVED_ERROR_CM_CEILING = 1.5

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def fresh_transitions(config: GenerateConfig) -> TransitionBatch:
    """48 transitions generated with `config`, as the model reads them."""
    arrays, _ = generate_shard(config, 0, 48)
    extra = ("stable", "names", "boxes_t", "boxes_t1", "overlap")
    return TransitionBatch.from_numpy({k: v for k, v in arrays.items() if k not in extra})


@pytest.fixture(scope="module")
def held_out() -> TransitionBatch:
    return fresh_transitions(GenerateConfig(task="mixed", seed=HELD_OUT_SEED))


def test_the_delta_model_is_shipped() -> None:
    assert ROOT / "delta" in SHIPPED


def test_learned_models_fit_the_budget() -> None:
    total = sum(f.stat().st_size for f in ROOT.rglob("*") if f.is_file())
    assert total < 40e6


@pytest.mark.parametrize("directory", SHIPPED, ids=lambda p: p.name)
def test_shipped_model_beats_floors_and_untrained(
    directory: Path, held_out: TransitionBatch
) -> None:
    loaded = load_checkpoint(directory)
    assert loaded.model.variant == json.loads((directory / "config.json").read_text())["variant"]
    thresholds = loaded.config.thresholds or None
    trained = evaluate_single_step(loaded.model, held_out, thresholds=thresholds)
    torch.manual_seed(0)
    untrained = evaluate_single_step(RDModel(loaded.model.config, loaded.model.variant), held_out)
    spatial = trained["current"]["per_group"]["spatial"]
    assert spatial >= SPATIAL_F1_FLOOR
    assert spatial > untrained["current"]["per_group"]["spatial"] + 0.2
    assert trained["predicted"]["per_group"]["spatial"] >= PREDICTED_SPATIAL_F1_FLOOR
    # Where the manipulated object goes is what matters (most objects never move).
    moved = trained["pose_error_cm"]["moved_object"]["median"]
    assert moved <= MOVED_ERROR_CM_CEILING
    assert moved < 0.25 * untrained["pose_error_cm"]["moved_object"]["median"]


def test_the_shipped_extent_decoder_reads_noisy_clouds_better_than_their_boxes() -> None:
    """On fresh kernel-5 clouds (on 600 held-out transitions the median corner error was 1.91 cm
    from the clouds' boxes and 0.30 cm from the decoder)."""
    from p2p_tamp.training.extent import corner_errors, encode_samples

    model = load_checkpoint(ROOT / "delta").model
    decoder = load_extent_decoder(ROOT / "delta", model.config.feature_dim)
    config = GenerateConfig(task="mixed", seed=HELD_OUT_SEED, mask_kernel=5)
    samples = encode_samples(model, [generate_shard(config, 0, 24)[0]])
    cloud, learned = corner_errors(None, samples), corner_errors(decoder, samples)
    assert float(learned.median()) < 0.6 * float(cloud.median())
    assert float(learned.median()) < 0.01


def test_cutting_noisy_clouds_to_the_extent_decoders_boxes_lifts_the_models_reading() -> None:
    """On fresh kernel-5 transitions the shipped delta's predicted feasibility and spatial F1
    rise when each movable cloud is cut to its decoded box (`--extents crop`; on the 600
    held-out kernel-5 transitions 0.518 → 0.861 and 0.842 → 0.963)."""
    import numpy as np

    from p2p_tamp.evaluation.model_eval import crop_transitions

    loaded = load_checkpoint(ROOT / "delta")
    decoder = load_extent_decoder(ROOT / "delta", loaded.model.config.feature_dim)
    data = fresh_transitions(GenerateConfig(task="mixed", seed=HELD_OUT_SEED, mask_kernel=5))
    cut = crop_transitions(loaded.model, decoder, data, np.random.default_rng(0))
    thresholds = loaded.config.thresholds or None
    given, cropped = (
        evaluate_single_step(loaded.model, d, thresholds=thresholds)["predicted"]["per_group"]
        for d in (data, cut)
    )
    assert cropped["feasibility"] > given["feasibility"] + 0.1
    assert cropped["spatial"] > given["spatial"] + 0.03


def test_the_shipped_interpenetration_decoder_judges_noisy_placements_better_than_boxes() -> None:
    """On fresh kernel-5 probes the decoder's F1 beats the clouds' boxes overlapping (on the
    recipe's 1,000 held-out kernel-5 probes: 0.785 against 0.529)."""
    from p2p_tamp.training.interpenetration import box_overlap, probabilities, roll_probes, scores

    model = load_checkpoint(ROOT / "delta").model
    decoder = load_interpenetration_decoder(ROOT / "delta", model.config.latent_dim)
    config = GenerateConfig(task="mixed", seed=HELD_OUT_SEED, mask_kernel=5, probes=8)
    samples = roll_probes(model, generate_shard(config, 0, 240)[0])
    assert int(samples.label.sum()) >= 20  # enough interpenetrating pairs to judge
    learned = scores(probabilities(decoder, samples) > decoder.config.threshold, samples)
    assert learned["f1"] > scores(box_overlap(samples), samples)["f1"] + 0.05
