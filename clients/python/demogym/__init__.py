"""demogym's Python client: Gymnasium-shaped remote envs, Minari-layout
datasets and C++-trained MLP policies, over demogym-server's ZeroMQ +
Protobuf protocol (docs/design.md §2).

    import demogym
    env = demogym.make("CartPoleSwingUp-v0", sensor_noise_deg=1)
    obs, info = env.reset(seed=123)
    obs, reward, terminated, truncated, info = env.step([0.0])
    env.close()

With Gymnasium, `import demogym` registers the built-in envs as
`demogym/<EnvId>`: gymnasium.make("demogym/CartPoleSwingUp-v0") and
gymnasium.make_vec(...) work; env.spec is Gymnasium's EnvSpec and
env.unwrapped.demogym_spec demogym's own (names, units, options, teachers).

Without an endpoint, an embedded demogym-server ($DEMOGYM_SERVER, else a
checkout's build/bin, PATH, or beside the installed prefix: demogym.server)
is started on a free loopback port.
`demogym.sysid` fits and validates identification models (the C++ CLI);
`demogym.statistics` has Wilson intervals, rliable's aggregates (IQM, optimality
gap, probability of improvement, performance profiles) and a seeded stratified
bootstrap with the same bytes as core/statistics.h.
DAgger: `demogym.collect(..., policy=net, beta=b)` with a pupil in the loop
(an MlpPolicy server-side, any callable client-side: demogym.data.mixing) and
`demogym.dagger(...)`, the CLI's whole loop (demogym.learning.dagger).

The package by concern (docs/design.md §1.1): the envs and the client at the
top, demogym.data (datasets, episodes, mixing, features), demogym.learning
(policies, dagger, sysid, statistics), demogym.benchmark, and demogym.report
(`pip install './clients/python[report]'` brings its matplotlib).
"""
from typing import TYPE_CHECKING, Any, List

from demogym.client import Client, list_envs
from demogym.envs import RemoteEnv, RemoteVectorEnv, make, make_vec
from demogym.errors import (DemogymError, FailedPreconditionError, InternalError,
                            InvalidArgumentError, NotFoundError, ResourceExhaustedError,
                            ServerUnavailableError)
from demogym.spaces import HAVE_GYMNASIUM, Box
from demogym.registration import register_envs
from demogym.specs import EnvSpec, Limits

register_envs()  # demogym/<EnvId> for gymnasium.make, when Gymnasium is importable

__version__ = "0.1.0"

# The data and learning names load on first use (PEP 562), so that `import demogym` is the
# envs and the client alone (docs/design.md §3.8): name -> (module, attribute; None: the module).
_ON_FIRST_USE = {
    "Dataset": ("demogym.data.datasets", "Dataset"),
    "collect": ("demogym.data.datasets", "collect"),
    "load_dataset": ("demogym.data.datasets", "load_dataset"),
    "write_dataset": ("demogym.data.datasets", "write_dataset"),
    "Episode": ("demogym.data.episode", "Episode"),
    "DaggerResult": ("demogym.learning.dagger", "DaggerResult"),
    "dagger": ("demogym.learning.dagger", "dagger"),
    "MlpPolicy": ("demogym.learning.policies", "MlpPolicy"),
    "evaluate": ("demogym.learning.policies", "evaluate"),
    "evaluate_remote": ("demogym.learning.policies", "evaluate_remote"),
    "statistics": ("demogym.learning.statistics", None),
    "sysid": ("demogym.learning.sysid", None),
}

if TYPE_CHECKING:  # what static tools see: the same names, imported eagerly
    from demogym.data.datasets import Dataset, collect, load_dataset, write_dataset
    from demogym.data.episode import Episode
    from demogym.learning import statistics, sysid
    from demogym.learning.dagger import DaggerResult, dagger
    from demogym.learning.policies import MlpPolicy, evaluate, evaluate_remote


def __getattr__(name: str) -> Any:
    if name not in _ON_FIRST_USE:
        raise AttributeError(f"module 'demogym' has no attribute '{name}'")
    import importlib
    module_name, attribute = _ON_FIRST_USE[name]
    module = importlib.import_module(module_name)
    value = module if attribute is None else getattr(module, attribute)
    globals()[name] = value  # once: the next lookup is a plain attribute
    return value


def __dir__() -> List[str]:
    return sorted(set(globals()) | set(_ON_FIRST_USE))


__all__ = [
    "Box", "Client", "DaggerResult", "Dataset", "DemogymError", "EnvSpec", "Episode",
    "FailedPreconditionError", "HAVE_GYMNASIUM", "InternalError", "InvalidArgumentError",
    "Limits", "MlpPolicy", "NotFoundError", "RemoteEnv", "RemoteVectorEnv",
    "ResourceExhaustedError", "ServerUnavailableError", "collect", "dagger", "evaluate",
    "evaluate_remote", "list_envs", "load_dataset", "make", "make_vec", "statistics", "sysid",
    "write_dataset",
]
