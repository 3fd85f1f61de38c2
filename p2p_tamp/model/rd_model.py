"""RDModel: encoder E + dynamics T + relation decoder D_r + pose decoder D_p."""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor, nn

from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.decoders import PoseDecoder, RelationDecoder, RelationLogits, Relations
from p2p_tamp.model.dynamics import build_dynamics
from p2p_tamp.model.encoder import CloudGeometry, PointConvEncoder
from p2p_tamp.vocabulary import PRIMITIVES


@dataclass(frozen=True)
class StepOutput:
    """One dynamics step for K scenes.

    z_next: (K, M, D) predicted latent z'_{t+1}; dz: (K, M, D) z'_{t+1} − z_t; dp: (K, M, pose_dim)
    predicted xy displacement per object, world frame, metres. Zero for absent objects.
    """

    z_next: Tensor
    dz: Tensor
    dp: Tensor


def default_slots(mask: Tensor) -> Tensor:
    """Slot ids 0..M−1 for every scene: (K, M) long."""
    k, m = mask.shape
    return torch.arange(m, device=mask.device).expand(k, m)


_TRANSLATIONS = (PRIMITIVES.index("pick_and_place"), PRIMITIVES.index("pick_and_toss"))


def action_input(
    model: RDModel, points: Tensor, primitive: Tensor, moved: Tensor, params: Tensor
) -> Tensor:
    """The continuous parameters as the dynamics sees them: (K, MAX_PARAMETERS).

    params (K, MAX_PARAMETERS) world frame metres; points (K, M, P, 3) the current clouds. With
    `relative_actions`, place/toss targets become offsets from the moved object's cloud centre
    (bounding-box centre in xy), the same at training and planning time since both use clouds.
    """
    if not model.config.relative_actions:
        return params
    out = params.clone()
    out[:, :2] = torch.where(
        is_translation(primitive).unsqueeze(-1), target_offset(points, moved, params), params[:, :2]
    )
    return out


def is_translation(primitive: Tensor) -> Tensor:
    """(K,) bool: the primitive carries the moved object to a target xy (pick-and-place/-toss)."""
    return (primitive == _TRANSLATIONS[0]) | (primitive == _TRANSLATIONS[1])


def target_offset(points: Tensor, moved: Tensor, params: Tensor) -> Tensor:
    """(K, 2) xy offset of a translation's target (params[:, :2], world frame, m) from the moved
    object's cloud centre (bounding-box centre in xy); points (K, M, P, 3)."""
    rows = torch.arange(points.shape[0], device=points.device)
    cloud = points[rows, moved]  # (K, P, 3)
    return params[:, :2] - (cloud.amax(1) + cloud.amin(1))[:, :2] / 2


class RDModel(nn.Module):
    """The Points2Plans relational dynamics model (any registered dynamics variant).

    Shapes: points (K, M, P, 3) float32 world frame metres; mask (K, M) bool (False = absent
    object); slots (K, M) long slot ids in [0, max_objects) (default 0..M−1); z (K, M, latent_dim).
    """

    def __init__(self, config: ModelConfig, variant: str = "delta") -> None:
        super().__init__()
        self.config = config
        self.variant = variant
        self.encoder = PointConvEncoder(config)
        self.slot_embedding = nn.Embedding(config.max_objects, config.slot_dim)
        self.dynamics = build_dynamics(variant, config)
        self.relation_decoder = RelationDecoder(config)
        self.pose_decoder = PoseDecoder(config)

    @property
    def predicts_delta(self) -> bool:
        """Whether the dynamics outputs δz (True) or z_{t+1} (False)."""
        return self.dynamics.predicts_delta

    def encode_clouds(self, points: Tensor, geometry: CloudGeometry | None = None) -> Tensor:
        """PointConv features of individual clouds: (N, P, 3) -> (N, feature_dim). geometry: of
        clouds of which these are translated copies (`PointConvEncoder.geometry`)."""
        features: Tensor = self.encoder(points, geometry)
        return features

    def attach_slots(self, features: Tensor, mask: Tensor, slots: Tensor | None = None) -> Tensor:
        """z^i = P^i ⊕ Emb_slot(slot_i): (K, M, feature_dim) -> (K, M, latent_dim); absent = 0."""
        slots = default_slots(mask) if slots is None else slots
        z = torch.cat([features, self.slot_embedding(slots)], -1)
        return z * mask.unsqueeze(-1).to(z.dtype)

    def encode(self, points: Tensor, mask: Tensor, slots: Tensor | None = None) -> Tensor:
        """z_t = E(o_t): (K, M, P, 3) -> (K, M, latent_dim). Only present clouds are encoded."""
        return self.attach_slots(self.encode_features(points, mask), mask, slots)

    def encode_features(self, points: Tensor, mask: Tensor) -> Tensor:
        """PointConv features P^i of a scene's present clouds: (K, M, P, 3) -> (K, M,
        feature_dim), zero for absent objects (which are not encoded)."""
        if points.dim() != 4 or tuple(points.shape[:2]) != tuple(mask.shape):
            raise ValueError(
                f"points must be (K, M, P, 3) matching mask (K, M); got {tuple(points.shape)} "
                f"and {tuple(mask.shape)}"
            )
        k, m = mask.shape
        features = points.new_zeros(k, m, self.config.feature_dim)
        if bool(mask.all()):
            features = self.encode_clouds(points.reshape(k * m, *points.shape[2:])).view(k, m, -1)
        else:
            features = features.index_put((mask,), self.encode_clouds(points[mask]))
        return features

    def step(
        self,
        z: Tensor,
        mask: Tensor,
        primitive: Tensor,
        moved: Tensor,
        surface: Tensor,
        params: Tensor,
        slots: Tensor | None = None,
    ) -> StepOutput:
        """One dynamics step. primitive/moved/surface (K,) long, surface −1 = none;
        params (K, MAX_PARAMETERS) world frame metres; slots as in encode (used for I_m, I_p)."""
        slots = default_slots(mask) if slots is None else slots
        identity = self.slot_embedding(slots)
        out = self.dynamics(z, mask, primitive, moved, surface, params, identity)
        if self.predicts_delta:
            dz, z_next = out, z + out
        else:
            dz, z_next = out - z, out
        dp = self.pose_decoder(dz) * mask.unsqueeze(-1).to(dz.dtype)
        return StepOutput(z_next=z_next, dz=dz, dp=dp)

    def decode_logits(self, z: Tensor) -> RelationLogits:
        """Relation decoder before the sigmoid: z (K, M, latent_dim) -> RelationLogits."""
        logits: RelationLogits = self.relation_decoder(z)
        return logits

    def decode(self, z: Tensor) -> Relations:
        """r = D_r(z): predicate probabilities for every object and ordered pair."""
        return self.decode_logits(z).probabilities()

    def parameter_count(self) -> int:
        return sum(p.numel() for p in self.parameters())
