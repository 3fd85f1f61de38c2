"""The shipped constrained-packing test scenes are solvable yet genuinely constrained."""

from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.sim.packing import pack_myopically, pack_on_shelf
from p2p_tamp.sim.scene import load_scene

SCENES = sorted(
    (Path(__file__).resolve().parents[2] / "problems/test/packing").glob("*.scene.json")
)

pytestmark = [pytest.mark.sim, pytest.mark.slow]


def test_every_test_scene_has_a_collision_free_packing() -> None:
    assert len(SCENES) == 120
    missing = [
        p.name
        for p in SCENES
        if pack_on_shelf(
            load_scene(p, check_overlap=False), orders=24, rng=np.random.default_rng(0)
        )
        is None
    ]
    assert missing == []


def test_myopic_placement_often_fails_on_the_larger_scenes() -> None:
    # Measured when the catalogue was made: 32 %, 29 %, 33 % failures for 4, 5, 6 objects.
    trials = failures = 0
    for path in SCENES:
        scene = load_scene(path, check_overlap=False)
        if len(scene.objects) < 4:
            continue
        for k in range(3):
            trials += 1
            failures += pack_myopically(scene, np.random.default_rng(k)) is None
    assert failures / trials >= 0.2
