import numpy as np
import pytest
import torch

from p2p_tamp.training.batch import TransitionBatch
from p2p_tamp.training.synthetic import synthetic_arrays


def _arrays() -> dict[str, np.ndarray]:
    return synthetic_arrays(5, 4, np.random.default_rng(0))


def test_from_numpy_converts_dtypes_and_indexes() -> None:
    batch = TransitionBatch.from_numpy(_arrays())
    assert len(batch) == 5 and batch.num_objects == 4
    assert batch.points_t.dtype == torch.float32 and batch.points_t.shape == (5, 4, 128, 3)
    assert batch.mask.dtype == torch.bool
    assert batch.primitive.dtype == torch.long
    sub = batch.index(torch.tensor([3, 1]))
    assert len(sub) == 2 and torch.equal(sub.params[0], batch.params[3])
    both = TransitionBatch.concatenate([sub, sub])
    assert len(both) == 4


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("points_t", np.zeros((5, 4, 64, 3), np.float32), "points_t axis 2 must be 128"),
        ("spatial_t1", np.zeros((5, 4, 3, 9), np.float32), "spatial_t1 axis 2 .M. is 3"),
        ("mask", np.ones((5, 4), np.int64), "mask must be bool"),
        ("moved", np.zeros(5, np.float32), "moved must be an integer array"),
        ("params", np.zeros((5, 2, 1), np.float32), "params must have 2 dims"),
        ("unary_t", np.full((5, 4, 3), 0.5, np.float32), "unary_t labels must be 0 or 1"),
        ("positions_t", np.full((5, 4, 3), np.nan, np.float32), "positions_t contains NaN"),
    ],
)
def test_validation_errors_name_the_key(key: str, value: np.ndarray, message: str) -> None:
    arrays = _arrays()
    arrays[key] = value
    with pytest.raises((ValueError, TypeError), match=message):
        TransitionBatch.from_numpy(arrays)


def test_missing_and_unknown_keys_are_named() -> None:
    arrays = _arrays()
    del arrays["surface"]
    with pytest.raises(ValueError, match="missing keys surface"):
        TransitionBatch.from_numpy(arrays)
    arrays = {**_arrays(), "extra": np.zeros(5)}
    with pytest.raises(ValueError, match="unknown keys extra"):
        TransitionBatch.from_numpy(arrays)


def test_moved_must_be_a_present_object() -> None:
    arrays = _arrays()
    arrays["mask"][0] = [True, True, False, False]
    arrays["moved"][0] = 3
    with pytest.raises(ValueError, match="moved points at an absent object"):
        TransitionBatch.from_numpy(arrays)
