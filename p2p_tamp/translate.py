"""The one translator between names and tensors, shared by data generation, the optimiser and
execution.

* scene clouds (names + (M, P, 3)) ↔ the model's (K, M, P, 3) points, (K, M) mask and slots;
* a primitive step with names (primitive, object, target, parameters) ↔ the integer rows the
  dynamics takes (primitive, moved, surface) and the padded parameter vector;
* a step's parameter bounds in its binding's frame (world, or offsets from the target's observed
  centre) → world-frame bounds.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from p2p_tamp.vocabulary import MAX_OBJECTS, MAX_PARAMETERS, PRIMITIVE_PARAMETERS, primitive_index

if TYPE_CHECKING:  # torch is imported where tensors are made: data generation's workers, which
    # use only the numpy half of this module, start without it (seconds each)
    from torch import Tensor


@dataclass(frozen=True)
class ActionSequence:
    """H actions for each of K candidates: primitive, moved, surface (K, H) long (surface −1 =
    none); params (K, H, MAX_PARAMETERS) float32, world frame, metres."""

    primitive: Tensor
    moved: Tensor
    surface: Tensor
    params: Tensor

    @property
    def horizon(self) -> int:
        return int(self.primitive.shape[1])

    @property
    def candidates(self) -> int:
        return int(self.primitive.shape[0])


@dataclass(frozen=True)
class EncodedAction:
    """One primitive as the dynamics sees it: slot indices and padded world-frame parameters."""

    primitive: int
    moved: int
    surface: int  # −1 when the target is not an observed segment (bin, hidden table), open/close
    params: np.ndarray  # (MAX_PARAMETERS,) float32


def slot_of(names: Sequence[str], name: str) -> int:
    """Index of `name` among the observed segments; ValueError listing them otherwise."""
    try:
        return list(names).index(name)
    except ValueError:
        raise ValueError(
            f"{name!r} is not an observed object; observed: {', '.join(names)}"
        ) from None


def encode_action(
    names: Sequence[str], primitive: str, obj: str, target: str | None, params: Sequence[float]
) -> EncodedAction:
    """(primitive, object, target, params) with names → slot indices; params world frame, metres."""
    expected = len(PRIMITIVE_PARAMETERS.get(primitive, ()))
    index = primitive_index(primitive)
    if len(params) != expected:
        raise ValueError(f"{primitive} takes {expected} parameters, got {len(params)}")
    surface = names.index(target) if target in names and target != obj else -1
    padded = np.zeros(MAX_PARAMETERS, np.float32)
    padded[: len(params)] = params
    return EncodedAction(index, slot_of(names, obj), surface, padded)


def action_rows(
    names: Sequence[str], steps: Sequence[tuple[str, str, str | None]], params: Tensor
) -> ActionSequence:
    """The ActionSequence of one skeleton for K parameter samples.

    steps: H (primitive, object, target) triples; params (K, H, MAX_PARAMETERS) world frame.
    """
    import torch

    k, h = params.shape[0], len(steps)
    if tuple(params.shape[1:]) != (h, MAX_PARAMETERS):
        raise ValueError(f"params must be (K, {h}, {MAX_PARAMETERS}); got {tuple(params.shape)}")
    zero = [0.0] * MAX_PARAMETERS
    rows = [
        encode_action(names, p, o, t, zero[: len(PRIMITIVE_PARAMETERS[p])]) for p, o, t in steps
    ]

    def column(values: list[int]) -> Tensor:
        return torch.tensor(values, dtype=torch.long, device=params.device).expand(k, h)

    return ActionSequence(
        column([r.primitive for r in rows]),
        column([r.moved for r in rows]),
        column([r.surface for r in rows]),
        params,
    )


def pad_slots(array: np.ndarray, axes: tuple[int, ...], slots: int = MAX_OBJECTS) -> np.ndarray:
    """Zero-pad the object axes `axes` of `array` to `slots` entries (data shards hold 8)."""
    pad = [(0, 0)] * array.ndim
    for axis in axes:
        if array.shape[axis] > slots:
            raise ValueError(f"{array.shape[axis]} objects do not fit in {slots} slots")
        pad[axis] = (0, slots - array.shape[axis])
    return np.pad(array, pad)


@dataclass(frozen=True)
class SceneTensors:
    """One observed scene as the model takes it, for K candidates that share it.

    points (K, M, P, 3) float32 world frame metres; mask (K, M) bool, False = absent (a hidden
    object, or padding); slots (K, M) long. Expanded views: K copies cost no memory.
    """

    names: tuple[str, ...]
    points: Tensor
    mask: Tensor
    slots: Tensor

    @classmethod
    def from_clouds(
        cls, names: Sequence[str], points: np.ndarray, present: np.ndarray | None = None
    ) -> SceneTensors:
        """names (M,); points (M, P, 3) world frame; present (M,) bool (default all)."""
        import torch

        cloud = torch.as_tensor(np.asarray(points, np.float32))
        if cloud.dim() != 3 or cloud.shape[0] != len(names) or cloud.shape[-1] != 3:
            raise ValueError(f"points must be ({len(names)}, P, 3); got {tuple(cloud.shape)}")
        if len(names) > MAX_OBJECTS:
            raise ValueError(f"{len(names)} segments exceed the model's {MAX_OBJECTS} slots")
        mask = torch.ones(len(names), dtype=torch.bool)
        if present is not None:
            mask = torch.as_tensor(np.asarray(present, bool))
        m = len(names)
        return cls(
            tuple(names), cloud.unsqueeze(0), mask.unsqueeze(0), torch.arange(m).unsqueeze(0)
        )

    def expand(self, k: int) -> SceneTensors:
        """The same scene for k candidates (a view, not a copy)."""
        m = len(self.names)
        return SceneTensors(
            self.names,
            self.points[:1].expand(k, m, *self.points.shape[2:]),
            self.mask[:1].expand(k, m),
            self.slots[:1].expand(k, m),
        )

    def centre(self, name: str) -> np.ndarray:
        """(3,) bounding-box centre of `name`'s cloud (first candidate), world frame."""
        cloud = self.points[0, slot_of(self.names, name)]
        return ((cloud.amax(0) + cloud.amin(0)) / 2).numpy()


def world_bounds(
    frames: Sequence[str],
    lows: Sequence[float],
    highs: Sequence[float],
    target_centre: np.ndarray | None,
) -> tuple[np.ndarray, np.ndarray]:
    """World-frame (low, high) of a step's parameters, padded to MAX_PARAMETERS.

    frames: per parameter "world", "target" (offset from the target's centre, x then y) or
    "object" (a scalar along the object's own axis, e.g. a drawer displacement: unchanged).
    """
    low = np.zeros(MAX_PARAMETERS, np.float32)
    high = np.zeros(MAX_PARAMETERS, np.float32)
    for i, (frame, lo, hi) in enumerate(zip(frames, lows, highs, strict=True)):
        offset = 0.0
        if frame == "target":
            if target_centre is None:
                raise ValueError("a target-frame parameter needs the target's centre")
            offset = float(target_centre[i])
        low[i], high[i] = lo + offset, hi + offset
    return low, high
