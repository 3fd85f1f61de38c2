import pytest
import torch
import torch.nn.functional as F

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.encoder import (
    ChannelsLastGroupNorm,
    PointConvEncoder,
    PointConvSetAbstraction,
    farthest_point_indices,
    nearest_indices,
    squared_distances,
)


def test_group_norm_matches_torch_reference() -> None:
    torch.manual_seed(0)
    norm = ChannelsLastGroupNorm(4, 16)
    with torch.no_grad():
        norm.weight.uniform_(0.5, 1.5)
        norm.bias.uniform_(-1, 1)
    x = torch.randn(3, 10, 7, 16) * 2 + 0.7
    reference = F.group_norm(x.permute(0, 3, 1, 2), 4, norm.weight, norm.bias, eps=norm.eps)
    assert torch.allclose(norm(x), reference.permute(0, 2, 3, 1), atol=1e-5)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_nearest_indices_match_float_topk_with_ties_and_zeros(dtype: torch.dtype) -> None:
    torch.manual_seed(0)
    # Duplicated points give exact ties and zero distances away from the diagonal.
    xyz = torch.rand(6, 40, 3, dtype=dtype)
    xyz[:, 20:30] = xyz[:, :10]
    dist = squared_distances(xyz)
    for k in (1, 8, 16):
        expected = dist.topk(k, dim=-1, largest=False, sorted=True).indices
        assert torch.equal(nearest_indices(dist, k, sorted=True), expected)
        unsorted = nearest_indices(dist, k, sorted=False).sort(-1).values
        assert torch.equal(unsorted, expected.sort(-1).values)


def test_farthest_point_sampling_spreads_points() -> None:
    # Two tight clusters far apart: FPS of 2 must take one point from each.
    a = torch.randn(1, 10, 3) * 0.01
    b = torch.randn(1, 10, 3) * 0.01 + 5.0
    xyz = torch.cat([a, b], 1)
    idx = farthest_point_indices(xyz, 2)
    assert idx[0, 0] == 0
    assert idx[0, 1] >= 10
    picked = farthest_point_indices(torch.rand(4, 128, 3), 64)
    assert all(len(set(row.tolist())) == 64 for row in picked)


def test_farthest_point_sampling_matches_a_per_cloud_reference() -> None:
    clouds = torch.rand(6, 40, 3, generator=torch.Generator().manual_seed(3), dtype=torch.float64)
    picked = farthest_point_indices(clouds, 12)
    for cloud, row in zip(clouds, picked, strict=True):
        chosen = [0]
        while len(chosen) < 12:
            # Distance of every point to its nearest chosen point; take the farthest.
            nearest = torch.cdist(cloud, cloud[chosen]).min(1).values
            chosen.append(int(nearest.argmax()))
        assert row.tolist() == chosen
    # A cloud's picks do not depend on the rest of the batch (re-encoding one cloud is exact).
    assert torch.equal(farthest_point_indices(clouds[2:4], 12), picked[2:4])


def test_encoder_shape_and_default_sizes() -> None:
    config = ModelConfig()
    encoder = PointConvEncoder(config).eval()
    with torch.inference_mode():
        out = encoder(torch.rand(3, 128, 3))
    assert out.shape == (3, config.feature_dim) == (3, 128)
    assert encoder.layers[0].mlp.in_features == 6  # xyz as coordinates and as features
    assert encoder.layers[1].mlp.in_features == 32 + 3
    assert encoder.layers[2].mlp.in_features == 64 + 3


def test_encoding_a_subset_matches_the_full_batch() -> None:
    torch.manual_seed(0)
    encoder = PointConvEncoder(ModelConfig.small()).eval()
    clouds = torch.rand(6, 128, 3)
    with torch.inference_mode():
        full = encoder(clouds)
        part = encoder(clouds[[1, 4]])
        empty = encoder(clouds[:0])
    assert torch.allclose(full[[1, 4]], part, atol=1e-5)
    assert empty.shape == (0, encoder.feature_dim)


def test_encoder_depends_on_position() -> None:
    torch.manual_seed(0)
    encoder = PointConvEncoder(ModelConfig.small()).eval()
    cloud = torch.rand(1, 128, 3) * 0.05
    with torch.inference_mode():
        here, there = encoder(cloud), encoder(cloud + torch.tensor([0.3, 0.0, 0.0]))
    assert not torch.allclose(here, there, atol=1e-3)


def test_inference_mode_path_matches_autograd_path() -> None:
    # Inference normalises in place; the result must equal the autograd (out-of-place) path.
    torch.manual_seed(0)
    encoder = PointConvEncoder(ModelConfig.small(), chunk_size=3).eval()
    clouds = torch.rand(7, 128, 3)
    with_grad = encoder(clouds)
    assert with_grad.requires_grad
    with torch.inference_mode():
        fast = encoder(clouds)
    assert torch.allclose(with_grad.detach(), fast, atol=1e-5)


def test_grouped_norm_equals_group_norm_of_the_gathered_rows() -> None:
    # The layer normalises N projected points instead of S·K grouped rows p_j − q_s; its scale and
    # shift must give exactly the GroupNorm of those rows.
    torch.manual_seed(0)
    config = ModelConfig.small()
    layer = PointConvSetAbstraction(config.set_abstraction[1], 8, config)
    with torch.no_grad():
        layer.mlp_norm.weight.uniform_(0.5, 1.5)
        layer.mlp_norm.bias.uniform_(-1, 1)
    projected = torch.randn(3, 20, 16) * 2 + 0.5
    centre_part = torch.randn(3, 6, 16)
    neighbours = torch.rand(3, 6, 20).topk(5, dim=-1).indices  # distinct per centre
    rows = torch.stack([projected[b, neighbours[b]] for b in range(3)]) - centre_part.unsqueeze(2)
    scale, shift = layer._grouped_norm(projected, centre_part, neighbours)
    fast = torch.stack([(projected[b] * scale[b] + shift[b])[neighbours[b]] for b in range(3)]) - (
        centre_part * scale
    ).unsqueeze(2)
    assert torch.allclose(fast, layer.mlp_norm(rows), atol=1e-4)


def test_only_the_last_set_abstraction_layer_may_group_all() -> None:
    layers = ModelConfig().set_abstraction
    group_all = layers[-1]
    with pytest.raises(ValueError, match="only it, must be group-all"):
        ModelConfig(set_abstraction=(layers[0], group_all, group_all))
    with pytest.raises(ValueError, match="only it, must be group-all"):
        ModelConfig(set_abstraction=layers[:2])


@pytest.mark.parametrize("dropout", [-0.1, 1.0])
def test_dropout_outside_unit_interval_is_refused(dropout: float) -> None:
    with pytest.raises(ValueError, match=r"dropout: must be in \[0, 1\)"):
        ModelConfig(dropout=dropout)


def test_sampling_before_chunking_and_shared_neighbours_match_layer_by_layer() -> None:
    """The encoder samples centres for all clouds first and shares one neighbour search between
    the layer that keeps every point and the next; running each layer on its own must agree."""
    encoder = PointConvEncoder(ModelConfig(), chunk_size=3).double().eval()
    points = torch.rand(7, 128, 3, generator=torch.Generator().manual_seed(5), dtype=torch.float64)
    with torch.inference_mode():
        xyz, features, dist = points, points, squared_distances(points)
        for layer in encoder.layers:
            assert dist is not None
            xyz, features, dist = layer(xyz, features, dist)
        assert torch.allclose(encoder(points), features.squeeze(1), atol=1e-9)


def _reference_set_abstraction(
    layer: PointConvSetAbstraction, xyz: torch.Tensor, features: torch.Tensor
) -> torch.Tensor:
    """PointConv's layer written out directly, one cloud at a time: group [x_j − x_s ⊕ f_j],
    MLP + GroupNorm + ReLU, kernel weightnet(x_j − x_s) · densitynet(inverse density / its max
    in the neighbourhood), conv over the neighbours, linear, GroupNorm, ReLU."""
    outputs = []
    for cloud, feats in zip(xyz, features, strict=True):
        dist = ((cloud[:, None] - cloud[None]) ** 2).sum(-1)
        density = torch.exp(-dist / (2 * layer.bandwidth**2)).mean(-1) / (2.5 * layer.bandwidth)
        if layer.npoint is None:
            centres, neighbours = cloud.new_zeros(1, 3), torch.arange(len(cloud))[None]
        else:
            index = (
                farthest_point_indices(cloud[None], layer.npoint)[0]
                if layer.npoint < len(cloud)
                else torch.arange(len(cloud))
            )
            centres = cloud[index]
            neighbours = (
                ((centres[:, None] - cloud[None]) ** 2)
                .sum(-1)
                .topk(min(layer.nsample, len(cloud)), largest=False)
                .indices
            )
        offsets = cloud[neighbours] - centres[:, None]  # (S, K, 3)
        grouped = torch.cat([offsets, feats[neighbours]], -1)
        hidden = (
            F.group_norm(
                layer.mlp(grouped).permute(2, 0, 1)[None],
                layer.mlp_norm.groups,
                layer.mlp_norm.weight,
                layer.mlp_norm.bias,
                eps=layer.mlp_norm.eps,
            )[0]
            .permute(1, 2, 0)
            .relu()
        )
        inverse = 1.0 / density[neighbours]  # (S, K)
        scale = layer.densitynet((inverse / inverse.amax(-1, keepdim=True))[..., None])
        kernel = layer.weightnet(offsets) * scale  # (S, K, W)
        conv = torch.einsum("skc,skw->scw", hidden, kernel).reshape(len(centres), -1)
        out = F.group_norm(
            layer.linear(conv).t()[None],
            layer.linear_norm.groups,
            layer.linear_norm.weight,
            layer.linear_norm.bias,
            eps=layer.linear_norm.eps,
        )[0].t()
        outputs.append(out.relu())
    return torch.stack(outputs)


@pytest.mark.parametrize("grad", [False, True])
def test_set_abstraction_layers_match_a_direct_pointconv(grad: bool) -> None:
    # The layers fold the first MLP layer and its GroupNorm before the gather and run weightnet and
    # densitynet as one block-diagonal matmul chain; the direct form must give the same features.
    config = ModelConfig.small()
    encoder = PointConvEncoder(config).double()
    torch.manual_seed(3)
    with torch.no_grad():
        for parameter in encoder.parameters():
            parameter.add_(torch.randn_like(parameter) * 0.1)
    generator = torch.Generator().manual_seed(4)
    points = torch.rand(3, 48, 3, generator=generator, dtype=torch.float64) * 0.1 + 0.4
    xyz, features = points, points
    with torch.set_grad_enabled(grad):
        for layer in encoder.layers:
            expected = _reference_set_abstraction(layer, xyz, features)
            xyz, features, _ = layer(xyz, features, squared_distances(xyz))
            assert torch.allclose(features, expected, atol=1e-9)


def test_weightnet_and_densitynet_need_the_same_depth() -> None:
    with pytest.raises(ValueError, match="weightnet_hidden and densitynet_hidden"):
        ModelConfig(weightnet_hidden=(8,), densitynet_hidden=(16, 8))
