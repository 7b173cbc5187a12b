"""Rendered stand-ins for the thesis's iCub (§4.4) and Kinect (§4.5) sets, with POV-Ray.

* **icub**: 1-3 cubes and spheres (plain saturated colours, cube side 5-8 cm,
  sphere radius 2.5-4 cm) on a table with a fine granite texture, lit from above,
  each scene seen from three head positions: ``front`` (camera at ``(0, 0.45, -0.5)``
  looking at ``(0, 0, 0.05)``), ``left`` and ``right`` (camera moved 12 cm sideways,
  fixation moved 4 cm, as a robot head stepping across the table); 50 degree
  horizontal field of view.
* **kinect**: one Rubik's-style cube (5.7 cm, dark body, 3 x 3 stickers per face in
  scrambled colours with per-sticker brightness and tint jitter, so faces are not
  uniform) on a wooden table before a wall, lit unevenly by a close light that fades
  with distance (``fade_power 2``) from a random side plus a weak fill, and an
  exposure gain drifting smoothly from view to view (0.75-1.25); 11 views
  (``view-00`` .. ``view-10``) from a camera orbiting the cube in steps of 5 degrees
  (azimuth ``-25 + 5k`` degrees plus a per-scene offset), 57 degree field of view
  (the Kinect's).
  No other object or clutter: the thesis describes its real images as a Rubik's cube
  alone (§4.1.1, §4.5, Table A.3), so none is added (and truth holds the cube only).

Ground truth: each object's box is the extent of its projected silhouette points
(cube corners; the sphere's grazing circle; every sticker corner) under the same
:class:`~hmlv.vision.datasets.camera.PinholeCamera` written into the scene,
clipped to the image; amodal (the full extent also where another object hides
part of it).  Objects wholly outside a view are left out of that view's truth.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hmlv.errors import ConfigError, did_you_mean

from .camera import PinholeCamera
from .files import write_png
from .povray import PovrayNotFoundError, find_povray, run_povray
from .scene import Cube, Light, RubikCube, Sphere
from .truth import TruthImage, TruthObject, TruthSet, write_truth

__all__ = [
    "RENDER_SETS",
    "PovrayNotFoundError",
    "RenderSpec",
    "find_povray",
    "Scene",
    "make_icub_scene",
    "make_kinect_scene",
    "make_scene",
    "project_bbox",
    "scene_to_pov",
    "render_view",
    "view_names",
    "render_mask",
    "generate_render_set",
]

#: the rendered sets
RENDER_SETS: tuple[str, ...] = ("icub", "kinect")

SceneObject = Cube | Sphere | RubikCube

_COLOURS = (
    (0.85, 0.1, 0.1),
    (0.1, 0.65, 0.15),
    (0.1, 0.25, 0.85),
    (0.9, 0.8, 0.1),
    (0.8, 0.35, 0.05),
    (0.6, 0.1, 0.7),
    (0.1, 0.7, 0.75),
)
_RUBIK = (
    (0.92, 0.92, 0.9),
    (0.95, 0.85, 0.05),
    (0.8, 0.05, 0.05),
    (0.95, 0.45, 0.02),
    (0.05, 0.2, 0.75),
    (0.05, 0.6, 0.2),
)


@dataclass(frozen=True)
class RenderSpec:
    """Options of the rendered sets.

    Parameters
    ----------
    dataset : str
        ``icub`` or ``kinect``.
    size : tuple of int
        Image ``(width, height)``.
    antialias : float or None
        POV-Ray ``+A`` threshold (None: off).
    """

    dataset: str = "icub"
    size: tuple[int, int] = (640, 480)
    antialias: float | None = 0.3

    def __post_init__(self) -> None:
        if self.dataset not in RENDER_SETS:
            hint = did_you_mean(self.dataset, RENDER_SETS)
            raise ConfigError(f"unknown render set '{self.dataset}'{hint} (icub or kinect)")
        width, height = self.size
        if width < 16 or height < 16 or width > 8192 or height > 8192:
            raise ConfigError(f"bad image size {width}x{height}")


@dataclass(frozen=True)
class Scene:
    """A scene: objects, lights, a setting and the named views.

    Attributes
    ----------
    objects : tuple
        :class:`Cube`, :class:`Sphere` or :class:`RubikCube` objects.
    lights : tuple of Light
        The light sources.
    setting : str
        POV-Ray text of the table, floor, walls and sky (drawn only in full renders).
    views : tuple of (str, PinholeCamera)
        View name and camera, in order.
    exposures : tuple of float
        Per-view gain applied to the rendered image (a camera's auto exposure);
        empty means 1 for every view.
    """

    objects: tuple[SceneObject, ...]
    lights: tuple[Light, ...]
    setting: str
    views: tuple[tuple[str, PinholeCamera], ...]
    exposures: tuple[float, ...] = ()

    def exposure(self, view: str) -> float:
        """The gain of ``view`` (1 when the scene has none)."""
        if not self.exposures:
            return 1.0
        names = [name for name, _ in self.views]
        if view not in names:
            self.camera(view)  # raises the unknown-view error
        return self.exposures[names.index(view)]

    def camera(self, view: str) -> PinholeCamera:
        """The camera of ``view``."""
        for name, camera in self.views:
            if name == view:
                return camera
        names = [name for name, _ in self.views]
        raise ConfigError(f"unknown view '{view}'{did_you_mean(view, names)}")


def _free_spot(
    rng: np.random.Generator,
    radius: float,
    taken: list[tuple[float, float, float]],
    xs: tuple[float, float],
    zs: tuple[float, float],
) -> tuple[float, float]:
    for _ in range(500):
        x, z = rng.uniform(*xs), rng.uniform(*zs)
        if all(np.hypot(x - tx, z - tz) >= radius + tr + 0.02 for tx, tz, tr in taken):
            taken.append((x, z, radius))
            return x, z
    raise ConfigError("cannot place the objects on the table without overlap")


def make_icub_scene(rng: np.random.Generator, size: tuple[int, int] = (640, 480)) -> Scene:
    """A table-top scene with 1-3 cubes and spheres and front/left/right views."""
    width, height = size
    count = int(rng.integers(1, 4))
    taken: list[tuple[float, float, float]] = []
    objects: list[SceneObject] = []
    colours = rng.permutation(len(_COLOURS))
    for k in range(count):
        colour = _COLOURS[int(colours[k])]
        if rng.random() < 0.5:
            side = float(rng.uniform(0.05, 0.08))
            x, z = _free_spot(rng, side * 0.71, taken, (-0.14, 0.14), (-0.04, 0.14))
            objects.append(Cube((x, side / 2, z), side, float(rng.uniform(0, 90)), colour))
        else:
            radius = float(rng.uniform(0.025, 0.04))
            x, z = _free_spot(rng, radius, taken, (-0.14, 0.14), (-0.04, 0.14))
            objects.append(Sphere((x, radius, z), radius, colour))
    tone = rng.uniform(0.85, 1.1)
    dark = tuple(float(c * tone) for c in (0.5, 0.36, 0.22))
    light = tuple(float(min(1.0, c * tone)) for c in (0.72, 0.56, 0.38))
    grain = rng.uniform(0.008, 0.015)
    setting = "\n".join(
        [
            "background { color rgb <0.55, 0.62, 0.7> }",
            "plane { y, -0.75 pigment { rgb <0.35, 0.35, 0.38> } }",
            "box { <-0.6, -0.04, -0.45>, <0.6, 0, 0.6> "
            f"pigment {{ granite scale {grain:.5f} color_map {{ [0 rgb <{dark[0]:.3f}, "
            f"{dark[1]:.3f}, {dark[2]:.3f}>] [1 rgb <{light[0]:.3f}, {light[1]:.3f}, "
            f"{light[2]:.3f}>] }} }} finish {{ ambient 0.15 diffuse 0.75 }} }}",
        ]
    )
    lights = (
        Light((float(rng.uniform(-0.6, 0.6)), 1.6, -0.8), (0.9, 0.9, 0.9)),
        Light((0.0, 1.2, -1.5), (0.3, 0.3, 0.3), shadows=False),
    )
    views = []
    for name, shift in (("front", 0.0), ("left", -0.12), ("right", 0.12)):
        camera = PinholeCamera((shift, 0.45, -0.5), (shift / 3, 0.0, 0.05), 50.0, width, height)
        views.append((name, camera))
    return Scene(tuple(objects), lights, setting, tuple(views))


def make_kinect_scene(rng: np.random.Generator, size: tuple[int, int] = (640, 480)) -> Scene:
    """A Rubik's-style cube under uneven light, 11 views 5 degrees apart."""
    width, height = size
    side = 0.057
    stickers = []
    for _ in range(54):
        base = np.asarray(_RUBIK[int(rng.integers(0, len(_RUBIK)))])
        tint = base * rng.uniform(0.7, 1.05) + rng.uniform(-0.06, 0.06, 3)
        stickers.append(tuple(float(c) for c in np.clip(tint, 0.0, 1.0)))
    cube = RubikCube((0.0, side / 2, 0.0), side, float(rng.uniform(0, 90)), tuple(stickers))
    wall = rng.uniform(0.55, 0.8)
    setting = "\n".join(
        [
            "background { color rgb <0.2, 0.2, 0.22> }",
            f"plane {{ z, 0.9 pigment {{ rgb <{wall:.3f}, {wall * 0.95:.3f}, {wall * 0.85:.3f}> }}"
            " finish { ambient 0.1 diffuse 0.7 } }",
            "box { <-1.2, -0.04, -1.2>, <1.2, 0, 0.9> pigment { wood turbulence 0.08 "
            "scale 0.04 rotate <90, 20, 0> color_map { [0 rgb <0.55, 0.37, 0.2>] "
            "[0.6 rgb <0.45, 0.28, 0.14>] [1 rgb <0.6, 0.42, 0.25>] } } "
            "finish { ambient 0.1 diffuse 0.75 specular 0.05 } }",
        ]
    )
    side_sign = 1.0 if rng.random() < 0.5 else -1.0
    key = Light(
        (side_sign * float(rng.uniform(0.25, 0.5)), float(rng.uniform(0.25, 0.45)), -0.15),
        (1.6, 1.5, 1.35),
        fade_distance=0.35,
    )
    fill = Light((-side_sign * 0.8, 1.0, -1.0), (0.18, 0.18, 0.2), shadows=False)
    offset = float(rng.uniform(-10, 10))
    distance = float(rng.uniform(0.3, 0.4))
    elevation = float(rng.uniform(0.12, 0.22))
    target = (float(rng.uniform(-0.02, 0.02)), side / 2, float(rng.uniform(-0.02, 0.02)))
    views = []
    for k in range(11):
        azimuth = np.deg2rad(-25.0 + 5.0 * k + offset)
        location = (distance * np.sin(azimuth), elevation, -distance * np.cos(azimuth))
        camera = PinholeCamera(tuple(float(v) for v in location), target, 57.0, width, height)
        views.append((f"view-{k:02d}", camera))
    # the sensor's exposure drifts as it turns: a smooth gain between about 0.75 and 1.25
    phase = float(rng.uniform(0, 2 * np.pi))
    swing = float(rng.uniform(0.1, 0.25))
    exposures = tuple(float(1 + swing * np.sin(phase + 0.6 * k)) for k in range(11))
    return Scene((cube,), (key, fill), setting, tuple(views), exposures)


def make_scene(dataset: str, rng: np.random.Generator, size: tuple[int, int] = (640, 480)) -> Scene:
    """Make a scene of ``dataset`` (``icub`` or ``kinect``)."""
    RenderSpec(dataset, size)
    if dataset == "icub":
        return make_icub_scene(rng, size)
    return make_kinect_scene(rng, size)


def project_bbox(obj: SceneObject, camera: PinholeCamera) -> tuple[float, ...] | None:
    """Projected box ``(x, y, w, h)`` of ``obj`` clipped to the image, or None if outside.

    Parameters
    ----------
    obj : Cube, Sphere or RubikCube
        The object.
    camera : PinholeCamera
        The view.

    Returns
    -------
    tuple of float or None
        Box in pixels (edges, so a box covering pixel columns 3..5 is ``x=3, w=3``).
    """
    pts = camera.project(obj.points(camera))
    if np.isnan(pts).any():
        return None
    x0 = max(0.0, float(pts[:, 0].min()))
    y0 = max(0.0, float(pts[:, 1].min()))
    x1 = min(float(camera.width), float(pts[:, 0].max()))
    y1 = min(float(camera.height), float(pts[:, 1].max()))
    if x1 - x0 < 1.0 or y1 - y0 < 1.0:
        return None
    return (round(x0, 1), round(y0, 1), round(x1 - x0, 1), round(y1 - y0, 1))


def scene_to_pov(scene: Scene, view: str, only: int | None = None) -> str:
    """POV-Ray text of ``scene`` seen from ``view``.

    Parameters
    ----------
    scene : Scene
        The scene.
    view : str
        One of its view names.
    only : int, optional
        Render only object ``only`` in flat white on black (no setting, no lights):
        its pixel mask.
    """
    lines = ["#version 3.7;", "global_settings { assumed_gamma 1.0 max_trace_level 5 }"]
    lines.append(scene.camera(view).to_pov())
    if only is None:
        lines.append(scene.setting)
        lines += [light.pov() for light in scene.lights]
        lines += [obj.pov() for obj in scene.objects]
    else:
        lines.append("background { color rgb 0 }")
        lines.append(scene.objects[only].pov(flat=True))
    return "\n".join(lines) + "\n"


def render_view(
    scene: Scene, view: str, *, antialias: float | None = 0.3
) -> tuple[np.ndarray, TruthImage]:
    """Render one view at its camera's size; return the RGB image and its truth.

    Returns
    -------
    tuple
        ``(image, truth)`` where ``truth.image`` is a placeholder ``"image.png"``.
    """
    camera = scene.camera(view)
    text = scene_to_pov(scene, view)
    image = run_povray(text, camera.width, camera.height, antialias=antialias)
    gain = scene.exposure(view)
    if gain != 1.0:
        image = np.clip(np.rint(image * gain), 0, 255).astype(np.uint8)
    objects = []
    for obj in scene.objects:
        box = project_bbox(obj, camera)
        if box is not None:
            objects.append(TruthObject(obj.label, box))
    return image, TruthImage("image.png", tuple(objects), "none", view)


def view_names(dataset: str) -> tuple[str, ...]:
    """The view names of every scene of ``dataset``."""
    if dataset == "icub":
        return ("front", "left", "right")
    return tuple(f"view-{k:02d}" for k in range(11))


def render_mask(scene: Scene, view: str, index: int) -> np.ndarray:
    """Boolean pixel mask of object ``index`` alone in ``view`` (no anti-aliasing)."""
    camera = scene.camera(view)
    text = scene_to_pov(scene, view, only=index)
    image = run_povray(text, camera.width, camera.height, antialias=None)
    return image.max(axis=2) > 127


def generate_render_set(
    outdir: str | os.PathLike,
    n_scenes: int,
    rng: np.random.Generator,
    spec: RenderSpec | None = None,
    *,
    views: tuple[str, ...] | None = None,
    progress: Callable[[int], None] | None = None,
    scene_maker: Callable[[np.random.Generator, tuple[int, int]], Scene] | None = None,
    prefix: str | None = None,
) -> TruthSet:
    """Render ``n_scenes`` scenes, every view, into ``outdir`` with ``truth.json``.

    Images are named ``{dataset}_{scene:04d}_{view}.png`` (``icub_0003_left.png``,
    ``kinect_0000_view-07.png``).

    Parameters
    ----------
    outdir : path-like
        Output folder (created if missing).
    n_scenes : int
        Scenes (3 images each for icub, 11 for kinect).
    rng : numpy.random.Generator
        The only source of randomness.
    spec : RenderSpec, optional
        Options (default icub at 640x480).
    views : tuple of str, optional
        Render only these views of each scene (the scenes are the same as without).
    progress : callable, optional
        Called with 1 after each image.
    scene_maker : callable, optional
        ``scene_maker(rng, size)`` makes each scene instead of the data set's own
        maker (a style family's, :mod:`~hmlv.vision.datasets.render_styles`); its
        scenes must have the data set's view names.
    prefix : str, optional
        Image names start with this instead of the data set's name.

    Returns
    -------
    TruthSet
        What ``outdir/truth.json`` holds.

    Raises
    ------
    PovrayNotFoundError
        ``povray`` is not on ``PATH`` (checked before anything is written).
    """
    spec = spec or RenderSpec()
    if n_scenes < 0:
        raise ConfigError("the number of scenes must be non-negative")
    names = view_names(spec.dataset)
    for view in views or ():
        if view not in names:
            raise ConfigError(f"unknown view '{view}'{did_you_mean(view, names)}")
    find_povray()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    entries = []
    for index in range(n_scenes):
        if scene_maker is None:
            scene = make_scene(spec.dataset, rng, spec.size)
        else:
            scene = scene_maker(rng, spec.size)
        for view, _ in scene.views:
            if views is not None and view not in views:
                continue
            image, truth = render_view(scene, view, antialias=spec.antialias)
            name = f"{prefix or spec.dataset}_{index:04d}_{view}.png"
            write_png(outdir / name, image)
            entries.append(TruthImage(name, truth.objects, truth.noise, truth.view))
            if progress is not None:
                progress(1)
    result = TruthSet(tuple(entries))
    write_truth(outdir / "truth.json", result)
    return result
