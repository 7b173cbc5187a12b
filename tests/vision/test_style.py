"""The picture-style measures of hmlv.vision.style on images of known make-up."""

import numpy as np
import pytest

from hmlv.vision.style import _palette, estimate_style


def _blocks(background, ink, between, shares):
    """A 200x300 RGB image of three solid blocks covering ``shares`` of its rows."""
    img = np.empty((200, 300, 3), np.uint8)
    rows = np.cumsum([0, *[int(round(s * 200)) for s in shares]])
    for colour, (a, b) in zip((background, ink, between), zip(rows[:-1], rows[1:], strict=True),
                                  strict=True):
        img[a:b] = colour
    return img


@pytest.mark.parametrize("background, ink", [((250, 248, 240), (20, 30, 200)),
                                             ((30, 30, 40), (240, 240, 90))])
def test_palette_counts_the_pixels_between_background_and_ink(background, ink):
    # 60 % background, 30 % ink, 10 % a colour 64 levels off the background in one channel
    between = tuple(int(c + (64 if c < 128 else -64)) if i == 1 else c
                    for i, c in enumerate(background))
    img = _blocks(background, ink, between, (0.6, 0.3, 0.1))
    share, n_colours = _palette(img)
    assert share == pytest.approx(0.1, abs=1e-9)
    assert n_colours == 3


def test_palette_background_near_levels_are_not_between():
    # a colour 20 levels off the background counts as background, not as shading
    img = _blocks((200, 200, 200), (10, 10, 10), (220, 200, 200), (0.5, 0.3, 0.2))
    assert _palette(img)[0] == 0.0


def test_a_drawing_and_a_shaded_scene_are_told_apart():
    drawing = np.full((240, 320, 3), 245, np.uint8)
    drawing[60:62, 40:280] = 15
    drawing[60:180, 40:42] = 15
    assert estimate_style(drawing).style == "drawing"
    # a smooth vertical shading over a third of the picture: many in-between pixels
    scene = drawing.copy()
    ramp = np.linspace(245, 100, 80).astype(np.uint8)
    scene[160:240] = ramp[:, None, None]
    assert estimate_style(scene).style == "render"
