"""Sharded transition storage: `.npz` shards plus a JSON manifest, written atomically, read safely.

A dataset directory holds `manifest.json` and `shard-NNNNN.npz` files. Each shard is written to a
temporary name and renamed into place, then the manifest (also renamed into place) records its
count and SHA-256, so a killed run loses at most the shard in flight and `--resume` continues.
Shards are read with `allow_pickle=False`: a shared dataset cannot run code on the reader's machine.
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
import zipfile
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

SCHEMA_VERSION = 1
MANIFEST = "manifest.json"

# Shard arrays: the TransitionBatch fields plus bookkeeping. Shapes use N (transitions), M (slots).
ARRAY_KEYS = (
    "points_t",
    "points_t1",
    "positions_t",
    "positions_t1",
    "mask",
    "unary_t",
    "unary_t1",
    "spatial_t",
    "spatial_t1",
    "feasibility_t",
    "feasibility_t1",
    "primitive",
    "moved",
    "surface",
    "params",
)
EXTRA_KEYS = ("stable", "names")  # (N,) bool physics-stable outcome; (N, M) '<U24' object names


class ShardError(ValueError):
    """A missing, truncated, corrupt or mismatching shard or manifest; names the file."""


@dataclass(frozen=True)
class ShardInfo:
    """One shard as the manifest records it."""

    file: str
    count: int
    sha256: str
    seed: int


@dataclass(frozen=True)
class Manifest:
    """What a dataset directory holds: schema, generation settings, and the shards written so far."""

    schema_version: int
    task: str
    seed: int
    transitions: int  # requested total
    shard_size: int
    settings: dict[str, Any] = field(default_factory=dict)
    shards: tuple[ShardInfo, ...] = ()

    @property
    def written(self) -> int:
        return sum(s.count for s in self.shards)

    @property
    def complete(self) -> bool:
        return self.written >= self.transitions

    def to_json(self) -> str:
        data = asdict(self)
        data["written"] = self.written
        data["complete"] = self.complete
        return json.dumps(data, indent=2, sort_keys=True)

    @classmethod
    def from_json(cls, text: str, path: Path) -> Manifest:
        try:
            data = json.loads(text)
            version = data["schema_version"]
            if version != SCHEMA_VERSION:
                raise ShardError(
                    f"{path}: schema_version {version}, this version of p2p_tamp reads "
                    f"{SCHEMA_VERSION}; regenerate the dataset"
                )
            shards = tuple(ShardInfo(**s) for s in data["shards"])
            return cls(
                SCHEMA_VERSION,
                str(data["task"]),
                int(data["seed"]),
                int(data["transitions"]),
                int(data["shard_size"]),
                dict(data.get("settings", {})),
                shards,
            )
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise ShardError(f"{path}: not a valid manifest ({type(error).__name__}: {error})") from None


def shard_name(index: int) -> str:
    return f"shard-{index:05d}.npz"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)


def write_manifest(directory: Path, manifest: Manifest) -> None:
    _atomic_write_bytes(directory / MANIFEST, manifest.to_json().encode())


def read_manifest(directory: Path | str) -> Manifest:
    path = Path(directory) / MANIFEST
    if not path.exists():
        raise ShardError(f"{path}: no manifest; is this a dataset directory?")
    return Manifest.from_json(path.read_text(), path)


def write_shard(directory: Path, index: int, arrays: Mapping[str, np.ndarray], seed: int) -> ShardInfo:
    """Write one shard atomically (temporary name, fsync, rename); returns its manifest entry."""
    missing = [k for k in (*ARRAY_KEYS, *EXTRA_KEYS) if k not in arrays]
    if missing:
        raise ValueError(f"shard {index}: missing arrays {', '.join(missing)}")
    counts = {len(arrays[k]) for k in (*ARRAY_KEYS, *EXTRA_KEYS)}
    if len(counts) != 1:
        raise ValueError(f"shard {index}: arrays disagree on the number of transitions {counts}")
    for key, value in arrays.items():
        if value.dtype == object:
            raise ValueError(f"shard {index}: {key} has dtype object, which would need pickling")
    path = directory / shard_name(index)
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as handle:
        np.savez(handle, **arrays)  # type: ignore[arg-type]
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)
    return ShardInfo(path.name, counts.pop(), _sha256(path), seed)


def load_shard(directory: Path, info: ShardInfo, verify: bool = True) -> dict[str, np.ndarray]:
    """Read one shard without unpickling; ShardError names it if it is missing, corrupt or wrong."""
    path = directory / info.file
    if not path.exists():
        raise ShardError(f"{path}: listed in the manifest but missing")
    if verify and _sha256(path) != info.sha256:
        raise ShardError(f"{path}: checksum mismatch (truncated or modified)")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {key: data[key] for key in data.files}
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as error:
        raise ShardError(f"{path}: unreadable ({type(error).__name__}: {error})") from None
    missing = [k for k in (*ARRAY_KEYS, *EXTRA_KEYS) if k not in arrays]
    if missing:
        raise ShardError(f"{path}: missing arrays {', '.join(missing)}")
    if any(len(arrays[k]) != info.count for k in ARRAY_KEYS):
        raise ShardError(f"{path}: holds a different number of transitions than the manifest says")
    return arrays


def _pad_objects(arrays: dict[str, np.ndarray], m: int) -> dict[str, np.ndarray]:
    """Pad the object axes of one shard's arrays to m slots (shards may differ in M)."""
    current = arrays["mask"].shape[1]
    if current == m:
        return arrays
    out = {}
    for key, value in arrays.items():
        pad = [(0, 0)] * value.ndim
        if key in ("spatial_t", "spatial_t1", "feasibility_t", "feasibility_t1"):
            pad[1] = pad[2] = (0, m - current)
        elif value.ndim >= 2 and key not in ("params",) and value.shape[1] == current:
            pad[1] = (0, m - current)
        if all(p == (0, 0) for p in pad):
            out[key] = value
        else:
            fill: str | int = "" if value.dtype.kind == "U" else 0
            out[key] = np.pad(value, pad, constant_values=fill)
    return out


def read_dataset(
    directory: Path | str, skip_corrupt: bool = False, verify: bool = True
) -> tuple[Manifest, dict[str, np.ndarray]]:
    """All shards of a dataset concatenated along N (object axes padded to the largest M).

    A bad shard raises ShardError naming it, or with `skip_corrupt` is skipped with a warning.
    """
    directory = Path(directory)
    manifest = read_manifest(directory)
    parts: list[dict[str, np.ndarray]] = []
    for info in manifest.shards:
        try:
            parts.append(load_shard(directory, info, verify))
        except ShardError as error:
            if not skip_corrupt:
                raise
            warnings.warn(f"skipping {error}", stacklevel=2)
    if not parts:
        raise ShardError(f"{directory}: no readable shards")
    m = max(p["mask"].shape[1] for p in parts)
    padded = [_pad_objects(p, m) for p in parts]
    keys: Sequence[str] = (*ARRAY_KEYS, *EXTRA_KEYS)
    return manifest, {k: np.concatenate([p[k] for p in padded]) for k in keys}
