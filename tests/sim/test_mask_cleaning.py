"""Mask cleaning on rendered test scenes: noisy masks' clouds come back near the exact ones."""

from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.perception.cleaning import MaskCleaning
from p2p_tamp.sim.scene import load_scene
from p2p_tamp.sim.world import World

ROOT = Path(__file__).resolve().parents[2] / "problems/test"
SCENES = [ROOT / "packing/packing-4-0.scene.json", ROOT / "retrieval/retrieval-4-1.scene.json"]

pytestmark = [pytest.mark.sim]


def _extent_errors(kernel: int, cleaning: MaskCleaning | None) -> np.ndarray:
    """Per movable object and seed: the largest per-axis error (m) of the cloud's extent against
    the exact mask's cloud; only the movable objects' masks are cleaned, as the planner does."""
    errors = []
    for path in SCENES:
        with World(load_scene(path)) as world:
            view = world.render()
            exact = world.clouds(view, np.random.default_rng(0))
            movable = [n for n in exact.names if n != "table" and not n.startswith("shelf")]
            for seed in range(3):
                noisy = world.clouds(
                    view,
                    np.random.default_rng(seed),
                    mask_kernel=kernel,
                    cleaning=cleaning,
                    kinds={n: "object" if n in movable else "surface" for n in exact.names},
                )
                for i, name in enumerate(exact.names):
                    if name not in movable:
                        continue
                    error = np.ptp(noisy.points[i], 0) - np.ptp(exact.points[i], 0)
                    errors.append(np.abs(error).max())
    return np.array(errors)


@pytest.mark.parametrize("kernel", [5, 10])
def test_cleaning_brings_noisy_clouds_back_near_the_exact_ones(kernel: int) -> None:
    raw, cleaned = _extent_errors(kernel, None), _extent_errors(kernel, MaskCleaning())
    assert np.median(cleaned) < 0.25 * np.median(raw)
    assert np.median(cleaned) < 0.01
    assert np.quantile(cleaned, 0.9) < 0.5 * np.quantile(raw, 0.9)


def test_cleaning_exact_masks_changes_little() -> None:
    assert np.median(_extent_errors(0, MaskCleaning())) < 0.005
