"""A non-editable install must carry every module and data file hmlv reads at run time."""

from __future__ import annotations

import fnmatch
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
PACKAGE = REPO / "hmlv"

#: the package-data patterns of setup.py, for files under hmlv/
DATA_PATTERNS = ("*/*.lark", "*/presets/*.json", "**/*.lark", "**/*.json", "**/*.pov", "**/*.inc")


def test_every_folder_with_modules_is_a_package():
    missing = [str(d.relative_to(REPO)) for d in PACKAGE.rglob("*")
               if d.is_dir() and d.name != "__pycache__" and any(d.glob("*.py"))
               and not (d / "__init__.py").exists()]
    assert missing == [], f"folders that setuptools would leave out of a wheel: {missing}"


def test_every_data_file_is_declared_package_data():
    data = [p for p in PACKAGE.rglob("*") if p.is_file() and "__pycache__" not in p.parts
            and p.suffix not in {".py", ".pyc"}]
    undeclared = [str(p.relative_to(REPO)) for p in data
                  if not any(fnmatch.fnmatch(str(p.relative_to(PACKAGE)), pattern)
                             for pattern in DATA_PATTERNS)]
    assert data and undeclared == []


def test_setup_py_declares_the_same_patterns():
    text = (REPO / "setup.py").read_text()
    for pattern in DATA_PATTERNS:
        assert f'"{pattern}"' in text
    assert '"hmlv.mln_files": "mln_files"' in text
