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


def placements(k: int, h: int, seed: int) -> ActionSequence:
    """k candidates placing object 0 on object 2 h times, at random parameters."""
    g = torch.Generator().manual_seed(seed)
    return ActionSequence(
        torch.full((k, h), PRIMITIVES.index("pick_and_place")),
        torch.zeros(k, h, dtype=torch.long),
        torch.full((k, h), 2),
        torch.rand(k, h, 2, generator=g),
    )


def test_registry() -> None:
    assert set(rollout_strategies()) == {"hybrid", "latent", "commanded"}
    with pytest.raises(ValueError, match="known: hybrid, latent, commanded"):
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


@pytest.mark.parametrize("strategy", ["hybrid", "latent"])
def test_broadcast_features_equal_encoding_every_candidate(model: RDModel, strategy: str) -> None:
    """K = 64 candidates share one observation with an absent object: features encoded once
    and broadcast give the same rollout as encoding all K copies, and no autograd graph."""
    k = 64
    points, _ = scene()
    one = points[:1]
    mask = torch.tensor([[True, False, True]])
    features = model.encode_features(one, mask)
    acts = placements(k, H, seed=3)
    wide_points, wide_mask = one.expand(k, M, 128, 3), mask.expand(k, M)
    shared = rollout(strategy, model, wide_points, wide_mask, acts, features=features)
    copies = rollout(strategy, model, wide_points.clone(), wide_mask.clone(), acts)
    assert not shared.z_final.requires_grad
    assert torch.allclose(shared.z_final, copies.z_final, atol=1e-5)
    assert torch.allclose(shared.displacements, copies.displacements, atol=1e-6)
    assert torch.all(shared.displacements[:, :, 1] == 0), "the absent object never moves"
    assert torch.all(shared.z_final[:, 1] == 0)


def test_commanded_moves_only_the_manipulated_object_to_its_command(model: RDModel) -> None:
    points, mask = scene()
    acts = actions("pick_and_place", 2)
    result = rollout("commanded", model, points, mask, acts)
    centre = (points[:, 0].amax(-2) + points[:, 0].amin(-2)) / 2
    assert torch.allclose(
        result.displacements[:, -1, 0, :2], acts.params[:, -1] - centre[:, :2], atol=1e-6
    )
    assert torch.all(result.displacements[:, :, 1:] == 0)


@pytest.mark.parametrize("strategy", ["hybrid", "latent", "commanded"])
def test_a_check_stops_rows_and_the_others_roll_on_unchanged(model: RDModel, strategy: str) -> None:
    """A check that stops candidate 0 after the first step: its later states are zeros, every
    other candidate's states are those of the rollout without a check, and the check sees each
    step of the rows still rolled out."""
    k, h = 6, 3
    points, _ = scene()
    one, mask = points[:1], torch.ones(1, M, dtype=torch.bool)
    acts = placements(k, h, seed=4)
    wide_points, wide_mask = one.expand(k, M, 128, 3), mask.expand(k, M)
    features = model.encode_features(one, mask)
    seen: list[list[int]] = []

    def stop_first(
        t: int, rows: Tensor, before: object, moved: Tensor, z: Tensor | None = None
    ) -> Tensor:
        seen.append(rows.tolist())
        assert moved.shape == (len(rows), M, 3)
        assert z is not None and z.shape == (len(rows), M, model.config.latent_dim)
        return rows != 0

    full = rollout(strategy, model, wide_points, wide_mask, acts, features=features)
    cut = rollout(
        strategy, model, wide_points, wide_mask, acts, features=features, check=stop_first
    )
    assert seen == [list(range(k))] + [list(range(1, k))] * (h - 1)
    for t in range(h + 1):
        for name in ("unary", "spatial", "feasibility"):
            a, b = getattr(full.relations[t], name), getattr(cut.relations[t], name)
            assert torch.allclose(a[1:], b[1:], atol=1e-5)
            if t <= 1:
                assert torch.allclose(a[0], b[0], atol=1e-5)
            else:
                assert torch.all(b[0] == 0)
    assert torch.allclose(full.displacements[1:], cut.displacements[1:], atol=1e-6)
    assert torch.allclose(full.displacements[0, :2], cut.displacements[0, :2], atol=1e-6)
    assert torch.all(cut.displacements[0, 2:] == 0)
    assert torch.allclose(full.z_final[1:], cut.z_final[1:], atol=1e-5)
    assert torch.all(cut.z_final[0] == 0)
