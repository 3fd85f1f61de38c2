"""Scene files: round trip and every bad-scene case raising SceneError that names the entry."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from p2p_tamp.sim.catalogue import bowl_scene, drawer_scene, shelf_scene
from p2p_tamp.sim.scene import Scene, SceneError, load_scene, save_scene


@pytest.mark.parametrize("make", [shelf_scene, bowl_scene, drawer_scene])
def test_round_trip(tmp_path: Path, make: object) -> None:
    scene = make()  # type: ignore[operator]
    path = tmp_path / "scene.json"
    save_scene(scene, path)
    assert load_scene(path) == scene


def _write(tmp_path: Path, mutate: object) -> Path:
    data = json.loads(shelf_scene().to_json())
    mutate(data)  # type: ignore[operator]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    return path


BAD_CASES = [
    (
        lambda d: d["objects"][2].update({"class": "teapot"}),
        r"objects\[2\] \(cup_1\): unknown object class 'teapot'",
    ),
    (
        lambda d: d["objects"][2].update({"size": [0.05, 0.05, 0.0]}),
        r"objects\[2\] \(cup_1\): size must be positive",
    ),
    (
        lambda d: d["objects"][1].update({"size": [-0.1, 0.05, 0.05]}),
        r"objects\[1\] \(box_2\): size must be positive",
    ),
    (
        lambda d: d["objects"][2].update({"position": [-0.15, 0.07, 0.34]}),
        r"objects\[2\] \(cup_1\): overlaps box_1",
    ),
    (
        lambda d: d["objects"][0].update({"position": [-0.15, 0.08, 0.3]}),
        r"objects\[0\] \(box_1\): overlaps shelf_low",
    ),
    (lambda d: d.pop("camera"), r"camera: missing"),
    (
        lambda d: d["objects"][3].update({"name": "cup_9"}),
        r"objects\[3\] \(cup_9\): name must start",
    ),
    (lambda d: d["objects"][0].update({"size": [0.1]}), r"objects\[0\] \(box_1\): malformed"),
]


@pytest.mark.parametrize(("mutate", "message"), BAD_CASES)
def test_bad_scenes_raise_scene_error_naming_file_and_entry(
    tmp_path: Path, mutate: object, message: str
) -> None:
    path = _write(tmp_path, mutate)
    with pytest.raises(SceneError, match=message) as info:
        load_scene(path)
    assert str(path) in str(info.value)
    assert isinstance(info.value, ValueError)


def test_invalid_json_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "broken.json"
    path.write_text("{")
    with pytest.raises(SceneError, match=r"broken\.json: not valid JSON"):
        load_scene(path)


def test_scene_records_are_frozen() -> None:
    scene = shelf_scene()
    with pytest.raises(AttributeError):
        scene.name = "x"  # type: ignore[misc]
    assert isinstance(Scene.from_json(scene.to_json()), Scene)
