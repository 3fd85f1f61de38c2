"""Single-worker throughput of one data-generation transition.

A transition = one random primitive (teleport + settle) + ground-truth predicates + one render +
per-object clouds, the work the dataset generator does per recorded step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from p2p_tamp.sim.generate import random_scene
from p2p_tamp.sim.world import World


@dataclass(frozen=True)
class BenchResult:
    """Transitions per second and the mean cost (ms) of each stage."""

    transitions_per_s: float
    apply_ms: float
    predicates_ms: float
    render_ms: float
    clouds_ms: float
    transitions: int


def transitions_per_second(
    task: str = "packing", n_objects: int = 5, transitions: int = 100, seed: int = 0
) -> BenchResult:
    """Run ``transitions`` random transitions in one world (resetting to a fresh scene every 10)."""
    rng = np.random.default_rng(seed)
    scene = random_scene(task, n_objects, rng)
    stages = np.zeros(4)
    with World(scene) as world:
        start = time.perf_counter()
        for i in range(transitions):
            if i % 10 == 0 and i:
                world.reset(scene)
            t0 = time.perf_counter()
            world.apply_action(world.random_action(rng))
            t1 = time.perf_counter()
            world.ground_truth()
            world.pddl_facts()
            t2 = time.perf_counter()
            obs = world.render()
            t3 = time.perf_counter()
            world.clouds(obs, rng, on_empty="flag")
            t4 = time.perf_counter()
            stages += (t1 - t0, t2 - t1, t3 - t2, t4 - t3)
        total = time.perf_counter() - start
    ms = stages / transitions * 1e3
    apply_ms, predicates_ms, render_ms, clouds_ms = (float(v) for v in ms)
    return BenchResult(
        transitions / total, apply_ms, predicates_ms, render_ms, clouds_ms, transitions
    )


if __name__ == "__main__":
    for task in ("packing", "retrieval", "multi-retrieval", "drawer"):
        print(task, transitions_per_second(task, 4))
