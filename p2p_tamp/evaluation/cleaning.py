"""How far noisy masks' clouds are from the exact masks' clouds, with and without cleaning.

Per movable object of each scene and per noise draw: the largest per-axis error (m) of the
cloud's extent (its axis-aligned bounding box size, world frame) against the cloud of the exact
mask. Surfaces are cleaned as the planner cleans them, but only the movable objects are scored.
Per object class (the name before its number), also how often the cloud comes out narrower in x
or y than the exact one by more than NARROWER (m): what lets a placement interpenetrate.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from p2p_tamp.data.problems import load_problem_scene
from p2p_tamp.perception.cleaning import MaskCleaning
from p2p_tamp.planner.plan import CLEANING_KINDS
from p2p_tamp.planner.problem import load_planning_problem
from p2p_tamp.sim.world import World

#: A cloud narrower than the exact mask's by more than this (m, in x or y) is counted.
NARROWER = 0.01


def extent_errors(
    problems: Sequence[Path], kernels: Sequence[int], draws: int = 3
) -> dict[str, Any]:
    """For each kernel: the median and 90th percentile (cm) of the extent errors as given and
    cleaned, over `problems` × `draws` noise draws, and the mean seconds of one segmentation
    (all masks of a view) either way."""
    errors: dict[tuple[int, bool], list[float]] = {}
    narrowing: dict[tuple[int, bool, str], list[float]] = {}
    seconds: dict[bool, list[float]] = {False: [], True: []}
    for path in problems:
        problem = load_planning_problem(path)
        kinds = {n: CLEANING_KINDS.get(t, "") for n, t in problem.task.objects().items()}
        with World(load_problem_scene(path)) as world:
            view = world.render()
            exact = world.clouds(view, np.random.default_rng(0))
            for kernel in kernels:
                for cleaned in (False, True):
                    for draw in range(draws):
                        start = time.perf_counter()
                        noisy = world.clouds(
                            view,
                            np.random.default_rng(draw + 1),
                            mask_kernel=kernel,
                            cleaning=MaskCleaning() if cleaned else None,
                            kinds=kinds,
                            on_empty="flag",
                        )
                        seconds[cleaned].append(time.perf_counter() - start)
                        for i, name in enumerate(exact.names):
                            if kinds.get(name) != "object" or not noisy.valid[i]:
                                continue
                            size = np.ptp(noisy.points[i], 0) - np.ptp(exact.points[i], 0)
                            errors.setdefault((kernel, cleaned), []).append(
                                float(np.abs(size).max())
                            )
                            cls = name.rsplit("_", 1)[0]
                            narrowing.setdefault((kernel, cleaned, cls), []).append(
                                float(size[:2].min())
                            )
    rows = {}
    for kernel in kernels:
        row = {}
        for cleaned, label in ((False, "as_given"), (True, "cleaned")):
            values = np.array(errors.get((kernel, cleaned), [np.nan])) * 100
            row[label] = {
                "median_cm": round(float(np.median(values)), 2),
                "p90_cm": round(float(np.quantile(values, 0.9)), 2),
                "narrower_share_by_class": {
                    cls: round(float(np.mean(np.array(v) < -NARROWER)), 2)
                    for (k, c, cls), v in sorted(narrowing.items())
                    if k == kernel and c == cleaned
                },
            }
        rows[str(kernel)] = row
    return {
        "kernels": rows,
        "objects_scored": len(errors.get((kernels[0], False), [])),
        "seconds_per_view": {
            "as_given": round(float(np.mean(seconds[False])), 3),
            "cleaned": round(float(np.mean(seconds[True])), 3),
        },
    }
