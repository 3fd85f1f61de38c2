import numpy as np
import pytest

from p2p_tamp.sim.generate import random_object
from p2p_tamp.sim.geometry import FclBody, body_distance, load_obj, object_pieces


def test_broken_shipped_mesh_is_refused() -> None:
    # pybullet_data ships random_urdfs/168 with NaN vertices; it must never reach a scene.
    with pytest.raises(ValueError, match="non-finite"):
        load_obj("random_urdfs/168/168.obj")


def test_random_meshes_have_finite_positive_sizes() -> None:
    rng = np.random.default_rng(0)
    sizes = np.array([random_object("mesh", 1, rng).size for _ in range(300)])
    assert np.all(np.isfinite(sizes)) and np.all(sizes > 0)


@pytest.mark.parametrize(
    ("gap", "other"),
    [(-0.02, "mug"), (-0.01, "mug"), (0.03, "mug"), (-0.01, "box"), (0.02, "box")],
)
def test_mesh_distances_are_signed_hull_distances(gap: float, other: str) -> None:
    # Two bodies side by side along x with their AABBs `gap` apart (negative: overlapping). The
    # mug's hull reaches its AABB's ±x faces (rim and handle tip), so the signed distance is the
    # gap. Triangle soups gave 0.0 or ~0.4 mm for any overlap.
    size = (0.082, 0.12, 0.10)
    mug = FclBody.build(object_pieces("mug", size))
    other_size = size if other == "mug" else (0.05, 0.05, 0.05)
    body = FclBody.build(object_pieces(other, other_size))
    body.set_pose(
        np.array([(size[0] + other_size[0]) / 2 + gap, 0.0, 0.0]), np.array([0, 0, 0, 1.0])
    )
    assert body_distance(mug, body) == pytest.approx(gap, abs=2e-3)
