"""The one-way imports of the architecture, read from the source with ``ast`` (nothing is
imported, so a module that would pull in a forbidden package cannot hide it behind a lazy
import inside a function: those are read too).

- ``sitl_mock`` knows no controller: from ``swarmctl`` only ``wire``, ``world``, ``mission``
  and ``errors``.
- ``swarmctl/wire`` is neutral wire code both sides share: nothing else from ``swarmctl`` but
  ``errors``.
- ``swarmctl/planning`` is pure: no asyncio (nor ``async def``/``await``), no MAVLink, no
  ``fleet``/``flight``; also not through the ``swarmctl`` modules it imports.
- ``swarmctl/fleet`` knows no planner.
"""

from __future__ import annotations

import ast
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGES = ("swarmctl", "sitl_mock")
ASYNC_OR_MAVLINK = ("asyncio", "anyio", "trio", "pymavlink", "mavsdk", "grpc")


@dataclass(frozen=True)
class Rule:
    """Modules under ``package`` may import from ``swarmctl`` only ``allowed`` (None: any) and
    never ``forbidden``; ``pure`` also forbids async syntax and forbidden imports reached
    through the ``swarmctl`` modules they import."""

    package: str
    allowed: tuple[str, ...] | None = None
    forbidden: tuple[str, ...] = ()
    pure: bool = False


RULES = (
    Rule(
        "sitl_mock",
        allowed=("swarmctl.wire", "swarmctl.world", "swarmctl.mission", "swarmctl.errors"),
    ),
    Rule("swarmctl.wire", allowed=("swarmctl.wire", "swarmctl.errors")),
    Rule(
        "swarmctl.planning",
        forbidden=(*ASYNC_OR_MAVLINK, "swarmctl.fleet", "swarmctl.flight"),
        pure=True,
    ),
    Rule("swarmctl.fleet", forbidden=("swarmctl.planning",)),
)


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


def imports_of(source: str, module: str, is_package: bool) -> Iterator[tuple[int, str]]:
    """(line, dotted name) of every import in ``source``; ``from a import b`` gives ``a.b``
    (b may be a module or a name in ``a``), relative imports resolved against ``module``."""
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = module.split(".")
                keep = len(parts) - node.level + (1 if is_package else 0)
                base = ".".join(parts[:keep] + ([base] if base else []))
            for alias in node.names:
                yield node.lineno, base if alias.name == "*" else f"{base}.{alias.name}"


def async_syntax(source: str) -> Iterator[int]:
    """Lines with ``async def``, ``await``, ``async for`` or ``async with``."""
    kinds = (ast.AsyncFunctionDef, ast.Await, ast.AsyncFor, ast.AsyncWith)
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, kinds):
            yield node.lineno


def direct_violations(rule: Rule, module: str, source: str, is_package: bool = False) -> list[str]:
    """What ``source`` (the text of ``module``) does against ``rule``, one line each."""
    out = []
    for line, name in imports_of(source, module, is_package):
        if any(_under(name, f) for f in rule.forbidden):
            out.append(f"{module}:{line} imports {name}")
        elif (
            rule.allowed is not None
            and _under(name, "swarmctl")
            and not any(_under(name, a) for a in rule.allowed)
        ):
            out.append(f"{module}:{line} imports {name} (allowed: {', '.join(rule.allowed)})")
    if rule.pure:
        out += [f"{module}:{line} uses async syntax" for line in async_syntax(source)]
    return out


def _modules() -> dict[str, Path]:
    found = {}
    for package in PACKAGES:
        for path in sorted((REPO / package).rglob("*.py")):
            parts = list(path.relative_to(REPO).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            found[".".join(parts)] = path
    return found


MODULES = _modules()


def _is_package(module: str) -> bool:
    return MODULES[module].name == "__init__.py"


def _own_module(name: str) -> str | None:
    """The longest prefix of ``name`` that is one of our modules (``a.b.Name`` -> ``a.b``)."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in MODULES:
            return candidate
        parts.pop()
    return None


def reached_violations(rule: Rule, module: str) -> list[str]:
    """Forbidden imports reached from ``module`` through our own modules (chain shown)."""
    seen = {module}
    todo = [(module, [module])]
    out = []
    while todo:
        current, chain = todo.pop()
        source = MODULES[current].read_text(encoding="utf-8")
        for _line, name in imports_of(source, current, _is_package(current)):
            if current != module and any(_under(name, f) for f in rule.forbidden):
                out.append(f"{' -> '.join(chain)} imports {name}")
            target = _own_module(name)
            if target is not None and target not in seen:
                seen.add(target)
                todo.append((target, [*chain, target]))
    return out


def _checked(rule: Rule) -> list[str]:
    return [m for m in MODULES if _under(m, rule.package)]


@pytest.mark.parametrize("rule", RULES, ids=[r.package for r in RULES])
def test_every_module_keeps_the_import_rules(rule: Rule) -> None:
    modules = _checked(rule)
    assert modules, f"no module under {rule.package}: the rule checks nothing"
    found = []
    for module in modules:
        source = MODULES[module].read_text(encoding="utf-8")
        found += direct_violations(rule, module, source, _is_package(module))
        if rule.pure:
            found += reached_violations(rule, module)
    assert found == [], "\n".join(found)


_RULE = {r.package: r for r in RULES}


@pytest.mark.parametrize(
    ("package", "module", "source", "expected"),
    [
        ("sitl_mock", "sitl_mock.x", "from swarmctl.fleet.link import Link", "swarmctl.fleet"),
        ("sitl_mock", "sitl_mock.x", "def f():\n    import swarmctl.flight.loop", "flight"),
        ("sitl_mock", "sitl_mock.x", "from swarmctl import planning", "swarmctl.planning"),
        ("swarmctl.wire", "swarmctl.wire.x", "from ..fleet import link", "swarmctl.fleet.link"),
        ("swarmctl.wire", "swarmctl.wire.x", "from swarmctl.mission import Mission", "mission"),
        ("swarmctl.planning", "swarmctl.planning.x", "import asyncio", "asyncio"),
        ("swarmctl.planning", "swarmctl.planning.x", "from pymavlink import mavutil", "pymavlink"),
        ("swarmctl.planning", "swarmctl.planning.x", "import mavsdk", "mavsdk"),
        ("swarmctl.planning", "swarmctl.planning.x", "from swarmctl.flight import loop", "flight"),
        ("swarmctl.planning", "swarmctl.planning.x", "from ..fleet import fleet", "fleet"),
        ("swarmctl.planning", "swarmctl.planning.x", "async def f():\n    pass", "async"),
        ("swarmctl.fleet", "swarmctl.fleet.x", "from swarmctl.planning import engine", "planning"),
        ("swarmctl.fleet", "swarmctl.fleet.x", "from ..planning.engine import Engine", "planning"),
    ],
)
def test_the_checker_catches_a_violation(
    package: str, module: str, source: str, expected: str
) -> None:
    found = direct_violations(_RULE[package], module, source)
    assert len(found) == 1 and expected in found[0], found


@pytest.mark.parametrize(
    ("package", "module", "source"),
    [
        ("sitl_mock", "sitl_mock.x", "from swarmctl.wire.grid import Cell\nimport asyncio"),
        ("sitl_mock", "sitl_mock.x", "from swarmctl.errors import UserError"),
        ("swarmctl.wire", "swarmctl.wire.x", "from .grid import Cell\nfrom ..errors import E"),
        ("swarmctl.planning", "swarmctl.planning.x", "import numpy\nfrom .engine import Engine"),
        ("swarmctl.fleet", "swarmctl.fleet.x", "import asyncio\nfrom ..wire import signing"),
    ],
)
def test_the_checker_passes_what_the_rules_allow(package: str, module: str, source: str) -> None:
    assert direct_violations(_RULE[package], module, source) == []


def test_the_reach_check_follows_our_own_imports() -> None:
    """Planning reaches numpy only through its own and the wire modules: forbidding numpy shows
    the chain is followed beyond the module itself (so a hidden asyncio would be found)."""
    rule = Rule("swarmctl.planning", forbidden=("numpy",), pure=True)
    found = reached_violations(rule, "swarmctl.planning.engine")
    assert any(" -> swarmctl.wire." in chain for chain in found), found
