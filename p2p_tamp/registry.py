"""One registry type for the extension points (optimisers, methods, …): names → entries, filled
once at import, a duplicate refused, an unknown name answered with the known ones."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Generic, TypeVar

T = TypeVar("T")


class Registry(Generic[T]):
    """`what` names the kind of entry in errors ("optimiser", "method")."""

    def __init__(self, what: str) -> None:
        self.what = what
        self._entries: dict[str, T] = {}

    def add(self, name: str, entry: T) -> T:
        if name in self._entries:
            raise ValueError(f"{self.what} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def get(self, name: str) -> T:
        entry = self._entries.get(name)
        if entry is None:
            known = ", ".join(self._entries)
            raise ValueError(f"unknown {self.what} {name!r}; known: {known}")
        return entry

    def names(self) -> tuple[str, ...]:
        return tuple(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)
