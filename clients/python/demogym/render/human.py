"""render_mode="human": a window showing the frames, through matplotlib's
interactive backend (TkAgg needs python3-tk) or pygame (python3-pygame), on
a display (DISPLAY or WAYLAND_DISPLAY set)."""
from __future__ import annotations

import importlib.util
import os
from typing import Any, Optional

import numpy as np


class RenderError(RuntimeError):
    """Human rendering is impossible here (the message says what is missing)."""


def missing() -> Optional[str]:
    """None when a window can be shown, else what is missing."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return "a display (DISPLAY and WAYLAND_DISPLAY are unset)"
    if importlib.util.find_spec("pygame") is None and importlib.util.find_spec("tkinter") is None:
        return "a window toolkit: python3-pygame, or python3-tk for matplotlib's TkAgg backend"
    return None


def check() -> None:
    """Raises RenderError naming what human rendering lacks here."""
    what = missing()
    if what is not None:
        raise RenderError(f"render_mode='human' needs {what}; use render_mode='rgb_array' "
                          "and show or save the frames env.render() returns")


class Window:
    """One window; show(frame) paints it and keeps it responsive."""

    def __init__(self, title: str, fps: float) -> None:
        self.title, self.fps = title, fps
        self._impl: Any = None

    def show(self, frame: np.ndarray) -> None:
        if importlib.util.find_spec("pygame") is not None:
            self._show_pygame(frame)
        else:
            self._show_matplotlib(frame)

    def _show_pygame(self, frame: np.ndarray) -> None:
        import pygame
        if self._impl is None:
            pygame.init()
            pygame.display.set_caption(self.title)
            self._impl = (pygame.display.set_mode((frame.shape[1], frame.shape[0])),
                          pygame.time.Clock())
        screen, clock = self._impl
        pygame.event.pump()
        screen.blit(pygame.surfarray.make_surface(frame.swapaxes(0, 1)), (0, 0))
        pygame.display.flip()
        clock.tick(self.fps)

    def _show_matplotlib(self, frame: np.ndarray) -> None:
        import matplotlib
        import matplotlib.pyplot as plt
        if self._impl is None:
            if matplotlib.get_backend().lower() == "agg":
                plt.switch_backend("TkAgg")
            plt.ion()
            fig, ax = plt.subplots(num=self.title, figsize=(6, 4), dpi=100)
            ax.set_axis_off()
            fig.subplots_adjust(0, 0, 1, 1)
            self._impl = (fig, ax.imshow(frame))
        fig, image = self._impl
        image.set_data(frame)
        fig.canvas.draw_idle()
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        if self._impl is None:
            return
        if importlib.util.find_spec("pygame") is not None:
            import pygame
            pygame.display.quit()
        else:
            import matplotlib.pyplot as plt
            plt.close(self._impl[0])
        self._impl = None
