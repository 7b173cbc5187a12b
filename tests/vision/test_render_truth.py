"""Projected layer-0 ground truth of the rendered scenes, and the scoring of an extraction.

Helpers shared by ``test_render_recall.py`` and ``benchmarks/bench_extract_render.py``;
the tests here check the projection itself against a rendered object mask.

What counts as truth in one view (all from the scene's own camera, no image):

* a cube's visible faces are those whose outward normal points towards the camera;
  its visible edges are the edges of those faces, its visible vertices their corners;
* a sphere's silhouette is the projected grazing circle (``Sphere.points``), summarised
  by the ellipse fitted to it (centre, semi-axes);
* a primitive counts only when it lies inside the image (``MARGIN_PX`` from the border)
  and no nearer object's projected outline covers it (at most ``OCCLUDED_MAX`` of an
  edge's or silhouette's sample points, or the vertex itself); the others are neither
  required nor counted as spurious when found.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import cv2
import numpy as np
import pytest

from hmlv.vision.datasets.povray import find_povray
from hmlv.vision.datasets.render import make_scene, render_mask
from hmlv.vision.datasets.scene import Cube, RubikCube, Sphere, yaw_matrix

MARGIN_PX = 5.0
OCCLUDED_MAX = 0.1

#: the 6 faces of a unit cube as (axis, sign) and their 4 corner indices into the
#: corner order of ``Cube.points`` (index = 4 i + 2 j + k for low/high in x, y, z)
_FACES = {
    (0, -1): (0, 1, 3, 2),
    (0, 1): (4, 5, 7, 6),
    (1, -1): (0, 1, 5, 4),
    (1, 1): (2, 3, 7, 6),
    (2, -1): (0, 2, 6, 4),
    (2, 1): (1, 3, 7, 5),
}


@dataclass
class ViewTruth:
    """Projected truth of one view."""

    edges: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    vertices: list[np.ndarray] = field(default_factory=list)
    spheres: list[tuple[np.ndarray, float, float]] = field(default_factory=list)
    cube_faces: list[np.ndarray] = field(default_factory=list)
    cube_hulls: list[np.ndarray] = field(default_factory=list)
    ignore_edges: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    ignore_spheres: list[tuple[np.ndarray, float, float]] = field(default_factory=list)


def _cube_geometry(obj, camera):
    half = obj.size / 2
    grid = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)
    local = -half + grid * obj.size
    rot = yaw_matrix(obj.yaw)
    world = local @ rot.T + np.asarray(obj.center)
    cam = np.asarray(camera.location, dtype=float)
    faces = []
    for (axis, sign), idx in _FACES.items():
        normal = np.zeros(3)
        normal[axis] = sign
        normal = rot @ normal
        centre = world[list(idx)].mean(axis=0)
        if float(normal @ (cam - centre)) > 1e-9:
            faces.append(idx)
    return world, faces


def _outline(obj, camera) -> np.ndarray:
    """Convex hull (float32, k x 2) of the object's projection."""
    pts = camera.project(obj.points(camera)).astype(np.float32)
    return cv2.convexHull(pts).reshape(-1, 2)


def _depth(obj, camera) -> float:
    return float(np.linalg.norm(np.subtract(obj.center, camera.location)))


def _occluded(points: np.ndarray, own: int, objects, camera, hulls) -> np.ndarray:
    """Per point: inside the outline of an object nearer than object ``own``."""
    out = np.zeros(len(points), dtype=bool)
    mine = _depth(objects[own], camera)
    for k, obj in enumerate(objects):
        if k == own or _depth(obj, camera) >= mine:
            continue
        hull = hulls[k].reshape(-1, 1, 2)
        for i, (x, y) in enumerate(points):
            if cv2.pointPolygonTest(hull, (float(x), float(y)), measureDist=True) > 1.0:
                out[i] = True
    return out


def _inside(points: np.ndarray, width: int, height: int) -> bool:
    p = np.asarray(points)
    return bool(
        np.all(p[:, 0] >= MARGIN_PX)
        and np.all(p[:, 0] <= width - MARGIN_PX)
        and np.all(p[:, 1] >= MARGIN_PX)
        and np.all(p[:, 1] <= height - MARGIN_PX)
    )


def view_truth(scene, view: str) -> ViewTruth:
    """Project the visible cube edges, vertices and sphere silhouettes of one view."""
    camera = scene.camera(view)
    w, h = camera.width, camera.height
    objects = scene.objects
    hulls = [_outline(o, camera) for o in objects]
    truth = ViewTruth()
    for k, obj in enumerate(objects):
        if isinstance(obj, (Cube, RubikCube)):
            world, faces = _cube_geometry(obj, camera)
            img = camera.project(world)
            edges = set()
            for idx in faces:
                for a, b in zip(idx, idx[1:] + idx[:1], strict=True):
                    edges.add((min(a, b), max(a, b)))
                truth.cube_faces.append(img[list(idx)])
            truth.cube_hulls.append(hulls[k])
            for a, b in sorted(edges):
                samples = img[a] + np.linspace(0, 1, 21)[:, None] * (img[b] - img[a])
                ok = _inside(samples, w, h) and (
                    _occluded(samples, k, objects, camera, hulls).mean() <= OCCLUDED_MAX
                )
                (truth.edges if ok else truth.ignore_edges).append((img[a], img[b]))
            for v in sorted({i for idx in faces for i in idx}):
                p = img[v : v + 1]
                if _inside(p, w, h) and not _occluded(p, k, objects, camera, hulls)[0]:
                    truth.vertices.append(img[v])
        elif isinstance(obj, Sphere):
            pts = camera.project(obj.points(camera, count=180))
            (cx, cy), (d1, d2), _ = cv2.fitEllipse(pts.astype(np.float32))
            entry = (np.array([cx, cy]), max(d1, d2) / 2, min(d1, d2) / 2)
            ok = _inside(pts, w, h) and (
                _occluded(pts, k, objects, camera, hulls).mean() <= OCCLUDED_MAX
            )
            (truth.spheres if ok else truth.ignore_spheres).append(entry)
    return truth


# --- scoring -------------------------------------------------------------------------

EDGE_PX = 6.0
EDGE_DEG = 6.0
EDGE_COVER = 0.6
CORNER_PX = 6.0
SPHERE_CENTRE_REL = 0.15
SPHERE_CENTRE_PX = 4.0
SPHERE_AXIS_REL = 0.2


def _angle(p: np.ndarray, q: np.ndarray) -> float:
    d = np.subtract(q, p)
    return math.degrees(math.atan2(d[1], d[0])) % 180.0


def segment_matches(seg, edge, px: float = EDGE_PX, deg: float = EDGE_DEG, cover=EDGE_COVER):
    """Segment ``(p1, p2)`` lies along ``edge``: within ``deg`` of its direction, both
    ends within ``px`` of its line and at most ``px`` beyond its ends, covering at least
    ``cover`` of its length."""
    p1, p2 = (np.asarray(v, dtype=float) for v in seg)
    q1, q2 = (np.asarray(v, dtype=float) for v in edge)
    diff = abs(_angle(p1, p2) - _angle(q1, q2)) % 180.0
    if min(diff, 180.0 - diff) > deg:
        return False
    length = float(np.linalg.norm(q2 - q1))
    u = (q2 - q1) / length
    normal = np.array([-u[1], u[0]])
    ts = []
    for p in (p1, p2):
        t = float((p - q1) @ u)
        if abs(float((p - q1) @ normal)) > px or t < -px or t > length + px:
            return False
        ts.append(min(max(t, 0.0), length))
    return abs(ts[1] - ts[0]) >= cover * length


def sector_matches(sector, sphere) -> bool:
    """A full sector centred on the silhouette with semi-axes near its radius."""
    centre, major, minor = sphere
    tol = max(SPHERE_CENTRE_PX, SPHERE_CENTRE_REL * minor)
    if math.dist(sector.center, centre) > tol:
        return False
    a, b = max(sector.axes), min(sector.axes)
    return abs(a - major) <= SPHERE_AXIS_REL * major and abs(b - minor) <= SPHERE_AXIS_REL * minor


def _on_silhouette(seg, sphere, px: float = EDGE_PX) -> bool:
    centre, major, _ = sphere
    return all(abs(math.dist(p, centre) - major) <= px for p in seg)


@dataclass
class Score:
    """Counts over one or more views."""

    edges: int = 0
    edges_found: int = 0
    vertices: int = 0
    vertices_found: int = 0
    spheres: int = 0
    spheres_full: int = 0
    spheres_round: int = 0
    spurious_lines: int = 0
    spurious_sectors: int = 0
    lines: int = 0
    views: int = 0
    spurious_per_view: list[int] = field(default_factory=list)

    def add(self, other: Score) -> None:
        for name in ("edges", "edges_found", "vertices", "vertices_found", "spheres"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        for name in ("spheres_full", "spheres_round", "spurious_lines", "spurious_sectors"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.lines += other.lines
        self.views += other.views
        self.spurious_per_view += other.spurious_per_view

    def ratio(self, hits: str, total: str) -> float:
        t = getattr(self, total)
        return getattr(self, hits) / t if t else float("nan")


def score_view(layer0, truth: ViewTruth, round_ratio: float = 0.75) -> Score:
    """Score one extraction against one view's truth.

    A line is spurious when it matches no cube edge (visible or ignored, with the
    coverage requirement dropped) and does not lie on a sphere's silhouette; a sector
    is spurious when its centre is not near a sphere's silhouette centre.
    """
    lines = [(np.asarray(g.p1), np.asarray(g.p2)) for g in layer0.lines.values()]
    sectors = list(layer0.sectors.values())
    corners = [np.asarray(g.p) for g in layer0.corners.values()]
    s = Score(views=1, lines=len(lines))
    s.edges = len(truth.edges)
    s.edges_found = sum(any(segment_matches(ln, e) for ln in lines) for e in truth.edges)
    s.vertices = len(truth.vertices)
    s.vertices_found = sum(
        any(math.dist(c, v) <= CORNER_PX for c in corners) for v in truth.vertices
    )
    s.spheres = len(truth.spheres)
    for sphere in truth.spheres:
        good = [sc for sc in sectors if sector_matches(sc, sphere) and sc.full]
        s.spheres_full += bool(good)
        s.spheres_round += any(min(sc.axes) >= round_ratio * max(sc.axes) for sc in good)
    all_edges = truth.edges + truth.ignore_edges
    all_spheres = truth.spheres + truth.ignore_spheres
    for ln in lines:
        if any(segment_matches(ln, e, cover=0.0) for e in all_edges):
            continue
        if any(_on_silhouette(ln, sp) for sp in all_spheres):
            continue
        s.spurious_lines += 1
    for sc in sectors:
        near = any(
            math.dist(sc.center, sp[0]) <= max(SPHERE_CENTRE_PX, SPHERE_CENTRE_REL * sp[1]) * 2
            for sp in all_spheres
        )
        s.spurious_sectors += not near
    s.spurious_per_view = [s.spurious_lines + s.spurious_sectors]
    return s


# --- tests of the projection ---------------------------------------------------------


def _povray_or_skip() -> None:
    try:
        find_povray()
    except Exception as error:  # PovrayNotFoundError
        pytest.skip(f"povray is not installed ({error})")


def _scene_with(kind: type, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(50):
        scene = make_scene("icub", rng)
        if any(isinstance(o, kind) for o in scene.objects):
            return scene
    raise AssertionError("no scene with the wanted object")


def test_cube_vertices_and_edges_lie_on_the_rendered_mask():
    _povray_or_skip()
    scene = _scene_with(Cube, 5)
    view = "front"
    index = next(k for k, o in enumerate(scene.objects) if isinstance(o, Cube))
    mask = render_mask(scene, view, index).astype(np.uint8)
    truth = view_truth(scene, view)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    outline = max(contours, key=cv2.contourArea).reshape(-1, 1, 2).astype(np.float32)
    hull = truth.cube_hulls[0]
    # the projected outline is the mask's outline: the hull vertices lie on it
    for x, y in hull:
        assert abs(cv2.pointPolygonTest(outline, (float(x), float(y)), True)) <= 1.5
    # a cube seen from above shows 3 faces (or 2 face-on): 9 (7) edges, 7 (6) vertices
    assert len(truth.edges) + len(truth.ignore_edges) in (7, 9)
    assert len(truth.vertices) in (6, 7)
    # every visible vertex is inside the mask or on its border
    for v in truth.vertices:
        assert cv2.pointPolygonTest(outline, (float(v[0]), float(v[1])), True) >= -1.5


def test_sphere_silhouette_matches_the_rendered_mask():
    _povray_or_skip()
    scene = _scene_with(Sphere, 6)
    view = "left"
    index = next(k for k, o in enumerate(scene.objects) if isinstance(o, Sphere))
    mask = render_mask(scene, view, index).astype(np.uint8)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    (cx, cy), (d1, d2), _ = cv2.fitEllipse(max(contours, key=cv2.contourArea))
    truth = view_truth(scene, view)
    spheres = truth.spheres + truth.ignore_spheres
    centre, major, minor = min(spheres, key=lambda s: math.dist(s[0], (cx, cy)))
    assert math.dist(centre, (cx, cy)) <= 1.0
    assert abs(max(d1, d2) / 2 - major) <= 1.0
    assert abs(min(d1, d2) / 2 - minor) <= 1.0
    # perspective makes the silhouette an ellipse, but a nearly round one
    assert minor / major > 0.9
