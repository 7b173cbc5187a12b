"""Image noise for the synthetic set: salt-and-pepper, RGB speckle, Gaussian, JPEG.

A noise description is a string of terms joined by ``+`` (applied left to right):

* ``none``: nothing.
* ``sp-P``: salt and pepper; exactly ``round(P * H * W)`` distinct pixels (chosen
  uniformly) are set to black or white (each with probability 1/2), all three
  channels alike.  ``sp-0.03`` changes 3 % of the pixels.
* ``rgb-P``: RGB speckle ("RGB noise" of thesis §4.3); exactly ``round(P * H * W)``
  distinct pixels get a random colour, each channel drawn uniformly from 0..255.
  ``rgb-0.008`` is the thesis's 0.8 %.
* ``gauss-S``: every channel of every pixel gets independent Gaussian noise of
  standard deviation ``S`` grey levels, rounded and clipped to 0..255.
* ``jpeg-Q``: the image is encoded as JPEG at quality ``Q`` (1..100, OpenCV's
  encoder, 4:2:0 chroma subsampling) and decoded again: block and ringing
  artefacts as in a photographed or re-saved drawing.  Uses no randomness.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from hmlv.errors import ConfigError, did_you_mean

__all__ = ["NoiseTerm", "parse_noise", "format_noise", "apply_noise"]

_KINDS = ("none", "sp", "rgb", "gauss", "jpeg")


@dataclass(frozen=True)
class NoiseTerm:
    """One noise step.

    Parameters
    ----------
    kind : str
        ``sp``, ``rgb``, ``gauss`` or ``jpeg``.
    amount : float
        Pixel fraction (``sp``, ``rgb``), standard deviation in grey levels
        (``gauss``) or JPEG quality 1..100 (``jpeg``).
    """

    kind: str
    amount: float

    def __str__(self) -> str:
        return f"{self.kind}-{self.amount:g}"


def parse_noise(text: str) -> tuple[NoiseTerm, ...]:
    """Parse a noise description such as ``sp-0.03`` or ``sp-0.01+rgb-0.008``.

    Parameters
    ----------
    text : str
        The description; ``none`` (or empty) means no noise.

    Returns
    -------
    tuple of NoiseTerm
        The steps in order (empty for ``none``).

    Raises
    ------
    ConfigError
        An unknown kind, a missing or non-numeric amount, a fraction outside
        [0, 1] or a negative deviation.
    """
    terms: list[NoiseTerm] = []
    for raw in text.strip().split("+"):
        raw = raw.strip()
        if raw in ("", "none"):
            continue
        kind, sep, amount_text = raw.partition("-")
        if kind not in _KINDS or kind == "none":
            raise ConfigError(
                f"unknown noise kind '{kind}' in '{text}'{did_you_mean(kind, _KINDS)}"
                " (expected none, sp-P, rgb-P, gauss-SIGMA or jpeg-Q)"
            )
        try:
            amount = float(amount_text)
        except ValueError:
            raise ConfigError(f"noise '{raw}' needs a number after '{kind}-'") from None
        if not sep or not np.isfinite(amount) or amount < 0:
            raise ConfigError(f"noise '{raw}' needs a non-negative number after '{kind}-'")
        if kind in ("sp", "rgb") and amount > 1:
            raise ConfigError(f"noise '{raw}': the pixel fraction must be at most 1")
        if kind == "jpeg" and not (amount.is_integer() and 1 <= amount <= 100):
            raise ConfigError(f"noise '{raw}': the JPEG quality must be a whole number 1..100")
        terms.append(NoiseTerm(kind, amount))
    return tuple(terms)


def format_noise(terms: tuple[NoiseTerm, ...]) -> str:
    """Return the canonical string of ``terms`` (``none`` when empty)."""
    return "+".join(str(term) for term in terms) if terms else "none"


def apply_noise(
    image: np.ndarray, terms: tuple[NoiseTerm, ...] | str, rng: np.random.Generator
) -> np.ndarray:
    """Return a noisy copy of an ``H x W x 3`` uint8 image.

    Parameters
    ----------
    image : ndarray
        ``H x W x 3`` uint8.
    terms : tuple of NoiseTerm or str
        The noise (a description string is parsed with :func:`parse_noise`).
    rng : numpy.random.Generator
        The only source of randomness.

    Returns
    -------
    ndarray
        A new array; ``image`` is not modified.
    """
    if isinstance(terms, str):
        terms = parse_noise(terms)
    out = image.copy()
    height, width = out.shape[:2]
    flat = out.reshape(height * width, -1)
    for term in terms:
        if term.kind == "gauss":
            noisy = flat.astype(np.float64) + rng.normal(0.0, term.amount, size=flat.shape)
            flat[:] = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
            continue
        if term.kind == "jpeg":
            flat[:] = _jpeg(out, int(term.amount)).reshape(flat.shape)
            continue
        count = int(round(term.amount * height * width))
        if count == 0:
            continue
        chosen = rng.choice(height * width, size=count, replace=False)
        if term.kind == "sp":
            values = np.where(rng.random(count) < 0.5, 0, 255).astype(np.uint8)
            flat[chosen] = values[:, None]
        else:  # rgb
            flat[chosen] = rng.integers(0, 256, size=(count, flat.shape[1]), dtype=np.uint8)
    return out


def _jpeg(image: np.ndarray, quality: int) -> np.ndarray:
    """Encode an RGB image as JPEG at ``quality`` and decode it again."""
    bgr = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_RGB2BGR)
    ok, encoded = cv2.imencode(".jpg", bgr, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:  # pragma: no cover - OpenCV always encodes a uint8 RGB image
        raise ValueError("cannot encode the image as JPEG")
    return cv2.cvtColor(cv2.imdecode(encoded, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
