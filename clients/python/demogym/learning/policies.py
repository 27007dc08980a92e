"""C++-trained MLP policies in numpy, and the execution protocol (docs/design.md §8)
run client-side (`evaluate`) or server-side (`evaluate_remote`)."""
from __future__ import annotations

import dataclasses
import json
import math
import os
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Union

import numpy as np

from demogym._batching import BatchActor
from demogym._proto import pb
from demogym._options import options_to_wire
from demogym.client import DEFAULT_TIMEOUT_S, Client
from demogym.specs import EnvSpec
from demogym.data.episode import episode_from_wire
from demogym.double_buffer import is_stateful, protocol_batch_size
from demogym.envs import RemoteEnv, RemoteVectorEnv
from demogym.job_options import env_options as job_env_options
from demogym.job_options import with_observation_convention
from demogym.learning.protocol_episodes import run_protocol_episodes
from demogym.data.features import (FeatureHistory, compute_features, history_steps,
                                   parse_features, parse_history_features)

POLICY_FORMAT = "demogym-mlp-policy"
POLICY_VERSION = 1
POLICY_HISTORY_VERSION = 2  # inputs k steps back; the file names history_steps
_ACTIVATIONS = ("tansig", "logsig", "purelin")
_SCALINGS = ("none", "mapminmax", "zscore")


@dataclasses.dataclass
class Scaling:
    """y = (x - offset) * scale, per row (learners/mlp.h)."""
    kind: str
    offset: np.ndarray
    scale: np.ndarray

    @staticmethod
    def identity(dim: int) -> "Scaling":
        return Scaling("none", np.zeros(dim), np.ones(dim))

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": self.kind, "offset": self.offset.tolist(), "scale": self.scale.tolist()}


def _scaling(value: Mapping[str, Any], dim: int, what: str) -> Scaling:
    kind = value.get("kind", "none")
    if kind not in _SCALINGS:
        raise ValueError(f"{what}.kind is '{kind}'; use none, mapminmax or zscore")
    if "offset" not in value and "scale" not in value:
        if kind != "none":
            raise ValueError(f"{what} of kind {kind} needs offset and scale")
        return Scaling.identity(dim)
    offset = np.asarray(value["offset"], dtype=np.float64)
    scale = np.asarray(value["scale"], dtype=np.float64)
    if offset.shape != (dim,) or scale.shape != (dim,):
        raise ValueError(f"{what} needs offset and scale of size {dim}, got {offset.shape} and "
                         f"{scale.shape}")
    if not (np.isfinite(offset).all() and np.isfinite(scale).all()) or (scale == 0).any():
        raise ValueError(f"{what} needs finite offsets and finite non-zero scales")
    return Scaling(kind, offset, scale)


_SKLEARN_ACTIVATIONS = {"tanh": "tansig", "logistic": "logsig", "identity": "purelin"}


def _activation_name(name: str, what: str) -> str:
    """Our activation for scikit-learn's name (or ours)."""
    if name in _ACTIVATIONS:
        return name
    if name in _SKLEARN_ACTIVATIONS:
        return _SKLEARN_ACTIVATIONS[name]
    raise ValueError(f"{what} '{name}' is not supported; use tanh, logistic or identity "
                     "(tansig, logsig, purelin): the server's MLP has no other")


def _scaling_of(value: Any, dim: int, what: str) -> Scaling:
    """A Scaling from None, a Scaling, or a fitted scikit-learn
    StandardScaler ((x - mean_) / scale_) or MinMaxScaler (x * scale_ + min_)."""
    if value is None:
        return Scaling.identity(dim)
    if isinstance(value, Scaling):
        return _scaling(value.to_dict(), dim, what)
    scale = getattr(value, "scale_", None)
    if hasattr(value, "min_") and scale is not None:  # MinMaxScaler
        scale = np.asarray(scale, dtype=np.float64)
        return _scaling({"kind": "mapminmax", "offset": -np.asarray(value.min_) / scale,
                         "scale": scale}, dim, what)
    if hasattr(value, "mean_") or hasattr(value, "scale_"):  # StandardScaler
        mean = getattr(value, "mean_", None)
        offset = np.zeros(dim) if mean is None else np.asarray(mean, dtype=np.float64)
        scale = np.ones(dim) if scale is None else np.asarray(scale, dtype=np.float64)
        return _scaling({"kind": "zscore", "offset": offset, "scale": 1.0 / scale}, dim, what)
    raise TypeError(f"{what} takes None, a demogym Scaling or a fitted scikit-learn "
                    f"StandardScaler / MinMaxScaler, got {type(value).__name__}")


def _eigen_pexp(v: np.ndarray) -> np.ndarray:
    """Eigen 3.4's vectorised exp (pexp_double, SSE2 build: no FMA), step by
    step, so that the policy matches the C++ one bit for bit."""
    x = np.maximum(np.minimum(v, 709.784), -709.784)
    fx = np.floor(1.4426950408889634073599 * x + 0.5)
    x = x - fx * 0.693145751953125
    x = x - fx * 1.42860682030941723212e-6
    x2 = x * x
    px = (1.26177193074810590878e-4 * x2 + 3.02994407707441961300e-2) * x2 + \
        9.99999999999999999910e-1
    px = px * x
    qx = ((3.00198505138664455042e-6 * x2 + 2.52448340349684104192e-3) * x2 +
          2.27265548208155028766e-1) * x2 + 2.00000000000000000009e0
    x = 2.0 * (px / (qx - px)) + 1.0
    return np.maximum(np.ldexp(x, fx.astype(np.int64)), v)



def _exp_as_eigen(z: np.ndarray) -> np.ndarray:
    """exp of a layer's net inputs z (N samples x n neurons) as Eigen computes
    it for one sample (a column of n values): neurons in whole packets of two
    through pexp, an odd last one through std::exp (= math.exp, both libm)."""
    out = np.empty_like(z)
    n = z.shape[1]
    vectorised = n - n % 2
    if vectorised:
        out[:, :vectorised] = _eigen_pexp(z[:, :vectorised])
    if n % 2:
        def libm(v: float) -> float:
            try:
                return math.exp(v)
            except OverflowError:
                return math.inf
        out[:, -1] = [libm(v) for v in z[:, -1]]
    return out


def _activate(name: str, z: np.ndarray) -> np.ndarray:
    # as learners/mlp.cc: tansig = 2/(1 + e^{-2n}) - 1 (MATLAB's form)
    with np.errstate(over="ignore"):
        if name == "tansig":
            return 2.0 / (1.0 + _exp_as_eigen(-2.0 * z)) - 1.0
        if name == "logsig":
            return 1.0 / (1.0 + _exp_as_eigen(-z))
    return z


class MlpPolicy:
    """A multilayer perceptron policy file of `demogym train` (format
    demogym-mlp-policy v1), run in numpy.

    policy(obs) / policy.act(obs) take one observation (obs_dim,) or a batch
    (N, obs_dim) and return (act_dim,) or (N, act_dim). Inputs are the
    features named in `observation_layout` ("theta", "sin(theta)", ...) of
    the env's observation, found by the env's `observation_names` (given to
    load(), set by bind(env | spec | names), or by evaluate()).
    `forward(x)` runs the network on already computed features (N, n_in).
    Outputs equal the C++ network's bit for bit (Eigen's operation order and
    exp, libm's sin/cos) on the default (SSE2, no FMA) build.
    `observation_options` is the observation convention it was trained under
    (e.g. {"angle_wrap": "pi"}; empty for files of older builds): evaluate()
    and evaluate_remote() run the env under it and refuse another value.
    Inputs k steps back ("theta1[-2]", a version-2 file with history_steps)
    make act() remember the observations it was given: one call per step,
    reset() at every episode start (evaluate() does)."""

    def __init__(self, layer_sizes: Sequence[int], activations: Sequence[str],
                 weights: Sequence[float], input_scaling: Optional[Scaling] = None,
                 output_scaling: Optional[Scaling] = None, env_id: str = "",
                 observation_layout: Optional[Sequence[str]] = None,
                 action_layout: Optional[Sequence[str]] = None,
                 observation_names: Optional[Sequence[str]] = None,
                 training: Optional[Mapping[str, Any]] = None,
                 observation_options: Optional[Mapping[str, Any]] = None,
                 source: str = "the policy") -> None:
        sizes = [int(n) for n in layer_sizes]
        if len(sizes) < 2 or min(sizes) < 1:
            raise ValueError(f"layer sizes {sizes}: need an input and an output layer, each "
                             "with at least one neuron")
        if len(activations) != len(sizes) - 1:
            raise ValueError(f"layer sizes {sizes} need {len(sizes) - 1} activations, got "
                             f"{len(activations)}")
        for a in activations:
            if a not in _ACTIVATIONS:
                raise ValueError(f"unknown activation '{a}'; use tansig, logsig or purelin")
        w = np.asarray(weights, dtype=np.float64).ravel()
        needed = sum(sizes[l] * (sizes[l - 1] + 1) for l in range(1, len(sizes)))
        if w.size != needed or not np.isfinite(w).all():
            raise ValueError(f"layer sizes {sizes} need {needed} finite weights, got {w.size}")
        self.layer_sizes: List[int] = sizes
        self.activations: List[str] = list(activations)
        self.weights = w
        self.input_scaling = input_scaling or Scaling.identity(sizes[0])
        self.output_scaling = output_scaling or Scaling.identity(sizes[-1])
        self.env_id = env_id
        self.observation_layout = list(observation_layout or [])
        self.action_layout = list(action_layout or [])
        if len(self.observation_layout) != sizes[0]:
            raise ValueError(f"'observation_layout' has {len(self.observation_layout)} names but "
                             f"the network has {sizes[0]} inputs; name every input")
        if self.action_layout and len(self.action_layout) != sizes[-1]:
            raise ValueError(f"'action_layout' has {len(self.action_layout)} names but the "
                             f"network has {sizes[-1]} outputs")
        self.training = dict(training or {})
        self.observation_options: Dict[str, Any] = dict(observation_options or {})
        self.source = source  # names the policy in errors ("policy file 'p.json'")
        # per layer: W (n_l x n_{l-1}) from its column-major block, then b
        self._layers = []
        offset = 0
        for l in range(1, len(sizes)):
            n, m = sizes[l], sizes[l - 1]
            W = w[offset:offset + n * m].reshape(m, n).T
            b = w[offset + n * m:offset + n * m + n]
            self._layers.append((np.ascontiguousarray(W), b.copy(), self.activations[l - 1]))
            offset += n * (m + 1)
        self.observation_names: Optional[List[str]] = None
        self._features: Any = None  # parsed features, or a FeatureHistory
        if observation_names is not None:
            self.bind(observation_names)

    # -------------------------------------------------------------- files

    @classmethod
    def from_dict(cls, j: Mapping[str, Any],
                  observation_names: Optional[Sequence[str]] = None,
                  source: str = "the policy") -> "MlpPolicy":
        if j.get("format") != POLICY_FORMAT:
            raise ValueError(f"field 'format' is {j.get('format')!r}, expected '{POLICY_FORMAT}'")
        if j.get("version") not in (POLICY_VERSION, POLICY_HISTORY_VERSION):
            raise ValueError(f"field 'version' is {j.get('version')!r}; this client reads "
                             f"versions {POLICY_VERSION} and {POLICY_HISTORY_VERSION}")
        steps = history_steps(list(j["observation_layout"]))
        if j["version"] == POLICY_VERSION and (steps > 1 or "history_steps" in j):
            raise ValueError("field 'observation_layout' reads past observations (inputs "
                             f"NAME[-k]), which only a version {POLICY_HISTORY_VERSION} file "
                             "with 'history_steps' may carry")
        if j["version"] == POLICY_HISTORY_VERSION and (j.get("history_steps") != steps or
                                                       steps < 2):
            raise ValueError(f"field 'history_steps' is {j.get('history_steps')!r} but the "
                             f"inputs read {steps} observations (1 + their largest lag, at "
                             f"least 2 in a version {POLICY_HISTORY_VERSION} file)")
        sizes = list(j["layer_sizes"])
        recorded = j.get("observation_options", {})
        if not isinstance(recorded, Mapping):
            raise ValueError("field 'observation_options' must be an object of env options")
        return cls(sizes, list(j["activations"]), j["weights"],
                   _scaling(j["input_scaling"], int(sizes[0]), "input_scaling"),
                   _scaling(j["output_scaling"], int(sizes[-1]), "output_scaling"),
                   str(j["env_id"]), list(j["observation_layout"]), list(j["action_layout"]),
                   observation_names, j.get("training"), recorded, source)

    @classmethod
    def from_weights(cls, coefs: Sequence[Any], intercepts: Sequence[Any], *, env_id: str,
                     observation_layout: Sequence[str], activation: str = "tanh",
                     output_activation: str = "identity",
                     action_layout: Optional[Sequence[str]] = None,
                     input_scaling: Any = None, output_scaling: Any = None,
                     observation_names: Optional[Sequence[str]] = None) -> "MlpPolicy":
        """A policy from plain weight arrays in scikit-learn's MLPRegressor
        layout: coefs[l] (n_l x n_{l+1}) and intercepts[l] (n_{l+1},), layer
        l+1 = act(layer_l @ coefs[l] + intercepts[l]) (net.coefs_,
        net.intercepts_). `activation` is the hidden layers' ('tanh',
        'logistic', 'identity', as MLPRegressor names them, or tansig,
        logsig, purelin), `output_activation` the last layer's (MLPRegressor:
        'identity'). `env_id` is the env the policy runs on (the server
        needs it). `observation_layout` names the net's inputs (features
        of the env's observation: "theta", "sin(theta)", ...);
        `action_layout` its outputs (default output_0, ...: the server
        checks their number, the env's action order is the outputs' order).
        `input_scaling` is applied to the features before the net and
        `output_scaling` undone after it: None, a Scaling, or a fitted
        scikit-learn StandardScaler / MinMaxScaler (of the features; of the
        targets, e.g. a TransformedTargetRegressor's transformer_). The
        weights go into learners/mlp.h's flat layout (docs/design.md §7.1:
        per layer W column-major, then b), so the policy runs here and
        server-side (evaluate_remote, collect(policy=...)) alike."""
        if len(coefs) != len(intercepts) or not coefs:
            raise ValueError(f"{len(coefs)} weight matrices and {len(intercepts)} bias vectors: "
                             "give one of each per layer (net.coefs_, net.intercepts_)")
        mats = [np.asarray(c, dtype=np.float64) for c in coefs]
        biases = [np.asarray(b, dtype=np.float64).reshape(-1) for b in intercepts]
        sizes = [mats[0].shape[0] if mats[0].ndim == 2 else -1]
        for l, (W, b) in enumerate(zip(mats, biases)):
            if W.ndim != 2 or W.shape[0] != sizes[-1] or b.shape != (W.shape[1],):
                raise ValueError(
                    f"layer {l}: weights of shape {W.shape} and bias of shape {b.shape} do not "
                    f"follow {sizes[-1]} inputs; expected ({sizes[-1]}, n) and (n,), as "
                    "MLPRegressor's coefs_[l] and intercepts_[l]")
            sizes.append(W.shape[1])
        hidden = _activation_name(activation, "activation")
        last = _activation_name(output_activation, "output_activation")
        weights = np.concatenate([np.concatenate([W.ravel(), b]) for W, b in zip(mats, biases)])
        return cls(sizes, [hidden] * (len(sizes) - 2) + [last], weights,
                   _scaling_of(input_scaling, sizes[0], "input_scaling"),
                   _scaling_of(output_scaling, sizes[-1], "output_scaling"), env_id,
                   list(observation_layout),
                   list(action_layout or [f"output_{i}" for i in range(sizes[-1])]),
                   observation_names,
                   {"source": "from_weights"})

    @classmethod
    def load(cls, path: Union[str, os.PathLike],
             observation_names: Optional[Sequence[str]] = None) -> "MlpPolicy":
        """Reads a policy JSON file written by `demogym train`."""
        with open(path) as f:
            try:
                j = json.load(f)
            except json.JSONDecodeError as e:
                raise ValueError(f"policy file '{path}' is not valid JSON: {e}") from e
        try:
            return cls.from_dict(j, observation_names, f"policy file '{path}'")
        except (KeyError, TypeError, ValueError) as e:
            raise ValueError(f"policy file '{path}': {e}") from e

    def to_dict(self) -> Dict[str, Any]:
        steps = history_steps(self.observation_layout)
        return {"format": POLICY_FORMAT,
                "version": POLICY_HISTORY_VERSION if steps > 1 else POLICY_VERSION,
                "env_id": self.env_id, "observation_layout": self.observation_layout,
                **({"history_steps": steps} if steps > 1 else {}),
                "action_layout": self.action_layout, "layer_sizes": self.layer_sizes,
                "activations": self.activations, "weights": self.weights.tolist(),
                "input_scaling": self.input_scaling.to_dict(),
                "output_scaling": self.output_scaling.to_dict(),
                **({"observation_options": self.observation_options}
                   if self.observation_options else {}),
                "training": self.training}

    def save(self, path: Union[str, os.PathLike]) -> None:
        temp = f"{path}.tmp.{os.getpid()}"
        with open(temp, "w") as f:
            json.dump(self.to_dict(), f, indent=2)
            f.write("\n")
        os.replace(temp, path)

    def to_wire(self) -> Any:
        """The policy as a demogym.v1.Mlp message."""
        def scaling(s: Scaling) -> Any:
            return pb.Scaling(kind=s.kind, offset=s.offset.tolist(), scale=s.scale.tolist())

        mlp = pb.Mlp(layer_sizes=self.layer_sizes, activations=self.activations,
                     weights=self.weights.tolist(), input_scaling=scaling(self.input_scaling),
                     output_scaling=scaling(self.output_scaling), env_id=self.env_id,
                     observation_layout=self.observation_layout,
                     action_layout=self.action_layout)
        options_to_wire(self.observation_options, mlp.observation_options)
        return mlp

    # -------------------------------------------------------------- running

    @property
    def num_inputs(self) -> int:
        return self.layer_sizes[0]

    @property
    def num_outputs(self) -> int:
        return self.layer_sizes[-1]

    def bind(self, observation_names: Union[Sequence[str], EnvSpec, Any]) -> "MlpPolicy":
        """Sets the env's observation component names (a list, an EnvSpec or
        an env: its unwrapped.demogym_spec.observation_names) used to compute
        the inputs."""
        names = getattr(observation_names, "observation_names", None)
        if names is None and hasattr(observation_names, "unwrapped"):
            spec = getattr(observation_names.unwrapped, "demogym_spec", None)
            names = getattr(spec, "observation_names", None)
        if names is None:
            names = observation_names
        if history_steps(self.observation_layout) > 1:
            self._features = FeatureHistory(parse_history_features(self.observation_layout,
                                                                   list(names)))
        else:
            self._features = parse_features(self.observation_layout, list(names))
        self.observation_names = list(names)
        return self

    @property
    def history_steps(self) -> int:
        """How many observations an action reads: 1 + the largest input lag."""
        return history_steps(self.observation_layout)

    def reset(self) -> None:
        """Starts new episodes: a policy with inputs k steps back forgets its
        history, and the next act() fills it with its observations (no-op
        for a policy without history). Call it after every env reset."""
        if isinstance(self._features, FeatureHistory):
            self._features.reset()

    def forward(self, x: Any) -> np.ndarray:
        """The network on features x (n_in,) or (N, n_in), with the stored
        input/output scalings, in learners/mlp.cc's order of operations."""
        x = np.asarray(x, dtype=np.float64)
        single = x.ndim == 1
        a = np.atleast_2d(x)
        if a.shape[1] != self.num_inputs:
            raise ValueError(f"MLP with {self.num_inputs} inputs given {a.shape[1]} features")
        a = (a - self.input_scaling.offset) * self.input_scaling.scale
        for W, b, activation in self._layers:
            # z = W a + b, summed over inputs in order (as Eigen's product)
            z = a[:, 0:1] * W[:, 0]
            for j in range(1, W.shape[1]):
                z = z + a[:, j:j + 1] * W[:, j]
            a = _activate(activation, z + b)
        y = a / self.output_scaling.scale + self.output_scaling.offset
        return y[0] if single else y

    def features(self, obs: Any) -> np.ndarray:
        if self._features is None:
            raise ValueError(
                "the policy does not know the env's observation names; pass "
                "observation_names= to MlpPolicy.load or call policy.bind(env)")
        if isinstance(self._features, FeatureHistory):  # remembers obs: one call per step
            return self._features(obs)
        return compute_features(obs, self._features)

    def act(self, obs: Any) -> np.ndarray:
        """Action(s) for one observation (obs_dim,) or a batch (N, obs_dim)."""
        return self.forward(self.features(obs))

    __call__ = act

    def __repr__(self) -> str:
        return (f"MlpPolicy({self.env_id}, {self.layer_sizes}, {self.activations}, inputs "
                f"{self.observation_layout})")


# ---------------------------------------------------------------- evaluation

def _grid36(spec: EnvSpec) -> List[np.ndarray]:
    """The env's execution grid (the server's Env::ExecutionGrid, sent in the spec)."""
    if not spec.execution_grid:
        raise NotImplementedError(f"the server sent no execution grid for {spec.id}; use "
                                  "evaluate_remote")
    return [np.array(s, dtype=np.float64) for s in spec.execution_grid]


def _parse_protocol(protocol: str) -> Optional[tuple]:
    """None for grid36, (N, SEED) for random:N,SEED."""
    if protocol == "grid36":
        return None
    if protocol.startswith("random:"):
        parts = protocol[len("random:"):].split(",")
        if len(parts) == 2 and parts[0].isdigit() and parts[1].isdigit():
            n = int(parts[0])
            if 1 <= n <= 100000:
                return n, int(parts[1])
    raise ValueError(f"unknown execution protocol '{protocol}'; use grid36 or random:N,SEED "
                     "(e.g. random:100,7)")


def _result(protocol: str, env_id: str, per_episode: List[Dict[str, Any]]) -> Dict[str, Any]:
    successes = sum(1 for e in per_episode if e["success"])
    return {"env_id": env_id, "protocol": protocol, "episodes": len(per_episode),
            "successes": successes,
            "success_rate": successes / len(per_episode) if per_episode else 0.0,
            "per_episode": per_episode}


def evaluate(policy: Union[MlpPolicy, Callable[[np.ndarray], Any]], env_id: str,
             protocol: str = "grid36", seed: int = 1000000, sensor_noise_deg: float = 0.0,
             duration_s: Optional[float] = None, endpoint: Optional[str] = None,
             timeout_s: float = DEFAULT_TIMEOUT_S, batch: int = 64,
             vectorized: Optional[bool] = None, **options: Any) -> Dict[str, Any]:
    """The execution protocol client-side: the episodes the server's Evaluate
    runs (grid36: the env's grid, episode k seeded seed + k; random:N,SEED:
    reset(seed=SEED + k) from the start distribution), stepped through remote
    envs (`batch` episodes at a time in one vector env, as two
    double-buffered halves when their count is even: demogym.double_buffer)
    with `policy` computing the actions here, on one half while the server
    steps the other. Returns {"episodes", "successes",
    "success_rate", "per_episode": [{"index", "seed", "initial_state",
    "success", "terminated", "steps", "total_reward",
    "final_window_mean"}]}, success from each episode's final info.

    `policy` is an MlpPolicy or any callable obs -> action. A callable is
    first given the whole batch (n, obs_dim) of a step: if it returns an
    (n, act_dim) array it is called once per step from then on (fast);
    if it raises or returns another shape it is called one observation
    (obs_dim,) at a time (demogym._batching). vectorized=True always
    passes the batch, vectorized=False always one observation (for a
    callable that must not see the probe); an MlpPolicy always takes the
    batch.

    Noise and disturbance: both protocols run the env with exactly the
    options given here (sensor_noise_deg, ...) and nothing else; neither
    adds the actuator disturbance (actuator_noise_power defaults to 0), as
    the experiments evaluate. grid36: the env's 36 grid starts, fresh
    sensor-noise seeds seed + k; random:N,SEED: N starts drawn from the
    task's start distribution with seeds SEED + k."""
    parsed = _parse_protocol(protocol)
    env_options = job_env_options(options, sensor_noise_deg=sensor_noise_deg)
    if isinstance(policy, MlpPolicy):  # its observation convention applies
        env_options = with_observation_convention(policy.observation_options, env_options,
                                                  policy.source)
    with Client(endpoint, timeout_s) as client:
        spec = client.env_spec(env_id)
        if env_options:
            # the grid and the observation's components (task=reach, observe_estimate, ...)
            # may depend on the options: take the spec from an env made with them
            with RemoteEnv(env_id, endpoint=client.endpoint, timeout_s=timeout_s,
                           **env_options) as probe:
                spec = probe.demogym_spec
        if duration_s is not None:
            if not (duration_s > 0 and math.isfinite(duration_s)):
                raise ValueError(f"duration_s must be a positive number of seconds, got "
                                 f"{duration_s}")
            env_options["max_episode_steps"] = max(1, math.ceil(duration_s / spec.dt - 1e-9))
        if parsed is None:
            starts = [(seed + k, s) for k, s in enumerate(_grid36(spec))]
        else:
            n, base = parsed
            starts = [(base + k, None) for k in range(n)]
        window_s = env_options.get("success_window_s", spec.options.get("success_window_s"))
        window = max(1, int(round(float(window_s) / spec.dt))) if window_s else 1
        if isinstance(policy, MlpPolicy):
            if policy.env_id and policy.env_id != env_id:
                raise ValueError(f"the policy was trained on {policy.env_id}, not {env_id}; "
                                 f"evaluate it on {policy.env_id}")
            policy.bind(spec)
            vectorized = True
        act = BatchActor(policy, spec.act_dim, vectorized)
        endpoint = client.endpoint
        per_episode: List[Dict[str, Any]] = []
        for first in range(0, len(starts), batch):
            chunk = starts[first:first + batch]
            if isinstance(policy, MlpPolicy):
                policy.reset()  # new episodes: a policy with history starts afresh
            per_episode.extend(_run_chunk(env_id, chunk, first, act, window, endpoint,
                                          timeout_s, env_options, is_stateful(policy)))
    return _result(protocol, env_id, per_episode)


def _run_chunk(env_id: str, starts: List[tuple], first_index: int,
               act: Callable[[np.ndarray], np.ndarray], window: int, endpoint: str,
               timeout_s: float, options: Mapping[str, Any],
               stateful: bool = False) -> List[Dict[str, Any]]:
    n = len(starts)
    with RemoteVectorEnv(env_id, n, endpoint=endpoint, timeout_s=timeout_s,
                         batch_size=protocol_batch_size(n, stateful, endpoint),
                         **options) as env:
        initial = None if starts[0][1] is None else np.stack([s for _, s in starts])
        return run_protocol_episodes(env, act, [s for s, _ in starts], initial, window,
                                     first_index)


def evaluate_remote(policy: Union[str, os.PathLike, MlpPolicy, None], env_id: str,
                    protocol: str = "grid36", seed: int = 1000000,
                    sensor_noise_deg: float = 0.0, duration_s: Optional[float] = None,
                    endpoint: Optional[str] = None, timeout_s: float = DEFAULT_TIMEOUT_S,
                    teacher: Optional[str] = None,
                    teacher_options: Optional[Mapping[str, Any]] = None,
                    return_trajectories: bool = False, **options: Any) -> Dict[str, Any]:
    """The execution protocol server-side (the Evaluate message): `policy`
    (a policy JSON path or an MlpPolicy, sent as a demogym.v1.Mlp) or
    `teacher`. Noise and disturbance as `evaluate`: the env options given
    here and nothing else (no actuator disturbance unless
    actuator_noise_power is given). Same result shape as `evaluate`; with
    return_trajectories,
    each per_episode entry also has "trajectory" (a datasets.Episode whose
    teacher_actions are the controller's outputs at every observation)."""
    if (policy is None) == (teacher is None):
        raise ValueError("give one controller: a policy or teacher=")
    evaluate_msg = pb.Evaluate(env_id=env_id, protocol=protocol, seed=seed,
                               duration_s=float(duration_s or 0.0),
                               return_trajectories=return_trajectories)
    env_options = job_env_options(options, sensor_noise_deg=sensor_noise_deg)
    options_to_wire(teacher_options, evaluate_msg.teacher_options)
    if teacher is not None:
        evaluate_msg.teacher_id = teacher
    else:
        mlp = policy if isinstance(policy, MlpPolicy) else MlpPolicy.load(policy)  # type: ignore
        evaluate_msg.policy.CopyFrom(mlp.to_wire())  # the server applies its convention too
        env_options = with_observation_convention(mlp.observation_options, env_options,
                                                  mlp.source)
    options_to_wire(env_options, evaluate_msg.options)
    try:  # for the deadline only; the server judges the protocol
        parsed = _parse_protocol(protocol)
    except ValueError:
        parsed = None
    episodes = 36 if parsed is None else parsed[0]
    duration = duration_s if duration_s else 60.0
    with Client(endpoint, timeout_s) as client:
        client.ping()  # an absent server fails within timeout_s, not the job's long deadline
        spec = client.env_spec(env_id) if return_trajectories else None
        reply = client.call("evaluate", evaluate_msg,
                            timeout_s=client.timeout_s + episodes * duration / 100.0)
    per_episode = []
    for o in reply.outcomes:
        entry: Dict[str, Any] = {
            "index": int(o.index), "seed": int(o.seed), "initial_state": list(o.initial_state),
            "success": bool(o.success), "terminated": bool(o.terminated), "steps": int(o.steps),
            "total_reward": float(o.total_reward),
            "final_window_mean": list(o.final_window_mean)}
        if return_trajectories and spec is not None and o.HasField("trajectory"):
            entry["trajectory"] = episode_from_wire(o.trajectory, spec.obs_dim, spec.act_dim,
                                                    spec.state_dim, int(o.index))
        per_episode.append(entry)
    result = _result(reply.protocol, env_id, per_episode)
    result["successes"] = int(reply.successes)
    result["success_rate"] = float(reply.success_rate)
    return result
