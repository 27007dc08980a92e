"""The pieces of a vector env's slices (docs/design.md §3.8): one slice's
step reply (`SliceStep`, what send/recv, step_wait and DoubleBuffer hand
out), the slices' infos joined in env order, and Gymnasium's errors of the
asynchronous calls (its own classes where it is importable)."""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Dict, Sequence

import numpy as np

if TYPE_CHECKING:  # the reply readers load with the first Client (demogym.client)
    from demogym._reply_reader import Batch

__all__ = ["AlreadyPendingCallError", "NoAsyncCallError", "SliceStep", "join_infos"]

try:  # Gymnasium's own errors where it is importable, so that its callers' except clauses work
    from gymnasium.error import AlreadyPendingCallError, NoAsyncCallError
except ImportError:
    class AlreadyPendingCallError(Exception):  # type: ignore[no-redef]
        """An asynchronous call while another is pending (gymnasium.error's name)."""

        def __init__(self, message: str, name: str) -> None:
            super().__init__(message)
            self.name = name

    class NoAsyncCallError(Exception):  # type: ignore[no-redef]
        """A wait without the asynchronous call before it (gymnasium.error's name)."""

        def __init__(self, message: str, name: str) -> None:
            super().__init__(message)
            self.name = name


class SliceStep:
    """One slice's reply to a step (send/recv, step_wait, DoubleBuffer):
    env_ids (global, int32) and `rows`, the same envs as a slice (for views
    of per-env arrays), obs (batch_size, obs_dim); rewards, terminated,
    truncated and the infos read from the reply only when asked (info(j) of
    one env, infos() of all). A one-env slice whose episode had ended was
    reset instead (`reset_reply`): reward 0, both flags false, autoreset."""

    __slots__ = ("env_ids", "rows", "obs", "_batch", "reset_reply")

    def __init__(self, env_ids: np.ndarray, batch: Batch, obs_dim: int, reset_reply: bool) -> None:
        self.env_ids, self._batch, self.reset_reply = env_ids, batch, reset_reply
        self.rows = slice(int(env_ids[0]), int(env_ids[0]) + len(env_ids))
        self.obs = batch.obs.reshape(len(env_ids), obs_dim)

    @property
    def rewards(self) -> np.ndarray:
        return np.zeros(len(self.env_ids)) if self.reset_reply else self._batch.rewards

    @property
    def terminated(self) -> np.ndarray:
        return np.zeros(len(self.env_ids), bool) if self.reset_reply else self._batch.terminated

    @property
    def truncated(self) -> np.ndarray:
        return np.zeros(len(self.env_ids), bool) if self.reset_reply else self._batch.truncated

    def info(self, j: int) -> Dict[str, Any]:
        """The info of the slice's env j (global id env_ids[j])."""
        out = self._batch.info(j)
        if self.reset_reply:
            out["autoreset"] = True
        return out

    def states(self, envs: np.ndarray) -> np.ndarray:
        """info(j)["state"] of the slice's envs j in `envs`, as rows."""
        return self._batch.states(envs)

    def infos(self) -> Dict[str, Any]:
        out = self._batch.infos()
        if self.reset_reply:
            out["autoreset"] = out["_autoreset"] = np.ones(len(self.env_ids), dtype=bool)
        return out


def join_infos(parts: Sequence[Dict[str, Any]], sizes: Sequence[int]) -> Dict[str, Any]:
    """Slices' vector infos as one (Gymnasium's layout, env order): a key
    some slices lack gets zeros and a False mask there."""
    keys = list(dict.fromkeys(k for part in parts for k in part if not k.startswith("_")))
    out: Dict[str, Any] = {}
    for key in keys:
        like = next(part[key] for part in parts if key in part)
        values, masks = [], []
        for part, size in zip(parts, sizes):
            if key in part:
                values.append(part[key])
                masks.append(part["_" + key])
            else:
                values.append(np.zeros((size,) + like.shape[1:], dtype=like.dtype))
                masks.append(np.zeros(size, dtype=bool))
        out[key], out["_" + key] = np.concatenate(values), np.concatenate(masks)
    return out
