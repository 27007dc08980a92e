"""FlexArm-v0 (docs/design.md §4.4): the two flexible links from above, each
a polyline through its segment joints, with the hubs and the tip masses.
State = [q; qd] with q = [theta1, phi_1..N, theta2, psi_1..N], relative
angles (envs/flexarm_kinematics.h); the default lengths L1 = L2 = 0.5 m.
Task reach appends the targets [theta1*, theta2*] (4N + 6 values): the
target pose is drawn as a thin straight two-link line."""
from __future__ import annotations

import numpy as np

from demogym.render.canvas import HEADER_PX, HEIGHT, Canvas, View

LENGTH = 0.5  # L1 = L2 [m]
# the reach L1 + L2 = 1 m fits below the header band: centre and radius
CENTRE = (300.0, (HEADER_PX + HEIGHT) / 2.0)
SCALE = (HEIGHT - HEADER_PX) / 2.0 - 12.0  # px per m


def split_targets(state: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """[q; qd] and the reach targets, or None (4N + 4 values: task excite)."""
    if state.size % 4 == 2:
        return state[:-2], state[-2:]
    return state, None


def joint_points(state: np.ndarray) -> np.ndarray:
    """(2N + 3, 2) positions [m]: every joint, then the link-2 tip; row N + 1
    is hub 2 (the link-1 tip). state = [q; qd] (no targets)."""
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


def target_points(targets: np.ndarray) -> np.ndarray:
    """(3, 2): hub 1, hub 2 and the tip of the straight arm at the targets [m]."""
    alpha = np.cumsum(targets)
    steps = LENGTH * np.column_stack((np.cos(alpha), np.sin(alpha)))
    return np.vstack(([0.0, 0.0], np.cumsum(steps, axis=0)))


def draw(state: np.ndarray) -> np.ndarray:
    """state = [q; qd] (4N + 4 values), or [q; qd; theta1*, theta2*] (reach)."""
    state, targets = split_targets(state)
    points = joint_points(state)
    n = (state.size // 2 - 2) // 2
    c = Canvas()
    cx, cy = CENTRE
    view = View(cx, cy, SCALE)
    reach = SCALE * 2 * LENGTH
    c.draw.ellipse([cx - reach, cy - reach, cx + reach, cy + reach], outline=(225, 225, 225))
    if targets is not None:
        goal = target_points(targets)
        c.draw.line([view.px(*p) for p in goal], fill=(60, 170, 60), width=1)
        c.disc(view, goal[-1], 6, (255, 255, 255), outline=(60, 170, 60))
    link1, link2 = points[:n + 2], points[n + 1:]
    c.draw.line([view.px(*p) for p in link1], fill=(60, 60, 200), width=5)
    c.draw.line([view.px(*p) for p in link2], fill=(200, 140, 40), width=3)
    for p in points[1:n + 1]:
        c.disc(view, p, 2, (60, 60, 200), outline=(60, 60, 200))
    c.disc(view, points[0], 9, (80, 80, 80))
    c.disc(view, points[n + 1], 7, (80, 80, 80))
    c.disc(view, points[-1], 4, (200, 60, 40))
    theta1, theta2 = np.degrees(state[0]), np.degrees(state[n + 1])
    text = f"top view    θ1 = {theta1:+6.1f}°    θ2 = {theta2:+5.1f}°"
    if targets is not None:
        t1, t2 = np.degrees(targets)
        text += f"    target {t1:+5.1f}°, {t2:+5.1f}°"
    c.text((10, 8), text)
    return c.frame()
