"""Training a small decoder on a frozen checkpoint's precomputed samples: the extent and
interpenetration decoders (`training.extent`, `training.interpenetration`) share this loop."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TextIO, TypeVar

import torch
from torch import Tensor, nn

from p2p_tamp.progress import ProgressBar

Decoder = TypeVar("Decoder", bound=nn.Module)


@dataclass(frozen=True)
class HeadTrainConfig:
    """Adam at `lr`, cosine-annealed over `epochs` of minibatches of `batch_size` samples;
    `seed` fixes the initial weights and the order; `hidden`: the decoder's layer widths."""

    epochs: int = 40
    batch_size: int = 256
    lr: float = 1e-3
    seed: int = 0
    hidden: tuple[int, ...] = (128, 128)

    def __post_init__(self) -> None:
        if self.epochs < 1 or self.batch_size < 1 or not self.lr > 0:
            raise ValueError(
                f"epochs and batch_size must be ≥ 1 and lr > 0, got {self.epochs}, "
                f"{self.batch_size}, {self.lr}"
            )


def fit(
    make: Callable[[], Decoder],
    loss: Callable[[Decoder, Tensor], Tensor],
    samples: int,
    config: HeadTrainConfig,
    what: str,
    stream: TextIO | None = None,
) -> tuple[Decoder, list[float], float]:
    """A decoder from `make()` (seeded by `config.seed`) trained on `samples` samples,
    `loss(decoder, rows)` the loss of the samples `rows`, in eval mode; the mean loss of every
    epoch; the seconds it took."""
    torch.manual_seed(config.seed)
    decoder = make()
    start = time.perf_counter()
    generator = torch.Generator().manual_seed(config.seed)
    optimiser = torch.optim.Adam(decoder.parameters(), lr=config.lr)
    steps = math.ceil(samples / config.batch_size)
    schedule = torch.optim.lr_scheduler.CosineAnnealingLR(optimiser, config.epochs * steps)
    progress = ProgressBar(config.epochs, f"training the {what}", stream)
    history = []
    for epoch in range(config.epochs):
        decoder.train()
        order = torch.randperm(samples, generator=generator)
        total = 0.0
        for i in range(steps):
            value = loss(decoder, order[i * config.batch_size : (i + 1) * config.batch_size])
            optimiser.zero_grad()
            value.backward()
            optimiser.step()
            schedule.step()
            total += value.item()
        history.append(round(total / steps, 6))
        progress.update(epoch + 1, f"loss {history[-1]:.5f}")
    decoder.eval()
    return decoder, history, time.perf_counter() - start
