"""The oracle: parameters checked on the true simulator state, an upper bound for the methods.

For each step, K uniform samples within the step's bounds are tried back-first (largest y, the
far side of the surface, first: the order a packer that knows the future would use) by executing
them on a copy of the true state; the first whose execution is stable, without interpenetration,
and gives the step's symbolic effect (on/inside the target) is kept.
"""

from __future__ import annotations

import time

import numpy as np

from p2p_tamp.optimise.cem import OptimiseResult, OptimiseStatus
from p2p_tamp.optimise.evaluate import CONSTRAINTS
from p2p_tamp.optimise.problem import OptimisationProblem
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import MAX_PARAMETERS


def oracle(
    world: World, problem: OptimisationProblem, samples: int, rng: np.random.Generator
) -> OptimiseResult:
    """Choose parameters on the true state of `world` (left unchanged)."""
    start = time.perf_counter()
    state = world.scene
    h = problem.horizon
    chosen = np.zeros((h, MAX_PARAMETERS), np.float32)
    rejections = {c: [0] * h for c in CONSTRAINTS}
    found = True
    with World(state, validate=False) as sandbox:
        current = state
        for t, step in enumerate(problem.steps):
            draws = rng.uniform(step.low, step.high, size=(samples, MAX_PARAMETERS))
            draws[:, step.dims :] = 0.0
            if step.dims == 2:
                draws = draws[np.lexsort((draws[:, 0], -draws[:, 1]))]
            accepted = None
            for draw in draws:
                sandbox.reset(current, validate=False)
                target = step.target if step.target is not None else step.obj
                outcome = sandbox.apply(step.primitive, step.obj, target, tuple(draw[: step.dims]))
                facts = set(sandbox.pddl_facts())
                effect = step.target is None or any(
                    Fact(p, (step.obj, step.target)) in facts for p in ("on", "inside")
                )
                if outcome.stable and effect:
                    accepted = draw
                    break
                rejections["collision"][t] += 1
            if accepted is None:
                found = False
                accepted = draws[0]
                sandbox.reset(current, validate=False)
                target = step.target if step.target is not None else step.obj
                sandbox.apply(step.primitive, step.obj, target, tuple(accepted[: step.dims]))
            chosen[t] = accepted
            current = sandbox.scene
    status = OptimiseStatus.SOLVED if found else OptimiseStatus.INFEASIBLE
    return OptimiseResult(
        status,
        chosen,
        1.0 if found else 0.0,
        found,
        (),
        {c: tuple(v) for c, v in rejections.items()},
        samples * h,
        (),
        (),
        time.perf_counter() - start,
    )
