"""Double buffering (docs/design.md §3.8): the envs of a vector env split
into two halves, one half stepping on the server while the caller's policy
runs on the other, as Sample Factory's sampler does.

    import demogym
    from demogym.double_buffer import DoubleBuffer

    envs = demogym.make_vec("CartPoleSwingUp-v0", 64, batch_size=32)  # two halves
    obs, info = envs.reset(seed=0)
    loop = DoubleBuffer(envs, policy)          # policy: (32, obs_dim) -> (32, act_dim)
    for step in loop.run(obs):                 # each half's step (a SliceStep), as it arrives
        step.env_ids, step.obs, step.rewards, step.terminated, step.truncated
        step.rows                              # the half's envs as a slice: views of arrays
        step.infos(), step.info(j)             # Gymnasium's vector info of the half; env j's
        if enough(step):
            loop.stop(step.env_ids)            # that half is sent no more steps

run(obs) sends policy(obs of half A), then policy(obs of half B) (computed
while A steps), then repeats: recv the half that finished, yield it, and send
policy(its new obs), which is computed while the other half steps. It ends
when no half is in flight. With envs of one slice (batch_size = num_envs) it
is the synchronous loop; with more slices each is a "half".

The per-env results are byte for byte those of the synchronous loop
`obs = envs.step(policy(obs))[0]` for the same seeds and per-env actions,
whatever order the halves' replies arrive in, as long as `policy` computes
each env's action from that env's observation alone.
"""
from __future__ import annotations

import os
import re
from typing import Any, Callable, Iterator, List, Optional

import numpy as np

from demogym._slices import SliceStep
from demogym.envs import RemoteVectorEnv

Policy = Callable[[np.ndarray], Any]


class DoubleBuffer:
    """Steps the slices of `envs` (make_vec(..., batch_size=num_envs // 2):
    two halves) with `policy` computing each half's actions while the other
    half steps; see the module's loop."""

    def __init__(self, envs: RemoteVectorEnv, policy: Policy) -> None:
        self.envs = envs
        self.policy = policy
        self._stopped = np.zeros(envs.num_slices, dtype=bool)

    def stop(self, env_ids: np.ndarray) -> None:
        """No further step is sent for the slice(s) of `env_ids` (their
        steps already in flight are still yielded)."""
        self._stopped[np.unique(np.asarray(env_ids) // self.envs.batch_size)] = True

    def _send(self, env_ids: np.ndarray, obs: np.ndarray) -> None:
        """envs.send(policy(obs), env_ids) of one whole slice, not in flight
        (as run() keeps it), without send()'s checks of env_ids."""
        actions = np.asarray(self.policy(obs), dtype=np.float64)
        if actions.size != len(env_ids) * self.envs.demogym_spec.act_dim:
            raise ValueError(f"policy given {len(env_ids)} observations returned shape "
                             f"{actions.shape}, expected ({len(env_ids)}, "
                             f"{self.envs.demogym_spec.act_dim})")
        self.envs._send_slice(int(env_ids[0]) // self.envs.batch_size, actions.ravel())

    def run(self, obs: np.ndarray,
            stop_after: Optional[Callable[[SliceStep], bool]] = None) -> Iterator[SliceStep]:
        """Every half's step from `obs` (all envs, e.g. reset's), as it
        arrives, until every half is stopped and received.

        With `stop_after`, a half's next Step is sent before its step is
        yielded, so the caller's work on a step runs while the half steps
        again on the server (the synchronous loop of one slice overlaps too);
        stop_after(step), called first, True stops the half there (its next
        Step is not sent). A stop() in the loop's body then applies from the
        half's step after the one in flight."""
        envs, m = self.envs, self.envs.batch_size
        envs._check_idle("DoubleBuffer.run")
        self._stopped[:] = False
        halves: List[np.ndarray] = [np.arange(k * m, (k + 1) * m) for k in range(envs.num_slices)]
        for ids in halves:  # the second half's policy runs while the first steps
            self._send(ids, obs[ids])
        in_flight = envs.num_slices
        try:
            while in_flight:
                step = envs._recv_slice()
                in_flight -= 1
                k = int(step.env_ids[0]) // m
                if stop_after is not None:
                    self._stopped[k] |= stop_after(step)
                    if not self._stopped[k]:
                        self._send(step.env_ids, step.obs)  # runs while the caller works
                        in_flight += 1
                    yield step
                    continue
                yield step
                if not self._stopped[k]:
                    self._send(step.env_ids, step.obs)  # runs while the other half steps
                    in_flight += 1
        finally:  # the caller left the loop early: the halves still in flight are read
            while in_flight and envs._broken is None and not envs.closed:
                envs._recv_slice()
                in_flight -= 1


def halves(num_envs: int, stateful: bool = False) -> int:
    """The batch_size of two halves of `num_envs` envs: num_envs // 2 when
    even, else num_envs (one slice: the synchronous loop). A stateful policy
    (its action depends on its earlier calls, as an MlpPolicy with a
    measurement history: `history_steps` > 1) keeps one history over the
    rows it is called on, so it gets one slice: every env at every call."""
    if stateful:
        return num_envs
    return num_envs // 2 if num_envs % 2 == 0 and num_envs > 1 else num_envs


# endpoints that are this machine: loopback TCP, IPC and in-process
_LOCAL = re.compile(r"^(ipc|inproc)://|^tcp://(127\.[0-9.]+|localhost|\[::1\]|::1)(:|$)")


def double_buffer_pays(endpoint: str, cores: Optional[int] = None) -> bool:
    """Whether two double-buffered halves beat one handle stepped
    synchronously for a protocol's evaluation (docs/decisions.md
    "Short Steps on the front end"): False when the server runs on this
    machine (a loopback, ipc:// or inproc:// endpoint) and the machine has
    at most 2 cores (`cores`; default: the cores this process may use).
    There the halves have no core to overlap on: the server's thread that
    steps a half and the client's that runs the policy on the other share
    the two cores with both ZeroMQ I/O threads, and the halves send twice
    the messages, so one handle is faster (measured: 3.58x against 2.93x
    the server-side Evaluate)."""
    if not _LOCAL.match(endpoint):
        return True
    if cores is None:
        cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") \
            else (os.cpu_count() or 1)
    return cores > 2


def protocol_batch_size(num_envs: int, stateful: bool, endpoint: str) -> int:
    """The batch size of a protocol's vector env for client-side evaluation:
    two halves (halves) where double buffering pays (double_buffer_pays),
    else one handle of all `num_envs`."""
    return halves(num_envs, stateful) if double_buffer_pays(endpoint) else num_envs


def is_stateful(policy: Any) -> bool:
    """True for a policy that remembers its earlier calls (history_steps > 1)."""
    return int(getattr(policy, "history_steps", 1)) > 1
