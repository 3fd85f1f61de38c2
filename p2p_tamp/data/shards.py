"""Sharded transition storage: `.npz` shards plus a JSON manifest, written atomically, read safely.

A dataset directory holds `manifest.json` and `shard-NNNNN.npz` files. Each shard is written to a
temporary name and renamed into place, then the manifest (also renamed into place) records its
count and SHA-256, so a killed run loses at most the shard in flight and `--resume` continues.
Shards are read with `allow_pickle=False`: a shared dataset cannot run code on the reader's machine.
"""

from __future__ import annotations

import hashlib
import json
import warnings
import zipfile
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from p2p_tamp.files import atomic_write, atomic_write_bytes

SCHEMA_VERSION = 1
MANIFEST = "manifest.json"

# Arrays per dataset kind; every object axis is padded to MAX_OBJECTS (`mask` marks real slots).
# "transitions" (single steps) are the TransitionBatch fields, N transitions:
TRANSITION_KEYS = (
    "points_t",  # (N, M, 128, 3) float32, world frame, metres
    "points_t1",
    "positions_t",  # (N, M, 3) float32 object centres (bounding-box centres), world frame
    "positions_t1",
    "mask",  # (N, M) bool
    "unary_t",  # (N, M, 3) float32 0/1
    "unary_t1",
    "spatial_t",  # (N, M, M, 9) float32 0/1
    "spatial_t1",
    "feasibility_t",  # (N, M, M, 2) float32 0/1
    "feasibility_t1",
    "primitive",  # (N,) int64 index into PRIMITIVES
    "moved",  # (N,) int64 slot of the manipulated object
    "surface",  # (N,) int64 slot of the target surface, -1 = none
    "params",  # (N, MAX_PARAMETERS) float32, world frame, metres
    "stable",  # (N,) bool: the simulator reported nothing fell and no interpenetration
    "names",  # (N, M) '<U24' slot names ('' for padding)
)
# "trajectories" (H consecutive steps of one scene), N trajectories, states t = 1..H+1:
TRAJECTORY_KEYS = (
    "points",  # (N, H+1, M, 128, 3)
    "positions",  # (N, H+1, M, 3)
    "mask",  # (N, M)
    "unary",  # (N, H+1, M, 3)
    "spatial",  # (N, H+1, M, M, 9)
    "feasibility",  # (N, H+1, M, M, 2)
    "primitive",  # (N, H)
    "moved",  # (N, H)
    "surface",  # (N, H)
    "params",  # (N, H, MAX_PARAMETERS)
    "stable",  # (N, H)
    "names",  # (N, M)
)
# "placements" (pick-and-place probes, `p2p generate --probes`): N observed states, one
# placement each, and how deep every two objects interpenetrate right after its teleport (the
# physics is not stepped, the world is put back):
PLACEMENT_KEYS = (
    "points",  # (N, M, 128, 3)
    "positions",  # (N, M, 3)
    "mask",  # (N, M)
    "unary",  # (N, M, 3)
    "spatial",  # (N, M, M, 9)
    "boxes",  # (N, M, 2, 3) exact AABBs before the placement
    "primitive",  # (N,) always pick_and_place
    "moved",  # (N,)
    "surface",  # (N,)
    "params",  # (N, MAX_PARAMETERS)
    "overlap",  # (N, M, M) float32 metres, ≥ 0
    "names",  # (N, M)
)
KEYS = {
    "transitions": TRANSITION_KEYS,
    "trajectories": TRAJECTORY_KEYS,
    "placements": PLACEMENT_KEYS,
}
# Arrays that datasets made since 2026-12-24 hold and older ones lack; read where every shard has
# them. The exact AABBs (lower, upper corners; padding 0), world frame, metres; and "overlap",
# how deep (m, ≥ 0) two objects interpenetrate right after the action's teleport, before the
# physics settles (since 2026-12-25):
OPTIONAL_KEYS = {
    "transitions": ("boxes_t", "boxes_t1", "overlap"),  # (N, M, 2, 3) float32; (N, M, M)
    "trajectories": ("boxes", "overlap"),  # (N, H+1, M, 2, 3); (N, H, M, M)
    "placements": (),
}


class ShardError(ValueError):
    """A missing, truncated, corrupt or mismatching shard or manifest; names the file."""


@dataclass(frozen=True)
class ShardInfo:
    """One shard as the manifest records it."""

    file: str
    count: int
    sha256: str
    seed: int
    stats: dict[str, int] = field(default_factory=dict)  # attempted / kept / dropped counts


@dataclass(frozen=True)
class Manifest:
    """What a dataset directory holds: schema, generation settings, and the shards written so far."""

    schema_version: int
    kind: str  # "transitions", "trajectories" or "placements"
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
            if data["kind"] not in KEYS:
                raise ShardError(f"{path}: unknown dataset kind {data['kind']!r}")
            return cls(
                SCHEMA_VERSION,
                str(data["kind"]),
                str(data["task"]),
                int(data["seed"]),
                int(data["transitions"]),
                int(data["shard_size"]),
                dict(data.get("settings", {})),
                shards,
            )
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise ShardError(
                f"{path}: not a valid manifest ({type(error).__name__}: {error})"
            ) from None


def shard_name(index: int) -> str:
    return f"shard-{index:05d}.npz"


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_manifest(directory: Path, manifest: Manifest) -> None:
    atomic_write_bytes(directory / MANIFEST, manifest.to_json().encode())


def read_manifest(directory: Path | str) -> Manifest:
    path = Path(directory) / MANIFEST
    if not path.exists():
        raise ShardError(f"{path}: no manifest; is this a dataset directory?")
    return Manifest.from_json(path.read_text(), path)


def write_shard(
    directory: Path, index: int, arrays: Mapping[str, np.ndarray], seed: int, kind: str
) -> ShardInfo:
    """Write one shard atomically (temporary name, fsync, rename); returns its manifest entry."""
    missing = [k for k in KEYS[kind] if k not in arrays]
    if missing:
        raise ValueError(f"shard {index}: missing arrays {', '.join(missing)}")
    counts = {len(arrays[k]) for k in KEYS[kind]}
    if len(counts) != 1:
        raise ValueError(f"shard {index}: arrays disagree on the number of transitions {counts}")
    for key, value in arrays.items():
        if value.dtype == object:
            raise ValueError(f"shard {index}: {key} has dtype object, which would need pickling")
    path = directory / shard_name(index)
    atomic_write(path, lambda handle: np.savez(handle, **arrays))  # type: ignore[arg-type]
    return ShardInfo(path.name, counts.pop(), _sha256(path), seed)


def load_shard(
    directory: Path, info: ShardInfo, kind: str, verify: bool = True
) -> dict[str, np.ndarray]:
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
    missing = [k for k in KEYS[kind] if k not in arrays]
    if missing:
        raise ShardError(f"{path}: missing arrays {', '.join(missing)}")
    if any(len(arrays[k]) != info.count for k in KEYS[kind]):
        raise ShardError(f"{path}: holds a different number of transitions than the manifest says")
    return arrays


def read_dataset(
    directory: Path | str, skip_corrupt: bool = False, verify: bool = True
) -> tuple[Manifest, dict[str, np.ndarray]]:
    """All shards of a dataset concatenated along N.

    A bad shard raises ShardError naming it, or with `skip_corrupt` is skipped with a warning.
    """
    directory = Path(directory)
    manifest = read_manifest(directory)
    parts: list[dict[str, np.ndarray]] = []
    for info in manifest.shards:
        try:
            parts.append(load_shard(directory, info, manifest.kind, verify))
        except ShardError as error:
            if not skip_corrupt:
                raise
            warnings.warn(f"skipping {error}", stacklevel=2)
    if not parts:
        raise ShardError(f"{directory}: no readable shards")
    optional = [k for k in OPTIONAL_KEYS[manifest.kind] if all(k in p for p in parts)]
    keys = (*KEYS[manifest.kind], *optional)
    return manifest, {k: np.concatenate([p[k] for p in parts]) for k in keys}
