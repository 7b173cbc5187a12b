"""Editable copies of a bundled model, for tests that break its manifest on purpose."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from pathlib import Path

from hmlv.hierarchy.manifest import default_model_dir


def copy_model(tmp_path: Path, name: str) -> Path:
    """A copy of bundled model ``name`` (its directory under ``mln_files/``) in ``tmp_path``."""
    target = tmp_path / name
    shutil.copytree(default_model_dir() / name, target)
    return target


def edit_manifest(model: Path, change: Callable[[dict], None]) -> None:
    """Rewrite ``model/manifest.json`` after ``change`` edits its parsed JSON in place."""
    path = model / "manifest.json"
    data = json.loads(path.read_text())
    change(data)
    path.write_text(json.dumps(data, indent=1))
