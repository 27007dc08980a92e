"""Gymnasium-shaped remote envs: `make` (one env) and `make_vec` (a vector
env in NEXT_STEP autoreset mode, one Step message per call)."""
from __future__ import annotations

from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from demogym._proto import pb
from demogym._reply_reader import Batch, Reply
from demogym.client import DEFAULT_TIMEOUT_S, Client, EnvSpec, options_to_wire, spec_from_wire
from demogym.errors import DemogymError
from demogym.registration import gymnasium_spec
from demogym.spaces import HAVE_GYMNASIUM, batch_box, gymnasium

# Close on a vanished server delays by at most this much.
_CLOSE_TIMEOUT_S = 1.0

if HAVE_GYMNASIUM:  # pragma: no cover - depends on the system
    _EnvBase: Any = gymnasium.Env
    try:
        from gymnasium.vector import VectorEnv as _VectorEnvBase
    except ImportError:
        _VectorEnvBase = object
    try:
        from gymnasium.vector import AutoresetMode
        NEXT_STEP: Any = AutoresetMode.NEXT_STEP
    except ImportError:
        NEXT_STEP = "next_step"
else:
    NEXT_STEP = "next_step"

    class _EnvBase:  # the parts of gymnasium.Env that RemoteEnv relies on
        metadata: Dict[str, Any] = {"render_modes": []}
        render_mode: Optional[str] = None
        spec: Any = None
        _np_random: Optional[np.random.Generator] = None

        def reset(self, *, seed: Optional[int] = None,
                  options: Optional[Dict[str, Any]] = None) -> Any:
            if seed is not None:
                self._np_random = np.random.default_rng(seed)
            return None

        @property
        def np_random(self) -> np.random.Generator:
            if self._np_random is None:
                self._np_random = np.random.default_rng()
            return self._np_random

        @property
        def unwrapped(self) -> "_EnvBase":
            return self

        def render(self) -> None:
            return None

        def close(self) -> None:
            pass

        def __enter__(self) -> Any:
            return self

        def __exit__(self, *exc: Any) -> bool:
            self.close()
            return False

    _VectorEnvBase = object


def _render_modes() -> List[str]:
    """rgb_array always; human where a window can be shown (so that
    gymnasium's check_env, which makes the env in every listed mode, passes
    without a display)."""
    from demogym import render  # Pillow only where frames are drawn
    return ["rgb_array", "human"] if render.human.missing() is None else ["rgb_array"]


def _check_render_mode(render_mode: Optional[str]) -> None:
    if render_mode not in (None, "rgb_array", "human"):
        raise ValueError(f"render_mode must be None, 'rgb_array' or 'human', got {render_mode!r}")
    if render_mode == "human":
        from demogym import render
        render.human.check()


def _check_seed(seed: Any) -> Optional[int]:
    if seed is None:
        return None
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative int or None, got {seed!r}")
    return int(seed)


def _make(client: Client, env_id: str, num_envs: int, seed: int,
          options: Mapping[str, Any], label_with_teacher: Optional[str],
          teacher_options: Optional[Mapping[str, Any]]) -> Tuple[int, EnvSpec]:
    make = pb.Make(env_id=env_id, num_envs=num_envs, seed=_check_seed(seed) or 0,
                   label_with_teacher=label_with_teacher or "")
    options_to_wire(options, make.options)
    options_to_wire(teacher_options, make.teacher_options)
    reply = client.call("make", make)
    return int(reply.handle), spec_from_wire(reply.spec)


def _initial_states(options: Optional[Mapping[str, Any]], num_envs: int,
                    state_dim: int) -> Tuple[List[Any], Dict[str, Any]]:
    """Reset options: 'initial_state' (one state for every env) or
    'initial_states' (one per env); the rest goes to the server."""
    rest = dict(options or {})
    states: List[Any] = []
    if "initial_state" in rest and "initial_states" in rest:
        raise ValueError("give reset option 'initial_state' or 'initial_states', not both")
    if "initial_state" in rest:
        s = np.asarray(rest.pop("initial_state"), dtype=np.float64)
        if s.shape != (state_dim,):
            raise ValueError(f"reset option 'initial_state' needs {state_dim} values, got shape "
                             f"{s.shape}")
        states = [pb.State(values=s.tolist())]
    elif "initial_states" in rest:
        s = np.asarray(rest.pop("initial_states"), dtype=np.float64)
        if s.shape != (num_envs, state_dim):
            raise ValueError(f"reset option 'initial_states' needs shape ({num_envs}, "
                             f"{state_dim}), got {s.shape}")
        states = [pb.State(values=row.tolist()) for row in s]
    return states, rest


class _Remote:
    """A handle on the server, closed once."""

    client: Client
    handle: int
    num_envs: int
    _spec: EnvSpec

    def _open(self, env_id: str, num_envs: int, endpoint: Optional[str], seed: int,
              timeout_s: float, label_with_teacher: Optional[str],
              teacher_options: Optional[Mapping[str, Any]], options: Mapping[str, Any]) -> None:
        self.client = Client(endpoint, timeout_s)
        self.client.reply_type = Reply  # Step/Reset replies decoded into numpy (_reply_reader)
        self.handle = 0
        try:
            self.handle, self._spec = _make(self.client, env_id, num_envs, seed, options,
                                            label_with_teacher, teacher_options)
        except BaseException:
            self.client.close()
            raise
        self.num_envs = num_envs
        self.options = dict(options)
        # the constructor's arguments that differ from their defaults, for EnvSpec.kwargs
        given = {"endpoint": endpoint, "seed": seed or None,
                 "timeout_s": None if timeout_s == DEFAULT_TIMEOUT_S else timeout_s,
                 "label_with_teacher": label_with_teacher, "teacher_options": teacher_options}
        self._kwargs = {k: v for k, v in given.items() if v is not None}
        self._kwargs.update(options)

    @property
    def demogym_spec(self) -> EnvSpec:
        """demogym's own spec of the env (names, units, options, teachers,
        execution grid); `spec` is Gymnasium's EnvSpec."""
        return self._spec

    def _close(self) -> None:
        client = getattr(self, "client", None)
        if client is None or client.closed:
            return
        try:
            if self.handle and client.server_alive():
                client.call("close", pb.Close(handle=self.handle), timeout_s=_CLOSE_TIMEOUT_S,
                            tries=1)
        except DemogymError:
            pass  # the server is gone or forgot the handle: nothing to free
        finally:
            client.close()

    @property
    def closed(self) -> bool:
        client = getattr(self, "client", None)
        return client is None or client.closed

    def _reset_request(self, seeds: List[int], options: Optional[Mapping[str, Any]]) -> Batch:
        states, rest = _initial_states(options, self.num_envs, self._spec.state_dim)
        reset = pb.Reset(handle=self.handle, seeds=seeds, initial_states=states)
        options_to_wire(rest, reset.options)
        return self.client.call("reset", reset)

    def _actions(self, action: Any) -> np.ndarray:
        """The actions as a flat float64 array, shape-checked."""
        m, n = self._spec.act_dim, self.num_envs
        a = np.asarray(action, dtype=np.float64)
        expected = (m,) if self._is_single else (n, m)
        # a scalar for a 1-D action, or (n,) for a batch of 1-D actions
        ok = a.shape == expected or (m == 1 and a.shape == expected[:-1])
        if not ok:
            raise ValueError(f"{self._spec.id}: action of shape {a.shape}, expected "
                             f"{expected} ({', '.join(self._spec.action_names)})")
        return a.ravel()

    _is_single = True

    def _constructor_arguments(self) -> Tuple[Tuple[Any, ...], Dict[str, Any]]:
        """The positional and keyword arguments that make this env again."""
        raise NotImplementedError

    def __reduce__(self) -> Tuple[Any, ...]:
        """Pickling re-makes the env from its constructor's arguments (the
        same env id and options; `endpoint` if one was given, else the
        unpickling process's embedded server): a new server-side env on a new
        connection, to be reset before stepping. Reset with the same seed, it
        steps as the original does (docs/design.md §2.3, §2.4)."""
        args, kwargs = self._constructor_arguments()
        return (_remake, (type(self), args, kwargs))

    def __del__(self) -> None:
        try:
            self._close()
        except Exception:
            pass


def _remake(cls: type, args: Tuple[Any, ...], kwargs: Dict[str, Any]) -> Any:
    """Unpickles a RemoteEnv or RemoteVectorEnv (_Remote.__reduce__)."""
    return cls(*args, **kwargs)


class RemoteEnv(_Remote, _EnvBase):
    """One env on a demogym-server with Gymnasium's API.

    reset(seed=None, options=None) -> (obs, info); options may hold
    'initial_state' (the full state, demogym_spec.state_names). `spec` is a
    gymnasium EnvSpec (id demogym/<EnvId>; None without Gymnasium),
    `demogym_spec` demogym's own (names, units, options, teachers, grid).
    step(action) -> (obs, reward, terminated, truncated, info). Observations are float64
    arrays; info has action_clipped, episode_seed, elapsed_steps, state (true,
    noise-free), success (final step only), applied_action, teacher_action
    (with label_with_teacher)."""

    # what gymnasium.make reads off the class: it passes render_mode on;
    # an instance lists human only where a window can be shown
    metadata: Dict[str, Any] = {"render_modes": ["rgb_array", "human"]}

    def __init__(self, env_id: str, endpoint: Optional[str] = None, seed: int = 0,
                 timeout_s: float = DEFAULT_TIMEOUT_S, label_with_teacher: Optional[str] = None,
                 teacher_options: Optional[Mapping[str, Any]] = None,
                 render_mode: Optional[str] = None, **options: Any) -> None:
        _check_render_mode(render_mode)
        self._open(env_id, 1, endpoint, seed, timeout_s, label_with_teacher, teacher_options,
                   options)
        spec = self._spec
        self.spec = gymnasium_spec(env_id, spec.max_episode_steps, self._kwargs)
        self.env_id = spec.id
        self.dt = spec.dt
        self.max_episode_steps = spec.max_episode_steps
        self.observation_space = spec.observation_space
        self.action_space = spec.action_space
        self.metadata = {"render_modes": _render_modes(), "render_fps": 1.0 / spec.dt,
                         "dt": spec.dt, "env_id": spec.id}
        self.render_mode = render_mode
        self._state = np.zeros(spec.state_dim)  # the true state render() draws
        self._window: Any = None

    @property
    def endpoint(self) -> str:
        return self.client.endpoint

    def _constructor_arguments(self) -> Tuple[Tuple[Any, ...], Dict[str, Any]]:
        return (self.env_id,), {"render_mode": self.render_mode, **self._kwargs}

    def reset(self, *, seed: Optional[int] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        seed = _check_seed(seed)
        super().reset(seed=seed)  # seeds self.np_random as gymnasium does
        reply = self._reset_request([] if seed is None else [seed], options)
        info = reply.info(0) if reply.n else {}
        self._rendered(info)
        return reply.obs, info

    def step(self, action: Any) -> Tuple[np.ndarray, float, bool, bool, Dict[str, Any]]:
        reply = self.client.step(self.handle, self._actions(action))
        info = reply.info(0) if reply.n else {}
        self._rendered(info)
        reward, terminated, truncated = reply.outcome(0)
        return reply.obs, reward, terminated, truncated, info

    def render(self) -> Optional[np.ndarray]:
        """rgb_array: the (400, 600, 3) uint8 frame of the last true state
        (info['state']); human: shows it in a window; None: nothing."""
        if self.render_mode is None:
            return None
        from demogym import render
        frame = render.draw(self.env_id, self._state)
        if self.render_mode == "rgb_array":
            return frame
        if self._window is None:
            self._window = render.Window(self.env_id, self.metadata["render_fps"])
        self._window.show(frame)
        return None

    def _rendered(self, info: Dict[str, Any]) -> None:
        """Keeps the true state for render(); human mode shows every step."""
        if "state" in info and len(info["state"]) == len(self._state):
            self._state = info["state"]
        if self.render_mode == "human":
            self.render()

    def close(self) -> None:
        """Frees the server-side env; idempotent."""
        if getattr(self, "_window", None) is not None:
            self._window.close()
            self._window = None
        self._close()

    def __repr__(self) -> str:
        return f"RemoteEnv<{self._spec.id}>"


class RemoteVectorEnv(_Remote, _VectorEnvBase):
    """num_envs envs of one handle, stepped by one Step message per call, in
    Gymnasium's NEXT_STEP autoreset mode: the step after an env's episode
    ended resets it (reward 0, terminated = truncated = False, info
    'autoreset' True) and ignores its action."""

    _is_single = False

    def __init__(self, env_id: str, num_envs: int, endpoint: Optional[str] = None,
                 seed: int = 0, timeout_s: float = DEFAULT_TIMEOUT_S,
                 label_with_teacher: Optional[str] = None,
                 teacher_options: Optional[Mapping[str, Any]] = None, **options: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or \
                num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        self._open(env_id, int(num_envs), endpoint, seed, timeout_s, label_with_teacher,
                   teacher_options, options)
        spec = self._spec
        self.spec = gymnasium_spec(env_id, spec.max_episode_steps,
                                   {"num_envs": self.num_envs, **self._kwargs}, vector=True)
        self.env_id = spec.id
        self.dt = spec.dt
        self.max_episode_steps = spec.max_episode_steps
        self.single_observation_space = spec.observation_space
        self.single_action_space = spec.action_space
        self.observation_space = batch_box(spec.observation_space, self.num_envs)
        self.action_space = batch_box(spec.action_space, self.num_envs)
        self.metadata = {"render_modes": [], "render_fps": 1.0 / spec.dt, "dt": spec.dt,
                         "env_id": spec.id, "autoreset_mode": NEXT_STEP}
        self.render_mode = None
        # the server autoresets handles of num_envs > 1; with one env we do
        self._episode_over = False

    @property
    def endpoint(self) -> str:
        return self.client.endpoint

    def _constructor_arguments(self) -> Tuple[Tuple[Any, ...], Dict[str, Any]]:
        return (self.env_id, self.num_envs), dict(self._kwargs)

    @property
    def closed(self) -> bool:  # type: ignore[override]
        return _Remote.closed.fget(self)  # type: ignore[attr-defined]

    @closed.setter
    def closed(self, value: bool) -> None:  # gymnasium's VectorEnv assigns it
        pass

    def reset(self, *, seed: Union[int, Sequence[int], None] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        """seed: None (each env continues its seed stream), an int s (env i
        gets s + i) or one seed per env. options: 'initial_state' (one state
        for every env) or 'initial_states' (num_envs x state_dim)."""
        if seed is None:
            seeds: List[int] = []
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [_check_seed(seed)]  # type: ignore[list-item]
        else:
            seeds = [_check_seed(s) for s in seed]  # type: ignore[misc]
            if len(seeds) != self.num_envs:
                raise ValueError(f"reset needs one seed or {self.num_envs} seeds, got "
                                 f"{len(seeds)}")
        if seeds:
            self._np_random = np.random.default_rng(seeds[0])
        reply = self._reset_request(seeds, options)
        self._episode_over = False
        return reply.obs.reshape(self.num_envs, self._spec.obs_dim), reply.infos()

    def step(self, actions: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          Dict[str, Any]]:
        flat = self._actions(actions)
        n, d = self.num_envs, self._spec.obs_dim
        if n == 1 and self._episode_over:
            # NEXT_STEP autoreset of a one-env handle: a seedless Reset draws
            # the next episode seed from the env's stream, as the server does
            reply = self.client.call("reset", pb.Reset(handle=self.handle))
            self._episode_over = False
            infos = reply.infos()
            infos["autoreset"], infos["_autoreset"] = np.ones(n, dtype=bool), np.ones(n, dtype=bool)
            return (reply.obs.reshape(n, d), np.zeros(n), np.zeros(n, dtype=bool),
                    np.zeros(n, dtype=bool), infos)
        reply = self.client.step(self.handle, flat)
        if n == 1:
            _, terminated, truncated = reply.outcome(0)
            self._episode_over = terminated or truncated
        return (reply.obs.reshape(n, d), reply.rewards, reply.terminated, reply.truncated,
                reply.infos())

    def close(self, **kwargs: Any) -> None:
        """Frees the server-side envs; idempotent."""
        self._close()

    @property
    def unwrapped(self) -> "RemoteVectorEnv":
        return self

    @property
    def np_random(self) -> np.random.Generator:
        if getattr(self, "_np_random", None) is None:
            self._np_random = np.random.default_rng()
        return self._np_random

    def __enter__(self) -> "RemoteVectorEnv":
        return self

    def __exit__(self, *exc: Any) -> bool:
        self.close()
        return False

    def __repr__(self) -> str:
        return f"RemoteVectorEnv<{self._spec.id}, num_envs={self.num_envs}>"


def make(env_id: str, endpoint: Optional[str] = None, seed: int = 0,
         timeout_s: float = DEFAULT_TIMEOUT_S, render_mode: Optional[str] = None,
         **options: Any) -> RemoteEnv:
    """One remote env. Without `endpoint`, the process's embedded
    demogym-server is used (started on a free loopback port if needed).
    `seed` starts the env's episode-seed stream (resets without a seed draw
    from it); `options` are env options (sensor_noise_deg=1,
    max_episode_steps=..., ...). `label_with_teacher='T'` (and
    `teacher_options`) adds the teacher's action to every info.
    `render_mode`: None, 'rgb_array' or 'human' (demogym.render)."""
    return RemoteEnv(env_id, endpoint=endpoint, seed=seed, timeout_s=timeout_s,
                     render_mode=render_mode, **options)


def make_vec(env_id: str, num_envs: int, endpoint: Optional[str] = None, seed: int = 0,
             timeout_s: float = DEFAULT_TIMEOUT_S, **options: Any) -> RemoteVectorEnv:
    """`num_envs` envs in one vector handle (env i's seed stream starts at
    seed + i), NEXT_STEP autoreset."""
    return RemoteVectorEnv(env_id, num_envs, endpoint=endpoint, seed=seed, timeout_s=timeout_s,
                           **options)
