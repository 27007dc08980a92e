"""demogym.render's drawings, RemoteEnv's render hook (rgb_array, the human
mode's error without a display, gymnasium's check_env render check) and the
report's execution GIF."""
import os
import pathlib

import numpy as np
import pytest
from PIL import Image

import demogym
from demogym import render, report
from demogym.report import video
from demogym.report.common import Execution

REPO = pathlib.Path(__file__).resolve().parents[3]
# beside the clone (/work/main) or beside its worktrees' folder (/work/wt/NAME)
PEERS = next((d / "shared" / "peers" / "gymnasium-1.4.0" for d in (REPO.parent, REPO.parent.parent)
              if (d / "shared" / "peers" / "gymnasium-1.4.0").is_dir()),
             REPO.parent / "shared" / "peers" / "gymnasium-1.4.0")
STATES = {  # two different states of every drawn env
    "CartPoleSwingUp-v0": ([0.0, 0.0, np.pi, 0.0], [1.0, 0.0, 0.5, 0.0]),
    "CartPoleSwingUpHome-v0": ([0.0, 0.0, 0.0, 0.0], [-1.5, 0.0, 2.0, 0.0]),
    "FurutaSwingUp-v0": ([0.0, 0.0, np.pi, 0.0], [1.0, 0.0, 0.3, 0.0]),
    "MuscleArmReach-v0": ([0.0, 0.0, 3.0, 3.0, 0.5], [0.4, 0.0, 5.5, 0.5, -0.5]),
    "FlexArm-v0": ([0.0] * 28, [0.5] + [0.03] * 6 + [0.4] + [0.05] * 6 + [0.0] * 14),
}
CART = (60, 60, 200)  # the cart's fill colour (demogym.render.cartpole)


@pytest.mark.parametrize("env_id", sorted(STATES))
def test_every_env_is_drawn(env_id):
    a, b = (render.draw(env_id, np.array(s)) for s in STATES[env_id])
    assert set(render.DRAWERS) == set(STATES)
    for frame in (a, b):
        assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
        assert np.count_nonzero(np.any(frame != 255, axis=2)) > 2000  # not blank
    assert np.count_nonzero(np.any(a != b, axis=2)) > 500  # the state shows


@pytest.mark.parametrize("x", [-2.0, 0.0, 0.7, 2.3])
def test_the_cart_is_drawn_where_x_says(x):
    frame = render.draw("CartPoleSwingUpHome-v0", np.array([x, 0.0, 0.0, 0.0]))
    cols = np.nonzero(np.all(frame == CART, axis=2))[1]
    assert cols.size > 500
    assert abs(cols.mean() - (300 + 100 * x)) < 2.0  # 100 px per m about the centre


def test_an_unknown_env_is_refused():
    with pytest.raises(ValueError, match="no drawing"):
        render.draw("Nope-v0", np.zeros(4))


def test_rgb_array_render_of_a_remote_env(endpoint):
    with demogym.make("CartPoleSwingUpHome-v0", endpoint=endpoint,
                      render_mode="rgb_array") as env:
        assert env.render_mode == "rgb_array" and "rgb_array" in env.metadata["render_modes"]
        assert env.metadata["render_fps"] == 100
        env.reset(seed=0, options={"initial_state": [1.2, 0.0, 0.0, 0.0]})
        frame = env.render()
        assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
        cols = np.nonzero(np.all(frame == CART, axis=2))[1]
        assert abs(cols.mean() - 420) < 2.0
        env.step(np.array([20.0]))
        assert not np.array_equal(env.render(), frame)
    with demogym.make("CartPoleSwingUp-v0", endpoint=endpoint) as env:
        assert env.render_mode is None and env.render() is None
    with pytest.raises(ValueError, match="render_mode"):
        demogym.make("CartPoleSwingUp-v0", endpoint=endpoint, render_mode="ansi")


def test_human_mode_without_a_display_names_what_is_missing(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    # refused before any server is asked
    with pytest.raises(render.RenderError, match="display.*rgb_array"):
        demogym.make("CartPoleSwingUp-v0", endpoint="tcp://127.0.0.1:1", render_mode="human")


def test_gymnasium_check_env_render_check(endpoint, run_python):
    """gymnasium.utils.env_checker.check_env with render_mode='rgb_array'
    (gymnasium imported before demogym so RemoteEnv is a gymnasium.Env)."""
    code = f"""
import importlib.util, sys, warnings
if importlib.util.find_spec("gymnasium") is None:
    sys.path.insert(0, {str(PEERS)!r})
    if importlib.util.find_spec("gymnasium") is None:
        print("SKIP"); sys.exit(0)
import gymnasium
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker
import demogym
warnings.simplefilter("error")  # a render warning fails the check
for env_id in {sorted(STATES)!r}:
    env = demogym.make(env_id, endpoint={endpoint!r}, render_mode="rgb_array")
    assert isinstance(env, gymnasium.Env)
    if not hasattr(env.spec, "make"):
        env.spec = None  # a demogym EnvSpec: check_env cannot remake it
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_close_check=True)
    env.reset(seed=1)
    frame = env_render_passive_checker(env)
    assert frame.shape == (400, 600, 3), frame.shape
    env.close()
print("OK")
"""
    done = run_python(code, env={"DISPLAY": "", "WAYLAND_DISPLAY": ""}, timeout=120)
    assert done.returncode == 0, done.stderr
    if done.stdout.strip() == "SKIP":
        pytest.skip(f"neither gymnasium nor {PEERS}")
    assert done.stdout.strip().endswith("OK"), done.stdout


def _episode(success: bool, x0: float, steps: int = 50) -> Execution:
    states = np.zeros((steps + 1, 4))
    states[:, 0] = x0 + np.linspace(0.0, 1.0, steps + 1)
    states[:, 2] = np.linspace(np.pi, 0.0, steps + 1)
    return Execution(initial_state=states[0], success=success, final_window_mean=np.zeros(4),
                     states=states, actions=np.zeros((steps, 1)))


def test_the_video_keeps_successes_and_failures(tmp_path):
    episodes = [_episode(k % 3 != 0, 0.1 * k) for k in range(9)]  # 3 failures, 6 successes
    chosen = video.pick(episodes)
    assert len(chosen) == video.MAX_EPISODES
    where = [next(i for i, x in enumerate(episodes) if x is e) for e in chosen]
    assert sum(e.success for e in chosen) == 2 and where == sorted(where)  # in grid order
    assert [id(e) for e in video.pick(episodes[1:3])] == [id(e) for e in episodes[1:3]]
    paths = video.write(tmp_path, "CartPoleSwingUp-v0", episodes, dt=0.01)
    with Image.open(paths[0]) as gif:
        assert gif.format == "GIF" and gif.size == (300, 200)
        assert gif.n_frames == 4 * 6  # 51 states at 100 Hz, every 10th
    assert paths[0].stat().st_size < 1_000_000


def test_the_report_writes_the_execution_gif(muscle_bc_run):
    paths = report.render(muscle_bc_run)
    gif_path = muscle_bc_run / report.VIDEO
    assert gif_path in paths
    with Image.open(gif_path) as gif:
        assert gif.n_frames > 10
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames // 2)
        assert not np.array_equal(np.asarray(gif.convert("RGB")), first)
    assert f"]({report.VIDEO})" in (muscle_bc_run / "index.md").read_text()


RED = (200, 0, 0)  # the Home task's track-limit marks


@pytest.mark.parametrize("x", [0.0, 2.4, -3.0])
def test_only_the_home_cart_pole_draws_track_limits(x):
    state = np.array([x, 0.0, 0.5, 0.0])
    infinite = render.draw("CartPoleSwingUp-v0", state)
    home = render.draw("CartPoleSwingUpHome-v0", state)
    assert not np.any(np.all(infinite == RED, axis=2))
    marks = np.nonzero(np.all(home == RED, axis=2))[1]
    assert marks.size > 100  # the marks are there on the Home track, at +-2.4 m in view
    shift = np.sign(x) * max(0.0, abs(x) - 2.6)
    visible = [300 + 100 * (limit - shift) for limit in (-2.4, 2.4)
               if 0 <= 300 + 100 * (limit - shift) < 600]
    assert all(min(abs(c - v) for v in visible) <= 3 for c in marks)


def test_the_flexarm_never_reaches_the_header():
    from demogym.render import canvas, flexarm
    # the header text alone ends inside the header band
    c = canvas.Canvas()
    c.text((10, 8), "top view    θ1 = +90.0°    θ2 = +0.0°")
    rows = np.nonzero(np.any(c.frame() != 255, axis=2))[0]
    assert rows.size and rows.max() < canvas.HEADER_PX
    # any pose: every drawn point of the arm lies below the band
    n = 6
    for theta1 in np.linspace(-np.pi, np.pi, 37):
        for theta2 in (-np.pi / 2, 0.0, np.pi / 2):
            q = np.zeros(2 * n + 2)
            q[0], q[n + 1] = theta1, theta2
            points = flexarm.joint_points(np.concatenate([q, np.zeros_like(q)]))
            rows_px = flexarm.CENTRE[1] - flexarm.SCALE * points[:, 1]
            assert rows_px.min() - 9 > canvas.HEADER_PX  # 9 px: the largest disc's radius
    # straight up towards the header (the pose that ran into it): the tip's red disc is clear
    q = np.zeros(2 * n + 2)
    q[0] = np.pi / 2
    frame = render.draw("FlexArm-v0", np.concatenate([q, np.zeros_like(q)]))
    tip_rows = np.nonzero(np.all(frame == (200, 60, 40), axis=2))[0]
    assert tip_rows.size and tip_rows.min() > canvas.HEADER_PX + 5


def test_gif_overlay_text_is_readable_at_300_px():
    states = np.tile([0.0, 0.0, np.pi, 0.0], (3, 1))
    episode = Execution(np.zeros(4), True, np.zeros(4), states, np.zeros((2, 1)))
    frame = np.asarray(video.frames("CartPoleSwingUp-v0", [episode], 0.1)[0].convert("RGB"))
    assert frame.shape == (200, 300, 3)
    band = frame[video.LABEL_TOP:]
    ink = np.nonzero(np.any(band < 200, axis=2))
    assert ink[0].max() - ink[0].min() >= 10  # the label's glyphs are >= 11 px high
    assert ink[1].max() - ink[1].min() >= 120  # "episode 1/1: success" spans >= 120 px
    header = np.nonzero(np.any(frame[:20] < 200, axis=2))[0]
    assert header.max() - header.min() >= 7  # the plant's header still >= 8 px at half size


def test_the_flexarm_reach_targets_are_drawn_where_they_say():
    from demogym.render import flexarm
    n = 6
    state = np.zeros(4 * n + 4)
    target_green = (60, 170, 60)
    frames = {}
    for t1 in (0.0, np.pi / 2):
        targets = np.array([t1, np.radians(-40.0)])
        frames[t1] = render.draw("FlexArm-v0", np.concatenate([state, targets]))
        rows, cols = np.nonzero(np.all(frames[t1] == target_green, axis=2))
        assert rows.size > 50  # the target line and its tip ring
        tip = flexarm.target_points(targets)[-1]
        tip_px = (flexarm.CENTRE[0] + flexarm.SCALE * tip[0], flexarm.CENTRE[1] - flexarm.SCALE * tip[1])
        # the ring around the target tip is green within 7 px of it
        near = np.hypot(cols - tip_px[0], rows - tip_px[1]) <= 7
        assert near.sum() > 10
    plain = render.draw("FlexArm-v0", state)
    assert not np.any(np.all(plain == target_green, axis=2))  # task excite: no target
    assert np.count_nonzero(np.any(frames[0.0] != frames[np.pi / 2], axis=2)) > 200
