"""Packaging glue that pyproject.toml cannot express: ship ``mln_files/`` as ``hmlv.mln_files``.

The thesis rule tables live at the top of the repository (``mln_files/``), where users read and edit
them; an installed hmlv finds them as package data of ``hmlv.mln_files``.
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["hmlv", "hmlv.*"]) + ["hmlv.mln_files"],
    package_dir={"hmlv.mln_files": "mln_files"},
    package_data={
        "hmlv": ["*/*.lark", "*/presets/*.json", "**/*.lark", "**/*.json", "**/*.pov", "**/*.inc"],
        "hmlv.mln_files": ["*.md", "*/*.mln", "*/*.json"],
    },
)
