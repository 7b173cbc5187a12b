"""``--model auto`` on renders: a lone object on a softly lit table is a scene.

Such a picture has few pixels between the table colour and the object's (the
in-between share alone calls it a drawing); the table's light fall-off spreads its
patch means, which a drawing's flat sheet, even a noisy one, does not.
"""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.style import background_spread, estimate_style


def _lit_table(rng: np.random.Generator, grain: float) -> np.ndarray:
    """A table lit from one side (about 25 grey levels of fall-off), with fine grain."""
    h, w = 480, 640
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    level = 200 - 25 * np.hypot(x - 150, y + 200) / 800 + rng.normal(0, grain, (h, w))
    return np.clip(np.stack([level, level * 0.98, level * 1.03], axis=2), 0, 255).astype(np.uint8)


def _flat_cube(img: np.ndarray, x: int, y: int, side: int,
               colours=((200, 120, 30), (230, 150, 50), (150, 90, 20))) -> np.ndarray:
    """Three flat-shaded faces of a box (no shading gradient on them)."""
    out = img.copy()
    d = side // 3
    front = np.array([[x, y + d], [x + side, y + d], [x + side, y + d + side], [x, y + d + side]])
    top = np.array([[x, y + d], [x + d, y], [x + side + d, y], [x + side, y + d]])
    right = np.array([[x + side, y + d], [x + side + d, y], [x + side + d, y + side],
                      [x + side, y + d + side]])
    for poly, colour in zip((front, top, right), colours, strict=True):
        cv2.fillPoly(out, [poly.astype(np.int32)], colour)
    return out


def test_a_lone_cube_on_a_lit_table_is_a_render():
    rng = np.random.default_rng(4)
    for grain in (0.0, 3.0):
        scene = _flat_cube(_lit_table(rng, grain), 400, 160, 80)
        est = estimate_style(scene)
        assert est.off_palette <= 0.02          # the in-between share says "drawing"
        assert est.style == "render", est


def test_a_box_of_one_flat_colour_on_a_lit_table_is_told_by_the_light():
    # no shades, few in-between pixels: only the table's light fall-off says "scene"
    rng = np.random.default_rng(4)
    for grain in (0.0, 3.0):
        scene = _flat_cube(_lit_table(rng, grain), 400, 160, 80, ((200, 120, 30),) * 3)
        est = estimate_style(scene)
        assert est.off_palette <= 0.02 and est.shades == 0
        assert est.style == "render", est
        assert est.spread > 10.0


def test_a_noisy_flat_sheet_stays_a_drawing():
    rng = np.random.default_rng(5)
    sheet = np.full((480, 640, 3), 245, np.uint8)
    cv2.rectangle(sheet, (100, 100), (260, 260), (20, 20, 20), 3, cv2.LINE_AA)
    cv2.circle(sheet, (450, 300), 70, (20, 20, 20), 2, cv2.LINE_AA)
    for sigma in (0.0, 12.0, 25.0):
        noisy = np.clip(sheet + rng.normal(0, sigma, sheet.shape), 0, 255).astype(np.uint8)
        est = estimate_style(noisy)
        assert est.style == "drawing", (sigma, est)


def test_background_spread_ignores_ink_and_follows_the_light():
    flat = np.full((240, 320, 3), 180, np.uint8)
    cv2.rectangle(flat, (40, 40), (200, 200), (0, 0, 0), -1)      # a big ink blot
    diff = cv2.absdiff(flat, np.full_like(flat, 180)).max(axis=2)
    spread, grain = background_spread(flat, diff)
    assert spread == 0.0 and grain == 0.0
    ramp = np.repeat(np.linspace(140, 200, 320)[None, :], 240, axis=0).astype(np.uint8)
    ramp = np.repeat(ramp[..., None], 3, axis=2)
    diff = np.zeros(ramp.shape[:2], np.uint8)
    spread, grain = background_spread(ramp, diff)
    assert 45.0 < spread < 60.0 and grain < 1.0
