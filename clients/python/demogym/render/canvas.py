"""The drawing machinery every plant's drawer shares: a 600x400 RGB canvas
(Pillow's ImageDraw) with a metres-to-pixels view, and the frame as a
(400, 600, 3) uint8 numpy array."""
from __future__ import annotations

import functools
import os
from typing import Any, Sequence, Tuple

import numpy as np
from PIL import Image, ImageDraw, ImageFont

WIDTH, HEIGHT = 600, 400
BACKGROUND = (255, 255, 255)
Color = Tuple[int, int, int]
TEXT_PX = 20  # header text height: still 10 px in the report's half-size GIF frames
HEADER_PX = 34  # the band at the top the headers take; plants are drawn below it


@functools.lru_cache(maxsize=None)
def font(size_px: int = TEXT_PX) -> Any:
    """DejaVu Sans at size_px (the system's, else matplotlib's copy), else
    Pillow's small built-in bitmap font."""
    candidates = ["DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"]
    try:
        import matplotlib
        candidates.append(os.path.join(matplotlib.get_data_path(), "fonts", "ttf",
                                       "DejaVuSans.ttf"))
    except ImportError:  # pragma: no cover - matplotlib is installed with the report
        pass
    for candidate in candidates:
        try:
            return ImageFont.truetype(candidate, size_px)
        except OSError:
            continue
    return ImageFont.load_default()  # pragma: no cover


class View:
    """World (x right, y up, metres) to pixels (column right, row down):
    px = cx + scale x, py = cy - scale y."""

    def __init__(self, cx: float, cy: float, scale: float) -> None:
        self.cx, self.cy, self.scale = cx, cy, scale

    def px(self, x: float, y: float) -> Tuple[float, float]:
        return self.cx + self.scale * x, self.cy - self.scale * y


class Canvas:
    """One frame being drawn; `frame()` hands it back as an array. Pillow
    draws straight into a numpy RGBX buffer (Image.frombuffer shares it):
    Image.tobytes, the usual way out, costs more than the drawing."""

    def __init__(self) -> None:
        self._pixels = np.empty((HEIGHT, WIDTH, 4), dtype=np.uint8)
        self._pixels[:, :, :3] = BACKGROUND
        self.image = Image.frombuffer("RGBX", (WIDTH, HEIGHT), self._pixels, "raw", "RGBX", 0, 1)
        self.image.readonly = False  # draw into the shared buffer, not a copy of it
        self.draw = ImageDraw.Draw(self.image)

    def line(self, view: View, a: Sequence[float], b: Sequence[float], color: Color,
             width: int = 2) -> None:
        self.draw.line([view.px(*a), view.px(*b)], fill=color, width=width)

    def disc(self, view: View, c: Sequence[float], radius_px: float, color: Color,
             outline: Color = (0, 0, 0)) -> None:
        x, y = view.px(*c)
        self.draw.ellipse([x - radius_px, y - radius_px, x + radius_px, y + radius_px],
                          fill=color, outline=outline)

    def box(self, view: View, lo: Sequence[float], hi: Sequence[float], color: Color,
            outline: Color = (0, 0, 0)) -> None:
        (x0, y1), (x1, y0) = view.px(*lo), view.px(*hi)
        self.draw.rectangle([x0, y0, x1, y1], fill=color, outline=outline)

    def text(self, xy: Tuple[float, float], text: str, color: Color = (0, 0, 0),
             size_px: int = TEXT_PX) -> None:
        self.draw.text(xy, text, fill=color, font=font(size_px))

    def frame(self) -> np.ndarray:
        return np.ascontiguousarray(self._pixels[:, :, :3])


def pressure_color(p_bar: float, p_max_bar: float = 6.0) -> Color:
    """Blue (0 bar gauge) to red (p_max_bar), linearly."""
    f = float(np.clip(p_bar / p_max_bar, 0.0, 1.0))
    return int(40 + 215 * f), 60, int(255 - 215 * f)
