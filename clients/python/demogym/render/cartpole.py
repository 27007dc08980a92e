"""CartPoleSwingUp-v0 and CartPoleSwingUpHome-v0 (docs/design.md §4.1): the
cart on its track, the pole (L = 1 m, theta = 0 upright, positive towards
+x). Only the Home task has track limits (|x| = 2.4 m, it terminates beyond
them): draw_home marks them in red. SwingUp's track is infinite: draw marks
every metre with a small grey tick (labelled every 2 m) instead, and the view
follows the cart past 2.6 m.
"""
from __future__ import annotations

import numpy as np

from demogym.render.canvas import Canvas, View

TRACK_LIMIT = 2.4  # m
POLE_LENGTH = 1.0  # m
SCALE = 100.0  # px per m: the view spans +-3 m
_CART_W, _CART_H = 0.4, 0.2  # m


def _draw(state: np.ndarray, track_limits: bool) -> np.ndarray:
    x, theta = float(state[0]), float(state[2])
    # keep the cart in view: the camera moves once it is 2.6 m off centre
    shift = float(np.sign(x)) * max(0.0, abs(x) - 2.6)
    view = View(300.0 - SCALE * shift, 260.0, SCALE)
    c = Canvas()
    c.line(view, (shift - 3.5, 0.0), (shift + 3.5, 0.0), (120, 120, 120), 2)
    if track_limits:
        for limit in (-TRACK_LIMIT, TRACK_LIMIT):
            c.line(view, (limit, -0.25), (limit, 0.25), (200, 0, 0), 4)
    else:
        for metre in range(int(np.floor(shift - 3.5)), int(np.ceil(shift + 3.5)) + 1):
            c.line(view, (metre, -0.06), (metre, 0.0), (150, 150, 150), 2)
            if metre % 2 == 0:
                px, py = view.px(metre, -0.1)
                c.text((px - 8, py), f"{metre}", (150, 150, 150), size_px=13)
    c.box(view, (x - _CART_W / 2, -_CART_H / 2), (x + _CART_W / 2, _CART_H / 2), (60, 60, 200))
    tip = (x + POLE_LENGTH * np.sin(theta), POLE_LENGTH * np.cos(theta))
    c.line(view, (x, 0.0), tip, (200, 140, 40), 8)
    c.disc(view, (x, 0.0), 5, (0, 0, 0))
    c.text((10, 8), f"x = {x:+.2f} m    θ = {np.degrees(theta) % 360:5.1f}°")
    return c.frame()


def draw(state: np.ndarray) -> np.ndarray:
    """CartPoleSwingUp-v0 (infinite track): state = [x, x_dot, theta, theta_dot]."""
    return _draw(state, track_limits=False)


def draw_home(state: np.ndarray) -> np.ndarray:
    """CartPoleSwingUpHome-v0 (track |x| <= 2.4 m, limits in red)."""
    return _draw(state, track_limits=True)
