"""Gymnasium-shaped remote envs: `make` (one env) and `make_vec` (a vector
env in NEXT_STEP autoreset mode, one Step message per call, or with
batch_size=M one per slice of M envs, several in flight: step_async /
step_wait as Gymnasium's AsyncVectorEnv, send / recv as EnvPool's;
docs/design.md §3.8)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from demogym import _proto
from demogym._options import options_to_wire
from demogym.client import DEFAULT_TIMEOUT_S, Client
from demogym.specs import EnvSpec, spec_from_wire
from demogym._slices import AlreadyPendingCallError, NoAsyncCallError, SliceStep, join_infos
from demogym.errors import DemogymError, ServerUnavailableError
from demogym.registration import gymnasium_spec
from demogym.spaces import HAVE_GYMNASIUM, batch_box, gymnasium

if TYPE_CHECKING:  # the reply readers load with the first Client (demogym.client)
    from demogym._reply_reader import Batch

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

if not HAVE_GYMNASIUM:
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
    make = _proto.pb.Make(env_id=env_id, num_envs=num_envs, seed=_check_seed(seed) or 0,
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
        states = [_proto.pb.State(values=s.tolist())]
    elif "initial_states" in rest:
        s = np.asarray(rest.pop("initial_states"), dtype=np.float64)
        if s.shape != (num_envs, state_dim):
            raise ValueError(f"reset option 'initial_states' needs shape ({num_envs}, "
                             f"{state_dim}), got {s.shape}")
        states = [_proto.pb.State(values=row.tolist()) for row in s]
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
        from demogym._reply_reader import Reply  # the wire modules: loaded by the Client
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
            for handle in getattr(self, "_handles", [self.handle]):
                if handle and client.server_alive():
                    try:
                        client.call("close", _proto.pb.Close(handle=handle),
                                    timeout_s=_CLOSE_TIMEOUT_S, tries=1)
                    except ServerUnavailableError:
                        break  # the server is gone: nothing to free, no wait per handle
                    except DemogymError:
                        pass  # it forgot the handle: nothing to free
        finally:
            client.close()

    @property
    def closed(self) -> bool:
        client = getattr(self, "client", None)
        return client is None or client.closed

    def _reset_request(self, seeds: List[int], options: Optional[Mapping[str, Any]]) -> Batch:
        states, rest = _initial_states(options, self.num_envs, self._spec.state_dim)
        reset = _proto.pb.Reset(handle=self.handle, seeds=seeds, initial_states=states)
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
    """num_envs envs in Gymnasium's NEXT_STEP autoreset mode: the step after
    an env's episode ended resets it (reward 0, terminated = truncated =
    False, info 'autoreset' True) and ignores its action.

    batch_size=M (dividing num_envs; default num_envs) makes num_envs / M
    server handles ("slices") of M envs, slice k made with seed + k·M, so env
    i has the episode-seed stream of seed + i and steps to the same bytes as
    in one handle (docs/design.md §3.8). Slices step concurrently:
    step_async(actions) / step_wait() (Gymnasium's AsyncVectorEnv names and
    errors) send every slice and return all envs in env order;
    send(actions, env_ids) / recv() (EnvPool's) send whole slices and return
    the first slice that finished, with info['env_id']. step() is
    step_async + step_wait (one Step message with one slice)."""

    _is_single = False

    def __init__(self, env_id: str, num_envs: int, endpoint: Optional[str] = None,
                 seed: int = 0, timeout_s: float = DEFAULT_TIMEOUT_S,
                 label_with_teacher: Optional[str] = None,
                 teacher_options: Optional[Mapping[str, Any]] = None,
                 batch_size: Optional[int] = None, **options: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or \
                num_envs < 1:
            raise ValueError(f"num_envs must be an int >= 1, got {num_envs!r}")
        n = int(num_envs)
        m = n if batch_size is None else batch_size
        if isinstance(m, bool) or not isinstance(m, (int, np.integer)) or not 1 <= m <= n or \
                n % m:
            raise ValueError(f"batch_size must be an int from 1 to num_envs that divides "
                             f"num_envs={n}, got {batch_size!r}; e.g. batch_size={n // 2 or 1} "
                             "for two halves")
        m = int(m)
        self._open(env_id, m, endpoint, seed, timeout_s, label_with_teacher, teacher_options,
                   options)
        self._handles = [self.handle]
        try:  # slice k: seed + k·M (docs/design.md §3.8)
            for k in range(1, n // m):
                self._handles.append(_make(self.client, env_id, m, (seed or 0) + k * m, options,
                                           label_with_teacher, teacher_options)[0])
        except BaseException:
            self._close()
            raise
        self.num_envs, self.batch_size = n, m
        if m != n:
            self._kwargs["batch_size"] = m
        self._in_flight: List[Optional[int]] = [None] * len(self._handles)  # request id
        self._slice_ids = [np.arange(k * m, (k + 1) * m, dtype=np.int32)
                           for k in range(len(self._handles))]  # each slice's env ids
        self._sent_reset = np.zeros(len(self._handles), dtype=bool)  # a one-env slice's reset
        self._episode_over = np.zeros(len(self._handles), dtype=bool)  # one-env slices
        self._waiting: Optional[str] = None  # "step" after step_async, "reset" after reset_async
        self._broken: Optional[str] = None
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

    @property
    def endpoint(self) -> str:
        return self.client.endpoint

    @property
    def num_slices(self) -> int:
        """num_envs / batch_size: the server handles, each stepped by its own message."""
        return len(self._handles)

    def _constructor_arguments(self) -> Tuple[Tuple[Any, ...], Dict[str, Any]]:
        return (self.env_id, self.num_envs), dict(self._kwargs)

    @property
    def closed(self) -> bool:  # type: ignore[override]
        return _Remote.closed.fget(self)  # type: ignore[attr-defined]

    @closed.setter
    def closed(self, value: bool) -> None:  # gymnasium's VectorEnv assigns it
        pass

    def _check_idle(self, call: str) -> None:
        """`call` needs no slice in flight (Gymnasium: AlreadyPendingCallError)."""
        self._check_usable()
        if self._waiting or any(r is not None for r in self._in_flight):
            busy = [k for k, r in enumerate(self._in_flight) if r is not None]
            raise AlreadyPendingCallError(
                f"calling `{call}` while slices {busy} are in flight: finish them first "
                f"({self._waiting + '_wait()' if self._waiting else 'recv() until none is'})",
                self._waiting or "step")

    def _check_usable(self) -> None:
        if self._broken is not None:
            raise ServerUnavailableError(f"this vector env is unusable: {self._broken}; make "
                                         "a new one")

    def reset(self, *, seed: Union[int, Sequence[int], None] = None,
              options: Optional[Dict[str, Any]] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        """seed: None (each env continues its seed stream), an int s (env i
        gets s + i) or one seed per env. options: 'initial_state' (one state
        for every env) or 'initial_states' (num_envs x state_dim)."""
        if self.num_slices > 1:
            self.reset_async(seed=seed, options=options)
            return self.reset_wait()
        self._check_idle("reset")
        seeds = self._seeds(seed)
        self._episode_over[:] = False
        reply = self._reset_request(seeds, options)
        return reply.obs.reshape(self.num_envs, self._spec.obs_dim), reply.infos()

    def _seeds(self, seed: Union[int, Sequence[int], None]) -> List[int]:
        """reset's seeds as the Reset message takes them; np_random seeded."""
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
        return seeds

    def reset_async(self, seed: Union[int, Sequence[int], None] = None,
                    options: Optional[Dict[str, Any]] = None) -> None:
        """Sends every slice's Reset (slice k: seed + k·M, its rows of
        per-env seeds and initial_states) without waiting; reset_wait()
        returns reset's result. AlreadyPendingCallError while anything is in
        flight."""
        self._check_idle("reset_async")
        seeds = self._seeds(seed)
        states, rest = _initial_states(options, self.num_envs, self._spec.state_dim)
        self._episode_over[:] = False
        m = self.batch_size
        for k, handle in enumerate(self._handles):  # every slice's Reset in flight at once
            part = slice(k * m, (k + 1) * m)
            reset = _proto.pb.Reset(handle=handle,
                             seeds=[seeds[0] + k * m] if len(seeds) == 1 else seeds[part],
                             initial_states=states if len(states) <= 1 else states[part])
            options_to_wire(rest, reset.options)
            self._in_flight[k] = self.client.send("reset", reset)
        self._waiting = "reset"

    def reset_wait(self, timeout: Optional[float] = None) -> Tuple[np.ndarray, Dict[str, Any]]:
        """reset_async's (obs, infos) of every env in env order;
        NoAsyncCallError without reset_async before (`timeout` as step_wait's)."""
        self._check_usable()
        if self._waiting != "reset":
            raise NoAsyncCallError("calling `reset_wait` without any prior call to "
                                   "`reset_async`", "reset")
        replies = [self._wait(k, r)[1] for k, r in enumerate(self._in_flight)]  # type: ignore
        self._in_flight = [None] * self.num_slices
        self._waiting = None
        obs = np.concatenate([b.obs for b in replies]).reshape(self.num_envs, -1)
        if len(replies) == 1:
            return obs, replies[0].infos()
        return obs, join_infos([b.infos() for b in replies], [self.batch_size] * len(replies))

    def step(self, actions: Any) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          Dict[str, Any]]:
        if self.batch_size != self.num_envs or self.batch_size == 1:
            self.step_async(actions)
            return self.step_wait()
        if self._waiting or self._in_flight[0] is not None or self._broken is not None:
            self._check_idle("step")
        reply = self.client.step(self.handle, self._actions(actions))
        n, d = self.num_envs, self._spec.obs_dim
        return (reply.obs.reshape(n, d), reply.rewards, reply.terminated, reply.truncated,
                reply.infos())

    # ------------------------------------------------------------ in flight

    def _send_slice(self, k: int, actions: np.ndarray) -> None:
        """Slice k's Step (a one-env slice whose episode ended: its Reset,
        the server's NEXT_STEP autoreset done here) without waiting."""
        handle = self._handles[k]
        if self._episode_over[k]:  # a seedless Reset: the next seed of the env's stream
            self._in_flight[k] = self.client.send("reset", _proto.pb.Reset(handle=handle))
            self._sent_reset[k], self._episode_over[k] = True, False
        else:
            self._in_flight[k] = self.client.send_step(handle, actions)
            self._sent_reset[k] = False

    def _wait(self, k: int, request_id: int) -> Tuple[int, Batch]:
        """Slice k's reply to `request_id`; on any error the env is unusable."""
        try:
            return self.client.wait([request_id])
        except BaseException as e:
            self._fail(e)
            raise

    def _fail(self, error: BaseException) -> None:
        """Every slice's request forgotten: the slices' states are unknown now."""
        self.client.forget([r for r in self._in_flight if r is not None])
        self._in_flight = [None] * self.num_slices
        self._waiting = None
        self._broken = f"a request failed while slices were in flight ({error})"

    def _slice_step(self, k: int, batch: Batch) -> SliceStep:
        m = self.batch_size
        self._in_flight[k] = None
        result = SliceStep(self._slice_ids[k], batch, self._spec.obs_dim,
                            bool(self._sent_reset[k]))
        if m == 1 and not result.reset_reply:
            _, terminated, truncated = batch.outcome(0)
            self._episode_over[k] = terminated or truncated
        return result

    def step_async(self, actions: Any) -> None:
        """Sends every slice's Step (actions: num_envs x act_dim) without
        waiting; step_wait() returns the result. AlreadyPendingCallError if
        a step is already in flight."""
        self._check_idle("step_async")
        flat = self._actions(actions).reshape(self.num_slices, -1)
        for k in range(self.num_slices):
            self._send_slice(k, flat[k])
        self._waiting = "step"

    def step_wait(self, timeout: Optional[float] = None) -> Tuple[
            np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        """The step_async'ed step of every env, in env order: (obs, rewards,
        terminated, truncated, infos), byte for byte those of one handle.
        NoAsyncCallError without step_async before. `timeout` is accepted for
        Gymnasium's signature; the client's timeout_s and tries govern (a
        server that does not answer raises ServerUnavailableError)."""
        self._check_usable()
        if self._waiting != "step":
            raise NoAsyncCallError("calling `step_wait` without any prior call to "
                                   "`step_async`", "step")
        parts = [self._slice_step(k, self._wait(k, r)[1])
                 for k, r in enumerate(self._in_flight)]  # type: ignore[arg-type]
        self._waiting = None
        if len(parts) == 1:
            p = parts[0]
            return p.obs, p.rewards, p.terminated, p.truncated, p.infos()
        return (np.concatenate([p.obs for p in parts]),
                np.concatenate([p.rewards for p in parts]),
                np.concatenate([p.terminated for p in parts]),
                np.concatenate([p.truncated for p in parts]),
                join_infos([p.infos() for p in parts], [self.batch_size] * len(parts)))

    def _slices_of(self, env_ids: Any) -> np.ndarray:
        """The slices whose envs env_ids names, each whole and not in flight;
        else ValueError naming the rule."""
        n, m = self.num_envs, self.batch_size
        ids = np.asarray(env_ids)
        if ids.ndim != 1 or ids.size == 0 or not np.issubdtype(ids.dtype, np.integer):
            raise ValueError(f"env_ids must be a non-empty 1-D array of env indices, got "
                             f"{env_ids!r}")
        if ids.min() < 0 or ids.max() >= n:
            raise ValueError(f"env_ids must be in 0..{n - 1}, got {ids.min()}..{ids.max()}")
        slices = np.unique(ids // m)
        whole = (slices[:, None] * m + np.arange(m)).ravel()
        if ids.size != whole.size or not np.array_equal(np.sort(ids), whole):
            raise ValueError(f"env_ids must cover whole slices of batch_size={m} envs (slice k "
                             f"is envs k*{m} .. k*{m}+{m - 1}), each once; got {ids.tolist()}")
        busy = [int(k) for k in slices if self._in_flight[k] is not None]
        if busy:
            raise ValueError(f"slices {busy} (envs {busy[0] * m}..{busy[0] * m + m - 1}, ...) "
                             "are in flight already: recv() them before sending them again")
        return slices

    def send(self, actions: Any, env_ids: Any = None) -> None:
        """EnvPool's send: the Steps of the slices whose envs env_ids lists
        (default: every env), actions[i] for env env_ids[i], without
        waiting. env_ids must cover whole slices of batch_size envs, none of
        them in flight (ValueError otherwise)."""
        if self._waiting:
            raise AlreadyPendingCallError(f"calling `send` while a {self._waiting}_async is in "
                                          f"flight: {self._waiting}_wait() first", self._waiting)
        self._check_usable()
        ids = np.arange(self.num_envs) if env_ids is None else np.asarray(env_ids)
        slices = self._slices_of(ids)
        m, act_dim = self.batch_size, self._spec.act_dim
        a = np.asarray(actions, dtype=np.float64)
        if a.shape not in ((ids.size, act_dim),) + (((ids.size,),) if act_dim == 1 else ()):
            raise ValueError(f"{self._spec.id}: actions of shape {a.shape} for {ids.size} "
                             f"env_ids, expected ({ids.size}, {act_dim})")
        rows = a.reshape(ids.size, act_dim)[np.argsort(ids, kind="stable")]
        for j, k in enumerate(slices):
            self._send_slice(int(k), rows[j * m:(j + 1) * m])

    def recv(self) -> Tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, Dict[str, Any]]:
        """EnvPool's recv: the first slice that finished (batch_size envs):
        (obs, rewards, terminated, truncated, infos) with infos['env_id']
        the envs' global indices (int32)."""
        part = self._recv_slice()
        infos = part.infos()
        infos["env_id"] = part.env_ids
        return part.obs, part.rewards, part.terminated, part.truncated, infos

    def _recv_slice(self) -> SliceStep:
        """recv() as a SliceStep (its infos read only when asked)."""
        self._check_usable()
        if self._waiting:
            raise AlreadyPendingCallError(f"calling `recv` while a {self._waiting}_async is in "
                                          f"flight: use {self._waiting}_wait()", self._waiting)
        ids = [r for r in self._in_flight if r is not None]
        if not ids:
            raise NoAsyncCallError("calling `recv` with no slice in flight: send() first",
                                   "step")
        try:
            request_id, batch = self.client.wait(ids)
        except BaseException as e:
            self._fail(e)
            raise
        return self._slice_step(self._in_flight.index(request_id), batch)

    def close(self, **kwargs: Any) -> None:
        """Frees the server-side envs; idempotent. Slices in flight are forgotten."""
        client = getattr(self, "client", None)
        if client is not None and not client.closed:
            client.forget([r for r in getattr(self, "_in_flight", []) if r is not None])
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
             timeout_s: float = DEFAULT_TIMEOUT_S, batch_size: Optional[int] = None,
             **options: Any) -> RemoteVectorEnv:
    """`num_envs` envs (env i's seed stream starts at seed + i), NEXT_STEP
    autoreset: one vector handle, or with batch_size=M num_envs / M handles
    of M envs stepped concurrently (step_async/step_wait, send/recv with
    info['env_id'], demogym.double_buffer)."""
    return RemoteVectorEnv(env_id, num_envs, endpoint=endpoint, seed=seed, timeout_s=timeout_s,
                           batch_size=batch_size, **options)
