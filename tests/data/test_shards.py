from pathlib import Path

import numpy as np
import pytest

from p2p_tamp.data.shards import (
    MANIFEST,
    SCHEMA_VERSION,
    Manifest,
    ShardError,
    read_dataset,
    read_manifest,
    write_manifest,
    write_shard,
)


def fake_arrays(n: int, m: int, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Random arrays with the shard schema (values are arbitrary; the storage layer only stores)."""
    f = np.float32
    return {
        "points_t": rng.normal(size=(n, m, 128, 3)).astype(f),
        "points_t1": rng.normal(size=(n, m, 128, 3)).astype(f),
        "positions_t": rng.normal(size=(n, m, 3)).astype(f),
        "positions_t1": rng.normal(size=(n, m, 3)).astype(f),
        "mask": np.ones((n, m), bool),
        "unary_t": rng.integers(0, 2, (n, m, 3)).astype(f),
        "unary_t1": rng.integers(0, 2, (n, m, 3)).astype(f),
        "spatial_t": rng.integers(0, 2, (n, m, m, 9)).astype(f),
        "spatial_t1": rng.integers(0, 2, (n, m, m, 9)).astype(f),
        "feasibility_t": rng.integers(0, 2, (n, m, m, 2)).astype(f),
        "feasibility_t1": rng.integers(0, 2, (n, m, m, 2)).astype(f),
        "primitive": rng.integers(0, 4, n),
        "moved": np.zeros(n, np.int64),
        "surface": np.full(n, -1, np.int64),
        "params": rng.normal(size=(n, 2)).astype(f),
        "stable": np.ones(n, bool),
        "names": np.array([[f"box_{i}" for i in range(m)]] * n, dtype="<U24"),
    }


def make_dataset(tmp_path: Path, sizes: tuple[int, ...], m: int = 8) -> Manifest:
    rng = np.random.default_rng(0)
    shards = tuple(
        write_shard(tmp_path, i, fake_arrays(n, m, rng), seed=i, kind="transitions")
        for i, n in enumerate(sizes)
    )
    manifest = Manifest(SCHEMA_VERSION, "transitions", "mixed", 0, sum(sizes), 4, {}, shards)
    write_manifest(tmp_path, manifest)
    return manifest


def test_round_trip(tmp_path: Path) -> None:
    manifest = make_dataset(tmp_path, (3, 2))
    written = fake_arrays(3, 8, np.random.default_rng(0))  # what make_dataset wrote first
    read_back, arrays = read_dataset(tmp_path)
    assert read_back == manifest and read_back.complete and read_back.written == 5
    assert arrays["points_t"].shape == (5, 8, 128, 3)
    assert arrays["spatial_t"].shape == (5, 8, 8, 9)
    assert all(np.array_equal(arrays[k][:3], written[k]) for k in written)
    assert arrays["names"][4, 3] == "box_3"
    assert not list(tmp_path.glob("*.tmp")), "no temporary files left behind"


def test_truncated_shard_is_named(tmp_path: Path) -> None:
    manifest = make_dataset(tmp_path, (3, 3))
    bad = tmp_path / manifest.shards[1].file
    bad.write_bytes(bad.read_bytes()[:1000])
    with pytest.raises(ShardError, match=f"{bad.name}: checksum mismatch"):
        read_dataset(tmp_path)
    with pytest.raises(ShardError, match=f"{bad.name}: unreadable"):
        read_dataset(tmp_path, verify=False)
    with pytest.warns(UserWarning, match=bad.name):
        _, arrays = read_dataset(tmp_path, skip_corrupt=True)
    assert len(arrays["mask"]) == 3


def test_pickled_shard_is_refused(tmp_path: Path) -> None:
    manifest = make_dataset(tmp_path, (2,))
    arrays = fake_arrays(2, 8, np.random.default_rng(1))
    arrays["names"] = np.array([[object()] * 8] * 2, dtype=object)
    with pytest.raises(ValueError, match="pickling"):
        write_shard(tmp_path, 1, arrays, seed=1, kind="transitions")
    # a shard written by someone else with an object array cannot be loaded either
    path = tmp_path / manifest.shards[0].file
    np.savez(path, **arrays)  # type: ignore[arg-type]
    with pytest.raises(ShardError, match="unreadable"):
        read_dataset(tmp_path, verify=False)


def test_manifest_errors(tmp_path: Path) -> None:
    with pytest.raises(ShardError, match="no manifest"):
        read_manifest(tmp_path)
    (tmp_path / MANIFEST).write_text("{not json")
    with pytest.raises(ShardError, match="not a valid manifest"):
        read_manifest(tmp_path)
    make_dataset(tmp_path, (1,))
    text = (tmp_path / MANIFEST).read_text().replace('"schema_version": 1', '"schema_version": 0')
    (tmp_path / MANIFEST).write_text(text)
    with pytest.raises(ShardError, match="schema_version 0"):
        read_manifest(tmp_path)
