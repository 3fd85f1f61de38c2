"""Rollout strategies: predict the states a sequence of primitives leads to (paper §IV-B)."""

from p2p_tamp.rollout.strategies import RolloutResult, rollout, rollout_strategies
from p2p_tamp.translate import ActionSequence

__all__ = ["ActionSequence", "RolloutResult", "rollout", "rollout_strategies"]
