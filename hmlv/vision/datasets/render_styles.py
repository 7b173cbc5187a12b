"""Table-top scenes that vary the way users' renders and photographs do.

A :class:`RenderStyle` fixes what a style family of rendered cubes and spheres
holds; :func:`make_styled_scene` draws one scene of it:

* **table**: ``plain`` (one matte colour, a random light or mid tone), ``granite``
  (POV-Ray's granite pattern between two random browns or greys, grain 0.8-2 cm) or
  ``wood`` (POV-Ray's wood rings with turbulence, three random wood tones, rings
  2-6 cm apart, their axis nearly level and turned by a random angle, so the top
  shows long grain stripes); ``any`` picks one per scene.
* **light**: ``point`` (one key light casting hard shadows, a shadowless fill) or
  ``area`` (the key light a 0.3-0.6 m square area light: soft shadows);
  ``any`` picks one per scene.
* **palette**: ``basic`` (six saturated colours of ``hmlv render``'s iCub set: red,
  green, blue, yellow, orange, purple) or ``all`` (those plus white, light yellow,
  cyan, light green, pink, light grey and dark brown, every colour a cube may have).
* **camera**: the front view looks at the table point ``(0, 0, 0.05)`` from
  0.8-1.1 m away and 25-45 degrees above the table top, turned by up to 20 degrees
  about the vertical, 35-45 degree horizontal field of view; ``left`` and ``right``
  move it 12 cm sideways (its fixation 4 cm), as a robot head stepping across.
* **objects**: 1-3 cubes (side 6-12 cm, any yaw) and spheres (radius 3-6 cm),
  cube or sphere with equal odds, never touching; ``single`` puts one large object
  (cube side 10-14 cm or sphere radius 5-7 cm) alone on the table.

Truth is the projected silhouette box of each object
(:func:`hmlv.vision.datasets.render.project_bbox`), exact for every variation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError

from .camera import PinholeCamera
from .render import _COLOURS as ICUB_COLOURS
from .render import Scene
from .scene import Cube, Light, Sphere

__all__ = ["RenderStyle", "TABLES", "LIGHTS", "PALETTES", "make_styled_scene"]

#: table surfaces
TABLES: tuple[str, ...] = ("plain", "granite", "wood")
#: key-light kinds
LIGHTS: tuple[str, ...] = ("point", "area")
#: object colour palettes
PALETTES: dict[str, tuple[tuple[float, float, float], ...]] = {"basic": ICUB_COLOURS[:6]}
PALETTES["all"] = PALETTES["basic"] + (
    (0.92, 0.92, 0.9),
    (0.95, 0.9, 0.2),
    (0.1, 0.75, 0.8),
    (0.35, 0.8, 0.3),
    (0.95, 0.55, 0.7),
    (0.7, 0.7, 0.72),
    (0.3, 0.18, 0.1),
)


@dataclass(frozen=True)
class RenderStyle:
    """What one family of rendered scenes varies (module docstring).

    Parameters
    ----------
    table : {"plain", "granite", "wood", "any"}
    light : {"point", "area", "any"}
    palette : {"basic", "all"}
    single : bool
        One large object per scene instead of 1-3.
    """

    table: str = "granite"
    light: str = "point"
    palette: str = "basic"
    single: bool = False

    def __post_init__(self) -> None:
        if self.table not in (*TABLES, "any"):
            raise ConfigError(f"unknown table '{self.table}' ({', '.join(TABLES)} or any)")
        if self.light not in (*LIGHTS, "any"):
            raise ConfigError(f"unknown light '{self.light}' ({', '.join(LIGHTS)} or any)")
        if self.palette not in PALETTES:
            raise ConfigError(f"unknown palette '{self.palette}' ({', '.join(PALETTES)})")


def _pick(choice: str, options: tuple[str, ...], rng: np.random.Generator) -> str:
    return options[int(rng.integers(0, len(options)))] if choice == "any" else choice


def _rgb(colour) -> str:
    return "rgb <" + ", ".join(f"{float(c):.3f}" for c in colour) + ">"


def _table(kind: str, rng: np.random.Generator) -> str:
    """POV-Ray text of the table top (a box whose top face is ``y = 0``)."""
    box = "box { <-1.5, -0.04, -1.5>, <1.5, 0, 1.5> "
    finish = "finish { ambient 0.12 diffuse 0.75 specular 0.05 }"
    if kind == "plain":
        tone = rng.uniform(0.3, 0.85)
        tint = rng.uniform(0.85, 1.1, 3)
        return box + f"pigment {{ {_rgb(np.clip(tone * tint, 0, 1))} }} {finish} }}"
    if kind == "granite":
        dark = rng.uniform(0.25, 0.5) * rng.uniform(0.75, 1.0, 3)
        light = np.clip(dark + rng.uniform(0.15, 0.35), 0, 1)
        grain = rng.uniform(0.008, 0.02)
        return (box + f"pigment {{ granite scale {grain:.5f} color_map {{ [0 {_rgb(dark)}] "
                f"[1 {_rgb(light)}] }} }} {finish} }}")
    base = np.array([0.55, 0.37, 0.2]) * rng.uniform(0.7, 1.3)
    tones = [np.clip(base * f, 0, 1) for f in (1.0, 0.8, 1.1)]
    rings = rng.uniform(0.02, 0.06)
    turn = rng.uniform(0, 180)
    tilt = rng.uniform(1.0, 6.0)   # ring axis nearly level: long grain stripes on the top
    return (box + f"pigment {{ wood turbulence {rng.uniform(0.03, 0.12):.3f} scale {rings:.4f} "
            f"rotate <{tilt:.2f}, {turn:.1f}, 0> color_map {{ [0 {_rgb(tones[0])}] "
            f"[0.6 {_rgb(tones[1])}] [1 {_rgb(tones[2])}] }} }} {finish} }}")


def _objects(style: RenderStyle, rng: np.random.Generator) -> list:
    palette = PALETTES[style.palette]
    count = 1 if style.single else int(rng.integers(1, 4))
    colours = rng.permutation(len(palette))
    taken: list[tuple[float, float, float]] = []
    objects: list = []
    for k in range(count):
        colour = palette[int(colours[k])]
        cube = rng.random() < 0.5
        if style.single:
            extent = rng.uniform(0.1, 0.14) if cube else rng.uniform(0.05, 0.07)
        else:
            extent = rng.uniform(0.06, 0.12) if cube else rng.uniform(0.03, 0.06)
        reach = extent * 0.71 if cube else extent
        for _ in range(500):
            x, z = rng.uniform(-0.2, 0.2), rng.uniform(-0.06, 0.18)
            if all(np.hypot(x - tx, z - tz) >= reach + tr + 0.02 for tx, tz, tr in taken):
                break
        else:
            raise ConfigError("cannot place the objects on the table without overlap")
        taken.append((x, z, reach))
        if cube:
            objects.append(Cube((x, extent / 2, z), float(extent), float(rng.uniform(0, 90)),
                                colour))
        else:
            objects.append(Sphere((x, extent, z), float(extent), colour))
    return objects


def _views(rng: np.random.Generator, size: tuple[int, int]):
    width, height = size
    distance = rng.uniform(0.8, 1.1)
    elevation = np.deg2rad(rng.uniform(25.0, 45.0))
    azimuth = np.deg2rad(rng.uniform(-20.0, 20.0))
    fov = float(rng.uniform(35.0, 45.0))
    target = np.array([0.0, 0.0, 0.05])
    back = np.array([np.sin(azimuth), 0.0, -np.cos(azimuth)])
    location = target + distance * (np.cos(elevation) * back + np.array([0, np.sin(elevation), 0]))
    side = np.array([np.cos(azimuth), 0.0, np.sin(azimuth)])
    views = []
    for name, shift in (("front", 0.0), ("left", -0.12), ("right", 0.12)):
        eye = tuple(float(v) for v in location + shift * side)
        look = tuple(float(v) for v in target + shift / 3 * side)
        views.append((name, PinholeCamera(eye, look, fov, width, height)))
    return tuple(views)


def make_styled_scene(style: RenderStyle, rng: np.random.Generator,
                      size: tuple[int, int] = (640, 480)):
    """Draw one scene of ``style`` (module docstring) with front/left/right views.

    Parameters
    ----------
    style : RenderStyle
        What the family varies.
    rng : numpy.random.Generator
        The only source of randomness.
    size : tuple of int
        Image ``(width, height)``.

    Returns
    -------
    hmlv.vision.datasets.render.Scene
    """
    table = _pick(style.table, TABLES, rng)
    light = _pick(style.light, LIGHTS, rng)
    objects = _objects(style, rng)
    sky = rng.uniform(0.45, 0.75, 3)
    setting = "\n".join([
        f"background {{ color {_rgb(sky)} }}",
        f"plane {{ y, -0.75 pigment {{ {_rgb(sky * 0.5)} }} }}",
        _table(table, rng),
    ])
    key_at = (float(rng.uniform(-0.8, 0.8)), float(rng.uniform(1.2, 1.8)),
              float(rng.uniform(-1.0, -0.3)))
    strength = float(rng.uniform(0.8, 1.0))
    key = Light(key_at, (strength,) * 3,
                area=float(rng.uniform(0.3, 0.6)) if light == "area" else None)
    fill = Light((0.0, 1.2, -1.5), (0.3, 0.3, 0.3), shadows=False)
    return Scene(tuple(objects), (key, fill), setting, _views(rng, size))
