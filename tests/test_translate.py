"""The names ↔ tensors translator: action encoding, action rows, parameter bounds, scene tensors."""

import numpy as np
import pytest
import torch

from p2p_tamp.translate import (
    SceneTensors,
    action_rows,
    encode_action,
    pad_slots,
    slot_of,
    world_bounds,
)
from p2p_tamp.vocabulary import MAX_OBJECTS, MAX_PARAMETERS, PRIMITIVES

NAMES = ("cup_1", "box_1", "drawer_1", "shelf_low", "table")


# ----------------------------------------------------------------------------- encode_action
def test_encode_action_uses_slot_indices_and_pads_parameters() -> None:
    encoded = encode_action(NAMES, "pick_and_place", "box_1", "shelf_low", (0.1, -0.2))
    assert encoded.primitive == PRIMITIVES.index("pick_and_place")
    assert encoded.moved == 1 and encoded.surface == 3
    assert encoded.params.dtype == np.float32 and encoded.params.shape == (MAX_PARAMETERS,)
    np.testing.assert_allclose(encoded.params[:2], [0.1, -0.2], rtol=1e-6)

    opened = encode_action(NAMES, "open", "drawer_1", None, (0.15,))
    assert opened.primitive == PRIMITIVES.index("open") and opened.moved == 2
    assert opened.surface == -1  # open/close have no surface
    np.testing.assert_allclose(opened.params, [0.15] + [0.0] * (MAX_PARAMETERS - 1), rtol=1e-6)


@pytest.mark.parametrize(
    ("target", "why"),
    [
        ("bin_1", "the bin is not an observed segment"),
        ("cup_1", "the target is the moved object itself"),
        (None, "no target"),
    ],
)
def test_surface_is_minus_one_for_unobserved_targets(target: str | None, why: str) -> None:
    primitive = "pick_and_toss" if target == "bin_1" else "pick_and_place"
    assert encode_action(NAMES, primitive, "cup_1", target, (0.0, 0.0)).surface == -1, why


def test_encode_action_errors() -> None:
    with pytest.raises(ValueError, match="pick_and_place takes 2 parameters, got 1"):
        encode_action(NAMES, "pick_and_place", "cup_1", "table", (0.1,))
    with pytest.raises(ValueError, match="open takes 1 parameters, got 2"):
        encode_action(NAMES, "open", "drawer_1", None, (0.1, 0.2))
    with pytest.raises(ValueError, match="unknown primitive 'fly'"):
        encode_action(NAMES, "fly", "cup_1", None, ())
    # the moved object must be observed; the error lists what is
    with pytest.raises(
        ValueError, match="'mug_9' is not an observed object; observed: cup_1, box_1"
    ):
        encode_action(NAMES, "pick_and_place", "mug_9", "table", (0.0, 0.0))
    with pytest.raises(ValueError, match="observed: cup_1"):
        slot_of(NAMES, "bin_1")


# ----------------------------------------------------------------------------- action_rows
def test_action_rows_shapes_and_values() -> None:
    steps = [
        ("open", "drawer_1", None),
        ("pick_and_place", "box_1", "table"),
        ("pick_and_toss", "cup_1", "bin_1"),
    ]
    k = 5
    params = torch.randn(k, len(steps), MAX_PARAMETERS)
    rows = action_rows(NAMES, steps, params)
    assert rows.candidates == k and rows.horizon == 3
    for column in (rows.primitive, rows.moved, rows.surface):
        assert column.shape == (k, 3) and column.dtype == torch.long
        assert bool((column == column[:1]).all())  # every candidate shares the skeleton
    index = PRIMITIVES.index
    assert rows.primitive[0].tolist() == [
        index("open"),
        index("pick_and_place"),
        index("pick_and_toss"),
    ]
    assert rows.moved[0].tolist() == [2, 1, 0]
    assert rows.surface[0].tolist() == [-1, 4, -1]
    assert rows.params is params  # the parameters are passed through, not copied


def test_action_rows_rejects_params_of_the_wrong_shape() -> None:
    steps = [("pick_and_place", "box_1", "table")]
    with pytest.raises(ValueError, match=r"params must be \(K, 1, 2\); got \(4, 2, 2\)"):
        action_rows(NAMES, steps, torch.zeros(4, 2, MAX_PARAMETERS))
    with pytest.raises(ValueError, match="params must be"):
        action_rows(NAMES, steps, torch.zeros(4, 1, MAX_PARAMETERS + 1))


# ----------------------------------------------------------------------------- world_bounds
def test_world_bounds_frames() -> None:
    centre = np.array([0.4, -0.3, 0.7])
    low, high = world_bounds(("world", "world"), (-0.1, -0.2), (0.1, 0.2), centre)
    np.testing.assert_allclose(low, [-0.1, -0.2], rtol=1e-6)
    np.testing.assert_allclose(high, [0.1, 0.2], rtol=1e-6)

    # target frame: offsets from the target's centre, x then y (z of the centre is never used)
    low, high = world_bounds(("target", "target"), (-0.1, -0.2), (0.1, 0.2), centre)
    np.testing.assert_allclose(low, [0.3, -0.5], rtol=1e-6)
    np.testing.assert_allclose(high, [0.5, -0.1], rtol=1e-6)

    # object frame (a drawer displacement): unchanged, and padded to MAX_PARAMETERS
    low, high = world_bounds(("object",), (0.05,), (0.3,), centre)
    assert low.shape == high.shape == (MAX_PARAMETERS,)
    assert low.dtype == high.dtype == np.float32
    np.testing.assert_allclose(low, [0.05, 0.0], rtol=1e-6)
    np.testing.assert_allclose(high, [0.3, 0.0], rtol=1e-6)
    # an object-frame parameter needs no centre
    assert world_bounds(("object",), (0.05,), (0.3,), None)[1][0] == pytest.approx(0.3)


def test_world_bounds_errors() -> None:
    with pytest.raises(ValueError, match="needs the target's centre"):
        world_bounds(("target", "target"), (0.0, 0.0), (0.1, 0.1), None)
    with pytest.raises(ValueError):  # frames and bounds of different lengths
        world_bounds(("world",), (0.0, 0.0), (0.1, 0.1), None)


# ----------------------------------------------------------------------------- SceneTensors
def _clouds(m: int, p: int = 16, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-1, 1, size=(m, p, 3)).astype(np.float32)


def test_from_clouds_shapes_mask_and_slots() -> None:
    points = _clouds(4)
    scene = SceneTensors.from_clouds(NAMES[:4], points)
    assert scene.names == NAMES[:4]
    assert scene.points.shape == (1, 4, 16, 3) and scene.points.dtype == torch.float32
    assert scene.mask.tolist() == [[True] * 4]
    assert scene.slots.tolist() == [[0, 1, 2, 3]]
    np.testing.assert_array_equal(scene.points[0].numpy(), points)

    hidden = SceneTensors.from_clouds(NAMES[:4], points, np.array([True, False, True, True]))
    assert hidden.mask.tolist() == [[True, False, True, True]]


def test_from_clouds_errors() -> None:
    with pytest.raises(ValueError, match=r"points must be \(3, P, 3\); got \(4, 16, 3\)"):
        SceneTensors.from_clouds(NAMES[:3], _clouds(4))
    with pytest.raises(ValueError, match=r"points must be \(4, P, 3\)"):
        SceneTensors.from_clouds(NAMES[:4], _clouds(4)[..., :2])
    many = tuple(f"obj_{i}" for i in range(MAX_OBJECTS + 1))
    with pytest.raises(ValueError, match=f"{MAX_OBJECTS + 1} segments exceed"):
        SceneTensors.from_clouds(many, _clouds(MAX_OBJECTS + 1))


def test_expand_is_a_view_with_k_rows() -> None:
    scene = SceneTensors.from_clouds(NAMES[:3], _clouds(3), np.array([True, False, True]))
    big = scene.expand(7)
    assert big.names == scene.names
    assert big.points.shape == (7, 3, 16, 3)
    assert big.mask.shape == big.slots.shape == (7, 3)
    for expanded, original in ((big.points, scene.points), (big.mask, scene.mask)):
        # a view: the same storage, stride 0 along the candidate axis
        assert expanded.data_ptr() == original.data_ptr()
        assert expanded.stride(0) == 0
    assert big.slots.data_ptr() == scene.slots.data_ptr()
    assert bool((big.points == scene.points).all())
    assert big.mask[6].tolist() == [True, False, True]
    assert big.slots[3].tolist() == [0, 1, 2]
    # expanding an expanded scene keeps it a view of the first candidate
    assert scene.expand(2).expand(5).points.data_ptr() == scene.points.data_ptr()


def test_centre_is_the_bounding_box_centre() -> None:
    # many points near one end: the box centre, not the mean
    cloud = np.zeros((10, 3), np.float32)
    cloud[:, 0] = [0.0] * 9 + [1.0]
    cloud[:, 1] = np.linspace(-0.2, 0.4, 10)
    cloud[:, 2] = 0.5
    points = np.stack([cloud, cloud + 3.0])
    scene = SceneTensors.from_clouds(("a", "b"), points)
    np.testing.assert_allclose(scene.centre("a"), [0.5, 0.1, 0.5], rtol=1e-6)
    np.testing.assert_allclose(scene.centre("b"), [3.5, 3.1, 3.5], rtol=1e-6)
    with pytest.raises(ValueError, match="not an observed object"):
        scene.centre("c")


# ----------------------------------------------------------------------------- pad_slots
def test_pad_slots_zero_pads_the_object_axes() -> None:
    relations = np.ones((3, 3, 9), np.float32)
    padded = pad_slots(relations, (0, 1))
    assert padded.shape == (MAX_OBJECTS, MAX_OBJECTS, 9)
    assert bool((padded[:3, :3] == 1).all())
    assert float(padded[3:].sum()) == 0.0 and float(padded[:, 3:].sum()) == 0.0
    # other axes untouched; a custom slot count
    assert pad_slots(np.ones((2, 5)), (0,), slots=4).shape == (4, 5)
    full = np.arange(MAX_OBJECTS)
    np.testing.assert_array_equal(pad_slots(full, (0,)), full)


def test_pad_slots_errors_on_too_many_objects() -> None:
    too_many = np.zeros((MAX_OBJECTS + 1, 4))
    with pytest.raises(ValueError, match=f"{MAX_OBJECTS + 1} objects do not fit in {MAX_OBJECTS}"):
        pad_slots(too_many, (0,))
    with pytest.raises(ValueError, match="5 objects do not fit in 4 slots"):
        pad_slots(np.zeros((3, 5)), (0, 1), slots=4)
