"""One registry type for agents, planners and models: names to factories with their configs."""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

from fml.settings import ConfigError, apply_overrides

T = TypeVar("T")


class UnknownNameError(ValueError):
    """A name that is not in a registry; the message lists the accepted names."""


@dataclass(frozen=True)
class Entry(Generic[T]):
    """One registered item."""

    name: str
    """Registry name (what params files and ``--set`` use)."""
    factory: Callable[..., T]
    """Builds the item; the call's signature depends on the registry."""
    config_cls: type
    """Frozen dataclass of the item's hyperparameters."""
    description: str
    """One line for listings."""
    meta: Mapping[str, Any] = field(default_factory=dict)
    """Registry-specific facts (e.g. which action spaces an agent supports)."""
    configure: Callable[..., Any] | None = None
    """Optional custom ``(params, space) -> config`` (default: overrides on ``config_cls()``);
    ``space`` is the task's action-space kind (``"discrete"``, ``"box"``) where known, else
    None (a preset may differ by it)."""

    def make_config(self, params: Mapping[str, Any] | None = None, space: str | None = None) -> Any:
        """The item's config with ``params`` applied; unknown keys raise naming the key.
        ``space``: the action-space kind of the task it will act in, where known."""
        if self.configure is not None:
            return self.configure(dict(params or {}), space)
        return apply_overrides(self.config_cls(), params, where=f"{self.name}")


class Registry(Generic[T]):
    """Named entries of one kind (``kind`` is used in error messages)."""

    def __init__(self, kind: str):
        self.kind = kind
        self._entries: dict[str, Entry[T]] = {}

    def register(
        self,
        name: str,
        factory: Callable[..., T],
        config_cls: type,
        description: str,
        configure: Callable[[Mapping[str, Any]], Any] | None = None,
        **meta: Any,
    ) -> Entry[T]:
        if name in self._entries:
            raise ValueError(f"{self.kind} {name!r} is registered twice")
        entry = Entry(name, factory, config_cls, description, meta, configure)
        self._entries[name] = entry
        return entry

    def get(self, name: str) -> Entry[T]:
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            close = difflib.get_close_matches(str(name), list(self._entries), n=1)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise UnknownNameError(
                f"unknown {self.kind} {name!r}{hint}; accepted: {', '.join(self.names())}"
            ) from None

    def names(self) -> list[str]:
        return list(self._entries)

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __iter__(self) -> Iterator[Entry[T]]:
        return iter(self._entries.values())


__all__ = ["ConfigError", "Entry", "Registry", "UnknownNameError"]
