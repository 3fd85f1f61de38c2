"""The oracle: parameters checked on the true simulator state, an upper bound for the methods.
The one optimiser that imports the simulator: it is given the true scene as privileged input.

For each step, candidates are tried by executing them on a copy of the true state; the first
whose execution is stable (nothing fell, no interpenetration) and gives the step's symbolic effect
(on/inside the target) is kept. The first candidate of a placement is where a packing search on
the true shapes (`sim.packing.pack_on_shelf`, orientations kept, the objects that stay on the
surface as obstacles) puts the object among everything the skeleton places on that surface: a
joint packing, so an early placement does not take the room a later one needs. Then come K
uniform samples within the step's bounds, back-first (largest y, the far side of the surface).
"""

from __future__ import annotations

import time
from typing import Final

import numpy as np

from p2p_tamp.optimise.cem import OptimiseResult, OptimiseStatus
from p2p_tamp.optimise.evaluate import CONSTRAINTS
from p2p_tamp.optimise.problem import OptimisationProblem, StepSpec
from p2p_tamp.sim.packing import pack_on_shelf
from p2p_tamp.sim.scene import Scene
from p2p_tamp.sim.world import World
from p2p_tamp.symbolic.records import Fact
from p2p_tamp.vocabulary import MAX_PARAMETERS

#: How far (m) a joint packing's position may lie outside a step's cloud-derived bounds.
BOUNDS_SLACK: Final = 0.01


def oracle(
    state: Scene,
    facts: frozenset[Fact],
    problem: OptimisationProblem,
    samples: int,
    rng: np.random.Generator,
) -> OptimiseResult:
    """Choose parameters on the true state `state` (the simulator's scene as it is now, where
    `facts` hold), in a sandbox world of its own."""
    start = time.perf_counter()
    h = problem.horizon
    chosen = np.zeros((h, MAX_PARAMETERS), np.float32)
    rejections = {c: [0] * h for c in CONSTRAINTS}
    found = True
    packed = _joint_packing(state, problem.steps, set(facts), rng)
    with World(state, validate=False) as sandbox:
        current = state
        for t, step in enumerate(problem.steps):
            draws = rng.uniform(step.low, step.high, size=(samples, MAX_PARAMETERS))
            draws[:, step.dims :] = 0.0
            if step.dims == 2:
                draws = draws[np.lexsort((draws[:, 0], -draws[:, 1]))]
            if t in packed:
                draws = np.concatenate([packed[t][None], draws])
            accepted = None
            for draw in draws:
                sandbox.reset(current, validate=False)
                target = step.target if step.target is not None else step.obj
                outcome = sandbox.apply(step.primitive, step.obj, target, tuple(draw[: step.dims]))
                after = set(sandbox.pddl_facts())
                effect = step.target is None or any(
                    Fact(p, (step.obj, step.target)) in after for p in ("on", "inside")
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


def _joint_packing(
    scene: Scene, steps: tuple[StepSpec, ...], facts: set[Fact], rng: np.random.Generator
) -> dict[int, np.ndarray]:
    """Step index → (MAX_PARAMETERS,) parameters putting its object where a joint packing of
    every object the skeleton places on that surface puts it (only for surfaces of the map
    and packings within the step's bounds)."""
    surfaces = {o.name for o in scene.objects}
    moved = {s.obj for s in steps}
    by_target: dict[str, dict[str, int]] = {}
    for t, step in enumerate(steps):
        if step.primitive == "pick_and_place" and step.target not in (None, *surfaces):
            by_target.setdefault(str(step.target), {})[step.obj] = t  # its last placement
    out: dict[int, np.ndarray] = {}
    for target, placed in by_target.items():
        staying = tuple(
            o.name
            for o in scene.objects
            if o.name not in moved
            and any(Fact(p, (o.name, target)) in facts for p in ("on", "inside"))
        )
        try:
            packing = pack_on_shelf(
                scene, tuple(placed), surface=target, rng=rng, keep_orientation=True, fixed=staying
            )
        except ValueError:
            continue  # not a surface the packing search knows
        for placement in packing or ():
            t = placed[placement.name]
            params = np.zeros(MAX_PARAMETERS, np.float32)
            params[:2] = placement.position[:2]
            step = steps[t]
            # The bounds come from the observed clouds, a few mm inside what the true shapes
            # allow: a packing that far outside is kept (executing it on the sandbox checks
            # it), one farther out is not this step's.
            if np.all(params >= step.low - BOUNDS_SLACK) and np.all(
                params <= step.high + BOUNDS_SLACK
            ):
                out[t] = params
    return out
