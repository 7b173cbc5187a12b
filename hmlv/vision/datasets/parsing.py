"""Parsing of the generators' command-line values (sizes, lists); errors are ConfigError."""

from __future__ import annotations

import re

from hmlv.errors import ConfigError

__all__ = ["parse_size", "parse_names", "parse_numbers"]


def parse_size(text: str) -> tuple[int, int]:
    """Parse ``WIDTHxHEIGHT`` (``640x480``) into ``(width, height)``."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if not match:
        raise ConfigError(f"bad size '{text}' (expected WIDTHxHEIGHT, e.g. 640x480)")
    return int(match.group(1)), int(match.group(2))


def parse_names(text: str) -> tuple[str, ...]:
    """Parse a comma-separated list of names (``square,triangle``)."""
    names = tuple(part.strip() for part in text.split(",") if part.strip())
    if not names:
        raise ConfigError(f"empty list '{text}'")
    return names


def parse_numbers(text: str) -> tuple[float, ...]:
    """Parse a comma-separated list of numbers (``0,30,45``)."""
    values = []
    for part in parse_names(text):
        try:
            values.append(float(part))
        except ValueError:
            raise ConfigError(f"'{part}' in '{text}' is not a number") from None
    return tuple(values)
