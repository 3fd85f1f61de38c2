"""One registry type for the extension points (proposers, methods, optimisers): names →
entries, a duplicate refused, an unknown name answered with the known ones, and entries from
other installed packages found through Python entry points (``[project.entry-points."GROUP"]``
in their pyproject, as pytest finds its plugins). A plugin that fails to load, or takes a name
already registered, is skipped and said in one line (`plugin_errors`); the built-ins keep
working."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from importlib.metadata import entry_points
from typing import Generic, TypeVar

T = TypeVar("T")

#: One line per plugin that could not be registered, in the order they were met.
_PLUGIN_ERRORS: list[str] = []


def plugin_errors() -> tuple[str, ...]:
    return tuple(_PLUGIN_ERRORS)


def named_instance(kind: type[T], label: str) -> Callable[[str, object], T]:
    """The `adapt` of a registry of records that carry their own `name` (methods, suites): the
    loaded object must be a `kind` (`label` names that type in the error) of the entry point's
    name."""

    def adapt(name: str, loaded: object) -> T:
        if not isinstance(loaded, kind):
            raise TypeError(f"{loaded!r} is not a {label}")
        own = getattr(loaded, "name", None)
        if own != name:
            raise ValueError(
                f"the entry point is {name!r} but the {kind.__name__.lower()} is {own!r}"
            )
        return loaded

    return adapt


class Registry(Generic[T]):
    """`what` names the kind of entry in errors ("optimiser", "method"); `group`, the entry-point
    group whose plugins are loaded on first use, each made into an entry by `adapt(name,
    loaded object)` (a ValueError or TypeError there skips the plugin)."""

    def __init__(
        self,
        what: str,
        group: str | None = None,
        adapt: Callable[[str, object], T] | None = None,
    ) -> None:
        self.what = what
        self.group = group
        self._adapt = adapt
        self._entries: dict[str, T] = {}
        self._plugins_loaded = group is None

    def add(self, name: str, entry: T) -> T:
        if name in self._entries:
            raise ValueError(f"{self.what} {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def get(self, name: str) -> T:
        self._load_plugins()
        entry = self._entries.get(name)
        if entry is None:
            known = ", ".join(self._entries)
            raise ValueError(f"unknown {self.what} {name!r}; known: {known}")
        return entry

    def names(self) -> tuple[str, ...]:
        self._load_plugins()
        return tuple(self._entries)

    def __contains__(self, name: object) -> bool:
        self._load_plugins()
        return name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def _load_plugins(self) -> None:
        if self._plugins_loaded:
            return
        self._plugins_loaded = True  # once, even when one fails
        assert self.group is not None and self._adapt is not None
        for point in entry_points(group=self.group):
            package = point.dist.name if point.dist is not None else "an unknown package"
            where = f"{self.what} plugin {point.name!r} ({point.value}, from {package})"
            try:
                self.add(point.name, self._adapt(point.name, point.load()))
            except Exception as error:  # a broken plugin must not break the built-ins
                text = " ".join(str(error).split()) or type(error).__name__
                _PLUGIN_ERRORS.append(f"{where}: {text}; skipped")
