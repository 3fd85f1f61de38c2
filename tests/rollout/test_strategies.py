import pytest
import torch
from torch import Tensor, nn

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.rollout import ActionSequence, rollout, rollout_strategies
from p2p_tamp.vocabulary import PRIMITIVES

K, M, H = 2, 3, 2


class FixedPose(nn.Module):
    """A pose decoder that moves object 0 by (0.1, -0.05) and object 1 by a sub-threshold 1 mm."""

    def forward(self, dz: Tensor) -> Tensor:
        dp = torch.zeros(*dz.shape[:-1], 2)
        dp[..., 0, :] = torch.tensor([0.1, -0.05])
        dp[..., 1, :] = torch.tensor([0.001, 0.0])
        return dp


@pytest.fixture
def model() -> RDModel:
    torch.manual_seed(0)
    m = RDModel(ModelConfig.small(), "delta").eval()
    m.pose_decoder = FixedPose()
    return m


def scene() -> tuple[Tensor, Tensor]:
    g = torch.Generator().manual_seed(1)
    points = torch.rand(K, M, 128, 3, generator=g) * 0.05
    points[:, 2, :, 2] += 0.3  # object 2 is a high surface: top near z = 0.35
    return points, torch.ones(K, M, dtype=torch.bool)


def actions(primitive: str, surface: int) -> ActionSequence:
    p = torch.full((K, H), PRIMITIVES.index(primitive))
    return ActionSequence(
        p, torch.zeros(K, H, dtype=torch.long), torch.full((K, H), surface), torch.rand(K, H, 2)
    )


def test_registry() -> None:
    assert set(rollout_strategies()) == {"hybrid", "latent"}
    with pytest.raises(ValueError, match="known: hybrid, latent"):
        rollout("teleport", RDModel(ModelConfig.small()), *scene(), actions("pick_and_place", 2))


def test_hybrid_moves_points_by_decoded_displacement(model: RDModel) -> None:
    points, mask = scene()
    with torch.inference_mode():
        result = rollout("hybrid", model, points, mask, actions("pick_and_toss", -1))
    assert result.points_final is not None
    moved = result.points_final - points
    assert torch.allclose(
        moved[:, 0, :, :2], torch.tensor([0.2, -0.1]).expand(K, 128, 2), atol=1e-6
    )
    assert torch.all(moved[:, 1] == 0), "sub-threshold displacements do not move points"
    assert torch.allclose(
        result.displacements[:, -1, 0, :2], torch.tensor([0.2, -0.1]).expand(K, 2), atol=1e-6
    )
    # re-encoding only the moved clouds equals encoding the final clouds from scratch
    with torch.inference_mode():
        assert torch.allclose(result.z_final, model.encode(result.points_final, mask), atol=1e-5)


def test_hybrid_place_rests_the_object_on_the_surface(model: RDModel) -> None:
    points, mask = scene()
    with torch.inference_mode():
        result = rollout("hybrid", model, points, mask, actions("pick_and_place", 2))
    assert result.points_final is not None
    top = points[:, 2, :, 2].amax(-1)
    assert torch.allclose(result.points_final[:, 0, :, 2].amin(-1), top, atol=1e-6)


def test_latent_accumulates_displacements_without_reencoding(model: RDModel) -> None:
    points, mask = scene()
    with torch.inference_mode():
        result = rollout("latent", model, points, mask, actions("pick_and_place", 2))
    assert result.points_final is None
    expected = torch.tensor([[0.1, -0.05], [0.001, 0.0], [0.0, 0.0]])
    for t in range(H + 1):
        assert torch.allclose(
            result.displacements[:, t, :, :2], t * expected.expand(K, M, 2), atol=1e-6
        )
    assert len(result.relations) == H + 1
