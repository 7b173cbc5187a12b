"""Annotated detection pictures (as thesis Figs. 4.3 and 4.8).

Every detection's supporting parts are drawn in their own colour (the primitives
under each argument of the detecting atom), the detection is boxed and labelled
with its probability.  Parts no detection uses are not drawn.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from hmlv.errors import HmlvError

__all__ = ["annotate", "write_png", "PALETTE"]

#: BGR colours of the supporting parts, in argument order (blue, green, magenta, yellow, ...)
PALETTE = ((255, 80, 0), (0, 180, 0), (200, 0, 200), (0, 200, 255), (255, 200, 0),
           (0, 120, 255))
BOX_COLOUR = (0, 0, 230)


def _draw_geometry(img: np.ndarray, geom, colour, thickness: int) -> None:
    kind = getattr(geom, "kind", "")
    if kind == "line":
        p1 = tuple(int(round(v)) for v in geom.p1)
        p2 = tuple(int(round(v)) for v in geom.p2)
        cv2.line(img, p1, p2, colour, thickness, cv2.LINE_AA)
    elif kind == "corner":
        cv2.circle(img, tuple(int(round(v)) for v in geom.p), 4, colour, -1, cv2.LINE_AA)
    else:
        pts = np.asarray(geom.points(), dtype=np.float64).reshape(-1, 2)
        if kind in ("sector", "texture") and len(pts) > 1:
            cv2.polylines(img, [np.round(pts).astype(np.int32)], kind == "texture", colour,
                          thickness, cv2.LINE_AA)
        else:
            for p in pts:
                cv2.circle(img, (int(round(p[0])), int(round(p[1]))), 3, colour, -1)


def annotate(image: np.ndarray, detections, parts_by_name: dict, primitives: dict
             ) -> np.ndarray:
    """Draw detections on a BGR copy of ``image``.

    Parameters
    ----------
    image : ndarray
        Grey or BGR/RGB ``uint8`` image.
    detections : list of Detection
    parts_by_name : dict
        Constant name -> Part, for the detections' argument constants.
    primitives : dict
        Layer-0 constant name -> geometry.
    """
    img = image.copy()
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
    thickness = max(2, int(round(max(img.shape[:2]) / 320)))
    for det in detections:
        for k, name in enumerate(det.parts):
            colour = PALETTE[k % len(PALETTE)]
            part = parts_by_name.get(name)
            names = sorted(part.primitives) if part is not None else [name]
            for prim in names:
                if prim in primitives:
                    _draw_geometry(img, primitives[prim], colour, thickness)
    for det in detections:
        x, y, w, h = (int(round(v)) for v in det.bbox)
        cv2.rectangle(img, (x, y), (x + w, y + h), BOX_COLOUR, thickness)
        text = f"{det.label} {det.probability:.2f}"
        (tw, th), base = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, 0.5, 1)
        ty = y - 4 if y - th - 6 >= 0 else y + h + th + 4
        cv2.rectangle(img, (x, ty - th - 2), (x + tw + 2, ty + base), BOX_COLOUR, -1)
        cv2.putText(img, text, (x + 1, ty), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1,
                    cv2.LINE_AA)
    return img


def write_png(path: Path, image: np.ndarray) -> None:
    """Write a PNG atomically (through :mod:`hmlv._io`)."""
    from hmlv._io import write_bytes

    ok, data = cv2.imencode(".png", image)
    if not ok:
        raise HmlvError(f"could not encode the annotated image for '{path}'")
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_bytes(path, data.tobytes(), what="annotated image")
