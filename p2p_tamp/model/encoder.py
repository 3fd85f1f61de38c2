"""PointConv encoder E: one object's point cloud -> one feature vector P^i.

Every cloud is encoded independently (GroupNorm is per cloud, no batch statistics), so a rollout
may re-encode only the clouds that moved and get bit-for-bit the features a full encode would give
for those objects. A moved cloud is a translated copy of its observed one, and the centres,
neighbours and densities depend on the points' relative positions alone: the hybrid rollout
computes them once per observed cloud (`PointConvEncoder.geometry`) and re-encodes with them,
equal to a fresh encode up to float rounding (a K = 256, 4-step rollout of packing-4-0: latents
within 4e-6, probabilities within 1e-5, 13 % faster).

Layout is channels-last throughout ((B, S, K, C) tensors and nn.Linear), which avoids the
permute/contiguous copies a Conv2d(kernel 1) formulation costs on CPU.

One code path, eager torch. C kernels for the top-k and the grouped conv were retired: this
path takes 1.16–1.29× their time at 1 thread (CPU time, batch 512, interleaved in one process),
but they cost a build step, a second tie-breaking rule and a private torch attribute.
torch.compile (inductor, CPU, torch 2.13) did not pay: compiling the per-chunk encode took
43–229 s, recompiled for batch 1 (7–100 s) and other sizes, and ran 4× slower than eager at 1
thread; grouped_conv alone took 61 s, farthest-point sampling alone did not finish compiling in
8 minutes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import torch
from torch import Tensor, nn

from p2p_tamp.model.config import ModelConfig, SetAbstractionConfig


class ChannelsLastGroupNorm(nn.Module):
    """GroupNorm over a (B, ..., C) tensor: statistics per sample and channel group."""

    def __init__(self, groups: int, channels: int, eps: float = 1e-5) -> None:
        super().__init__()
        self.groups = groups
        self.eps = eps
        self.weight = nn.Parameter(torch.ones(channels))
        self.bias = nn.Parameter(torch.zeros(channels))

    def forward(self, x: Tensor, inplace: bool = False) -> Tensor:
        """Normalise x (B, ..., C); with inplace=True x itself is overwritten (inference only)."""
        batch, channels = x.shape[0], x.shape[-1]
        flat = x.reshape(batch, -1, channels)
        count = flat.shape[1] * (channels // self.groups)
        # Per-channel sums then per-group: much faster on CPU than var_mean over strided dims.
        # (flat * flat).sum(1) costs a (B, L, C) temporary but is 10–30x faster than
        # vector_norm(flat, dim=1), whose reduction over the strided dim is not vectorised.
        # E[x²] − E[x]² is safe here: activations are O(1) with spreads far above fp32 epsilon.
        total = flat.sum(1).view(batch, self.groups, -1).sum(-1, keepdim=True)
        total_sq = (flat * flat).sum(1).view(batch, self.groups, -1).sum(-1, True)
        mean = total / count
        var = (total_sq / count - mean * mean).clamp_min(0.0)
        # Fold normalisation and affine into one scale/shift per (sample, channel): y = x·a + b.
        group_size = channels // self.groups
        scale = torch.rsqrt(var + self.eps) * self.weight.view(self.groups, -1)
        scale = scale.reshape(batch, 1, channels)
        shift = (
            self.bias.view(1, 1, channels)
            - mean.expand(-1, -1, group_size).reshape(batch, 1, channels) * scale
        )
        if inplace:
            return flat.mul_(scale).add_(shift).view(x.shape)
        return torch.addcmul(shift, flat, scale).view(x.shape)


def _mlp(sizes: list[int], final: nn.Module | None) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i < len(sizes) - 2:
            # In place on the Linear's fresh output (its backward needs only its input).
            layers.append(nn.ReLU(inplace=True))
    if final is not None:
        layers.append(final)
    return nn.Sequential(*layers)


def squared_distances(xyz: Tensor) -> Tensor:
    """Pairwise squared distances within each cloud: (B, N, 3) -> (B, N, N), clamped at 0."""
    sq = (xyz * xyz).sum(-1)
    dist = torch.baddbmm(sq.unsqueeze(-1) + sq.unsqueeze(-2), xyz, xyz.transpose(1, 2), alpha=-2.0)
    return dist.clamp_min_(0.0)


_SAME_WIDTH_INT = {torch.float32: torch.int32, torch.float64: torch.int64}


def _order_keys(values: Tensor) -> Tensor:
    """Non-negative floats (and +inf) order exactly as their bit patterns read as integers: an
    integer view of the same memory, for top-k and argmax without the float comparator's NaN
    checks (same indices, ties included; 3–5 % of a forward pass for the top-k, about 1 % for
    FPS's argmax, each measured in one process alternating with the float version)."""
    dtype = _SAME_WIDTH_INT.get(values.dtype)
    return values if dtype is None else values.view(dtype)


def nearest_indices(dist: Tensor, k: int, sorted: bool) -> Tensor:
    """Indices of the k smallest entries of each row of squared distances (≥ 0, clamped):
    (..., N) -> (..., k), ascending by distance when sorted.

    torch.topk on the integer view of the distances (see `_order_keys`); among tied distances
    it may take any of the tied points.
    """
    return _order_keys(dist).topk(k, dim=-1, largest=False, sorted=sorted).indices


def grouped_conv(
    point_part: Tensor, centre_part: Tensor, neighbours: Tensor, weights: Tensor
) -> Tensor:
    """PointConv's density-weighted convolution over each centre's gathered neighbours:
    conv[b, s] = Σ_k weights[b, s, k] ⊗ relu(point_part[b, n_bsk] − centre_part[b, s]).

    point_part (B, N, C'), centre_part (B, S, C'), neighbours (B, S, K) indices into N,
    weights (B, S, K, W) -> (B, S, C', W), the layout self.linear's weights are stored for:
    gather, subtract, relu and one batched matmul, (C', K) x (K, W) per centre.
    """
    hidden = _gather_rows(point_part, neighbours).sub_(centre_part.unsqueeze(2)).relu_()
    return torch.matmul(hidden.transpose(-1, -2), weights)


def farthest_point_indices(xyz: Tensor, count: int) -> Tensor:
    """Batched farthest-point sampling: xyz (B, N, 3) -> (B, count) long indices.

    The first pick is point 0, so the result is deterministic for a given cloud order. Each
    iteration is a handful of small tensor ops, so the loop's cost is mostly per-call overhead:
    run it over as many clouds at once as possible (the encoder runs it before chunking).
    Coordinates go in as three (B, N) planes so every op is contiguous and elementwise; a cloud's
    picks do not depend on the other clouds in the batch.
    """
    batch, n, _ = xyz.shape
    row_offset = torch.arange(batch, device=xyz.device) * n
    planes = xyz.permute(2, 0, 1).contiguous()  # (3, B, N)
    flat = planes.view(3, batch * n)
    nearest = torch.full((batch, n), float("inf"), dtype=xyz.dtype, device=xyz.device)
    current = torch.zeros(batch, dtype=torch.long, device=xyz.device)
    picked = []
    for _ in range(count):
        picked.append(current)
        point = flat.index_select(1, row_offset + current).unsqueeze(-1)  # (3, B, 1)
        # x² + y² + z² as two in-place adds on the fresh squares: the sum(0) it replaces adds
        # in the same order (same bits), but fills and reduces into a new tensor (FPS 86 -> 76
        # µs/cloud at 1 thread, batch 512, alternating in one process).
        square = (planes - point).square_()
        torch.minimum(nearest, square[0].add_(square[1]).add_(square[2]), out=nearest)
        current = _order_keys(nearest).argmax(-1)  # nearest ≥ 0
    return torch.stack(picked, 1)


def _gather_rows(values: Tensor, index: Tensor) -> Tensor:
    """values (B, N, C), index (B, S, K) -> (B, S, K, C) via one flat index_select."""
    batch, n, channels = values.shape
    offset = (torch.arange(batch, device=index.device) * n).view(batch, 1, 1)
    flat = values.reshape(batch * n, channels).index_select(0, (index + offset).reshape(-1))
    return flat.view(*index.shape, channels)


@dataclass(frozen=True, eq=False)
class LayerGeometry:
    """What one set-abstraction layer derives from its input points' positions alone, unchanged
    when the cloud is translated: inverse kernel density (B, N, 1), centres (B, S) as indices
    into the input (None where the layer keeps every point or groups all), each centre's
    neighbours (B, S, K) (None for group-all), and the centres' squared distances (B, S, S) for
    the next layer (None after group-all, or when not computed)."""

    inverse_density: Tensor
    centre_idx: Tensor | None
    neighbours: Tensor | None
    centre_dist: Tensor | None = None


@dataclass(frozen=True, eq=False)
class CloudGeometry:
    """Per layer, the translation-invariant structure of N clouds (`LayerGeometry` without the
    distances): what a translated copy of a cloud can be encoded with instead of searching its
    centres and neighbours again (`PointConvEncoder.forward(points, geometry)`)."""

    layers: tuple[LayerGeometry, ...]

    def select(self, index: Tensor | slice) -> CloudGeometry:
        """The geometry of clouds `index` (a (N',) long tensor or a slice)."""

        def rows(t: Tensor | None) -> Tensor | None:
            return None if t is None else t[index]

        return CloudGeometry(
            tuple(
                LayerGeometry(g.inverse_density[index], rows(g.centre_idx), rows(g.neighbours))
                for g in self.layers
            )
        )


class PointConvSetAbstraction(nn.Module):
    """PointConv density-weighted set abstraction (Wu et al. 2019), channels-last.

    forward(xyz (B, N, 3), features (B, N, C), dist (B, N, N) squared distances of xyz,
    centre_idx (B, S) farthest-point samples of xyz when the layer samples S < N centres,
    neighbours (B, S, K) indices of each centre's K nearest points, if already known)
    -> (centres (B, S, 3), features (B, S, C'), squared distances of the centres (B, S, S), or None
    after group-all).

    The first MLP layer acts on [x_j − x_s ⊕ f_j]; being linear, it is applied per input point
    before grouping (W·[x_j − x_s, f_j] = (W_x x_j + W_f f_j) − W_x x_s), so the gather moves
    C'-wide rows once instead of running the layer K times per centre. Its GroupNorm statistics
    over the S·K grouped rows follow from per-point and per-centre sums (see `_grouped_norm`), so
    the normalisation is also applied before the gather, to N rows instead of S·K.
    """

    def __init__(self, spec: SetAbstractionConfig, in_channels: int, config: ModelConfig) -> None:
        super().__init__()
        self.npoint = spec.npoint
        self.nsample = spec.nsample
        self.bandwidth = spec.bandwidth
        out = spec.out_channels
        self.mlp = nn.Linear(3 + in_channels, out)
        self.mlp_norm = ChannelsLastGroupNorm(config.norm_groups, out)
        self.weightnet = _mlp([3, *config.weightnet_hidden, config.weightnet_out], nn.ReLU(True))
        self.densitynet = _mlp([1, *config.densitynet_hidden, 1], nn.Sigmoid())
        self.linear = nn.Linear(out * config.weightnet_out, out)
        self.linear_norm = ChannelsLastGroupNorm(config.norm_groups, out)

    def forward(
        self,
        xyz: Tensor,
        features: Tensor,
        dist: Tensor,
        centre_idx: Tensor | None = None,
        neighbours: Tensor | None = None,
    ) -> tuple[Tensor, Tensor, Tensor | None]:
        geometry = self.structure(xyz, dist, centre_idx, neighbours)
        centres, out = self.apply_to(xyz, features, geometry)
        return centres, out, geometry.centre_dist

    def structure(
        self,
        xyz: Tensor,
        dist: Tensor,
        centre_idx: Tensor | None = None,
        neighbours: Tensor | None = None,
    ) -> LayerGeometry:
        """This layer's `LayerGeometry` of points xyz (B, N, 3) with squared distances dist
        (B, N, N); centre_idx and neighbours where already known."""
        # Kernel density estimate per input point; its inverse up-weights sparse regions.
        # exp_ on the product's fresh memory: one (B, N, N) pass and allocation fewer (≈ 1.7 %).
        density = (dist * (-0.5 / self.bandwidth**2)).exp_().mean(-1) / (2.5 * self.bandwidth)
        inverse_density = density.reciprocal().unsqueeze(-1)  # (B, N, 1)
        n = xyz.shape[1]
        if self.npoint is None:
            return LayerGeometry(inverse_density, None, None)
        if self.npoint >= n:
            to_points = centre_dist = dist
        else:
            if centre_idx is None:
                centre_idx = farthest_point_indices(xyz, self.npoint)
            to_points = _gather_rows(dist, centre_idx.unsqueeze(-1)).squeeze(2)  # (B, S, N)
            centre_dist = to_points.gather(2, centre_idx.unsqueeze(1).expand(-1, self.npoint, -1))
        if neighbours is None:
            neighbours = nearest_indices(to_points, min(self.nsample, n), sorted=False)
        return LayerGeometry(inverse_density, centre_idx, neighbours, centre_dist)

    def apply_to(
        self, xyz: Tensor, features: Tensor, geometry: LayerGeometry
    ) -> tuple[Tensor, Tensor]:
        """(centres (B, S, 3), features (B, S, C')) of points xyz (B, N, 3) with features
        (B, N, C), given the layer's geometry of xyz (or of a translated copy of it)."""
        batch, n, _ = xyz.shape
        inverse_density = geometry.inverse_density
        w_xyz = self.mlp.weight[:, :3]
        # W·[x_j, f_j] + b for every input point, one GEMM.
        projected = torch.addmm(
            self.mlp.bias,
            torch.cat([xyz, features], -1).reshape(batch * n, -1),
            self.mlp.weight.t(),
        ).view(batch, n, -1)

        # In place when no autograd graph is being recorded (planning): saves (B, S, K, C') copies.
        inplace = not torch.is_grad_enabled()
        neighbours = geometry.neighbours
        if self.npoint is None:
            # Group-all: one centre at the origin, so offsets are world coordinates.
            hidden = self.mlp_norm(projected.unsqueeze(1), inplace=inplace).relu_()  # (B,1,N,C')
            centres = xyz.new_zeros(batch, 1, 3)
            offsets = xyz.unsqueeze(1)
            inv_grouped = inverse_density.unsqueeze(1)
        else:
            assert neighbours is not None
            if geometry.centre_idx is None:
                centres = xyz
            else:
                centres = _gather_rows(xyz, geometry.centre_idx.unsqueeze(-1)).squeeze(2)
            # q_s = W_x x_s. p_j − q_s is unchanged by a common shift of both; removing their
            # mean world-position term keeps the moment sums below free of cancellation.
            centre_part = centres @ w_xyz.t()
            reference = centre_part.mean(1, keepdim=True)
            centre_part = centre_part - reference
            projected = projected - reference
            scale, shift = self._grouped_norm(projected, centre_part, neighbours)
            # normalised (p_j − q_s) = (a·p_j + b) − a·q_s
            point_part = torch.addcmul(shift, projected, scale)
            offsets = _gather_rows(xyz, neighbours) - centres.unsqueeze(2)
            inv_grouped = _gather_rows(inverse_density, neighbours)

        weights = self._kernel_weights(
            offsets, inv_grouped / inv_grouped.amax(dim=2, keepdim=True), inplace
        )  # (B, S, K, W)
        # PointConv's density-weighted conv -> (B, S, C', W), the layout self.linear's weights are
        # stored for: (C', N) x (N, W) for group-all, (C', K) x (K, W) per centre otherwise.
        if self.npoint is None:
            conv = torch.matmul(hidden.transpose(-1, -2), weights)
        else:
            assert neighbours is not None
            conv = grouped_conv(point_part, centre_part * scale, neighbours, weights)
        out = self.linear(conv.reshape(batch, conv.shape[1], -1))
        return centres, self.linear_norm(out, inplace=inplace).relu_()

    def _kernel_weights(self, offsets: Tensor, density: Tensor, inplace: bool) -> Tensor:
        """weightnet(offsets) · densitynet(density): (B, S, K, 3), (B, S, K, 1) -> (B, S, K, W).

        The two nets run as one block-diagonal MLP whose biases are an extra weight column
        against a constant-1 input (each hidden layer passes the 1 on). Their inputs and widths
        are tiny (3 and 1 in, 8–16 wide) over B·S·K rows, so as six nn.Linear calls the time
        went to per-call work and to broadcasting the biases into the outputs, not to the GEMMs.
        """
        weight_layers = [m for m in self.weightnet if isinstance(m, nn.Linear)]
        density_layers = [m for m in self.densitynet if isinstance(m, nn.Linear)]
        x = torch.cat([offsets, density, torch.ones_like(density)], -1)
        x = x.view(-1, x.shape[-1])
        last = len(weight_layers) - 1
        for i, (w, d) in enumerate(zip(weight_layers, density_layers, strict=True)):
            matrix = torch.cat(
                [torch.block_diag(w.weight, d.weight), torch.cat([w.bias, d.bias]).unsqueeze(1)], 1
            )
            if i < last:  # a row that carries the constant 1 to the next layer
                one = matrix.new_zeros(1, matrix.shape[1])
                one[0, -1] = 1.0
                matrix = torch.cat([matrix, one])
            x = x @ matrix.t()
            if (
                i < last
            ):  # ReLU in place on the matmul's fresh output (its backward needs its input)
                x = x.relu_()
        width = weight_layers[-1].out_features
        kernel, scale = x[:, :width], x[:, width:]
        if inplace:  # the product out of place: contiguous rows for the conv's matmul
            weights = torch.mul(kernel.relu_(), scale.sigmoid_())
        else:
            weights = kernel.relu() * scale.sigmoid()
        return weights.view(*offsets.shape[:-1], width)

    def _grouped_norm(
        self, projected: Tensor, centre_part: Tensor, neighbours: Tensor
    ) -> tuple[Tensor, Tensor]:
        """Per-(sample, channel) scale a and shift b, (B, 1, C') each, such that
        a·(p_j − q_s) + b is mlp_norm of the grouped rows p_j − q_s (j a neighbour of centre s).

        projected p: (B, N, C'); centre_part q: (B, S, C'); neighbours: (B, S, K) distinct per s.
        Sums over the S·K rows follow from per-point counts c_j and neighbourhood sums
        G_s = Σ_k p_j: Σ (p − q) = Σ_j c_j p_j − K Σ_s q_s, and
        Σ (p − q)² = Σ_j c_j p_j² − 2 Σ_s q_s·G_s + K Σ_s q_s². The second moment is taken about
        the group mean (p shifted by it), as a two-pass variance is, to avoid cancellation.
        """
        norm = self.mlp_norm
        batch, s, k = neighbours.shape
        channels = projected.shape[-1]
        count = s * k * (channels // norm.groups)

        def group_mean(per_channel: Tensor) -> Tensor:  # (B, C') sums -> (B, 1, C') group means
            means = per_channel.view(batch, norm.groups, -1).sum(-1, keepdim=True) / count
            return means.expand(-1, -1, channels // norm.groups).reshape(batch, 1, channels)

        member = projected.new_zeros(batch, s, projected.shape[1]).scatter_(2, neighbours, 1.0)
        counts = member.sum(1).unsqueeze(-1)  # (B, N, 1): c_j
        centre_sum = centre_part.sum(1)
        mean = group_mean((counts * projected).sum(1) - k * centre_sum)
        shifted = projected - mean
        neighbourhood = torch.bmm(member, shifted)  # (B, S, C'): G_s of the shifted p
        residual_mean = group_mean((counts * shifted).sum(1) - k * centre_sum)  # ≈ 0
        second_moment = group_mean(
            (counts * shifted * shifted).sum(1)
            - 2.0 * (centre_part * neighbourhood).sum(1)
            + k * (centre_part * centre_part).sum(1)
        )
        var = (second_moment - residual_mean * residual_mean).clamp_min(0.0)
        scale = torch.rsqrt(var + norm.eps) * norm.weight
        # a·((p − q) − μ) + β, with the centre term left out: it is subtracted per row.
        return scale, norm.bias - (mean + residual_mean) * scale


class PointConvEncoder(nn.Module):
    """Per-object PointConv feature extractor.

    forward(points (N, P, 3) float32, world frame, metres) -> (N, feature_dim). The input xyz is
    used as coordinates and as the first layer's features (3 + 3 input channels).
    """

    def __init__(self, config: ModelConfig, chunk_size: int = 48) -> None:
        super().__init__()
        # Clouds go through in chunks so intermediates stay near the cache (one 512-cloud pass
        # is ≈ 25 % slower on CPU). Exact: no statistics are shared across clouds. With freed
        # memory kept (`p2p_tamp.allocator`, as the CLI runs), 48 was the fastest at 2 threads,
        # 3–6 % ahead of 32 and 64; with glibc's defaults every chunk re-faults the heap the
        # last one freed, which costs small chunks the most (measured on the clouds of
        # `p2p bench encoder`, one process per chunk size, alternating).
        self.chunk_size = chunk_size
        layers = []
        in_channels = 3
        for spec in config.set_abstraction:
            layers.append(PointConvSetAbstraction(spec, in_channels, config))
            in_channels = spec.out_channels
        self.layers = nn.ModuleList(layers)
        self.set_abstractions: tuple[PointConvSetAbstraction, ...] = tuple(layers)
        self.specs: tuple[SetAbstractionConfig, ...] = tuple(config.set_abstraction)
        self.feature_dim = config.feature_dim

    def forward(self, points: Tensor, geometry: CloudGeometry | None = None) -> Tensor:
        """geometry: that of clouds of which `points` are translated copies, row for row
        (`self.geometry`); their centres, neighbours and densities are then not searched again
        (the features equal a fresh encode's up to float rounding, and ties among neighbours)."""
        if points.dim() != 3 or points.shape[-1] != 3:
            raise ValueError(f"points must be (N, P, 3), got {tuple(points.shape)}")
        if points.shape[0] == 0:
            return points.new_zeros(0, self.feature_dim)
        centres = self.centre_indices(points) if geometry is None else []
        chunks = []
        for start in range(0, points.shape[0], self.chunk_size):
            rows = slice(start, start + self.chunk_size)
            layers: Sequence[LayerGeometry]
            if geometry is None:
                layers = self._structures(
                    points[rows], [None if c is None else c[rows] for c in centres]
                )
            else:
                layers = geometry.select(rows).layers
            chunks.append(self._encode(points[rows], layers))
        return chunks[0] if len(chunks) == 1 else torch.cat(chunks)

    def geometry(self, points: Tensor) -> CloudGeometry:
        """The translation-invariant structure of clouds (N, P, 3), for `forward`."""
        centres = self.centre_indices(points)
        chunks = [
            self._structures(
                points[start : start + self.chunk_size],
                [None if c is None else c[start : start + self.chunk_size] for c in centres],
            )
            for start in range(0, points.shape[0], self.chunk_size)
        ]
        return CloudGeometry(
            tuple(
                LayerGeometry(
                    torch.cat([c[i].inverse_density for c in chunks]),
                    _cat_or_none([c[i].centre_idx for c in chunks]),
                    _cat_or_none([c[i].neighbours for c in chunks]),
                )
                for i in range(len(self.layers))
            )
        )

    def centre_indices(self, points: Tensor) -> list[Tensor | None]:
        """Per layer, the farthest-point-sampled centres as (N, S) indices into that layer's input
        points; None where a layer keeps every point or groups all. Run on all N clouds at once,
        before chunking: sampling is a loop of small ops that a chunk would not amortise."""
        xyz, centres = points, list[Tensor | None]()
        for spec in self.specs:
            if spec.npoint is None or spec.npoint >= xyz.shape[1]:
                centres.append(None)
                continue
            index = farthest_point_indices(xyz, spec.npoint)
            centres.append(index)
            xyz = _gather_rows(xyz, index.unsqueeze(-1)).squeeze(2)
        return centres

    def _structures(self, points: Tensor, centres: list[Tensor | None]) -> list[LayerGeometry]:
        """Every layer's geometry of one chunk of clouds, given the sampled centres."""
        xyz = points
        # Squared distances once per chunk; each layer passes on those of its centres.
        dist: Tensor | None = squared_distances(points)
        # When a layer keeps every point, the next one groups over the same points: one sorted
        # nearest-neighbour search, as deep as the deeper of the two, serves both.
        shared: Tensor | None = None
        layers = []
        for i, (layer, spec, centre_idx) in enumerate(
            zip(self.set_abstractions, self.specs, centres, strict=True)
        ):
            assert dist is not None  # ModelConfig: only the last layer groups all points
            n, neighbours = xyz.shape[1], None
            following = self.specs[i + 1] if i + 1 < len(self.specs) else None
            if shared is not None:
                if centre_idx is not None:  # rows of this layer's centres
                    expand = centre_idx.unsqueeze(-1).expand(-1, -1, shared.shape[-1])
                    shared = shared.gather(1, expand)
                neighbours, shared = shared[..., : min(spec.nsample, n)], None
            elif (
                spec.npoint is not None
                and spec.npoint >= n
                and following is not None
                and following.npoint is not None
            ):
                depth = min(max(spec.nsample, following.nsample), n)
                shared = nearest_indices(dist, depth, sorted=True)
                neighbours = shared[..., : min(spec.nsample, n)]
            geometry = layer.structure(xyz, dist, centre_idx, neighbours)
            layers.append(geometry)
            if geometry.centre_idx is not None:
                xyz = _gather_rows(xyz, geometry.centre_idx.unsqueeze(-1)).squeeze(2)
            dist = geometry.centre_dist
        return layers

    def _encode(self, points: Tensor, layers: Sequence[LayerGeometry]) -> Tensor:
        xyz, features = points, points
        for layer, geometry in zip(self.set_abstractions, layers, strict=True):
            xyz, features = layer.apply_to(xyz, features, geometry)
        return features.squeeze(1)


def _cat_or_none(parts: list[Tensor | None]) -> Tensor | None:
    return None if parts[0] is None else torch.cat([p for p in parts if p is not None])
