"""Planner parameters from a mission's ``planner.params`` mapping, with one-line user errors."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, TypeVar

from swarmctl.errors import UserError

P = TypeVar("P")

_CASTS = {"int": int, "float": float, "str": str, "bool": bool}


def require(ok: bool, key: str, problem: str) -> None:
    """Raise the user error for an invalid ``planner.params.<key>``."""
    if not ok:
        raise UserError(f"planner.params.{key}: {problem}")


def _coerce(key: str, type_name: str, value: Any) -> Any:
    optional = type_name.endswith("| None")
    base = type_name.replace("| None", "").strip()
    if value is None and optional:
        return None
    cast = _CASTS.get(base)
    if cast is None:
        return value
    if base == "bool":
        require(isinstance(value, bool), key, f"expected true or false, got {value!r}")
        return value
    if base == "str":
        require(isinstance(value, str), key, f"expected a string, got {value!r}")
        return value
    ok = isinstance(value, int | float) and not isinstance(value, bool)
    if base == "int":
        ok = ok and float(value).is_integer()
    require(ok, key, f"expected {'an integer' if base == 'int' else 'a number'}, got {value!r}")
    return cast(value)


def parse_params(cls: type[P], params: Mapping[str, Any] | None) -> P:
    """Build the parameter dataclass ``cls`` from ``params``; unknown keys, wrong types and
    values the dataclass rejects (via :func:`require`) raise :class:`UserError`."""
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    params = dict(params or {})
    for key in params:
        if key not in fields:
            valid = ", ".join(sorted(fields)) or "none"
            raise UserError(f"planner.params.{key}: unknown parameter (valid: {valid})")
    values = {k: _coerce(k, str(fields[k].type), v) for k, v in params.items()}
    return cls(**values)
