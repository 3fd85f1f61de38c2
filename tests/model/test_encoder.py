import shutil
import subprocess
import sys

import pytest
import torch
import torch.nn.functional as F
from torch.autograd import forward_ad

import p2p_tamp.model.encoder as encoder_module
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.encoder import (
    ChannelsLastGroupNorm,
    PointConvEncoder,
    PointConvSetAbstraction,
    _kernels,
    _order_keys,
    farthest_point_indices,
    grouped_conv,
    kernels_built,
    nearest_indices,
    squared_distances,
    uses_conv_kernel,
    uses_select_kernel,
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
        if uses_select_kernel(dist, k):  # ties go to the lower index
            assert torch.equal(got, expected)
        # Whichever tied point the search takes, the distances are the k smallest, in order.
        assert torch.equal(dist.gather(-1, got), dist.gather(-1, expected))
        unsorted = nearest_indices(dist, k, sorted=False)
        assert torch.equal(dist.gather(-1, unsorted).sort(-1).values, dist.gather(-1, expected))


def test_integer_view_top_k_matches_float_top_k() -> None:
    dist = _tied_distances(torch.float32)
    for k in (1, 8, 16):
        expected = dist.topk(k, dim=-1, largest=False, sorted=True).indices
        assert torch.equal(_order_keys(dist).topk(k, -1, largest=False).indices, expected)


@pytest.mark.skipif(_kernels is None, reason="the C kernels were not built")
def test_select_kernel_matches_a_stable_sort_on_any_shape() -> None:
    generator = torch.Generator().manual_seed(1)
    cases = [(1, 1, 1), (3, 7, 7), (17, 128, 16), (33, 128, 8), (5, 200, 64), (2, 256, 256)]
    for rows, n, k in cases:
        # Values spread over many binades, with ties, zeros and infinities.
        dist = torch.rand(rows, n, generator=generator) ** 8 * 10.0
        dist[:, n // 2 :: 3] = dist[:, 0:1].clone()
        dist[:, ::5] = 0.0
        dist[:, 1::7] = float("inf")
        assert torch.equal(nearest_indices(dist, k, sorted=True), _stable_smallest(dist, k))
    # Keys one pattern apart, inside one search bucket: the per-row step must order them.
    close = torch.full((16, 64), 1.0).view(torch.int32)
    close += torch.randperm(64, generator=generator).to(torch.int32)
    dist = close.view(torch.float32)
    assert torch.equal(nearest_indices(dist, 20, sorted=True), _stable_smallest(dist, 20))


@pytest.mark.skipif(_kernels is None, reason="the C kernels were not built")
def test_select_kernel_refuses_bad_sizes() -> None:
    keys = torch.zeros(4, 10, dtype=torch.int32).numpy()
    out = torch.zeros(4, 3, dtype=torch.long).numpy()
    with pytest.raises(ValueError, match="k <= n"):
        _kernels.smallest(keys, 10, 11, out)
    with pytest.raises(ValueError, match="whole rows"):
        _kernels.smallest(keys, 7, 3, out)
    with pytest.raises(ValueError, match="rows x k"):
        _kernels.smallest(keys, 10, 2, out)


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler to build the kernel with")
def test_kernels_are_built_where_a_c_compiler_is() -> None:
    # setup.py builds them as optional, so a failed build would only show as a slower encoder.
    assert _kernels is not None and kernels_built()
    assert uses_select_kernel(torch.zeros(2, 128, 128), 16)
    inputs = _conv_inputs(2, 128, 64, 8, 32)
    with torch.inference_mode():
        assert uses_conv_kernel(*inputs)
    assert not uses_conv_kernel(*inputs)  # autograd


def _conv_inputs(batch: int, n: int, s: int, k: int, channels: int) -> list[torch.Tensor]:
    generator = torch.Generator().manual_seed(batch * 1000 + n + s + k + channels)
    point_part = torch.randn(batch, n, channels, generator=generator)
    centre_part = torch.randn(batch, s, channels, generator=generator) * 0.5
    neighbours = torch.randint(0, n, (batch, s, k), generator=generator)
    weights = torch.rand(batch, s, k, 16, generator=generator)
    return [point_part, centre_part, neighbours, weights]


@pytest.mark.skipif(_kernels is None, reason="the C kernels were not built")
def test_grouped_conv_kernel_matches_the_torch_steps() -> None:
    for shape in [(1, 1, 1, 1, 16), (3, 128, 128, 8, 32), (2, 128, 64, 16, 64), (2, 50, 7, 5, 48)]:
        inputs = _conv_inputs(*shape)
        reference = grouped_conv(*inputs)  # autograd on: the torch steps
        with torch.inference_mode():
            fused = grouped_conv(*inputs)
        assert fused.shape == reference.shape == (shape[0], shape[2], 16, shape[4])
        assert torch.allclose(fused, reference, rtol=1e-5, atol=1e-5)


@pytest.mark.skipif(_kernels is None, reason="the C kernels were not built")
def test_grouped_conv_kernel_refuses_bad_sizes_and_indices() -> None:
    point_part, centre_part, neighbours, weights = (
        t.numpy() for t in _conv_inputs(2, 10, 4, 3, 16)
    )
    out = torch.empty(2, 4, 16, 16).numpy()
    args = (point_part, centre_part, neighbours, weights, out)
    _kernels.grouped_conv(*args, 2, 10, 4, 3, 16)
    with pytest.raises(ValueError, match="multiple of 16"):
        _kernels.grouped_conv(*args, 2, 10, 4, 3, 8)
    with pytest.raises(ValueError, match="sizes must be"):
        _kernels.grouped_conv(*args, 2, 10, 4, 2, 16)
    neighbours[1, 2, 0] = 10
    with pytest.raises(IndexError, match="out of range"):
        _kernels.grouped_conv(*args, 2, 10, 4, 3, 16)
    # Sizes whose byte counts overflow to the buffers' real lengths must not pass the check.
    huge_n = 2**58 + 10
    with pytest.raises(ValueError, match="sizes must be"):
        _kernels.grouped_conv(*args, 2, huge_n, 4, 3, 16)
    with pytest.raises(ValueError, match="sizes must be"):
        _kernels.grouped_conv(*args, 2, 10, 4, 3, 2**60 + 16)


# Forward-mode AD warns of its own use of the deprecated torch.jit.script.
@pytest.mark.filterwarnings("ignore:`torch.jit.script` is deprecated:DeprecationWarning")
def test_grouped_conv_takes_the_torch_steps_for_other_dtypes_and_forward_mode_ad() -> None:
    point_part, centre_part, neighbours, weights = _conv_inputs(2, 30, 10, 4, 16)
    reference = grouped_conv(point_part, centre_part, neighbours, weights)
    with torch.inference_mode():
        assert not uses_conv_kernel(point_part, centre_part, neighbours.int(), weights)
        int32 = grouped_conv(point_part, centre_part, neighbours.int(), weights)
    assert torch.allclose(int32, reference, atol=1e-5)
    tangent = torch.randn_like(point_part)
    with torch.no_grad(), forward_ad.dual_level():
        dual = forward_ad.make_dual(point_part, tangent)
        assert not uses_conv_kernel(dual, centre_part, neighbours, weights)
        derivative = forward_ad.unpack_dual(grouped_conv(dual, centre_part, neighbours, weights))
    assert derivative.tangent is not None and derivative.tangent.abs().sum() > 0


def test_encoder_gives_the_same_features_with_and_without_the_kernels(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    torch.manual_seed(0)
    encoder = PointConvEncoder(ModelConfig()).eval()
    points = torch.rand(20, 1, 3) * 0.6 + torch.rand(20, 128, 3) * 0.1
    with torch.inference_mode():
        features = encoder(points)
        monkeypatch.setattr(encoder_module, "_kernels", None)
        fallback = encoder(points)
    # Near-ties in float32 distances may pick another, as near, neighbour: a small difference.
    assert torch.allclose(features, fallback, atol=2e-3)
    assert (features - fallback).abs().mean() < 1e-4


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


def test_a_build_without_the_kernels_warns_and_still_encodes() -> None:
    # A None entry in sys.modules makes the import fail, as a build without a compiler does.
    script = """
import sys, warnings
sys.modules["p2p_tamp.model._kernels"] = None
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    import p2p_tamp.model.encoder as encoder
import torch
from p2p_tamp.model.config import ModelConfig
with torch.inference_mode():
    features = encoder.PointConvEncoder(ModelConfig()).eval()(torch.rand(3, 128, 3))
print(encoder.kernels_built(), tuple(features.shape), [str(w.message) for w in caught])
"""
    result = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=True
    )
    assert result.stdout.startswith("False (3, 128) [")
    assert "C kernels (p2p_tamp/model/_kernels.c) were not built" in result.stdout
