"""The optimisers, by name (a method names one): CEM over a model rollout, the greedy baseline
and the oracle. Each takes the optimisation problem and an explicit context; a privileged one
(the oracle) also needs the true state, which the caller passes as a declared argument."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from p2p_tamp.model.rd_model import RDModel
from p2p_tamp.optimise.cem import CemConfig, OptimiseResult, optimise
from p2p_tamp.optimise.greedy import greedy
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.registry import Registry
from p2p_tamp.symbolic.records import Fact


@dataclass(frozen=True, eq=False)
class TrueState:
    """Privileged input for a method that may read the truth (the oracle): the simulator's
    scene as it is now (a `p2p_tamp.sim.scene.Scene`) and the facts that hold in it."""

    scene: Any
    facts: frozenset[Fact]


@dataclass(frozen=True, eq=False)
class OptimiserContext:
    """What every optimiser may use: the model, the method's rollout strategy, the CEM settings
    (samples, iterations, …), the call's random generators, and the true state (None unless the
    caller passed it)."""

    model: RDModel
    rollout: str
    cem: CemConfig
    generator: torch.Generator
    rng: np.random.Generator
    truth: TrueState | None = None


@dataclass(frozen=True)
class Optimiser:
    name: str
    run: Callable[[OptimisationProblem, OptimiserContext], OptimiseResult]
    #: needs OptimiserContext.truth
    privileged: bool = False


def _plugin(name: str, loaded: object) -> Optimiser:
    """An optimiser from another package's entry point: an Optimiser, or a function
    run(problem, context) -> OptimiseResult registered under the entry point's name."""
    if isinstance(loaded, Optimiser):
        return loaded
    if callable(loaded):
        return Optimiser(name, loaded)
    raise TypeError(f"{loaded!r} is neither an Optimiser nor a function")


#: Entry-point group of optimisers from other packages.
PLUGIN_GROUP = "p2p_tamp.optimisers"
OPTIMISERS: Registry[Optimiser] = Registry("optimiser", PLUGIN_GROUP, _plugin)


def register_optimiser(
    name: str, *, privileged: bool = False
) -> Callable[
    [Callable[[OptimisationProblem, OptimiserContext], OptimiseResult]],
    Callable[[OptimisationProblem, OptimiserContext], OptimiseResult],
]:
    """Function decorator adding an optimiser under `name`."""

    def add(
        run: Callable[[OptimisationProblem, OptimiserContext], OptimiseResult],
    ) -> Callable[[OptimisationProblem, OptimiserContext], OptimiseResult]:
        OPTIMISERS.add(name, Optimiser(name, run, privileged))
        return run

    return add


def get_optimiser(name: str) -> Optimiser:
    return OPTIMISERS.get(name)


@register_optimiser("cem")
def _cem(problem: OptimisationProblem, context: OptimiserContext) -> OptimiseResult:
    return optimise(context.model, context.rollout, problem, context.cem, context.generator)


@register_optimiser("greedy")
def _greedy(problem: OptimisationProblem, context: OptimiserContext) -> OptimiseResult:
    return greedy(context.model, problem, context.cem.samples, context.generator)


@register_optimiser("oracle", privileged=True)
def _oracle(problem: OptimisationProblem, context: OptimiserContext) -> OptimiseResult:
    # Imported here: the oracle executes candidates in the simulator, which nothing else on
    # the planning path needs.
    from p2p_tamp.optimise.oracle import oracle

    assert context.truth is not None
    return oracle(
        context.truth.scene, context.truth.facts, problem, context.cem.samples, context.rng
    )
