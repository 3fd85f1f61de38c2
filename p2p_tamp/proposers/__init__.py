"""Task-plan proposers: interchangeable sources of skeletons (one protocol, one registry)."""

from p2p_tamp.proposers import enumerate as _enumerate  # noqa: F401  (registers "enumerate")
from p2p_tamp.proposers import llm as _llm  # noqa: F401  (registers "llm")
from p2p_tamp.proposers import pddl as _pddl  # noqa: F401  (registers "pddl")
from p2p_tamp.proposers.base import (
    Proposal,
    Proposer,
    ProposerConfig,
    build_proposer,
    fallback_chain,
    proposer_names,
    register_proposer,
)

__all__ = [
    "Proposal",
    "Proposer",
    "ProposerConfig",
    "build_proposer",
    "fallback_chain",
    "proposer_names",
    "register_proposer",
]
