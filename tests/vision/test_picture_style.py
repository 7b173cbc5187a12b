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
    measures = _palette(img)
    share, thick, n_colours = measures.between, measures.solid, measures.n_colours
    assert share == pytest.approx(0.1, abs=1e-9)
    # the 20 in-between rows lie along the bottom edge: the two next to the ink are
    # not inside a solid 5x5 in-between neighbourhood
    assert thick == pytest.approx(18 / 200, abs=1e-9)
    assert n_colours == 3


def test_thin_in_between_rims_are_not_solid():
    img = np.full((200, 300, 3), 240, np.uint8)
    img[40:160:10] = 160          # one-pixel rows 80 levels off the paper
    img[40:160, 100:102] = 170    # and a two-pixel column
    measures = _palette(img)
    share, thick = measures.between, measures.solid
    assert share > 0.04
    assert thick == 0.0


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


def test_a_small_shaded_object_on_a_plain_table_is_a_scene():
    # too few in-between pixels in all (about 1 % of the picture), but a solid patch of them
    table = np.full((240, 320, 3), (200, 205, 200), np.uint8)
    ramp = np.linspace(150, 110, 30).astype(np.uint8)
    table[100:130, 150:180] = ramp[None, :, None]
    estimate = estimate_style(table)
    assert estimate.off_palette < 0.02
    assert estimate.thick > 0.005
    assert estimate.style == "render"


def _cube_like(shades):
    """Three touching parallelogram faces of one hue, one per shade, on a plain table."""
    import cv2

    img = np.full((240, 320, 3), (205, 200, 196), np.uint8)
    front = np.array([[120, 110], [170, 110], [170, 160], [120, 160]], np.int32)
    top = np.array([[120, 110], [140, 95], [190, 95], [170, 110]], np.int32)
    side = np.array([[170, 110], [190, 95], [190, 145], [170, 160]], np.int32)
    for face, value in zip((front, top, side), shades, strict=True):
        cv2.fillPoly(img, [face], (value, int(value * 0.3), int(value * 0.25)))
    return img


def test_a_flat_faced_solid_shows_its_hue_in_several_shades():
    lit = estimate_style(_cube_like((200, 240, 120)))
    assert lit.shades >= 4
    assert lit.style == "render"


def test_a_filled_outline_drawing_has_one_shade():
    import cv2

    img = _cube_like((200, 200, 200))
    outline = np.array([[120, 110], [140, 95], [190, 95], [190, 145], [170, 160], [120, 160]],
                       np.int32)
    cv2.polylines(img, [outline], True, (20, 20, 20), 2)
    drawing = estimate_style(img)
    assert drawing.shades == 0
    assert drawing.style == "drawing"


def test_an_outline_drawing_under_uneven_light_stays_a_drawing():
    import cv2

    # paper lit from one side (30 grey levels of fall-off), thin dark outlines
    y, x = np.mgrid[0:480, 0:640]
    paper = (235 - 30 * x / 640).astype(np.uint8)
    img = np.repeat(paper[..., None], 3, axis=2)
    cv2.rectangle(img, (100, 100), (260, 260), (25, 25, 25), 2, cv2.LINE_AA)
    cv2.ellipse(img, (450, 300), (80, 30), 0, 0, 360, (25, 25, 25), 2, cv2.LINE_AA)
    estimate = estimate_style(img)
    assert estimate.style == "drawing", estimate
