"""TransitionBatch: single-step transitions (o_t, r_t, p_t, ψ_t, o_{t+1}, r_{t+1}, p_{t+1}) as tensors.

The data pipeline hands numpy arrays to `TransitionBatch.from_numpy`, which checks every key,
shape and dtype once; training then slices the pre-tensorised arrays by index, with no per-sample
Python work.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from p2p_tamp.vocabulary import (
    FEASIBILITY_PREDICATES,
    MAX_OBJECTS,
    MAX_PARAMETERS,
    POINTS_PER_OBJECT,
    PRIMITIVES,
    SPATIAL_PREDICATES,
    UNARY_PREDICATES,
)

# Symbolic shapes per key: "B" batch, "M" objects (≤ MAX_OBJECTS); ints are fixed sizes.
_SPEC: dict[str, tuple[tuple[str | int, ...], str]] = {
    "points_t": (("B", "M", POINTS_PER_OBJECT, 3), "float"),
    "points_t1": (("B", "M", POINTS_PER_OBJECT, 3), "float"),
    "positions_t": (("B", "M", 3), "float"),
    "positions_t1": (("B", "M", 3), "float"),
    "mask": (("B", "M"), "bool"),
    "unary_t": (("B", "M", len(UNARY_PREDICATES)), "float"),
    "unary_t1": (("B", "M", len(UNARY_PREDICATES)), "float"),
    "spatial_t": (("B", "M", "M", len(SPATIAL_PREDICATES)), "float"),
    "spatial_t1": (("B", "M", "M", len(SPATIAL_PREDICATES)), "float"),
    "feasibility_t": (("B", "M", "M", len(FEASIBILITY_PREDICATES)), "float"),
    "feasibility_t1": (("B", "M", "M", len(FEASIBILITY_PREDICATES)), "float"),
    "primitive": (("B",), "int"),
    "moved": (("B",), "int"),
    "surface": (("B",), "int"),
    "params": (("B", MAX_PARAMETERS), "float"),
}


@dataclass(frozen=True)
class TransitionBatch:
    """A batch of B transitions, M object slots (padded; `mask` marks real objects).

    points_t, points_t1: (B, M, 128, 3) float32, world frame, metres.
    positions_t, positions_t1: (B, M, 3) float32 object centres, world frame, metres.
    mask: (B, M) bool. unary_*: (B, M, 3), spatial_*: (B, M, M, 9), feasibility_*: (B, M, M, 2)
    float32 0/1 labels in vocabulary order. primitive: (B,) long index into PRIMITIVES.
    moved: (B,) long object index; surface: (B,) long object index, −1 = none.
    params: (B, MAX_PARAMETERS) float32, padded with zeros past the primitive's own parameters.
    """

    points_t: Tensor
    points_t1: Tensor
    positions_t: Tensor
    positions_t1: Tensor
    mask: Tensor
    unary_t: Tensor
    unary_t1: Tensor
    spatial_t: Tensor
    spatial_t1: Tensor
    feasibility_t: Tensor
    feasibility_t1: Tensor
    primitive: Tensor
    moved: Tensor
    surface: Tensor
    params: Tensor

    @classmethod
    def from_numpy(cls, arrays: Mapping[str, np.ndarray]) -> TransitionBatch:
        """Validate and convert a dict of numpy arrays; errors name the offending key."""
        missing = sorted(set(_SPEC) - set(arrays))
        if missing:
            raise ValueError(f"TransitionBatch: missing keys {', '.join(missing)}")
        unknown = sorted(set(arrays) - set(_SPEC))
        if unknown:
            raise ValueError(f"TransitionBatch: unknown keys {', '.join(unknown)}")
        sizes: dict[str, int] = {}
        tensors: dict[str, Tensor] = {}
        for key, (shape, kind) in _SPEC.items():
            value = arrays[key]
            if not isinstance(value, np.ndarray):
                raise TypeError(f"TransitionBatch: {key} must be a numpy array, got {type(value)}")
            if value.ndim != len(shape):
                raise ValueError(
                    f"TransitionBatch: {key} must have {len(shape)} dims {shape}, got shape "
                    f"{value.shape}"
                )
            for axis, (want, got) in enumerate(zip(shape, value.shape, strict=True)):
                if isinstance(want, int):
                    if got != want:
                        raise ValueError(
                            f"TransitionBatch: {key} axis {axis} must be {want}, got shape "
                            f"{value.shape}"
                        )
                elif sizes.setdefault(want, got) != got:
                    raise ValueError(
                        f"TransitionBatch: {key} axis {axis} ({want}) is {got}, but other keys "
                        f"have {want}={sizes[want]}"
                    )
            tensors[key] = _convert(key, value, kind)
            if key.startswith(("unary", "spatial", "feasibility")) and not bool(
                ((tensors[key] == 0) | (tensors[key] == 1)).all()
            ):
                raise ValueError(f"TransitionBatch: {key} labels must be 0 or 1")
        if sizes["M"] > MAX_OBJECTS:
            raise ValueError(f"TransitionBatch: M={sizes['M']} exceeds MAX_OBJECTS={MAX_OBJECTS}")
        batch = cls(**tensors)
        batch.check_indices()
        return batch

    def check_indices(self) -> None:
        """Index fields in range; moved (and surface, when set) are real objects."""
        m = self.mask.shape[1]
        if bool(((self.primitive < 0) | (self.primitive >= len(PRIMITIVES))).any()):
            raise ValueError(f"TransitionBatch: primitive must be in [0, {len(PRIMITIVES)})")
        if bool(((self.moved < 0) | (self.moved >= m)).any()):
            raise ValueError(f"TransitionBatch: moved must be in [0, {m})")
        if bool(((self.surface < -1) | (self.surface >= m)).any()):
            raise ValueError(f"TransitionBatch: surface must be in [-1, {m})")
        rows = torch.arange(len(self))
        if not bool(self.mask[rows, self.moved].all()):
            raise ValueError("TransitionBatch: moved points at an absent object (mask False)")
        has_surface = self.surface >= 0
        if not bool(self.mask[rows[has_surface], self.surface[has_surface]].all()):
            raise ValueError("TransitionBatch: surface points at an absent object (mask False)")

    def __len__(self) -> int:
        return int(self.mask.shape[0])

    @property
    def num_objects(self) -> int:
        """M, the padded object-slot count."""
        return int(self.mask.shape[1])

    def index(self, rows: Tensor) -> TransitionBatch:
        """Sub-batch of the given rows (B',) long."""
        return TransitionBatch(
            **{f.name: getattr(self, f.name)[rows] for f in dataclasses.fields(self)}
        )

    def to(self, device: torch.device | str) -> TransitionBatch:
        return TransitionBatch(
            **{f.name: getattr(self, f.name).to(device) for f in dataclasses.fields(self)}
        )

    @staticmethod
    def concatenate(batches: list[TransitionBatch]) -> TransitionBatch:
        """Join batches with the same M along B."""
        return TransitionBatch(
            **{
                f.name: torch.cat([getattr(b, f.name) for b in batches])
                for f in dataclasses.fields(TransitionBatch)
            }
        )


def _convert(key: str, value: np.ndarray, kind: str) -> Tensor:
    if kind == "float":
        if not np.issubdtype(value.dtype, np.floating):
            raise TypeError(f"TransitionBatch: {key} must be floating point, got {value.dtype}")
        if not np.isfinite(value).all():
            raise ValueError(f"TransitionBatch: {key} contains NaN or inf")
        return torch.from_numpy(np.ascontiguousarray(value, dtype=np.float32))
    if kind == "bool":
        if value.dtype != np.bool_:
            raise TypeError(f"TransitionBatch: {key} must be bool, got {value.dtype}")
        return torch.from_numpy(np.ascontiguousarray(value))
    if not np.issubdtype(value.dtype, np.integer):
        raise TypeError(f"TransitionBatch: {key} must be an integer array, got {value.dtype}")
    return torch.from_numpy(np.ascontiguousarray(value, dtype=np.int64))
