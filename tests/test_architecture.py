"""House rules of the layout: lower rooms never import higher ones; only cli.py prints."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "hmlv"

#: room -> rooms it must never import
FORBIDDEN = {
    "lang": {"infer", "learn", "vision", "hierarchy", "experiments", "cli"},
    "ground": {"infer", "learn", "vision", "hierarchy", "experiments", "cli"},
    "infer": {"learn", "vision", "hierarchy", "experiments", "cli"},
    "learn": {"vision", "hierarchy", "experiments", "cli"},
    "vision": {"lang", "ground", "infer", "learn", "hierarchy", "experiments", "cli"},
    "hierarchy": {"experiments", "cli"},
    "experiments": {"cli"},
}


def modules(room: str):
    return sorted((PACKAGE / room).rglob("*.py"))


def imported_rooms(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return {n.split(".")[1] for n in names if n.startswith("hmlv.") and n.count(".") >= 1}


@pytest.mark.parametrize("room", sorted(FORBIDDEN))
def test_room_imports_only_lower_rooms(room):
    bad = {str(p.relative_to(PACKAGE)): sorted(imported_rooms(p) & FORBIDDEN[room])
           for p in modules(room)}
    assert {k: v for k, v in bad.items() if v} == {}


def test_only_cli_prints_or_exits():
    offenders = []
    for path in PACKAGE.rglob("*.py"):
        if path.name == "cli.py":
            continue
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Call):
                func = node.func
                name = func.id if isinstance(func, ast.Name) else (
                    f"{getattr(func.value, 'id', '')}.{func.attr}"
                    if isinstance(func, ast.Attribute) else "")
                if name in {"print", "exit", "sys.exit", "os._exit", "quit"}:
                    offenders.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {name}")
    assert offenders == []
