"""Shipped checkpoints: a directory holding weights.pt, config.json and metrics.json.

weights.pt is a flat dict of tensors only, loaded with `torch.load(weights_only=True)`; a file
that needs anything else (a pickled object) is refused. config.json holds format_version, variant,
the ModelConfig, decision thresholds and the weight storage; loading checks each against what the
caller asks for and raises `CheckpointError` saying what differs.

Storage (4 variants must fit in 40 MB): delta/absolute ≈ 11.1 M parameters, erd ≈ 13.7 M,
pairwise ≈ 3.4 M, i.e. ≈ 157 MB in float32 and ≈ 78 MB in float16, so the default is "int8":
every 2-D weight matrix with ≥ 1024 entries is quantised symmetrically per output row (int8 values
plus one float16 scale per row); the rest (biases, norms, embeddings, small layers) is float16.
A loaded model equals `roundtrip(model, storage)` of the saved one exactly.

Training state (optimizer, epoch, RNG states, full-precision weights) goes to a separate
training_state.pt, never into the shipped weights.
"""

from __future__ import annotations

import json
import pickle
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import torch
from torch import Tensor, nn

from p2p_tamp.files import atomic_write, atomic_write_bytes
from p2p_tamp.model.config import ModelConfig
from p2p_tamp.model.rd_model import RDModel

FORMAT_VERSION = 1
WEIGHTS_FILE = "weights.pt"
CONFIG_FILE = "config.json"
METRICS_FILE = "metrics.json"
TRAINING_STATE_FILE = "training_state.pt"
STORAGES = ("float32", "float16", "int8")
_SCALE_SUFFIX = "::scale"
_MIN_QUANTISED = 1024


class CheckpointError(ValueError):
    """A checkpoint cannot be used as requested; the message says why."""


@dataclass(frozen=True)
class CheckpointConfig:
    """Contents of config.json."""

    variant: str
    model: ModelConfig
    thresholds: dict[str, float] = field(default_factory=dict)
    storage: str = "int8"
    format_version: int = FORMAT_VERSION
    extra: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "format_version": self.format_version,
            "variant": self.variant,
            "storage": self.storage,
            "model": self.model.to_dict(),
            "thresholds": dict(self.thresholds),
            "extra": dict(self.extra),
        }


@dataclass(frozen=True)
class LoadedCheckpoint:
    model: RDModel
    config: CheckpointConfig


def _quantised(name: str, tensor: Tensor) -> bool:
    return tensor.is_floating_point() and tensor.dim() == 2 and tensor.numel() >= _MIN_QUANTISED


def encode_state(state: Mapping[str, Tensor], storage: str) -> dict[str, Tensor]:
    """Model state dict -> compact dict of tensors for `storage` (see module docstring)."""
    if storage not in STORAGES:
        raise ValueError(f"unknown storage {storage!r}; known: {', '.join(STORAGES)}")
    out: dict[str, Tensor] = {}
    for name, tensor in state.items():
        tensor = tensor.detach().to("cpu")
        if not tensor.is_floating_point() or storage == "float32":
            out[name] = tensor.clone()
        elif storage == "int8" and _quantised(name, tensor):
            t32 = tensor.float()
            scale = (t32.abs().amax(1, keepdim=True) / 127.0).half().float()
            scale = torch.where(scale > 0, scale, torch.ones_like(scale))
            out[name] = torch.round(t32 / scale).clamp_(-127, 127).to(torch.int8)
            out[name + _SCALE_SUFFIX] = scale.half()
        else:
            out[name] = tensor.half()
    return out


def decode_state(
    stored: Mapping[str, Tensor], reference: Mapping[str, Tensor]
) -> dict[str, Tensor]:
    """Inverse of encode_state, producing tensors with the dtypes of `reference`."""
    state: dict[str, Tensor] = {}
    for name, ref in reference.items():
        if name not in stored:
            raise CheckpointError(f"weights are missing tensor {name!r}")
        value = stored[name]
        if tuple(value.shape) != tuple(ref.shape):
            raise CheckpointError(
                f"tensor {name!r} has shape {tuple(value.shape)}, model expects {tuple(ref.shape)}"
            )
        if value.dtype == torch.int8 and ref.is_floating_point():
            scale = stored.get(name + _SCALE_SUFFIX)
            if scale is None:
                raise CheckpointError(f"quantised tensor {name!r} has no scale")
            value = value.float() * scale.float()
        state[name] = value.to(ref.dtype)
    expected = set(reference) | {n + _SCALE_SUFFIX for n in reference}
    extra = sorted(set(stored) - expected)
    if extra:
        raise CheckpointError(f"weights hold tensors the model lacks: {', '.join(extra[:5])}")
    return state


def roundtrip(model: RDModel, storage: str) -> RDModel:
    """Apply the storage's precision loss to `model` in place (what save→load would give)."""
    state = model.state_dict()
    model.load_state_dict(decode_state(encode_state(state, storage), state))
    return model


def save_checkpoint(
    model: RDModel,
    directory: str | Path,
    thresholds: Mapping[str, float] | None = None,
    storage: str = "int8",
    metrics: Mapping[str, Any] | None = None,
    extra: Mapping[str, Any] | None = None,
) -> CheckpointConfig:
    """Write weights.pt + config.json (+ metrics.json) into `directory` (created if needed)."""
    path = Path(directory)
    path.mkdir(parents=True, exist_ok=True)
    config = CheckpointConfig(
        variant=model.variant,
        model=model.config,
        thresholds=dict(thresholds or {}),
        storage=storage,
        extra=dict(extra or {}),
    )
    stored = encode_state(model.state_dict(), storage)
    atomic_write(path / WEIGHTS_FILE, lambda handle: torch.save(stored, handle))
    write_json(path / CONFIG_FILE, config.to_dict())
    if metrics is not None:
        write_json(path / METRICS_FILE, dict(metrics))
    return config


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    atomic_write_bytes(path, (json.dumps(data, indent=2, sort_keys=True) + "\n").encode())


def read_config(directory: str | Path) -> CheckpointConfig:
    """Parse and validate config.json of a checkpoint directory."""
    path = Path(directory) / CONFIG_FILE
    try:
        data = json.loads(path.read_text())
    except FileNotFoundError:
        raise CheckpointError(f"no {CONFIG_FILE} in {Path(directory)}") from None
    except json.JSONDecodeError as error:
        raise CheckpointError(f"{path} is not valid JSON: {error}") from None
    version = data.get("format_version")
    if version != FORMAT_VERSION:
        raise CheckpointError(
            f"{path}: format_version {version!r}, this code reads format_version {FORMAT_VERSION}"
        )
    for key in ("variant", "model", "storage"):
        if key not in data:
            raise CheckpointError(f"{path}: missing key {key!r}")
    try:
        model_config = ModelConfig.from_dict(data["model"])
    except (TypeError, ValueError) as error:
        raise CheckpointError(f"{path}: incompatible model config: {error}") from None
    if data["storage"] not in STORAGES:
        raise CheckpointError(f"{path}: unknown storage {data['storage']!r}")
    return CheckpointConfig(
        variant=data["variant"],
        model=model_config,
        thresholds={str(k): float(v) for k, v in data.get("thresholds", {}).items()},
        storage=data["storage"],
        format_version=version,
        extra=dict(data.get("extra", {})),
    )


def load_checkpoint(
    directory: str | Path,
    variant: str | None = None,
    expected_config: ModelConfig | None = None,
    device: str | torch.device = "cpu",
) -> LoadedCheckpoint:
    """Load a checkpoint, refusing another variant, another ModelConfig or an older format.

    The model is returned in eval mode on `device`.
    """
    config = read_config(directory)
    if variant is not None and config.variant != variant:
        raise CheckpointError(
            f"checkpoint {Path(directory)} holds variant {config.variant!r}, requested {variant!r}"
        )
    if expected_config is not None and expected_config != config.model:
        differences = "; ".join(expected_config.differences(config.model))
        raise CheckpointError(
            f"checkpoint {Path(directory)} has an incompatible model config (requested vs "
            f"stored): {differences}"
        )
    stored = load_tensors(Path(directory) / WEIGHTS_FILE)
    try:
        model = RDModel(config.model, config.variant)
    except ValueError as error:
        raise CheckpointError(f"checkpoint {Path(directory)}: {error}") from None
    model.load_state_dict(decode_state(stored, model.state_dict()))
    return LoadedCheckpoint(model=model.to(device).eval(), config=config)


def load_tensors(path: Path) -> dict[str, Tensor]:
    """torch.load(weights_only=True) of a flat dict of tensors; anything else is refused."""
    try:
        data = torch.load(path, map_location="cpu", weights_only=True)
    except FileNotFoundError:
        raise CheckpointError(f"no weights file {path}") from None
    except (pickle.UnpicklingError, RuntimeError, EOFError) as error:
        raise CheckpointError(
            f"{path} is not a plain tensor file (refusing to unpickle objects): "
            f"{str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__}"
        ) from None
    if not isinstance(data, dict) or not all(
        isinstance(k, str) and isinstance(v, Tensor) for k, v in data.items()
    ):
        raise CheckpointError(f"{path} must hold a dict of str -> Tensor")
    return data


def save_side_decoder(
    decoder: nn.Module,
    config: Any,
    directory: str | Path,
    files: tuple[str, str],
    training: Mapping[str, Any],
) -> None:
    """Write a decoder trained beside a checkpoint (extent, interpenetration): its float32
    weights to files[0] and its config (a dataclass) with `training` (how it was trained, its
    held-out figures) to files[1], in the checkpoint's folder."""
    directory = Path(directory)
    torch.save({k: v.detach().cpu() for k, v in decoder.state_dict().items()}, directory / files[0])
    data = {**asdict(config), "training": dict(training)}
    (directory / files[1]).write_text(json.dumps(data, indent=2) + "\n")


def read_side_config(directory: str | Path, name: str, missing: str) -> dict[str, Any]:
    """A side decoder's config file `name` in a checkpoint's folder; CheckpointError saying
    `missing` (what it is and how to train one) when there is none."""
    path = Path(directory) / name
    if not path.exists():
        raise CheckpointError(f"{directory} has no {missing}")
    data: dict[str, Any] = json.loads(path.read_text())
    return data
