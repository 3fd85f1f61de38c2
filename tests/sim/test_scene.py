"""Scene files: round trip and every bad-scene case raising SceneError that names the entry."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import pytest

from p2p_tamp.sim.catalogue import bowl_scene, drawer_scene, shelf_scene
from p2p_tamp.sim.scene import Scene, SceneError, load_scene, save_scene


@pytest.mark.parametrize("make", [shelf_scene, bowl_scene, drawer_scene])
def test_round_trip(tmp_path: Path, make: object) -> None:
    scene = make()  # type: ignore[operator]
    path = tmp_path / "scene.json"
    save_scene(scene, path)
    assert load_scene(path) == scene


def _write(tmp_path: Path, mutate: object, make: object = shelf_scene) -> Path:
    data = json.loads(make().to_json())  # type: ignore[operator]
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


def _set(path: tuple[object, ...], value: object) -> object:
    """A mutation setting the entry at ``path`` (keys and indices) to ``value``."""

    def mutate(data: dict[str, Any]) -> None:
        node: Any = data
        for step in path[:-1]:
            node = node[step]
        node[path[-1]] = value

    return mutate


# Values that once crashed python-fcl (NaN, infinite or huge environment sizes) or escaped as
# TypeError/AttributeError/KeyError, each now a one-line SceneError naming the entry.
MALFORMED_CASES = [
    (
        drawer_scene,
        ("environment", "cabinet", "depth"),
        math.nan,
        r"cabinet\.depth: must be finite",
    ),
    (
        drawer_scene,
        ("environment", "cabinet", "centre", 0),
        math.inf,
        r"cabinet\.centre\[0\]: must be fin",
    ),
    (drawer_scene, ("environment", "cabinet", "width"), 0.05, r"cabinet\.width: must be in"),
    (
        drawer_scene,
        ("environment", "cabinet", "opening"),
        0.3,
        r"cabinet\.opening: must be in \[0, 0\.25\]",
    ),
    (
        shelf_scene,
        ("environment", "cupboard", "thickness"),
        math.inf,
        r"cupboard\.thickness: must be fin",
    ),
    (
        shelf_scene,
        ("environment", "cupboard", "high_height"),
        0.31,
        r"cupboard\.high_height: must be in",
    ),
    (
        shelf_scene,
        ("environment", "cupboard", "width"),
        "wide",
        r"cupboard\.width: must be a number",
    ),
    (
        shelf_scene,
        ("environment", "cupboard"),
        3,
        r"environment: cupboard: must be an object or null",
    ),
    (shelf_scene, ("environment", "bin", "size"), [1e300] * 3, r"bin\.size\[0\]: must be in"),
    (shelf_scene, ("environment", "bin", "size"), 0.3, r"bin\.size: expected a list of 3 numbers"),
    (shelf_scene, ("environment", "table_segment"), "yes", r"table_segment: must be true or false"),
    (shelf_scene, ("environment",), [], r"environment: must be an object"),
    (shelf_scene, ("camera", "width"), 256.5, r"camera: width: must be a whole number"),
    (shelf_scene, ("camera", "width"), 10**6, r"camera: width must be in \[1, 4096\]"),
    (shelf_scene, ("camera", "eye"), {"x": 0}, r"camera: eye: expected a list of 3 numbers"),
    (
        shelf_scene,
        ("camera", "up"),
        [0.0, 2.4, -1.24],  # along target − eye of the shelf camera
        r"camera: up must be a non-zero vector not parallel",
    ),
    (shelf_scene, ("camera", "far"), 1e300, r"camera: need 0 < near < far"),
    (
        shelf_scene,
        ("objects", 0, "position", 2),
        10**400,
        r"objects\[0\] \(box_1\): malformed entry: position\[2\]: must be finite",
    ),
    (
        shelf_scene,
        ("objects", 0, "position"),
        [1e9, 0.0, 0.0],
        r"objects\[0\] \(box_1\): position must be 3 finite",
    ),
    (
        shelf_scene,
        ("objects", 0, "size", 1),
        True,
        r"objects\[0\] \(box_1\): malformed entry: size\[1\]: must be a number",
    ),
    (
        shelf_scene,
        ("objects", 0, "size"),
        [1e6, 0.06, 0.1],
        r"objects\[0\] \(box_1\): size must be positive",
    ),
    (
        shelf_scene,
        ("objects", 0, "orientation"),
        [1e300] * 4,
        r"objects\[0\] \(box_1\): orientation must be a unit",
    ),
    (
        shelf_scene,
        ("objects", 0, "color"),
        [2.0, 0.0, 0.0, 1.0],
        r"objects\[0\] \(box_1\): color must be",
    ),
    (
        shelf_scene,
        ("objects", 0, "name"),
        7,
        r"objects\[0\]: malformed entry: name: must be a string",
    ),
    (
        shelf_scene,
        ("objects", 0, "name"),
        "box_1\n(x)",
        r"objects\[0\] \('box_1\\n\(x\)'\): name may hold only",
    ),
    (
        shelf_scene,
        ("objects", 0, "mesh"),
        "random_urdfs/000/000.obj",
        r"class box takes no mesh file",
    ),
    (
        shelf_scene,
        ("objects", 0, "colour"),
        [0, 0, 0, 1],
        r"malformed entry: unknown keys \['colour'\]",
    ),
    (shelf_scene, ("objects", 1), None, r"objects\[1\]: malformed entry: must be an object"),
    (shelf_scene, ("objects",), {}, r"objects: must be a list"),
    (shelf_scene, ("version",), True, r"unsupported version True"),
    (shelf_scene, ("name",), ["x"], r"name: must be a string"),
    (
        bowl_scene,
        ("objects", 0, "size"),
        [0.012, 0.012, 0.06],
        r"objects\[0\] \(bowl_1\): a bowl needs room",
    ),
]


@pytest.mark.parametrize(("make", "where", "value", "message"), MALFORMED_CASES)
def test_malformed_values_raise_one_line_scene_error(
    tmp_path: Path, make: object, where: tuple[object, ...], value: object, message: str
) -> None:
    path = _write(tmp_path, _set(where, value), make)
    with pytest.raises(SceneError, match=message) as info:
        load_scene(path)
    assert str(info.value).startswith(f"{path}: ") and "\n" not in str(info.value)


def test_mesh_files_are_checked_before_fcl_sees_them(tmp_path: Path) -> None:
    flat = tmp_path / "flat.obj"  # every vertex at z = 0: no solid hull
    flat.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nv 0.5 0.5 0\n")
    text_file = tmp_path / "notes.txt"
    text_file.write_text("v 0 0 0\n")
    for mesh, message in [
        (str(flat), r"mesh '.*flat\.obj' unusable"),
        (str(text_file), r"mesh file '.*notes\.txt' not found \(an \.obj file\)"),
        (str(tmp_path), r"mesh file '.*' not found \(an \.obj file\)"),
    ]:
        data = json.loads(shelf_scene().to_json())
        data["objects"].append(
            {"name": "mesh_1", "class": "mesh", "size": [0.05, 0.05, 0.05], "mesh": mesh,
             "position": [0.5, -0.5, 0.026]}
        )  # fmt: skip
        path = tmp_path / "mesh.scene.json"
        path.write_text(json.dumps(data))
        with pytest.raises(SceneError, match=r"objects\[4\] \(mesh_1\): " + message):
            load_scene(path)


def test_unreadable_or_deeply_nested_files_raise_scene_error(tmp_path: Path) -> None:
    binary = tmp_path / "binary.json"
    binary.write_bytes(b"\xff\xfe{")
    with pytest.raises(SceneError, match=r"binary\.json: cannot read"):
        load_scene(binary)
    with pytest.raises(SceneError, match=r"deep\.json: not valid JSON"):
        Scene.from_json("[" * 100_000, "deep.json")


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
