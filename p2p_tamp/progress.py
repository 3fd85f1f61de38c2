"""A one-line progress bar on a text stream, for long jobs (generation, training, evaluation)."""

from __future__ import annotations

import time
from typing import TextIO


class ProgressBar:
    """`[#####.....] done/total message  elapsed, eta` redrawn in place; silent when stream is None."""

    def __init__(self, total: int, label: str, stream: TextIO | None, width: int = 30) -> None:
        self.total, self.label, self.stream, self.width = total, label, stream, width
        self.start = time.perf_counter()

    def update(self, done: int, message: str = "") -> None:
        if self.stream is None:
            return
        filled = int(self.width * min(done, self.total) / max(self.total, 1))
        elapsed = time.perf_counter() - self.start
        eta = elapsed / done * (self.total - done) if done else 0.0
        bar = "#" * filled + "." * (self.width - filled)
        self.stream.write(
            f"\r{self.label} [{bar}] {done}/{self.total} {message} {elapsed:.0f}s, eta {eta:.0f}s "
        )
        if done >= self.total:
            self.stream.write("\n")
        self.stream.flush()
