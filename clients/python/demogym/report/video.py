"""executions.gif: a few grid36 execution episodes of an imitation run drawn
by demogym.render from the true states results.json stores (no server):
up to MAX_EPISODES episodes, half successes and half failures where there
are both, one after the other, their first MAX_SECONDS (the swing-up or the
reach) downsampled to FPS frames a second, each frame half size (300x200)
in the 216-colour web palette with the episode's outcome written on it
(LABEL_PX high, on a white band at the bottom). Also
executions.mp4 where ffmpeg exists (optional)."""
from __future__ import annotations

import pathlib
import shutil
import subprocess
from typing import List, Sequence

from PIL import Image, ImageDraw

from demogym import render
from demogym.render.canvas import font
from demogym.report.common import Execution

VIDEO = "executions.gif"
MAX_EPISODES = 4
FPS = 10.0
MAX_SECONDS = 12.0
LABEL_PX = 15  # the outcome's text in the 300x200 frames (the plant's header halves to 10 px)
LABEL_TOP = 200 - LABEL_PX - 5
CAPTION = ("grid36 executions of the network (up to 4 episodes, successes and failures, "
           "their first 12 s)")


def pick(episodes: Sequence[Execution], n: int = MAX_EPISODES) -> List[Execution]:
    """Up to n episodes: the first successes and the first failures, half and
    half where both are there, in grid order."""
    good = [e for e in episodes if e.success]
    bad = [e for e in episodes if not e.success]
    n_bad = min(len(bad), max(n // 2, n - len(good)))
    chosen = good[:n - n_bad] + bad[:n_bad]
    return sorted(chosen, key=lambda e: next(i for i, x in enumerate(episodes) if x is e))


def frames(env_id: str, episodes: Sequence[Execution], dt: float, fps: float = FPS,
           seconds: float = MAX_SECONDS) -> List[Image.Image]:
    """The episodes' frames, every round(1 / (fps dt))-th state of their
    first `seconds`, half size, in the web palette (one for every frame and
    every plant's colours, so that frames differ only where the plant moved)."""
    step = max(1, int(round(1.0 / (fps * dt))))
    last = int(round(seconds / dt))
    out: List[Image.Image] = []
    for k, e in enumerate(episodes):
        label = f"episode {k + 1}/{len(episodes)}: {'success' if e.success else 'failure'}"
        color = (0, 140, 0) if e.success else (200, 0, 0)
        for state in e.states[:last + 1:step]:
            image = Image.fromarray(render.draw(env_id, state)).resize(
                (render.WIDTH // 2, render.HEIGHT // 2), Image.BILINEAR)
            overlay = ImageDraw.Draw(image)
            overlay.rectangle([0, LABEL_TOP, image.width, image.height], fill=(255, 255, 255))
            overlay.text((6, LABEL_TOP + 1), label, fill=color, font=font(LABEL_PX))
            out.append(image.convert("P", palette=Image.Palette.WEB, dither=Image.Dither.NONE))
    return out


def write(run_dir: pathlib.Path, env_id: str, episodes: Sequence[Execution],
          dt: float) -> List[pathlib.Path]:
    """executions.gif (and executions.mp4 with ffmpeg); the paths written."""
    images = frames(env_id, pick(episodes), dt)
    path = run_dir / VIDEO
    images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / FPS),
                   loop=0, optimize=False)
    paths = [path]
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg:  # pragma: no cover - depends on the system
        mp4 = path.with_suffix(".mp4")
        done = subprocess.run([ffmpeg, "-y", "-loglevel", "error", "-i", str(path),
                               "-movflags", "faststart", "-pix_fmt", "yuv420p", str(mp4)],
                              capture_output=True, timeout=120)
        if done.returncode == 0:
            paths.append(mp4)
    return paths


def supported(env_id: str) -> bool:
    return env_id in render.DRAWERS

