"""2-D drawings of the plants from their true state, 600x400 RGB uint8
frames (numpy + Pillow): `draw(env_id, state)`. RemoteEnv's render() uses
them (render_mode "rgb_array" returns the frame, "human" shows it in a
window, see demogym.render.human); demogym.report makes its execution GIFs
with them. One module per plant; DRAWERS maps the env id to its drawer."""
from __future__ import annotations

from typing import Callable, Dict

import numpy as np

from demogym.render import cartpole, flexarm, furuta, muscle_arm
from demogym.render.canvas import HEIGHT, WIDTH
from demogym.render.human import RenderError, Window

Drawer = Callable[[np.ndarray], np.ndarray]

DRAWERS: Dict[str, Drawer] = {
    "CartPoleSwingUp-v0": cartpole.draw,
    "CartPoleSwingUpHome-v0": cartpole.draw_home,
    "FurutaSwingUp-v0": furuta.draw,
    "MuscleArmReach-v0": muscle_arm.draw,
    "FlexArm-v0": flexarm.draw,
}

__all__ = ["DRAWERS", "HEIGHT", "WIDTH", "RenderError", "Window", "draw"]


def draw(env_id: str, state: np.ndarray) -> np.ndarray:
    """The (HEIGHT, WIDTH, 3) uint8 frame of env `env_id` at `state` (the
    env's full state, EnvSpec.state_names)."""
    try:
        drawer = DRAWERS[env_id]
    except KeyError:
        raise ValueError(f"no drawing for {env_id!r}; drawn envs: {', '.join(DRAWERS)}") from None
    return drawer(np.asarray(state, dtype=np.float64))
