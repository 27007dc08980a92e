"""FurutaSwingUp-v0 (docs/design.md §4.2): the arm (l1 = 0.205 m, angle alpha
about +z) and the pendulum (l2 = 0.208 m at the arm tip, angle beta about the
arm's axis, 0 upright) from the top (left) and from the side, looking along
the arm from its pivot (right). Rotation by beta maps the pendulum's +z to
(0, -sin beta, cos beta) in the arm's frame (envs/furuta.h)."""
from __future__ import annotations

import numpy as np

from demogym.render.canvas import Canvas, View

ARM_LENGTH = 0.205  # l1 [m]
PENDULUM_LENGTH = 0.208  # l2 [m]
SCALE = 600.0  # px per m


def draw(state: np.ndarray) -> np.ndarray:
    """state = [alpha, alpha_dot, beta, beta_dot]."""
    alpha, beta = float(state[0]), float(state[2])
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    tip = (ARM_LENGTH * ca, ARM_LENGTH * sa)
    # the pendulum's end: tip + l2 (-sin beta (arm's y) + cos beta z)
    end = (tip[0] + PENDULUM_LENGTH * sb * sa, tip[1] - PENDULUM_LENGTH * sb * ca,
           PENDULUM_LENGTH * cb)
    c = Canvas()
    c.draw.line([(300, 30), (300, 370)], fill=(200, 200, 200), width=1)
    top = View(150.0, 200.0, SCALE)
    c.line(top, (0.0, 0.0), tip, (60, 60, 200), 8)
    c.line(top, tip, end[:2], (200, 140, 40), 6)
    c.disc(top, (0.0, 0.0), 8, (80, 80, 80))
    c.disc(top, end[:2], 6, (200, 60, 40))
    side = View(450.0, 230.0, SCALE)  # horizontal: the arm's y, vertical: z
    c.line(side, (-0.22, -0.01), (0.22, -0.01), (120, 120, 120), 2)
    c.line(side, (0.0, 0.0), (-PENDULUM_LENGTH * sb, PENDULUM_LENGTH * cb), (200, 140, 40), 6)
    c.disc(side, (0.0, 0.0), 7, (60, 60, 200))
    c.disc(side, (-PENDULUM_LENGTH * sb, PENDULUM_LENGTH * cb), 6, (200, 60, 40))
    c.text((10, 8), f"top view   α = {np.degrees(alpha):+6.1f}°")
    c.text((310, 8), f"along the arm   β = {np.degrees(beta) % 360:5.1f}°")
    return c.frame()
