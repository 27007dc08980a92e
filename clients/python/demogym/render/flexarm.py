"""FlexArm-v0 (docs/design.md §4.4): the two flexible links from above, each
a polyline through its segment joints, with the hubs and the tip masses.
State = [q; qd] with q = [theta1, phi_1..N, theta2, psi_1..N], relative
angles (envs/flexarm_kinematics.h); the default lengths L1 = L2 = 0.5 m."""
from __future__ import annotations

import numpy as np

from demogym.render.canvas import HEADER_PX, HEIGHT, Canvas, View

LENGTH = 0.5  # L1 = L2 [m]
# the reach L1 + L2 = 1 m fits below the header band: centre and radius
CENTRE = (300.0, (HEADER_PX + HEIGHT) / 2.0)
SCALE = (HEIGHT - HEADER_PX) / 2.0 - 12.0  # px per m


def joint_points(state: np.ndarray) -> np.ndarray:
    """(2N + 3, 2) positions [m]: every joint, then the link-2 tip; row N + 1
    is hub 2 (the link-1 tip)."""
    n_q = state.size // 2
    n = (n_q - 2) // 2
    q = state[:n_q]
    seg = LENGTH / n
    # each joint's distance from the previous one, along the previous body
    link = np.concatenate(([seg / 2], np.full(n - 1, seg)))
    offsets = np.concatenate(([0.0], link, [seg / 2], link, [seg / 2]))
    alpha = np.cumsum(q)
    parent = np.concatenate(([0.0], alpha))
    steps = offsets[:, None] * np.column_stack((np.cos(parent), np.sin(parent)))
    return np.cumsum(steps, axis=0)


def draw(state: np.ndarray) -> np.ndarray:
    """state = [q; qd], 4N + 4 values."""
    points = joint_points(state)
    n = (state.size // 2 - 2) // 2
    c = Canvas()
    cx, cy = CENTRE
    view = View(cx, cy, SCALE)
    reach = SCALE * 2 * LENGTH
    c.draw.ellipse([cx - reach, cy - reach, cx + reach, cy + reach], outline=(225, 225, 225))
    link1, link2 = points[:n + 2], points[n + 1:]
    c.draw.line([view.px(*p) for p in link1], fill=(60, 60, 200), width=5)
    c.draw.line([view.px(*p) for p in link2], fill=(200, 140, 40), width=3)
    for p in points[1:n + 1]:
        c.disc(view, p, 2, (60, 60, 200), outline=(60, 60, 200))
    c.disc(view, points[0], 9, (80, 80, 80))
    c.disc(view, points[n + 1], 7, (80, 80, 80))
    c.disc(view, points[-1], 4, (200, 60, 40))
    theta1, theta2 = np.degrees(state[0]), np.degrees(state[n + 1])
    c.text((10, 8), f"top view    θ1 = {theta1:+6.1f}°    θ2 = {theta2:+5.1f}°")
    return c.frame()
