"""Completing a shelf's partial cloud from the map's board."""

from __future__ import annotations

import numpy as np

from p2p_tamp.perception.completion import HIDDEN_SHARE, complete_surface, hidden_top

LOW, HIGH = np.array([-0.05, -0.15]), np.array([0.05, 0.15])  # a 10 x 30 cm board
TOP = 0.3


def board_cloud(y_max: float, seed: int = 0) -> np.ndarray:
    """128 points on the board's top face up to y_max, as a view hiding the rest shows it."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(LOW, [HIGH[0], y_max], size=(128, 2))
    return np.concatenate([xy, np.full((128, 1), TOP)], 1).astype(np.float32)


def test_the_hidden_back_of_a_board_is_filled_on_its_top_face() -> None:
    front = board_cloud(0.0)
    hidden, share = hidden_top(front, LOW, HIGH, np.zeros((0, 3)))
    assert 0.3 < share < 0.5  # the back half, less the strip its front points cover
    assert hidden[:, 1].min() > 0.0
    done = complete_surface(front, LOW, HIGH, np.zeros((0, 3)), np.random.default_rng(0))
    assert done.shape == front.shape and done.dtype == np.float32
    assert done[:, 1].max() > 0.13  # reaches the back of the board
    assert np.all((done[:, :2] >= LOW - 1e-6) & (done[:, :2] <= HIGH + 1e-6))
    np.testing.assert_allclose(done[:, 2], TOP)
    # farthest-point sampling keeps the completed cloud even: about half its points at the back
    assert 40 < int((done[:, 1] > 0.0).sum()) < 90


def test_a_cloud_that_shows_its_board_or_objects_cover_the_rest_is_kept() -> None:
    whole = board_cloud(0.15)
    assert hidden_top(whole, LOW, HIGH, np.zeros((0, 3)))[1] < HIDDEN_SHARE
    kept = complete_surface(whole, LOW, HIGH, np.zeros((0, 3)), np.random.default_rng(0))
    assert kept is whole
    # a box standing on the back half: the hole behind it is the object's, as in training
    front = board_cloud(0.0)
    rng = np.random.default_rng(1)
    box = np.concatenate(
        [rng.uniform([-0.05, 0.0], [0.05, 0.15], (256, 2)), np.full((256, 1), TOP + 0.05)], 1
    )
    assert complete_surface(front, LOW, HIGH, box, rng) is front
