"""Drawings in colour: a line of ink across a fill as bright as the ink has almost no
grey step, but a chroma one; layer 0 finds it, and only there."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.extract import _lost_lines, extract_layer0
from hmlv.vision.presets import load_preset

PAPER, FILL = (215, 215, 226), (41, 118, 187)


def _grey(rgb) -> float:
    r, g, b = rgb
    return 0.299 * r + 0.587 * g + 0.114 * b


def _filled_square(ink):
    """A filled square outlined in ``ink``, split by an ink line down its middle."""
    image = np.zeros((300, 400, 3), np.uint8)
    image[:] = PAPER
    cv2.rectangle(image, (100, 60), (300, 240), FILL, -1, cv2.LINE_AA)
    cv2.rectangle(image, (100, 60), (300, 240), ink, 2, cv2.LINE_AA)
    cv2.line(image, (200, 60), (200, 240), ink, 2, cv2.LINE_AA)
    return image


def _middle_lines(image):
    lines = extract_layer0(image, load_preset("synthetic")).lines.values()
    return [ln for ln in lines
            if abs(ln.p1[0] - 200) < 6 and abs(ln.p2[0] - 200) < 6 and ln.length > 120]


def test_an_ink_line_on_a_fill_as_bright_as_the_ink_is_found():
    ink = (150, 90, 40)           # brown: within a few grey levels of the blue fill
    assert abs(_grey(ink) - _grey(FILL)) < 8
    image = _filled_square(ink)
    assert len(_middle_lines(image)) == 1
    # the grey picture alone has no such line: the chroma planes found it
    grey = cv2.cvtColor(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY), cv2.COLOR_GRAY2RGB)
    assert not _middle_lines(grey)


def test_a_dark_ink_line_is_found_once_whatever_the_colours():
    # dark ink: the grey edges hold it already, the chroma edges add no second line
    found = _middle_lines(_filled_square((60, 40, 70)))
    assert len(found) == 1


def test_lost_lines_keeps_chroma_edges_away_from_grey_edges_and_grows_them_back():
    edges = np.zeros((100, 100), np.uint8)
    edges[10, 10:90] = 255                                  # a grey edge
    extra = np.zeros_like(edges)
    extra[13, 10:90] = 255                                  # the same stroke's other side
    extra[11:80, 50] = 255                                  # a line the grey image lost
    kept = _lost_lines(extra, edges, reach=5)
    assert not kept[13, 10:40].any() and not kept[13, 60:90].any()
    assert kept[11:80, 50].all()                            # whole, up to the grey edge
    assert not _lost_lines(extra * 0, edges, reach=5).any()
