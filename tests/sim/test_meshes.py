import numpy as np
import pytest

from p2p_tamp.sim.generate import random_object
from p2p_tamp.sim.geometry import load_obj


def test_broken_shipped_mesh_is_refused() -> None:
    # pybullet_data ships random_urdfs/168 with NaN vertices; it must never reach a scene.
    with pytest.raises(ValueError, match="non-finite"):
        load_obj("random_urdfs/168/168.obj")


def test_random_meshes_have_finite_positive_sizes() -> None:
    rng = np.random.default_rng(0)
    sizes = np.array([random_object("mesh", 1, rng).size for _ in range(300)])
    assert np.all(np.isfinite(sizes)) and np.all(sizes > 0)
