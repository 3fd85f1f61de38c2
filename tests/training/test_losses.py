import numpy as np
import pytest
import torch

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.metrics import pair_mask
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.losses import LossConfig, compute_losses
from p2p_tamp.training.synthetic import synthetic_arrays


def _batch(n: int = 8, m: int = 4, seed: int = 0) -> TransitionBatch:
    return TransitionBatch.from_numpy(synthetic_arrays(n, m, np.random.default_rng(seed)))


def test_pair_mask_excludes_diagonal_and_absent() -> None:
    pairs = pair_mask(torch.tensor([[True, True, False]]))
    assert pairs[0].tolist() == [[False, True, False], [True, False, False], [False] * 3]


def test_loss_decreases_on_a_tiny_batch() -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta")
    batch = _batch()
    optimizer = torch.optim.Adam(model.parameters(), lr=3e-3)
    first, _ = compute_losses(model, batch, LossConfig())
    for _ in range(15):
        terms, _ = compute_losses(model, batch, LossConfig())
        optimizer.zero_grad()
        terms.total.backward()
        optimizer.step()
    last, _ = compute_losses(model, batch, LossConfig())
    assert float(last.total.detach()) < 0.8 * float(first.total.detach())
    assert float(last.cp.detach()) < float(first.cp.detach())
    assert float(last.pos.detach()) < float(first.pos.detach())


def test_labels_and_positions_of_absent_objects_do_not_count() -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    batch = _batch()
    absent = ~batch.mask
    assert absent.any()
    noisy = TransitionBatch(
        **{
            **batch.__dict__,
            "unary_t": batch.unary_t.masked_fill(absent.unsqueeze(-1), 1.0),
            "spatial_t1": batch.spatial_t1.masked_fill(absent[:, :, None, None], 1.0),
            "positions_t1": batch.positions_t1.masked_fill(absent.unsqueeze(-1), 9.0),
        }
    )
    with torch.no_grad():
        a, _ = compute_losses(model, batch, LossConfig())
        b, _ = compute_losses(model, noisy, LossConfig())
    assert torch.allclose(a.total, b.total)


def test_pose_loss_formula_and_reg_detach() -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    batch = _batch()
    terms, out = compute_losses(model, batch, LossConfig())
    target = (batch.positions_t1 - batch.positions_t)[..., :2]
    w = batch.mask.unsqueeze(-1).float()
    l1 = ((out.step.dp - target).abs() * w).sum() / (w.sum() * 2)
    assert torch.allclose(terms.pos, 5 * torch.sqrt(12 * l1 + 1e-8))
    detached, _ = compute_losses(model, batch, LossConfig(detach_target=True))
    assert torch.allclose(detached.reg, terms.reg)
    detached.reg.backward()
    # With a detached target, L_reg reaches the encoder only through z_t (not z_{t+1}): gradients
    # still exist but differ from the attached version.
    grad_detached = model.encoder.layers[0].mlp.weight.grad.clone()
    model.zero_grad()
    terms.reg.backward()
    assert not torch.allclose(grad_detached, model.encoder.layers[0].mlp.weight.grad)


def test_moved_pair_weight_weighs_the_moved_objects_relations_in_l_fp() -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    batch = _batch()
    with torch.no_grad():
        plain, out = compute_losses(model, batch, LossConfig())
        weighted, _ = compute_losses(model, batch, LossConfig(moved_pair_weight=3.0))
    # Only L_fp changes; written out here as a weighted mean per head.
    assert torch.equal(plain.cp, weighted.cp) and torch.equal(plain.reg, weighted.reg)
    rows = torch.arange(len(batch.moved))
    moved = torch.zeros_like(batch.mask)
    moved[rows, batch.moved] = True
    pairs = pair_mask(batch.mask).float()
    involved = (moved.unsqueeze(2) | moved.unsqueeze(1)).float() * pairs
    objects = batch.mask.float() + 2.0 * moved.float()
    logits = out.logits_pred

    def mean(lg: torch.Tensor, labels: torch.Tensor, w: torch.Tensor) -> torch.Tensor:
        bce = torch.nn.functional.binary_cross_entropy_with_logits(lg, labels, reduction="none")
        return (bce * w.unsqueeze(-1)).sum() / (w.sum() * lg.shape[-1])

    expected = (
        mean(logits.unary, batch.unary_t1, objects)
        + mean(logits.spatial, batch.spatial_t1, pairs + 2.0 * involved)
        + mean(logits.feasibility, batch.feasibility_t1, pairs + 2.0 * involved)
    )
    assert torch.allclose(weighted.fp, expected)
    assert not torch.allclose(weighted.fp, plain.fp)


def test_moved_pair_weight_must_be_positive() -> None:
    with pytest.raises(ValueError, match="moved_pair_weight"):
        LossConfig(moved_pair_weight=0.0)


def test_given_features_replace_the_encoder_exactly() -> None:
    torch.manual_seed(0)
    model = RDModel(ModelConfig.small(), "delta").eval()
    batch = _batch()
    with torch.no_grad():
        features = (
            model.encode_features(batch.points_t, batch.mask),
            model.encode_features(batch.points_t1, batch.mask),
        )
        slots = torch.arange(4).flip(0).expand(len(batch), 4)
        encoded, _ = compute_losses(model, batch, LossConfig(), slots)
        given, _ = compute_losses(model, batch, LossConfig(), slots, features)
    for name in ("total", "cp", "pos", "reg", "fp"):
        assert torch.allclose(getattr(encoded, name), getattr(given, name), atol=1e-6), name
