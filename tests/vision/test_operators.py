"""Layer-0 operators, each on a synthetic image (drawn with cv2) with a known answer."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from hmlv.vision.operators import (
    arc_extent,
    canny,
    dilate,
    eigen_corners,
    fit_sectors,
    gaussian_smooth,
    glcm,
    glcm_features,
    hough_circles,
    hough_segments,
    merge_segments,
    score_contours,
    select_corners,
    texture_regions,
)
from hmlv.vision.operators.ellipses import ellipse_residual, merge_sectors
from hmlv.vision.operators.lines import straight_segments
from hmlv.vision.operators.texture import region_features


def blank(h=480, w=640, value=245):
    return np.full((h, w), value, np.uint8)


def edge_band(img):
    return dilate(canny(gaussian_smooth(img, ksize=9), low=10, high=70))


def test_gaussian_smooth_matches_the_sampled_gaussian():
    img = np.zeros((31, 31), np.float64)
    img[15, 15] = 1.0
    sigma = 2.0
    out = gaussian_smooth(img, ksize=9, sigma=sigma)
    x = np.arange(-4, 5)
    k = np.exp(-(x**2) / (2 * sigma**2))
    k /= k.sum()
    np.testing.assert_allclose(out[11:20, 11:20], np.outer(k, k), atol=1e-6)
    assert out.sum() == pytest.approx(1.0, abs=1e-9)
    default = gaussian_smooth(img, ksize=9)  # sigma 0: OpenCV's own 9-tap kernel
    assert default.sum() == pytest.approx(1.0, abs=1e-9) and default[15, 15] < 0.1
    assert gaussian_smooth(img, ksize=1) is img


def test_dilate_grows_a_pixel_into_squares():
    m = np.zeros((21, 21), np.uint8)
    m[10, 10] = 255
    assert np.count_nonzero(dilate(m, iterations=1)) == 9
    two = dilate(m, iterations=2)
    assert np.count_nonzero(two) == 25 and two[8:13, 8:13].all()


def test_canny_finds_a_vertical_step_in_one_column_pair():
    img = blank(100, 100, 30)
    img[:, 50:] = 220
    e = canny(img, low=50, high=150)
    cols = np.unique(np.nonzero(e[5:-5])[1])
    assert set(cols) <= {49, 50} and len(cols) >= 1
    assert np.count_nonzero(e[5:-5]) == 90  # one edge pixel per row


def test_hough_and_merge_give_one_segment_per_drawn_edge():
    img = blank()
    cv2.line(img, (80, 100), (400, 100), 20, 3)
    cv2.line(img, (100, 150), (300, 150 + round(200 * math.tan(math.radians(30)))), 20, 3)
    band = edge_band(img)
    raw = hough_segments(band, threshold=40, min_length=25, max_gap=5)
    assert len(raw) > 2  # the Hough transform alone returns duplicates
    merged = merge_segments(raw, angle_deg=4, distance_px=5, gap_px=12)
    assert len(merged) == 2
    horiz = min(merged, key=lambda s: abs(s[1] - s[3]))
    xs = sorted((horiz[0], horiz[2]))
    assert abs(xs[0] - 80) <= 4 and abs(xs[1] - 400) <= 4
    assert abs(horiz[1] - 100) <= 1.5 and abs(horiz[3] - 100) <= 1.5
    slanted = max(merged, key=lambda s: abs(s[1] - s[3]))
    angle = math.degrees(math.atan2(slanted[3] - slanted[1], slanted[2] - slanted[0])) % 180
    assert angle == pytest.approx(30.0, abs=1.0)


def test_merge_segments_rules():
    a = [0, 0, 100, 0]
    assert merge_segments(np.array([a, [90, 1, 200, 1]])).shape == (1, 4)  # overlap
    assert merge_segments(np.array([a, [110, 0, 200, 0]])).shape == (1, 4)  # gap 10 <= 12
    assert merge_segments(np.array([a, [115, 0, 200, 0]])).shape == (2, 4)  # gap 15
    assert merge_segments(np.array([a, [0, 8, 100, 8]])).shape == (2, 4)  # 8 px apart
    assert merge_segments(np.array([a, [0, 0, 100, 10]])).shape == (2, 4)  # 5.7 degrees
    one = merge_segments(np.array([a, [90, 1, 200, 1]]))[0]
    assert sorted([one[0], one[2]]) == pytest.approx([0, 200], abs=0.6)
    assert merge_segments(np.zeros((0, 4))).shape == (0, 4)


def test_straight_segments_drops_chords_of_a_circle():
    img = blank()
    cv2.circle(img, (200, 200), 40, 20, 2)
    cv2.line(img, (350, 100), (550, 100), 20, 2)
    band = edge_band(img)
    ys, xs = np.nonzero(band)
    pts = np.stack([xs, ys], axis=1).astype(float)
    chord = np.array([[172.0, 172.0 - 0.0, 228.0, 172.0]])  # near the circle's top
    chord[0, 1] = chord[0, 3] = 200 - math.sqrt(40**2 - 28**2)
    line = np.array([[355.0, 100.0, 545.0, 100.0]])
    kept = straight_segments(np.vstack([chord, line]), pts, strip_px=5, max_sagitta_px=2.5)
    assert len(kept) == 1 and kept[0, 1] == pytest.approx(100, abs=1)
    assert min(kept[0, 0], kept[0, 2]) < 352  # extended towards the drawn end


def test_hough_circles_finds_a_drawn_circle():
    img = blank()
    cv2.circle(img, (320, 240), 60, 20, 3)
    found = hough_circles(
        gaussian_smooth(img, ksize=9),
        min_dist=50,
        param1=100,
        param2=30,
        min_radius=20,
        max_radius=100,
    )
    assert len(found) >= 1
    cx, cy, r = found[0]
    assert math.hypot(cx - 320, cy - 240) <= 2 and abs(r - 60) <= 3


def closed_band(img):
    band = edge_band(img)
    return cv2.morphologyEx(band, op=cv2.MORPH_CLOSE, kernel=np.ones((5, 5), np.uint8))


@pytest.mark.parametrize("angle", [0, 30, 125])
def test_fit_sectors_full_ellipse(angle):
    img = blank()
    cv2.ellipse(img, (320, 240), (90, 40), angle, 0, 360, 20, 2)
    sectors = merge_sectors(fit_sectors(closed_band(img)))
    assert len(sectors) == 1
    s = sectors[0]
    assert math.dist(s.center, (320, 240)) <= 1.5
    assert s.axes == pytest.approx((90, 40), abs=2.0)
    diff = abs(s.angle - angle) % 180
    assert min(diff, 180 - diff) <= 2.0
    assert s.full and s.extent >= 300


def test_fit_sectors_partial_arc_is_a_sector_not_full():
    img = blank()
    cv2.ellipse(img, (300, 200), (80, 30), 30, 0, 180, 20, 3)
    (s,) = fit_sectors(closed_band(img))
    assert not s.full
    assert math.dist(s.center, (300, 200)) <= 3
    assert s.extent == pytest.approx(180, abs=25)
    # the arc's middle (t = 90 in cv2.ellipse's convention) lies inside [start, end]
    turn = 0.0 if abs(s.angle - 30) < 90 else 180.0  # angle 30 + 180 flips t by 180
    mid = (90 + turn) % 360
    assert s.start <= mid <= s.end or s.start <= mid + 360 <= s.end


def test_fit_sectors_rejects_a_square_outline():
    img = blank()
    cv2.rectangle(img, (100, 100), (250, 250), 20, 2)
    assert fit_sectors(closed_band(img)) == []


def test_arc_extent_and_residual_on_exact_points():
    t = np.radians(np.arange(30, 201, 2.0))
    a, b, ang = 50.0, 20.0, 0.0
    pts = np.stack([100 + a * np.cos(t), 80 + b * np.sin(t)], axis=1)
    start, end = arc_extent(pts, (100, 80), (a, b), ang, bin_deg=10)
    assert start == pytest.approx(30, abs=0.5) and end == pytest.approx(200, abs=0.5)
    assert ellipse_residual(pts, (100, 80), (a, b), ang) < 1e-9
    moved = pts + np.array([0.0, 2.0]) * np.sign(np.sin(t))[:, None]
    assert ellipse_residual(moved, (100, 80), (a, b), ang) == pytest.approx(2.0, rel=0.35)


def test_eigen_corners_of_a_filled_square():
    img = blank(200, 200, 240)
    cv2.rectangle(img, (50, 60), (150, 160), 20, -1)
    found = eigen_corners(img, max_corners=10, quality=0.1, min_distance=10, block_size=3)
    assert len(found) == 4
    for vx, vy in [(50, 60), (150, 60), (150, 160), (50, 160)]:
        assert np.min(np.hypot(found[:, 0] - vx, found[:, 1] - vy)) <= 2.0


def test_contour_score_is_variance_over_count():
    s = 100.0
    corners = np.array([[0, 0], [s, 0], [s, s], [0, s], [400, 400]], dtype=float)
    contour = np.array([[[0, 0]], [[100, 0]], [[100, 100]], [[0, 100]]], dtype=np.int32)
    (score,) = score_contours(corners, [contour], radius_factor=1.6, min_contour_area=10)
    assert score.center == pytest.approx((50, 50))
    assert score.selected == (0, 1, 2, 3)
    # var(x) + var(y) = 2 * (s/2)^2, divided by 4 selected corners
    assert score.score == pytest.approx(s**2 / 8)
    kept = select_corners(corners, [score], max_score=s**2 / 8)
    assert kept.shape == (4, 2)
    assert select_corners(corners, [score], max_score=s**2 / 8 - 1).shape == (0, 2)
    assert score_contours(corners, [contour], min_contour_area=1e5) == []


def test_glcm_of_the_haralick_example():
    q = np.array([[0, 0, 1, 1], [0, 0, 1, 1], [0, 2, 2, 2], [2, 2, 3, 3]])
    p = glcm(q, levels=4, offset=(0, 1))
    counts = np.array([[2, 2, 1, 0], [0, 2, 0, 0], [0, 0, 3, 1], [0, 0, 0, 1]], float)
    sym = counts + counts.T
    np.testing.assert_allclose(p, sym / sym.sum())
    f = glcm_features(p)
    i, j = np.indices(p.shape)
    assert f["contrast"] == pytest.approx(float(((i - j) ** 2 * p).sum()))
    # contrast by hand: pairs with |i-j| = 1: (0,1) x2, (2,3) x1, twice each -> 6 of 24
    assert f["contrast"] == pytest.approx(6 / 24 * 1 + 2 / 24 * 4)
    assert f["energy"] == pytest.approx(float((p**2).sum()))


def test_glcm_features_of_a_checkerboard_and_a_constant_region():
    q = np.indices((8, 8)).sum(axis=0) % 2
    f = glcm_features(glcm(q, levels=2, offset=(0, 1)))
    assert f["contrast"] == pytest.approx(1.0)
    assert f["homogeneity"] == pytest.approx(0.5)
    assert f["energy"] == pytest.approx(0.5)
    assert f["entropy"] == pytest.approx(1.0)
    assert f["correlation"] == pytest.approx(-1.0)
    c = glcm_features(glcm(np.zeros((5, 5), int), levels=4, offset=(1, 1)))
    assert (c["contrast"], c["energy"], c["entropy"], c["homogeneity"]) == (0.0, 1.0, 0.0, 1.0)


def test_glcm_mask_keeps_only_pairs_inside():
    q = np.array([[0, 3], [3, 3]])
    mask = np.array([[1, 0], [1, 1]])
    p = glcm(q, levels=4, offset=(0, 1), mask=mask)  # only (1,0)-(1,1): 3,3
    assert p[3, 3] == pytest.approx(1.0)


def test_texture_regions_measure_inside_a_contour():
    img = blank(200, 300, 240)
    stripes = np.zeros((80, 80), np.uint8)
    stripes[:, ::2] = 255
    img[60:140, 40:120] = stripes
    cv2.rectangle(img, (38, 58), (121, 141), 0, 2)
    img[60:140, 180:260] = 128  # a flat patch
    cv2.rectangle(img, (178, 58), (261, 141), 0, 2)
    band = dilate(canny(img, low=50, high=150))
    regions = texture_regions(img, band, min_area=2000, levels=16)
    assert len(regions) == 2
    by_x = sorted(regions, key=lambda r: r[0][:, 0].mean())
    striped, flat = by_x[0][1], by_x[1][1]
    assert striped["contrast"] > 10 * flat["contrast"]  # flat: only the dark border counts
    assert flat["homogeneity"] > striped["homogeneity"]
    mask = np.zeros((80, 80), np.uint8)
    mask[:] = 1
    direct = region_features(stripes, mask, levels=16)
    # vertical stripes: horizontal and diagonal pairs differ by 15 levels, vertical equal
    assert direct["contrast"] == pytest.approx(3 / 4 * 225.0, rel=0.02)


def test_canny_colour_sees_a_boundary_of_equal_brightness():
    from hmlv.vision.io import as_grey
    from hmlv.vision.operators.edges import canny_colour

    img = np.zeros((100, 100, 3), np.uint8)
    img[:] = (150, 150, 150)
    img[:, 50:] = (250, 100, 145)  # grey 0.299*250 + 0.587*100 + 0.114*145 = 150.0
    assert abs(int(as_grey(img)[0, 0]) - int(as_grey(img)[0, 99])) <= 1
    assert np.count_nonzero(canny(as_grey(img), low=80, high=200)) == 0
    e = canny_colour(img, low=80, high=200)
    cols = np.unique(np.nonzero(e[5:-5])[1])
    assert set(cols) <= {49, 50} and np.count_nonzero(e[5:-5]) == 90


def test_chord_segments_tells_chords_of_a_curve_from_lines_touching_it():
    from hmlv.vision.operators.ellipses import (
        centreline_groups,
        centreline_points,
        chord_segments,
        erase_segments,
        ridge_map,
    )

    img = blank()
    cv2.circle(img, (200, 200), 60, 20, 2)
    cv2.line(img, (100, 260), (330, 260), 20, 2)  # tangent to the circle's bottom
    closed = closed_band(img)
    ridge = ridge_map(closed)
    support = centreline_points(closed, ridge)
    y = 200 - math.sqrt(60**2 - 15**2)
    chord = [185.0, y, 215.0, y]  # 30 px chord at the circle's top
    tangent = [100.0, 260.0, 330.0, 260.0]
    segs = np.array([chord, tangent])
    curves = erase_segments(closed, segs, thickness=11)
    pieces = centreline_groups(curves, min_points=5, ridge=ridge)
    is_chord = chord_segments(
        segs, pieces, support, reach_px=8.5, strip_px=5.0, max_residual_px=1.5
    )
    assert is_chord.tolist() == [True, False]


def test_split_at_junctions_adds_the_pieces_between_corners():
    from hmlv.vision.operators.lines import split_at_junctions

    segs = np.array([
        [0.0, 100.0, 300.0, 100.0],    # one stroke: bottom edges of two squares side by side
        [200.0, 100.0, 200.0, 0.0],    # the right square's left side ends on it at x = 200
        [0.0, 0.0, 0.0, 100.0],        # a corner at the stroke's end: no cut there
        [100.0, 150.0, 100.0, 50.0],   # crosses the stroke: no junction
        [250.0, 97.0, 280.0, 60.0],    # ends on it at 51 degrees, less than min_angle: none
    ])
    out = split_at_junctions(segs, tol_px=8.0, tol_rel=0.1, min_piece_px=10.0,
                             min_angle_deg=80.0)
    np.testing.assert_allclose(out[: len(segs)], segs)       # the whole segments stay
    np.testing.assert_allclose(out[len(segs):], [[0, 100, 200, 100], [200, 100, 300, 100]])
    # an end short of the line by less than tol_px + tol_rel * length still makes a junction
    short = np.array([[0.0, 100.0, 300.0, 100.0], [120.0, 89.0, 120.0, 0.0]])
    out = split_at_junctions(short, tol_px=8.0, tol_rel=0.1, min_piece_px=10.0)
    np.testing.assert_allclose(out[2:], [[0, 100, 120, 100], [120, 100, 300, 100]])
    far = np.array([[0.0, 100.0, 300.0, 100.0], [120.0, 80.0, 120.0, 0.0]])  # 20 > 8 + 8
    assert len(split_at_junctions(far, tol_px=8.0, tol_rel=0.1, min_piece_px=10.0)) == 2


def test_snap_to_sectors_moves_an_overshooting_end_onto_the_vertex():
    from hmlv.vision.geometry import Sector
    from hmlv.vision.operators.ellipses import snap_to_sectors

    top = Sector((100.0, 200.0), (60.0, 24.0), 90.0, 0.0, 360.0, True)  # vertices (100, 140/260)
    segs = np.array([
        [86.0, 141.0, 300.0, 141.0],   # overshoots the vertex by 14 px, 1 px off it
        [60.0, 300.0, 300.0, 300.0],   # nowhere near a vertex
    ])
    out = snap_to_sectors(segs, [top], reach_px=16.0, tol_px=5.0)
    np.testing.assert_allclose(out[0], [100.0, 141.0, 300.0, 141.0], atol=1e-9)
    np.testing.assert_allclose(out[1], segs[1])
    # beyond reach, or the vertex too far from the line: unchanged
    np.testing.assert_allclose(snap_to_sectors(segs[:1], [top], reach_px=12.0, tol_px=5.0),
                               segs[:1])
    np.testing.assert_allclose(snap_to_sectors(segs[:1], [top], reach_px=16.0, tol_px=0.5),
                               segs[:1])


def test_arc_coverage_and_supported_points_on_a_drawn_half_ellipse():
    from hmlv.vision.operators.ellipses import arc_coverage, supported_points

    mask = np.zeros((400, 400), np.uint8)
    cv2.ellipse(mask, (200, 200), (120, 60), 0, 0, 180, 255, 3)   # the lower half (y > 200)
    support = mask > 0
    assert arc_coverage(support, (200, 200), (120, 60), 0.0, 0.0, 180.0) >= 0.98
    assert arc_coverage(support, (200, 200), (120, 60), 0.0, 180.0, 360.0) <= 0.05
    assert 0.47 <= arc_coverage(support, (200, 200), (120, 60), 0.0, 0.0, 360.0) <= 0.53
    pts = supported_points(support, (200, 200), (120, 60), 0.0)
    assert len(pts) > 100 and (pts[:, 1] >= 196).all()   # the stroke is 3 px thick


def test_remove_impulses_clears_salt_and_pepper_but_keeps_thin_strokes():
    from hmlv.vision.operators.edges import remove_impulses

    img = blank(200, 200, value=140)   # mid grey: salt and pepper both stand out
    cv2.line(img, (20, 30), (180, 170), 20, 2)          # a 2 px diagonal stroke
    cv2.circle(img, (100, 60), 30, 20, 2)
    clean = img.copy()
    rng = np.random.default_rng(3)
    noisy = img.copy()
    ys, xs = rng.integers(0, 200, 400), rng.integers(0, 200, 400)
    far = np.array([(x - 100) ** 2 + (y - 60) ** 2 > 40**2 and abs((y - 30) - (x - 20) * 140 / 160)
                    > 8 for x, y in zip(xs, ys, strict=True)])
    noisy[ys[far], xs[far]] = np.where(rng.random(far.sum()) < 0.5, 0, 255)
    out = remove_impulses(noisy, threshold=60)
    assert np.array_equal(out, clean)                    # every impulse away from strokes gone
    assert np.array_equal(remove_impulses(clean, threshold=60), clean)   # strokes untouched
    assert not np.array_equal(cv2.medianBlur(clean, 3), clean)   # a median would eat them


def test_fit_sectors_full_ellipse_touched_by_tangent_lines():
    """A cylinder's top ellipse: lines touch it at both ends of its major axis."""
    from hmlv.vision.extract import extract_layer0
    from hmlv.vision.presets import load_preset

    img = np.full((400, 500, 3), 245, np.uint8)
    cv2.ellipse(img, (150, 120), (80, 30), 0, 0, 360, (20, 20, 20), 2)
    cv2.ellipse(img, (150, 300), (80, 30), 0, 0, 180, (20, 20, 20), 2)
    cv2.line(img, (70, 120), (70, 300), (20, 20, 20), 2)
    cv2.line(img, (230, 120), (230, 300), (20, 20, 20), 2)
    layer0 = extract_layer0(img, load_preset("synthetic"))
    sectors = sorted(layer0.sectors.values(), key=lambda s: s.center[1])
    assert len(sectors) == 2
    top, bottom = sectors
    assert math.dist(top.center, (150, 120)) <= 2 and top.full
    assert top.axes == pytest.approx((80, 30), abs=2.5)
    assert math.dist(bottom.center, (150, 300)) <= 3 and not bottom.full
    assert 170 <= bottom.extent <= 230   # the sides run along the curve near its ends
    lines = sorted(layer0.lines.values(), key=lambda ln: ln.p1[0])
    assert len(lines) == 2
    for ln, x in zip(lines, (70, 230), strict=True):   # the sides end at the vertices
        ys = sorted((ln.p1[1], ln.p2[1]))
        assert abs(ln.p1[0] - x) <= 1.5 and abs(ys[0] - 120) <= 4 and abs(ys[1] - 300) <= 4


def test_despeckle_is_harder_only_on_noisy_images():
    from hmlv.vision.operators.edges import despeckle, remove_impulses

    img = blank(200, 200, value=140)
    cv2.line(img, (20, 100), (180, 100), 20, 3)
    clean = img.copy()
    assert np.array_equal(despeckle(clean, threshold=60), clean)   # nothing to remove
    noisy = img.copy()
    noisy[97, 60] = 20                       # pepper stuck to the stroke's top side
    rng = np.random.default_rng(5)           # and 0.5 % isolated salt far from it
    ys, xs = rng.integers(0, 80, 200), rng.integers(0, 200, 200)
    noisy[ys, xs] = 255
    gentle = remove_impulses(noisy, threshold=60)
    assert gentle[97, 60] == 20 and (gentle[:80] == 140).all()   # isolated ones only
    out = despeckle(noisy, threshold=60)
    # all noise gone; the harder pass may only round off the stroke's one-pixel end caps
    assert np.array_equal(out[:, 19:182], clean[:, 19:182])
    assert (out[:, :19] == 140).all() and (out[:, 182:] == 140).all()


def test_fit_sectors_reads_a_nearly_straight_arc_as_no_sector():
    img = blank()
    # the flat top of a huge ellipse (bowing ~6 % of its chord: a slightly bowed
    # hand-drawn line), and a real arc
    cv2.ellipse(img, (320, 60), (300, 40), 0, 45, 135, 20, 2)
    cv2.ellipse(img, (300, 330), (80, 30), 0, 0, 180, 20, 2)
    found = fit_sectors(closed_band(img))
    assert len(found) == 1 and math.dist(found[0].center, (300, 330)) <= 3


def test_merge_segments_bridges_a_gap_relative_to_the_pieces():
    pieces = np.array([[0.0, 0.0, 80.0, 0.0], [100.0, 1.0, 180.0, 1.0]])   # 20 px gap
    assert len(merge_segments(pieces, gap_px=12.0)) == 2
    (merged,) = merge_segments(pieces, gap_px=12.0, gap_rel=0.25)
    assert abs(merged[2] - merged[0]) == pytest.approx(180.0, abs=1.0)


def test_straight_segments_keeps_a_line_beside_a_merged_parallel_stroke():
    # centre line of a stroke on y = 0; over its first third the closing has merged a
    # parallel stroke into the band, whose centre line lies 4 px off
    x = np.arange(0, 101, 1.0)
    pts = np.vstack([np.stack([x[x > 35], np.zeros((x > 35).sum())], axis=1),
                     np.stack([x[x <= 35], np.full((x <= 35).sum(), -4.2)], axis=1)])
    (seg,) = straight_segments(np.array([[0.0, 0.0, 100.0, 0.0]]), pts, strip_px=5.0,
                               max_sagitta_px=1.5, min_support=0.3)
    assert abs(seg[1]) <= 0.5 and abs(seg[3]) <= 0.5
    # a chord of a circle is still no line
    th = np.radians(np.arange(60, 121, 1.0))
    arc = np.stack([100 * np.cos(th), 100 * np.sin(th) - 100 * np.sin(np.radians(60))], axis=1)
    assert len(straight_segments(np.array([[-50.0, 0.0, 50.0, 0.0]]), arc, strip_px=5.0,
                                 max_sagitta_px=1.5, min_support=0.3)) == 0


def test_fit_sectors_reads_a_small_thick_square_as_no_sector():
    img = blank()
    cv2.rectangle(img, (100, 100), (150, 150), 20, 5)          # a small cab, thick ink
    cv2.circle(img, (400, 200), 25, 20, 5)                     # a wheel of the same size
    found = fit_sectors(closed_band(img))
    assert len(found) == 1 and math.dist(found[0].center, (400, 200)) <= 3


def test_despeckle_keeps_one_pixel_strokes_on_a_noisy_image():
    """The harder pass (pepper stuck to strokes) must not take a 1 px line's pixels for
    impulses: their similar neighbours lie on opposite sides of them."""
    from hmlv.vision.operators.edges import despeckle

    img = blank(240, 240, value=245)
    cv2.rectangle(img, (30, 30), (120, 120), 20, 1)             # 1 px, no anti-aliasing
    cv2.line(img, (140, 30), (220, 200), 20, 1)
    cv2.circle(img, (80, 180), 40, 20, 1)
    stroke = img < 128
    rng = np.random.default_rng(7)
    noisy = img.copy()
    spots = (rng.random(img.shape) < 0.03) & ~cv2.dilate(stroke.astype(np.uint8), np.ones((5, 5))
                                                       ).astype(bool)
    noisy[spots] = 0
    out = despeckle(noisy, threshold=60)
    assert (out[stroke] < 128).mean() >= 0.97                   # the strokes stay
    assert (out[spots] > 128).mean() >= 0.97                    # the pepper goes
