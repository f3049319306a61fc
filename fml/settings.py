"""Frozen-dataclass configs: field docs, and overrides checked against the fields.

Every agent, model and planner keeps its hyperparameters in one frozen dataclass with a docstring
under each field (cleanrl style). This module reads those docstrings for listings and applies
overrides from the CLI (``--set key=value``) or params files, rejecting unknown keys by name.
"""

from __future__ import annotations

import ast
import dataclasses
import difflib
import hashlib
import inspect
import json
import textwrap
import types
import typing
from collections.abc import Mapping
from functools import cache
from typing import Any, TypeVar

import yaml

C = TypeVar("C")

IDENTITY = "identity"
"""Key of a dataclass field's metadata saying how the field enters a run's identity."""


def implementation(default: Any) -> Any:
    """A field that changes how a result is computed, never the result (a builder, a kernel, a
    thread count): it is left out of a run's identity (:func:`identity`)."""
    return dataclasses.field(default=default, metadata={IDENTITY: "never"})


def added(default: Any) -> Any:
    """A result-affecting field added after runs were stored: it enters a run's identity only
    when it differs from ``default``, so runs stored before it existed keep their identity."""
    return dataclasses.field(default=default, metadata={IDENTITY: "unless_default"})


class ConfigError(ValueError):
    """A bad configuration value or key; the message names the key."""


@cache
def field_docs(cls: type) -> dict[str, str]:
    """The docstring written under each field of dataclass ``cls`` (and its bases)."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        try:
            source = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        body = ast.parse(source).body[0].body  # type: ignore[attr-defined]
        for prev, node in zip(body, body[1:], strict=False):
            if (
                isinstance(prev, ast.AnnAssign)
                and isinstance(prev.target, ast.Name)
                and isinstance(node, ast.Expr)
                and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)
            ):
                docs[prev.target.id] = " ".join(node.value.value.split())
    return docs


def describe(cls: type) -> list[tuple[str, str, Any, str]]:
    """``(name, type, default, doc)`` for every field of dataclass ``cls``."""
    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    rows = []
    for f in dataclasses.fields(cls):
        default = f.default if f.default is not dataclasses.MISSING else None
        if f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        rows.append((f.name, _type_name(hints.get(f.name, Any)), default, docs.get(f.name, "")))
    return rows


def _type_name(tp: Any) -> str:
    if isinstance(tp, type):
        return tp.__name__
    return str(tp).replace("typing.", "")


def parse_value(text: str) -> Any:
    """Parse a CLI value the way YAML would (``20`` -> int, ``0.7`` -> float, ``true`` -> bool)."""
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parse_assignments(items: list[str] | None) -> dict[str, Any]:
    """Parse ``["key=value", ...]`` (from repeated ``--set``) into a dict."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if not key:
            raise ConfigError(f"--set expects KEY=VALUE, got {item!r}")
        out[key] = parse_value(value)
    return out


def _coerce(value: Any, tp: Any, key: str, where: str) -> Any:
    """Check ``value`` against type hint ``tp``; ints are accepted for floats."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        errors = []
        for arm in typing.get_args(tp):
            try:
                return _coerce(value, arm, key, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(f"{where}: {key}={value!r} does not fit {_type_name(tp)}")
    if origin is typing.Literal:
        allowed = typing.get_args(tp)
        if value in allowed:
            return value
        raise ConfigError(f"{where}: {key}={value!r} is not one of {list(allowed)}")
    if tp is type(None):
        if value is None:
            return None
        raise ConfigError(f"{where}: {key} must be None, got {value!r}")
    if origin in (tuple, list):
        if not isinstance(value, list | tuple):
            raise ConfigError(f"{where}: {key} must be a list, got {value!r}")
        args = typing.get_args(tp)
        arm = args[0] if args else Any
        items = [_coerce(v, arm, key, where) for v in value]
        return tuple(items) if origin is tuple else items
    if origin is dict or tp is dict:
        if not isinstance(value, Mapping):
            raise ConfigError(f"{where}: {key} must be a mapping, got {value!r}")
        return dict(value)
    if tp is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: {key} must be true or false, got {value!r}")
    if tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        raise ConfigError(f"{where}: {key} must be an integer, got {value!r}")
    if tp is float:
        if isinstance(value, int | float) and not isinstance(value, bool):
            return float(value)
        raise ConfigError(f"{where}: {key} must be a number, got {value!r}")
    if tp is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{where}: {key} must be a string, got {value!r}")
    return value


def unknown_key_error(key: str, accepted: list[str], where: str) -> ConfigError:
    """An error for an unknown key, with the closest accepted name when there is one."""
    close = difflib.get_close_matches(key, accepted, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return ConfigError(
        f"{where}: unknown parameter {key!r}{hint}; accepted: {', '.join(sorted(accepted))}"
    )


def apply_overrides(config: C, overrides: Mapping[str, Any] | None, where: str = "config") -> C:
    """A copy of frozen dataclass ``config`` with ``overrides`` applied and type-checked.

    Raises :class:`ConfigError` naming the key for unknown keys and values of the wrong type.
    The dataclass's own ``__post_init__`` validation then runs on the result.
    """
    if not overrides:
        return config
    cls = type(config)
    hints = typing.get_type_hints(cls)
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    clean: dict[str, Any] = {}
    for key, value in overrides.items():
        if key not in names:
            raise unknown_key_error(key, names, where)
        clean[key] = _coerce(value, hints[key], key, where)
    try:
        return dataclasses.replace(config, **clean)  # type: ignore[type-var]
    except (ValueError, TypeError) as exc:
        raise ConfigError(f"{where}: {exc}") from exc


def as_dict(config: Any) -> dict[str, Any]:
    """A plain, YAML/JSON-friendly dict of a dataclass config."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        v = getattr(config, f.name)
        if dataclasses.is_dataclass(v):
            v = as_dict(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def _default_of(f: dataclasses.Field) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def _plain(v: Any) -> Any:
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return identity(v)
    if isinstance(v, tuple | list):
        return [_plain(x) for x in v]
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    return v


def identity(config: Any) -> dict[str, Any]:
    """The result-affecting content of a dataclass config, as a plain dict.

    Every field enters by name and value (nested configs recursively), except fields declared
    with :func:`implementation` (never) and with :func:`added` (only when not at their default).
    """
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        rule = f.metadata.get(IDENTITY, "always")
        v = getattr(config, f.name)
        if rule == "never":
            continue
        if rule == "unless_default" and v == _default_of(f):
            continue
        out[f.name] = _plain(v)
    return out


def digest(payload: Mapping[str, Any], length: int = 16) -> str:
    """A short, stable hash of a JSON-able mapping (keys sorted)."""
    blob = json.dumps(payload, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:length]


def restore_fields(obj: Any, state: dict[str, Any]) -> None:
    """``__setstate__`` of a frozen config dataclass: restore ``state`` (a pickle's) and give
    every field it lacks (one added after the pickle was written, e.g. by :func:`added`) its
    default, so that a checkpoint written by an earlier version resumes."""
    import dataclasses

    for f in dataclasses.fields(obj):
        if f.name not in state:
            if f.default is not dataclasses.MISSING:
                state[f.name] = f.default
            elif f.default_factory is not dataclasses.MISSING:
                state[f.name] = f.default_factory()
    for k, v in state.items():
        object.__setattr__(obj, k, v)
