"""The methods of the paper's experiments, by name (`p2p plan --method NAME`).

Each names its checkpoint in `learned_models/` and how parameters are chosen: CEM over a model
rollout (`optimiser = "cem"`), the myopic greedy baseline (`"greedy"`: each placement a random
collision-free spot given the observed clouds, chosen step by step, no dynamics), or the oracle
(`"oracle"`: every candidate checked by executing it on the true simulator state).
"""

from __future__ import annotations

from dataclasses import dataclass

from p2p_tamp.registry import Registry, named_instance


@dataclass(frozen=True)
class Method:
    name: str
    checkpoint: str  # directory name under learned_models/
    rollout: str  # rollout strategy (p2p_tamp.rollout)
    optimiser: str  # an optimiser of optimise/registry.py: "cem", "greedy" or "oracle"
    description: str


#: Entry-point group of methods from other packages (a Method each).
PLUGIN_GROUP = "p2p_tamp.methods"
METHODS: Registry[Method] = Registry(
    "method", PLUGIN_GROUP, named_instance(Method, "p2p_tamp.planner.Method")
)


def register_method(method: Method) -> Method:
    return METHODS.add(method.name, method)


def method_names() -> tuple[str, ...]:
    return METHODS.names()


def get_method(name: str) -> Method:
    return METHODS.get(name)


for _method in (
    Method("points2plans", "delta", "hybrid", "cem", "delta dynamics, hybrid rollout"),
    Method("points2plans-geo", "delta", "latent", "cem", "delta dynamics, latent only"),
    Method("points2plans-delta", "absolute", "hybrid", "cem", "absolute dynamics, hybrid"),
    Method("erdtransformer", "erd", "latent", "cem", "eRDTransformer, latent rollout"),
    Method("pairwise-rd", "pairwise", "latent", "cem", "pairwise MLP, latent rollout"),
    Method("greedy", "delta", "commanded", "greedy", "myopic collision-free placement"),
    Method("oracle", "delta", "commanded", "oracle", "candidates checked in simulation"),
):
    register_method(_method)
