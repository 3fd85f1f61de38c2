"""Observation and map files: what `p2p observe` writes reads back the same, every malformed
field is named with its file, and a fuzz of saved files finds nothing mishandled."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.perception.camera import PinholeIntrinsics
from p2p_tamp.perception.observation import (
    MIN_SEGMENT_POINTS,
    DepthView,
    Observation,
    ObservationError,
    load_observation,
    observation_clouds,
    save_observation,
)
from p2p_tamp.perception.scene_map import MapBox, SceneMap

MAP = SceneMap(
    (
        MapBox("shelf_low", "shelf", (0.0, 0.0, 0.28), (0.16, 0.3, 0.02)),
        MapBox("table", "table", (0.0, 0.0, -0.025), (3.0, 3.0, 0.05)),
    )
)


def clouds_observation(seed: int = 0) -> Observation:
    rng = np.random.default_rng(seed)
    return Observation.from_clouds(
        {
            "box_1": rng.uniform(-0.05, 0.05, (300, 3)),
            "box_2": rng.uniform(0.1, 0.2, (40, 3)),
            "box_3": np.zeros((0, 3)),  # known, not seen now
        },
        MAP,
    )


def raw_observation() -> Observation:
    depth = np.full((32, 48), 1.2, np.float32)
    labels = np.full((32, 48), -1, np.int32)
    labels[10:20, 10:20] = 0
    labels[5:8, 30:40] = 1
    view = DepthView(
        depth, labels, PinholeIntrinsics(48, 32, 40.0, 40.0, 24.0, 16.0), np.eye(4), 4.0
    )
    return Observation(("box_1", "box_2"), None, view, MAP)


def test_both_forms_read_back_as_written(tmp_path: Path) -> None:
    for name, made in (("clouds", clouds_observation()), ("raw", raw_observation())):
        path = save_observation(made, tmp_path / name)
        back = load_observation(tmp_path / name)
        assert back.names == made.names and back.form == made.form == name
        assert back.scene_map == MAP and back.source == str(path)
        if made.clouds is not None:
            assert back.clouds is not None
            for a, b in zip(made.clouds, back.clouds, strict=True):
                np.testing.assert_array_equal(a, b)
        else:
            assert made.view is not None and back.view is not None
            np.testing.assert_array_equal(back.view.depth, made.view.depth)
            np.testing.assert_array_equal(back.view.labels, made.view.labels)
            assert back.view.intrinsics == made.view.intrinsics
            np.testing.assert_array_equal(back.view.world_from_camera, made.view.world_from_camera)


def test_perception_samples_128_points_and_flags_what_is_not_seen() -> None:
    clouds = observation_clouds(clouds_observation(), np.random.default_rng(0))
    assert clouds.points.shape == (3, 128, 3) and clouds.valid.tolist() == [True, True, False]
    assert clouds.visible_pixels.tolist() == [300, 40, 0]
    raw = observation_clouds(raw_observation(), np.random.default_rng(0))
    assert raw.valid.tolist() == [True, True] and raw.visible_pixels.tolist() == [100, 30]
    np.testing.assert_allclose(raw.points[..., 2], 1.2)  # z-depth 1.2 m along the world z
    with pytest.raises(ValueError, match="need the raw form"):
        observation_clouds(clouds_observation(), np.random.default_rng(0), mask_kernel=5)


def _npz(tmp_path: Path, **arrays: object) -> Path:
    folder = tmp_path / "obs"
    save_observation(clouds_observation(), folder)
    data = dict(np.load(folder / "observation.npz"))
    data.update(arrays)
    data = {k: v for k, v in data.items() if v is not None}
    np.savez(folder / "observation.npz", **data)  # type: ignore[arg-type]
    return folder


def _raw_npz(tmp_path: Path, **arrays: object) -> Path:
    folder = tmp_path / "raw"
    save_observation(raw_observation(), folder)
    data = dict(np.load(folder / "observation.npz"))
    data.update(arrays)
    np.savez(folder / "observation.npz", **data)  # type: ignore[arg-type]
    return folder


BAD_POINTS = np.full((340, 3), np.nan, np.float32)


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda t: _npz(t, points=BAD_POINTS), "points of box_1: row 0 is not a finite point"),
        (lambda t: _npz(t, counts=np.array([338, 2, 0])), "points of box_2: 2 points, fewer"),
        (lambda t: _npz(t, counts=np.array([300, 40, 1])), "counts: sum to 341"),
        (lambda t: _npz(t, counts=np.array([300, 40])), "counts: must be (3,) integers"),
        (
            lambda t: _npz(t, points=np.zeros((340, 3), np.float64)),
            "points: must be (N, 3) float32",
        ),
        (lambda t: _npz(t, names=np.array([1, 2, 3])), "names: must be (M,) strings"),
        (lambda t: _npz(t, names=np.array(["a", "a", "b"])), "names: a named more than once"),
        (lambda t: _npz(t, extra=np.zeros(2)), "unknown ['extra']"),
        (lambda t: _npz(t, counts=None), "missing ['counts']"),
        (
            lambda t: _raw_npz(t, labels=np.zeros((31, 48), np.int32)),
            "labels: shape (31, 48) differs from depth's (32, 48)",
        ),
        (
            lambda t: _raw_npz(t, labels=np.zeros((32, 48), np.float32)),
            "labels: must be integers",
        ),
        (lambda t: _raw_npz(t, labels=np.full((32, 48), 5, np.int32)), "labels: values must"),
        (lambda t: _raw_npz(t, depth=np.zeros((32, 48), np.int16)), "depth: must be (H, W) float"),
        (
            lambda t: _raw_npz(t, world_from_camera=2 * np.eye(4)),
            "world_from_camera: must be a rigid",
        ),
        (lambda t: _raw_npz(t, intrinsics=np.array([0.0, 40, 24, 16])), "intrinsics: fx must"),
        (lambda t: _raw_npz(t, max_depth=np.float64(-1)), "max_depth: must be positive"),
    ],
)
def test_a_malformed_observation_names_its_file_and_field(
    tmp_path: Path, mutate: Callable[[Path], Path], field: str
) -> None:
    folder = mutate(tmp_path)
    with pytest.raises(ObservationError) as error:
        load_observation(folder)
    assert str(error.value).startswith(f"{folder / 'observation.npz'}: ")
    assert field in str(error.value)


def test_a_truncated_or_pickled_file_is_refused(tmp_path: Path) -> None:
    folder = tmp_path / "obs"
    path = save_observation(clouds_observation(), folder)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(ObservationError, match=r"not a readable \.npz"):
        load_observation(folder)
    np.savez(path, names=np.array(["a"], object), counts=np.array([0]), points=np.zeros((0, 3)))
    with pytest.raises(ObservationError, match=r"not a readable \.npz without pickles"):
        load_observation(folder)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d["boxes"][0].update(size=[0.1, -0.2, 0.02]), "boxes[0].size[1]: must be in"),
        (lambda d: d["boxes"][0].update({"class": "sofa"}), "boxes[0].class: must be one of"),
        (lambda d: d["boxes"][1].update(centre=[0, "x", 0]), "boxes[1].centre[1]: must be a"),
        (lambda d: d["boxes"][1].pop("size"), "boxes[1]: missing keys ['size']"),
        (lambda d: d.update(format="v0"), "format: must be 'p2p_tamp.map/1'"),
        (lambda d: d["boxes"].append(d["boxes"][0]), "shelf_low named more than once"),
    ],
)
def test_a_malformed_map_names_its_file_and_field(
    tmp_path: Path, change: Callable[[dict[str, object]], None], message: str
) -> None:
    folder = tmp_path / "obs"
    save_observation(clouds_observation(), folder)
    data = json.loads((folder / "map.json").read_text())
    change(data)
    (folder / "map.json").write_text(json.dumps(data))
    with pytest.raises(ObservationError) as error:
        load_observation(folder)
    assert str(error.value).startswith(f"{folder / 'map.json'}: ") and message in str(error.value)
    (folder / "map.json").write_text("{\n  nope")
    with pytest.raises(ObservationError, match=r"map\.json: line 2: not JSON"):
        load_observation(folder)


def test_fuzzed_observation_and_map_files_are_read_or_refused_in_one_line(tmp_path: Path) -> None:
    """Mutations of a saved observation of each form and of its map (bytes flipped, arrays
    reshaped, retyped or filled with extreme values, JSON values replaced): each one either reads
    as a valid observation, whose perception runs, or raises ObservationError; nothing else."""
    rng = np.random.default_rng(0)
    sources = {"clouds": clouds_observation(), "raw": raw_observation()}
    originals = {}
    for name, made in sources.items():
        save_observation(made, tmp_path / name)
        originals[name] = dict(np.load(tmp_path / name / "observation.npz"))
    map_text = (tmp_path / "clouds" / "map.json").read_text()
    extremes = [np.nan, np.inf, -1.0, 0.0, 1e9, -1e9]
    outcomes = {"read": 0, "refused": 0}
    for trial in range(300):
        name = ("clouds", "raw")[trial % 2]
        folder = tmp_path / f"fuzz-{trial}"
        folder.mkdir()
        (folder / "map.json").write_text(map_text)
        arrays = {k: v.copy() for k, v in originals[name].items()}
        key = str(rng.choice(sorted(arrays)))
        kind = trial % 6
        if kind == 0 and arrays[key].size:
            flat = arrays[key].reshape(-1)
            value = {"f": rng.choice(extremes), "U": ""}.get(flat.dtype.kind, -7)
            flat[rng.integers(flat.size)] = value
        elif kind == 1:
            arrays[key] = arrays[key].reshape(-1)[: max(0, arrays[key].size - 1)]
        elif kind == 2:
            dtype = rng.choice([np.float16, np.int64, np.bool_, np.str_])
            try:
                arrays[key] = arrays[key].astype(dtype)
            except ValueError:  # names as numbers: numbers of the array's shape
                arrays[key] = np.zeros(arrays[key].shape, dtype)
        elif kind == 3:
            del arrays[key]
        np.savez(folder / "observation.npz", **arrays)  # type: ignore[arg-type]
        if kind == 4:  # flip bytes of the file itself
            raw = bytearray((folder / "observation.npz").read_bytes())
            for i in rng.integers(len(raw), size=8):
                raw[i] ^= 0xFF
            (folder / "observation.npz").write_bytes(bytes(raw))
        if kind == 5:  # a map value replaced
            data = json.loads(map_text)
            box = data["boxes"][int(rng.integers(len(data["boxes"])))]
            field = str(rng.choice(sorted(box)))
            box[field] = [None, -1, "x", [], [0, 0], 1e400][int(rng.integers(6))]
            (folder / "map.json").write_text(json.dumps(data))
        try:
            observation = load_observation(folder)
        except ObservationError as error:
            assert "\n" not in str(error) and str(error).startswith(str(folder))
            outcomes["refused"] += 1
            continue
        observation_clouds(observation, np.random.default_rng(0))
        outcomes["read"] += 1
    assert outcomes["refused"] > 100 and outcomes["read"] > 10, outcomes


def test_the_minimum_is_stated() -> None:
    assert MIN_SEGMENT_POINTS == 3
    with pytest.raises(ValueError, match="fewer than the 3 a seen segment needs"):
        Observation.from_clouds({"box_1": np.zeros((2, 3))}, MAP)
