"""A small generation run end to end: shards, manifest, determinism, resume, and what the data holds."""

import json
from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.data.generate import GenerateConfig, generate, generate_shard
from p2p_tamp.data.shards import MANIFEST, PLACEMENT_KEYS, read_dataset
from p2p_tamp.training.dataset import load_transitions
from p2p_tamp.vocabulary import PENETRATION_TOLERANCE, PRIMITIVES

pytestmark = pytest.mark.sim


def test_small_run_end_to_end(tmp_path: Path) -> None:
    config = GenerateConfig(task="mixed", transitions=24, workers=2, seed=3, shard_size=10)
    manifest = generate(config, tmp_path, stream=None)
    assert manifest.complete and manifest.written == 24
    assert [s.count for s in manifest.shards] == [10, 10, 4]
    _, arrays = read_dataset(tmp_path)
    assert len(load_transitions(tmp_path)) == 24
    # every recorded action moves a real object, and pick-and-place moves it toward the command
    place = arrays["primitive"] == PRIMITIVES.index("pick_and_place")
    assert place.any()
    rows = np.flatnonzero(place)
    moved = arrays["moved"][rows]
    end_xy = arrays["positions_t1"][rows, moved, :2]
    assert np.all(np.linalg.norm(end_xy - arrays["params"][rows], axis=1) < 0.031)
    # the names of real slots are set, padding slots are empty
    assert np.all((arrays["names"] != "") == arrays["mask"])
    # points lie near their object's recorded position (a cloud is the object's own segment)
    real = arrays["mask"]
    spread = np.linalg.norm(arrays["points_t"].mean(axis=2) - arrays["positions_t"], axis=-1)[real]
    assert np.median(spread) < 0.15
    # the exact boxes hold their objects' clouds (exact masks: a few mm of depth noise), and
    # a movable object's centre is its recorded position to within a centimetre or so
    low, high = arrays["boxes_t"][..., 0, :][real], arrays["boxes_t"][..., 1, :][real]
    points = arrays["points_t"][real]
    assert np.all(points >= low[:, None] - 0.01) and np.all(points <= high[:, None] + 0.01)
    movable = arrays["unary_t"][..., 0][real] > 0.5
    offset = np.abs((low + high) / 2 - arrays["positions_t"][real])[movable]
    assert movable.any() and np.all(offset < 0.015)
    assert np.all(arrays["boxes_t1"][~real] == 0)
    # overlaps right after the teleport: symmetric, none with itself or a padding slot, and a
    # pick-and-place that overlaps another object by more than the tolerance is not stable
    overlap = arrays["overlap"]
    assert overlap.shape == (24, 8, 8) and np.all(overlap >= 0)
    assert np.array_equal(overlap, overlap.transpose(0, 2, 1))
    assert np.all(overlap[:, np.arange(8), np.arange(8)] == 0)
    assert np.all(overlap[~real] == 0)
    deepest = overlap[rows, moved].max(-1)
    assert not arrays["stable"][rows][deepest > PENETRATION_TOLERANCE].any()


def test_shards_are_deterministic_per_seed_and_index() -> None:
    config = GenerateConfig(task="retrieval", transitions=4, seed=7)
    a, _ = generate_shard(config, 2, 4)
    b, _ = generate_shard(config, 2, 4)
    c, _ = generate_shard(config, 3, 4)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["points_t"], c["points_t"])


def test_resume_continues_a_killed_run(tmp_path: Path) -> None:
    config = GenerateConfig(task="packing", transitions=12, workers=1, seed=5, shard_size=4)
    full = generate(config, tmp_path / "full", stream=None)
    generate(config, tmp_path / "killed", stream=None)
    # simulate a kill after the first shard: drop later shards from the manifest, leave a .tmp
    path = tmp_path / "killed" / MANIFEST
    data = json.loads(path.read_text())
    data["shards"] = data["shards"][:1]
    path.write_text(json.dumps(data))
    (tmp_path / "killed" / "shard-00001.npz.tmp").write_bytes(b"partial")
    with pytest.raises(ValueError, match="--resume"):
        generate(config, tmp_path / "killed", stream=None)
    resumed = generate(config, tmp_path / "killed", resume=True, stream=None)
    assert resumed.complete
    assert [s.sha256 for s in resumed.shards] == [s.sha256 for s in full.shards]
    assert not list((tmp_path / "killed").glob("*.tmp"))
    other = GenerateConfig(task="packing", transitions=12, workers=1, seed=6, shard_size=4)
    with pytest.raises(ValueError, match="seed: 5"):
        generate(other, tmp_path / "killed", resume=True, stream=None)


def test_trajectories_have_a_step_axis() -> None:
    arrays, stats = generate_shard(GenerateConfig(task="mixed", horizon=3, seed=1), 0, 2)
    assert arrays["points"].shape == (2, 4, 8, 128, 3)
    assert arrays["primitive"].shape == (2, 3)
    assert arrays["boxes"].shape == (2, 4, 8, 2, 3)
    assert arrays["overlap"].shape == (2, 3, 8, 8)
    assert stats["kept"] == 6


def test_placement_probes_share_their_state_and_find_overlaps() -> None:
    """Probes of one observed state see the same clouds (the world is put back after each);
    every probe is a pick-and-place; and most are drawn beside another object, so some of them
    interpenetrate it."""
    config = GenerateConfig(task="packing", probes=4, seed=2)
    arrays, stats = generate_shard(config, 0, 24)
    assert config.kind == "placements" and set(arrays) == set(PLACEMENT_KEYS)
    assert np.all(arrays["primitive"] == PRIMITIVES.index("pick_and_place"))
    assert all(np.array_equal(arrays["points"][i], arrays["points"][i + 1]) for i in (0, 1, 2))
    assert not np.array_equal(arrays["points"][0], arrays["points"][4])  # a step was taken
    placed = arrays["overlap"][np.arange(24), arrays["moved"]]  # (N, M)
    assert stats["interpenetrating"] == int((placed.max(-1) > PENETRATION_TOLERANCE).sum())
    assert 0 < stats["interpenetrating"] < 24
    with pytest.raises(ValueError, match="probes: a placements dataset has no horizon"):
        GenerateConfig(probes=4, horizon=2)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("task", "kitchen", "task: unknown"),
        ("transitions", 0, "transitions: must be"),
        ("mask_kernel", 3, "mask_kernel"),
        ("primitive_weights", (("push", 1.0),), "unknown primitive 'push'"),
        ("primitive_weights", (("open", -1.0),), "open must be finite"),
        ("primitive_weights", (("pick_and_place", 0.0),), "pick_and_place must be positive"),
    ],
)
def test_bad_config_names_the_key(key: str, value: object, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        GenerateConfig(**{key: value})  # type: ignore[arg-type]


def test_primitive_weights_are_settings_only_when_given() -> None:
    assert "primitive_weights" not in GenerateConfig().settings()  # older manifests still resume
    drawer = GenerateConfig(primitive_weights=(("open", 0.4), ("close", 0.4)))
    assert drawer.settings()["primitive_weights"]["close"] == 0.4
    assert drawer.weights["pick_and_place"] == GenerateConfig().weights["pick_and_place"]
    arrays, _ = generate_shard(
        GenerateConfig(task="drawer", seed=1, primitive_weights=drawer.primitive_weights), 0, 6
    )
    drawer_moves = np.isin(arrays["primitive"], [PRIMITIVES.index(p) for p in ("open", "close")])
    assert drawer_moves.sum() >= 2
