"""Layer-0 evidence: the constants an image yields, their geometry, and their files.

A :class:`Layer0` holds named constants (``L1``, ``S1``, ``C1``, ``T1``, ...) with
their geometry in full-image pixels.  It writes the Alchemy evidence file
(``isLine(L1)`` ...) and the JSON geometry sidecar beside it (same stem, ``.json``)::

    {"image": "f.png", "size": [w, h], "constants": {
        "L3": {"kind": "line", "p1": [x, y], "p2": [x, y]},
        "S2": {"kind": "sector", "center": [x, y], "axes": [a, b], "angle": deg,
               "start": deg, "end": deg, "full": true},
        "C7": {"kind": "corner", "p": [x, y]},
        "T1": {"kind": "texture", "contour": [[x, y], ...], "features": {"contrast": v, ...}}}}

Both files are written to a temporary file first and then renamed into place.
"""

from __future__ import annotations

import json
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np

from hmlv._io import atomic_output
from hmlv.errors import InputError
from hmlv.vision.geometry import Corner, Geometry, Line, Sector, Texture
from hmlv.vision.routines.tolerances import Tolerances

__all__ = ["Layer0", "EVIDENCE_PREDICATES", "merge_layer0", "read_layer0", "sidecar_path"]

#: evidence predicate and constant-name prefix of each primitive kind
EVIDENCE_PREDICATES = {
    "line": "isLine",
    "sector": "isSector",
    "corner": "isCorner",
    "texture": "isTexture",
}
PREFIXES = {"line": "L", "sector": "S", "corner": "C", "texture": "T"}
_NAME = re.compile(r"^([A-Z])(\d+)$")


def sidecar_path(db_path: str | os.PathLike) -> Path:
    """The JSON sidecar of an evidence file: same folder and stem, suffix ``.json``."""
    return Path(db_path).with_suffix(".json")


def _r(v: float) -> float:
    return round(float(v), 3)


def _geometry_json(g: Geometry) -> dict:
    if isinstance(g, Line):
        return {"kind": "line", "p1": [_r(g.p1[0]), _r(g.p1[1])], "p2": [_r(g.p2[0]), _r(g.p2[1])]}
    if isinstance(g, Sector):
        return {
            "kind": "sector",
            "center": [_r(g.center[0]), _r(g.center[1])],
            "axes": [_r(g.axes[0]), _r(g.axes[1])],
            "angle": _r(g.angle),
            "start": _r(g.start),
            "end": _r(g.end),
            "full": bool(g.full),
        }
    if isinstance(g, Corner):
        return {"kind": "corner", "p": [_r(g.p[0]), _r(g.p[1])]}
    if isinstance(g, Texture):
        return {
            "kind": "texture",
            "contour": [[_r(x), _r(y)] for x, y in g.contour],
            "features": {k: _r(v) if math.isfinite(v) else None for k, v in g.features.items()},
        }
    raise TypeError(f"no layer-0 JSON form for {type(g).__name__}")


def _geometry_from_json(name: str, d: Mapping, where: str) -> Geometry:
    try:
        kind = d["kind"]
        if kind == "line":
            return Line(tuple(map(float, d["p1"])), tuple(map(float, d["p2"])))
        if kind == "sector":
            return Sector(
                tuple(map(float, d["center"])),
                tuple(map(float, d["axes"])),
                float(d["angle"]),
                float(d["start"]),
                float(d["end"]),
                bool(d.get("full", float(d["end"]) - float(d["start"]) >= 359.999)),
            )
        if kind == "corner":
            return Corner(tuple(map(float, d["p"])))
        if kind == "texture":
            return Texture(
                tuple(tuple(map(float, p)) for p in d["contour"]),
                {k: float("nan") if v is None else float(v) for k, v in d["features"].items()},
            )
    except (KeyError, TypeError, ValueError) as error:
        raise InputError(f"{where}: constant '{name}' is malformed ({error})") from None
    raise InputError(f"{where}: constant '{name}' has unknown kind '{kind}'")


@dataclass(frozen=True)
class Layer0:
    """Layer-0 evidence of one image.

    Attributes
    ----------
    image : str
        The image's name as given (``"<array>"`` for an array).
    size : (int, int)
        Image width and height in pixels.
    constants : mapping of str to Geometry
        Constant name (``L1``, ``S1``, ``C1``, ``T1``, ...) to its geometry, read-only,
        in insertion order (lines, sectors, corners, textures).
    """

    image: str
    size: tuple[int, int]
    constants: Mapping[str, Geometry]

    def __post_init__(self) -> None:
        object.__setattr__(self, "constants", MappingProxyType(dict(self.constants)))

    @classmethod
    def from_primitives(
        cls,
        image: str,
        size: tuple[int, int],
        lines=(),
        sectors=(),
        corners=(),
        textures=(),
    ) -> Layer0:
        """Name primitives ``L1.., S1.., C1.., T1..`` in the order given."""
        constants: dict[str, Geometry] = {}
        for kind, items in (
            ("line", lines),
            ("sector", sectors),
            ("corner", corners),
            ("texture", textures),
        ):
            for i, g in enumerate(items, start=1):
                constants[f"{PREFIXES[kind]}{i}"] = g
        return cls(image, (int(size[0]), int(size[1])), constants)

    def of_kind(self, kind: str) -> dict[str, Geometry]:
        """The constants of one kind (``"line"``, ``"sector"``, ``"corner"``, ``"texture"``)."""
        return {n: g for n, g in self.constants.items() if g.kind == kind}

    @property
    def lines(self) -> dict[str, Line]:
        """Line constants."""
        return self.of_kind("line")

    @property
    def sectors(self) -> dict[str, Sector]:
        """Sector constants."""
        return self.of_kind("sector")

    @property
    def corners(self) -> dict[str, Corner]:
        """Corner constants."""
        return self.of_kind("corner")

    @property
    def textures(self) -> dict[str, Texture]:
        """Texture constants."""
        return self.of_kind("texture")

    def to_db(self) -> str:
        """Alchemy evidence text: one ``isLine(L1)`` line per constant."""
        return "".join(f"{EVIDENCE_PREDICATES[g.kind]}({n})\n" for n, g in self.constants.items())

    def to_json(self) -> dict:
        """The sidecar as a JSON-ready dict (schema in the module docstring)."""
        return {
            "image": self.image,
            "size": [int(self.size[0]), int(self.size[1])],
            "constants": {n: _geometry_json(g) for n, g in self.constants.items()},
        }

    def write(self, db_path: str | os.PathLike) -> tuple[Path, Path]:
        """Write the ``.db`` and its ``.json`` sidecar (same stem), each atomically.

        Returns
        -------
        (Path, Path)
            The evidence and sidecar paths.
        """
        db = Path(db_path)
        side = sidecar_path(db)
        if db.resolve() == side.resolve():
            raise InputError(
                f"the evidence file '{db}' should not end in .json (the sidecar's name)"
            )
        json_text = json.dumps(self.to_json(), indent=1) + "\n"
        db_text = self.to_db()
        # both files go to temporary names first, and are renamed only when both are written
        with atomic_output(side, what="sidecar file") as side_handle, \
                atomic_output(db, what="evidence file") as db_handle:
            side_handle.write(json_text)
            db_handle.write(db_text)
        return db, side


def read_layer0(path: str | os.PathLike) -> Layer0:
    """Read a layer-0 JSON sidecar (give the ``.json`` or its ``.db``).

    Raises
    ------
    InputError
        Missing file, bad JSON, or a constant that does not follow the schema.
    """
    p = Path(path)
    if p.suffix != ".json":
        p = sidecar_path(p)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"cannot read layer-0 geometry '{p}': no such file") from None
    except json.JSONDecodeError as error:
        raise InputError(
            f"{p}:{error.lineno}:{error.colno}: not valid JSON ({error.msg})"
        ) from None
    if not isinstance(data, dict) or "constants" not in data or "size" not in data:
        raise InputError(f"{p}: a layer-0 sidecar needs 'size' and 'constants'")
    constants = {n: _geometry_from_json(n, d, str(p)) for n, d in data["constants"].items()}
    size = data["size"]
    return Layer0(str(data.get("image", "")), (int(size[0]), int(size[1])), constants)


# --------------------------------------------------------------------------- merging


def _same(a: Geometry, b: Geometry, tol: Tolerances) -> bool:
    """Whether ``b`` is the same primitive as ``a`` (within the duplicate tolerances)."""
    if isinstance(a, Line) and isinstance(b, Line):
        diff = abs(a.angle - b.angle) % 180.0
        if min(diff, 180.0 - diff) > tol.duplicate_angle_deg:
            return False
        pa = np.array([a.p1, a.p2])
        d = pa[1] - pa[0]
        length = float(np.hypot(*d))
        if length == 0:
            return False
        u = d / length
        n = np.array([-u[1], u[0]])
        pb = np.array([b.p1, b.p2])
        if np.abs((pb - pa[0]) @ n).max() > tol.duplicate_px:
            return False
        t = (pb - pa[0]) @ u
        overlap = min(length, t.max()) - max(0.0, t.min())
        return overlap >= 0.5 * min(length, b.length)
    if isinstance(a, Sector) and isinstance(b, Sector):
        atol = tol.same_axes_rel * max(a.axes[0], b.axes[0])
        return (
            math.dist(a.center, b.center) <= max(tol.same_center_px, 0.1 * a.axes[0])
            and abs(a.axes[0] - b.axes[0]) <= atol
            and abs(a.axes[1] - b.axes[1]) <= atol
        )
    if isinstance(a, Corner) and isinstance(b, Corner):
        return math.dist(a.p, b.p) <= tol.duplicate_px
    if isinstance(a, Texture) and isinstance(b, Texture):
        ca = a.points().mean(axis=0)
        cb = b.points().mean(axis=0)
        big = max(a.area, b.area, 1e-9)
        return (
            bool(np.linalg.norm(ca - cb) <= tol.same_center_px * 2)
            and min(a.area, b.area) / big >= 0.8
        )
    return False


def merge_layer0(old: Layer0, new: Layer0, tol: Tolerances | None = None) -> Layer0:
    """Add the constants of ``new`` that ``old`` does not have yet.

    A new primitive is dropped when it is the same as an old one of its kind: lines
    within ``tol.duplicate_angle_deg`` whose endpoints lie within ``tol.duplicate_px`` of
    the old line and which overlap it for half the shorter length; sectors with centres
    within ``max(tol.same_center_px, 0.1 a)`` and semi-axes within ``tol.same_axes_rel``;
    corners within ``tol.duplicate_px``; textures with near centroids and areas within
    20 %.  Old constants keep their names and geometry; added ones are numbered after
    the highest old number of their prefix.

    Returns
    -------
    Layer0
        Same image and size as ``old``.
    """
    tol = tol or Tolerances()
    constants = dict(old.constants)
    next_index: dict[str, int] = {}
    for name in constants:
        m = _NAME.match(name)
        if m:
            next_index[m.group(1)] = max(next_index.get(m.group(1), 0), int(m.group(2)))
    for g in new.constants.values():
        if any(_same(o, g, tol) for o in constants.values() if o.kind == g.kind):
            continue
        prefix = PREFIXES[g.kind]
        next_index[prefix] = next_index.get(prefix, 0) + 1
        constants[f"{prefix}{next_index[prefix]}"] = g
    return Layer0(old.image, old.size, constants)
