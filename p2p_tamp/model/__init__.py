"""Relational dynamics model: PointConv encoder, dynamics variants, relation and pose decoders."""

from p2p_tamp.model.config import ModelConfig, SetAbstractionConfig
from p2p_tamp.model.decoders import PoseDecoder, RelationDecoder, RelationLogits, Relations
from p2p_tamp.model.dynamics import Dynamics, build_dynamics, dynamics_variants, register_dynamics
from p2p_tamp.model.encoder import PointConvEncoder
from p2p_tamp.model.rd_model import RDModel, StepOutput

__all__ = [
    "Dynamics",
    "ModelConfig",
    "PointConvEncoder",
    "PoseDecoder",
    "RDModel",
    "RelationDecoder",
    "RelationLogits",
    "Relations",
    "SetAbstractionConfig",
    "StepOutput",
    "build_dynamics",
    "dynamics_variants",
    "register_dynamics",
]
