"""Tables: the evaluation table on stdout, markdown tables, CSV files, atomic writes."""

from __future__ import annotations

import csv
import io
import math
import os
from collections.abc import Sequence
from pathlib import Path

from hmlv import _io

from .metrics import Evaluation

__all__ = ["evaluation_table", "markdown_table", "csv_text", "fmt", "write_text", "versus",
           "write_bytes"]


def fmt(value, digits: int = 2) -> str:
    """A number for a table: ``–`` for None/NaN, integers plain, floats to ``digits``."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _aligned(header: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) if rows else len(str(h))
              for i, h in enumerate(header)]
    lines = ["  ".join(str(h).ljust(w) if i == 0 else str(h).rjust(w)
                       for i, (h, w) in enumerate(zip(header, widths, strict=True)))]
    for row in rows:
        lines.append("  ".join(str(c).ljust(w) if i == 0 else str(c).rjust(w)
                               for i, (c, w) in enumerate(zip(row, widths, strict=True))))
    return lines


def evaluation_table(result: Evaluation) -> str:
    """The human-readable evaluation: precision/recall by class, noise, view; per object."""
    header = ["group", "truth", "detected", "TP", "FP", "FN", "precision", "recall"]
    rows = []

    def add(name: str, c) -> None:
        rows.append([name, c.n_truth, c.n_detections, c.tp, c.fp, c.fn,
                     fmt(c.precision, 3), fmt(c.recall, 3)])

    add("overall", result.overall)
    for title, groups in (("class", result.by_class), ("noise", result.by_noise),
                          ("view", result.by_view)):
        for key, counts in groups.items():
            add(f"{title} {key}", counts)
    lines = [f"{result.n_images} images, IoU >= {result.threshold:g}", ""]
    lines += _aligned(header, rows)
    if result.n_scenes < result.n_images:
        lines += ["", f"per object ({result.n_scenes} scenes; detected in any view):"]
        obj_rows = [["all", result.objects.detected, result.objects.total,
                     fmt(100 * result.objects.accuracy, 2) + " %"]]
        for label, oc in result.by_object.items():
            obj_rows.append([label, oc.detected, oc.total, fmt(100 * oc.accuracy, 2) + " %"])
        lines += _aligned(["class", "detected", "objects", "accuracy"], obj_rows)
    if result.images_missing:
        lines += ["", f"{len(result.images_missing)} truth image(s) had no detection entry "
                      "(counted as nothing detected)"]
    return "\n".join(lines)


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[object]],
                   digits: int = 2) -> str:
    """A GitHub markdown table; numbers through :func:`fmt`."""
    cells = [[fmt(c, digits) if not isinstance(c, str) else c for c in row] for row in rows]
    lines = ["| " + " | ".join(header) + " |",
             "| " + " | ".join("---" for _ in header) + " |"]
    lines += ["| " + " | ".join(row) + " |" for row in cells]
    return "\n".join(lines) + "\n"


def csv_text(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """CSV text; NaN and None become empty cells, floats keep 6 significant digits."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(["" if c is None or (isinstance(c, float) and math.isnan(c))
                         else (f"{c:.6g}" if isinstance(c, float) else c) for c in row])
    return out.getvalue()


def versus(what: str, thesis, mine, higher_is_better: bool = True, digits: int = 2) -> str:
    """One markdown bullet: hmlv's value against the thesis's, saying which is better."""
    if thesis is None or mine is None or (isinstance(mine, float) and math.isnan(mine)):
        return f"- {what}: hmlv {fmt(mine, digits)}, thesis {fmt(thesis, digits)} (not comparable)"
    if round(mine, digits) == round(thesis, digits):
        verdict = "the same"
    else:
        better = (mine > thesis) == higher_is_better
        verdict = "**hmlv better**" if better else "**hmlv worse**"
    return f"- {what}: hmlv {fmt(mine, digits)}, thesis {fmt(thesis, digits)}: {verdict}"


def write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    _io.write_bytes(target, data)
    return target


def write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    _io.write_text(target, text)
    return target
