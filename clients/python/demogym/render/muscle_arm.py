"""MuscleArmReach-v0 (docs/design.md §4.3): the arm turning in the horizontal
plane seen from above (theta = 0 straight up the picture, positive
anticlockwise), the target theta_ref as a dashed ray, the joint stops at
+-1.879 rad, and the two muscles on the pulley coloured by their gauge
pressure (blue 0 bar to red 6 bar, the supply) with their lengths
l0 (1 - eps_i), eps1 = eps0 + r theta / l0, eps2 = eps0 - r theta / l0."""
from __future__ import annotations

import numpy as np

from demogym.render.canvas import Canvas, View, pressure_color

THETA_MAX = 1.879  # rad, the joint stops
PULLEY_R, L0, EPS0 = 0.02, 0.25, 0.1  # m, m, -
ARM_PX = 150.0


def draw(state: np.ndarray) -> np.ndarray:
    """state = [theta, theta_dot, p1, p2, theta_ref] (rad, rad/s, bar, bar, rad)."""
    theta, p1, p2, ref = (float(state[i]) for i in (0, 2, 3, 4))
    c = Canvas()
    pivot = View(300.0, 230.0, 1.0)  # pixels around the pivot, y up

    def ray(angle: float, r: float):  # theta = 0 points up
        return (-r * np.sin(angle), r * np.cos(angle))

    for stop in (-THETA_MAX, THETA_MAX):
        c.line(pivot, (0.0, 0.0), ray(stop, ARM_PX + 20), (200, 200, 200), 2)
    for k in range(0, 10, 2):  # the target, dashed
        c.line(pivot, ray(ref, ARM_PX * (0.2 + 0.1 * k)), ray(ref, ARM_PX * (0.3 + 0.1 * k)),
               (0, 160, 0), 3)
    c.disc(pivot, ray(ref, ARM_PX), 7, (0, 200, 0))
    c.line(pivot, (0.0, 0.0), ray(theta, ARM_PX), (60, 60, 60), 10)
    # the muscles hang from the pulley's sides, 400 px per m of muscle
    for side, eps, p in ((-1, EPS0 + PULLEY_R * theta / L0, p1),
                         (1, EPS0 - PULLEY_R * theta / L0, p2)):
        length = 400.0 * L0 * (1.0 - eps)
        x = side * 40.0
        c.box(pivot, (x - 12, -20.0 - length), (x + 12, -20.0), pressure_color(p))
    c.disc(pivot, (0.0, 0.0), 40, (230, 230, 230))
    c.disc(pivot, (0.0, 0.0), 6, (0, 0, 0))
    c.text((10, 8), f"θ = {np.degrees(theta):+5.1f}°  target {np.degrees(ref):+5.1f}°  "
                    f"p1 {p1:.2f}  p2 {p2:.2f} bar")
    c.text((10, 378), "muscle 1 (left), muscle 2 (right): blue 0 bar .. red 6 bar",
           size_px=14)
    return c.frame()
