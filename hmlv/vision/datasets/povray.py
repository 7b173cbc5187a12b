"""Running POV-Ray: scene text in, RGB image out (in a private temp folder)."""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

import cv2
import numpy as np

from hmlv.errors import ConfigError, VisionError

__all__ = ["PovrayNotFoundError", "find_povray", "run_povray"]


class PovrayNotFoundError(ConfigError):
    """``povray`` is not installed (not on ``PATH``).  Exit status 2."""


def find_povray() -> str:
    """Return the path of the ``povray`` executable.

    Raises
    ------
    PovrayNotFoundError
        When ``povray`` is not on ``PATH``.
    """
    path = shutil.which("povray")
    if path is None:
        raise PovrayNotFoundError(
            "povray is not installed (not on PATH); install it, e.g. 'apt-get install povray'"
        )
    return path


def run_povray(
    scene: str,
    width: int,
    height: int,
    *,
    antialias: float | None = 0.3,
    timeout: float = 120.0,
) -> np.ndarray:
    """Render POV-Ray scene text and return the image.

    Runs ``povray +I scene.pov +O out.png +W.. +H.. -D +FN`` quietly in a temp
    folder, checks the exit status and that the PNG exists.

    Parameters
    ----------
    scene : str
        The scene description.
    width, height : int
        Image size in pixels.
    antialias : float or None
        POV-Ray's ``+A`` threshold, or None for no anti-aliasing.
    timeout : float
        Seconds before giving up.

    Returns
    -------
    ndarray
        ``height x width x 3`` uint8 RGB.

    Raises
    ------
    PovrayNotFoundError
        ``povray`` is not on ``PATH``.
    VisionError
        POV-Ray failed, timed out or wrote no image.
    """
    exe = find_povray()
    with tempfile.TemporaryDirectory(prefix="hmlv-povray-") as tmp:
        folder = Path(tmp)
        (folder / "scene.pov").write_text(scene, encoding="utf-8")
        args = [exe, "+Iscene.pov", "+Oout.png", f"+W{width}", f"+H{height}", "-D", "+FN", "-GA"]
        args.append(f"+A{antialias}" if antialias is not None else "-A")
        try:
            done = subprocess.run(
                args, cwd=folder, capture_output=True, text=True, timeout=timeout, check=False
            )
        except subprocess.TimeoutExpired:
            raise VisionError(f"povray did not finish within {timeout:g} s") from None
        except OSError as error:
            raise VisionError(f"cannot run povray: {error}") from None
        out = folder / "out.png"
        if done.returncode != 0 or not out.exists():
            tail = " ".join((done.stderr or done.stdout or "").strip().splitlines()[-3:])
            raise VisionError(f"povray failed (exit status {done.returncode}): {tail[-300:]}")
        image = cv2.imread(str(out), cv2.IMREAD_COLOR)
    if image is None or image.shape[:2] != (height, width):
        raise VisionError("povray wrote an unreadable or wrongly sized image")
    return cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
