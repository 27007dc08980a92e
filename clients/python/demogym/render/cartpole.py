"""CartPoleSwingUp-v0 and CartPoleSwingUpHome-v0 (docs/design.md §4.1): the
cart on its track, the pole (L = 1 m, theta = 0 upright, positive towards
+x) and the track limits |x| = 2.4 m (the Home task terminates beyond them;
SwingUp's track is infinite: the view follows the cart past them)."""
from __future__ import annotations

import numpy as np

from demogym.render.canvas import Canvas, View

TRACK_LIMIT = 2.4  # m
POLE_LENGTH = 1.0  # m
SCALE = 100.0  # px per m: the view spans +-3 m
_CART_W, _CART_H = 0.4, 0.2  # m


def draw(state: np.ndarray) -> np.ndarray:
    """state = [x, x_dot, theta, theta_dot]."""
    x, theta = float(state[0]), float(state[2])
    # keep the cart in view: the camera moves once it is 2.6 m off centre
    shift = float(np.sign(x)) * max(0.0, abs(x) - 2.6)
    view = View(300.0 - SCALE * shift, 260.0, SCALE)
    c = Canvas()
    c.line(view, (shift - 3.5, 0.0), (shift + 3.5, 0.0), (120, 120, 120), 2)
    for limit in (-TRACK_LIMIT, TRACK_LIMIT):
        c.line(view, (limit, -0.25), (limit, 0.25), (200, 0, 0), 4)
    c.box(view, (x - _CART_W / 2, -_CART_H / 2), (x + _CART_W / 2, _CART_H / 2), (60, 60, 200))
    tip = (x + POLE_LENGTH * np.sin(theta), POLE_LENGTH * np.cos(theta))
    c.line(view, (x, 0.0), tip, (200, 140, 40), 8)
    c.disc(view, (x, 0.0), 5, (0, 0, 0))
    c.text((10, 10), f"x = {x:+.2f} m   theta = {np.degrees(theta) % 360:5.1f} deg")
    return c.frame()
