import subprocess
import sys

import pytest
import torch
import torch.nn.functional as F
from torch.autograd import forward_ad

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.encoder import (
    ChannelsLastGroupNorm,
    PointConvEncoder,
    PointConvSetAbstraction,
    _order_keys,
    farthest_point_indices,
    grouped_conv,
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


def _stable_smallest(dist: torch.Tensor, k: int) -> torch.Tensor:
    """Reference: the k smallest by (distance, index)."""
    return dist.sort(dim=-1, stable=True).indices[..., :k]


def _tied_distances(dtype: torch.dtype, batch: int = 6, n: int = 40) -> torch.Tensor:
    torch.manual_seed(0)
    # Duplicated points give exact ties and zero distances away from the diagonal.
    xyz = torch.rand(batch, n, 3, dtype=dtype)
    xyz[:, n // 2 : n // 2 + n // 4] = xyz[:, : n // 4]
    return squared_distances(xyz)


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_nearest_indices_are_the_k_smallest_with_ties_and_zeros(dtype: torch.dtype) -> None:
    dist = _tied_distances(dtype)
    for k in (1, 8, 16):
        expected = _stable_smallest(dist, k)
        got = nearest_indices(dist, k, sorted=True)
        # Whichever tied point the search takes, the distances are the k smallest, in order.
        assert torch.equal(dist.gather(-1, got), dist.gather(-1, expected))
        unsorted = nearest_indices(dist, k, sorted=False)
        assert torch.equal(dist.gather(-1, unsorted).sort(-1).values, dist.gather(-1, expected))


def test_integer_view_top_k_matches_float_top_k() -> None:
    dist = _tied_distances(torch.float32)
    for k in (1, 8, 16):
        expected = dist.topk(k, dim=-1, largest=False, sorted=True).indices
        assert torch.equal(_order_keys(dist).topk(k, -1, largest=False).indices, expected)


def _conv_inputs(batch: int, n: int, s: int, k: int, channels: int) -> list[torch.Tensor]:
    generator = torch.Generator().manual_seed(batch * 1000 + n + s + k + channels)
    point_part = torch.randn(batch, n, channels, generator=generator)
    centre_part = torch.randn(batch, s, channels, generator=generator) * 0.5
    neighbours = torch.randint(0, n, (batch, s, k), generator=generator)
    weights = torch.rand(batch, s, k, 16, generator=generator)
    return [point_part, centre_part, neighbours, weights]


def _direct_grouped_conv(
    point_part: torch.Tensor,
    centre_part: torch.Tensor,
    neighbours: torch.Tensor,
    weights: torch.Tensor,
) -> torch.Tensor:
    """Reference: one centre at a time, Σ_k relu(p[n_k] − q) ⊗ weights[k], (C', W)."""
    batch, s, _ = neighbours.shape
    out = point_part.new_zeros(batch, s, point_part.shape[-1], weights.shape[-1])
    for b in range(batch):
        for i in range(s):
            for k, j in enumerate(neighbours[b, i].tolist()):
                hidden = (point_part[b, j] - centre_part[b, i]).relu()  # (C',)
                out[b, i] += torch.outer(hidden, weights[b, i, k])
    return out


def test_grouped_conv_matches_a_direct_sum_over_the_neighbours() -> None:
    for shape in [(1, 1, 1, 1, 16), (3, 20, 12, 8, 32), (2, 50, 7, 5, 48), (2, 30, 10, 4, 8)]:
        inputs = _conv_inputs(*shape)
        expected = _direct_grouped_conv(*inputs)
        with torch.inference_mode():
            fast = grouped_conv(*inputs)
        assert fast.shape == (shape[0], shape[2], shape[4], 16)
        assert torch.allclose(fast, expected, rtol=1e-5, atol=1e-5)
        assert torch.allclose(grouped_conv(*inputs), expected, rtol=1e-5, atol=1e-5)


# Forward-mode AD warns of its own use of the deprecated torch.jit.script.
@pytest.mark.filterwarnings("ignore:`torch.jit.script` is deprecated:DeprecationWarning")
def test_grouped_conv_takes_int32_indices_and_forward_mode_ad() -> None:
    point_part, centre_part, neighbours, weights = _conv_inputs(2, 30, 10, 4, 16)
    reference = grouped_conv(point_part, centre_part, neighbours, weights)
    with torch.inference_mode():
        int32 = grouped_conv(point_part, centre_part, neighbours.int(), weights)
    assert torch.allclose(int32, reference, atol=1e-5)
    tangent = torch.randn_like(point_part)
    with torch.no_grad(), forward_ad.dual_level():
        dual = forward_ad.make_dual(point_part, tangent)
        derivative = forward_ad.unpack_dual(grouped_conv(dual, centre_part, neighbours, weights))
    assert derivative.tangent is not None and derivative.tangent.abs().sum() > 0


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


@pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
def test_farthest_point_sampling_sums_the_squares_as_a_sum_over_xyz_does(
    dtype: torch.dtype,
) -> None:
    # Same bits as (planes − point)².sum(0), so the picks (and the shipped models' features) are
    # those of the formulation it replaced, near-ties included.
    generator = torch.Generator().manual_seed(7)
    xyz = torch.rand(64, 1, 3, generator=generator, dtype=dtype) * 0.6
    xyz = xyz + torch.rand(64, 128, 3, generator=generator, dtype=dtype) * 0.1
    planes = xyz.permute(2, 0, 1)
    nearest = torch.full(xyz.shape[:2], float("inf"), dtype=dtype)
    current, expected = torch.zeros(64, dtype=torch.long), []
    for _ in range(48):
        expected.append(current)
        point = planes[:, torch.arange(64), current].unsqueeze(-1)
        nearest = torch.minimum(nearest, (planes - point).square().sum(0))
        current = nearest.argmax(-1)
    assert torch.equal(farthest_point_indices(xyz, 48), torch.stack(expected, 1))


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


def test_importing_the_encoder_warns_of_nothing() -> None:
    script = """
import warnings
warnings.simplefilter("error")
import torch
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.encoder import PointConvEncoder
with torch.inference_mode():
    features = PointConvEncoder(ModelConfig()).eval()(torch.rand(3, 128, 3))
print(tuple(features.shape))
"""
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    assert result.stdout.strip() == "(3, 128)"
    assert result.stderr == ""


def test_translated_clouds_encode_the_same_with_the_originals_geometry() -> None:
    """A rollout moves clouds rigidly: encoding the copies with the observed clouds' centres,
    neighbours and densities gives the features a fresh encode does (float64: no near-ties)."""
    encoder = PointConvEncoder(ModelConfig(), chunk_size=4).double().eval()
    g = torch.Generator().manual_seed(7)
    observed = torch.rand(3, 128, 3, generator=g, dtype=torch.float64) * 0.1
    rows = torch.tensor([0, 2, 2, 1, 0, 1, 2, 0, 1, 1])  # more copies than one chunk
    shift = torch.rand(len(rows), 1, 3, generator=g, dtype=torch.float64) - 0.5
    moved = observed[rows] + shift
    with torch.inference_mode():
        geometry = encoder.geometry(observed)
        fresh, reused = encoder(moved), encoder(moved, geometry.select(rows))
        assert torch.allclose(reused, fresh, atol=1e-9)
        assert torch.equal(encoder(observed, geometry.select(slice(None))), encoder(observed))
        assert not torch.allclose(fresh[0], encoder(observed[:1])[0], atol=1e-3)
