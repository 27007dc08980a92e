"""The Python API as a researcher with their own net uses it: a callable's
batch form detected by evaluate and by collect(policy=callable), printed
Datasets and Episodes, MlpPolicy.from_weights against scikit-learn's
MLPRegressor, collect(out=...) checking its folder before it collects."""
import json
import math
import time
import warnings

import numpy as np
import pytest

import demogym
from demogym._batching import BatchActor
from demogym.errors import InvalidArgumentError
from outcomes import assert_same_outcomes

ENV = "CartPoleSwingUp-v0"
NAMES = ["x", "x_dot", "theta", "theta_dot"]
LAYOUT = ["x", "x_dot", "sin(theta)", "cos(theta)", "theta_dot"]


def net(seed=3):
    """A random tansig net on five features (differs from the teacher)."""
    rng = np.random.default_rng(seed)
    sizes = [5, 6, 1]
    n = sum(sizes[l] * (sizes[l - 1] + 1) for l in range(1, len(sizes)))
    return demogym.MlpPolicy(sizes, ["tansig", "purelin"], 3.0 * rng.normal(size=n),
                             env_id=ENV, observation_layout=LAYOUT,
                             action_layout=["force"]).bind(NAMES)


class Recorder:
    """A controller that records the shapes it is called with. one=True: it
    takes one observation only (a batch raises, as `K @ obs` would)."""

    def __init__(self, policy, one=False):
        self.policy, self.one, self.shapes = policy, one, []

    def __call__(self, obs):
        obs = np.asarray(obs)
        if self.one and obs.ndim != 1:
            raise ValueError("one observation at a time")
        self.shapes.append(obs.shape)
        return self.policy(obs)


# ---------------------------------------------------------------- batches

def test_batch_actor_rule():
    obs = np.arange(12.0).reshape(3, 4)
    batch = BatchActor(lambda o: o[:, :1] * 2, 1)
    np.testing.assert_array_equal(batch(obs), obs[:, :1] * 2)
    assert batch.vectorized is True
    calls = []
    single = BatchActor(lambda o: calls.append(o.shape) or [o[0] * 2], 1)  # returns (1,) or (1,n)
    np.testing.assert_array_equal(single(obs), obs[:, :1] * 2)
    assert single.vectorized is False and calls == [(3, 4), (4,), (4,), (4,)]
    raising = BatchActor(lambda o: [float(o @ np.ones(4))], 1)  # float() of (n,) raises
    np.testing.assert_array_equal(raising(obs), obs.sum(axis=1, keepdims=True))
    assert raising.vectorized is False
    forced = BatchActor(lambda o: calls.append(o.shape) or o[:, :1], 1, vectorized=False)
    with pytest.raises(IndexError):  # vectorized=False never passes the batch
        forced(obs)
    wrong = BatchActor(lambda o: np.zeros((2, 1)), 1, vectorized=True)
    with pytest.raises(ValueError, match=r"returned shape \(2, 1\), expected \(3, 1\)"):
        wrong(obs)


def test_evaluate_gives_a_batch_callable_the_batch(endpoint):
    p = net()
    kwargs = dict(protocol="random:5,3", duration_s=1.0, endpoint=endpoint, sensor_noise_deg=1)
    reference = demogym.evaluate(p, ENV, **kwargs)
    batched, single = Recorder(p), Recorder(p, one=True)
    a = demogym.evaluate(batched, ENV, **kwargs)
    b = demogym.evaluate(single, ENV, **kwargs)
    steps = reference["per_episode"][0]["steps"]
    assert steps == 100
    assert set(batched.shapes) == {(5, 4)} and len(batched.shapes) == steps
    assert set(single.shapes) == {(4,)} and len(single.shapes) == 5 * steps
    assert_same_outcomes(a, reference, tol=0)
    assert_same_outcomes(b, reference, tol=0)
    forced = Recorder(p)
    demogym.evaluate(forced, ENV, vectorized=False, **kwargs)
    assert set(forced.shapes) == {(4,)}


def test_collect_steps_a_batch_pupil_in_one_vector_env(endpoint):
    p = net()
    args = dict(env_id=ENV, teacher="bangbang-pd", episodes=4, seed=5, init="random",
                duration_s=1.0, endpoint=endpoint, progress=False, sensor_noise_deg=1.0,
                actuator_noise_power=0.1)
    server = demogym.collect(policy=p, beta=0.0, **args)  # the pupil server-side
    batched, single = Recorder(p), Recorder(p, one=True)
    a = demogym.collect(policy=batched, beta=0.0, **args)
    b = demogym.collect(policy=single, beta=0.0, **args)
    assert set(batched.shapes) == {(4, 4)} and len(batched.shapes) == 100
    assert set(single.shapes) == {(4,)} and len(single.shapes) == 400
    for x, y, z in zip(server, a, b, strict=True):
        for field in ("observations", "actions", "teacher_actions", "rewards", "states"):
            np.testing.assert_array_equal(getattr(x, field), getattr(y, field), err_msg=field)
            np.testing.assert_array_equal(getattr(x, field), getattr(z, field), err_msg=field)
        np.testing.assert_array_equal(y.acted_by, np.zeros(y.steps, dtype=np.uint8))


def test_collect_batches_only_the_episodes_still_running(endpoint):
    # the Home track terminates beyond |x| = 2.4 m: a pupil that pushes hard
    # ends some episodes early; the batch shrinks to the ones still running
    shapes = []

    def push(obs):
        shapes.append(obs.shape[0])
        return np.where(obs[:, :1] >= 0, 20.0, -20.0)

    starts = [[0.0, 0.0, math.pi, 0.0], [2.3, 1.0, math.pi, 0.0], [-2.3, -1.0, math.pi, 0.0]]
    d = demogym.collect("CartPoleSwingUpHome-v0", teacher="energy-lqr", episodes=3, seed=1,
                        init="explicit", initial_states=starts, duration_s=2.0, policy=push,
                        beta=0.0, endpoint=endpoint, progress=False)
    steps = [e.steps for e in d]
    assert steps[1] < 200 and steps[2] < 200 and d[1].terminations[-1]
    assert shapes[0] == 3 and shapes[-1] < 3
    assert sum(shapes) == sum(steps)  # the pupil saw each running episode's observations once
    for e in d:
        assert e.observations.shape == (e.steps + 1, 4) and e.acted_by.shape == (e.steps,)


def test_vectorised_collect_is_faster_per_simulated_second(endpoint):
    """The measurement behind the README's numbers: a batch pupil over one
    vector env against the same pupil one observation at a time."""
    p = net()
    args = dict(env_id=ENV, teacher="bangbang-pd", episodes=16, seed=0, init="random",
                duration_s=2.0, endpoint=endpoint, progress=False, policy=p.act, beta=0.5)
    started = time.perf_counter()
    demogym.collect(**args)
    batch_s = time.perf_counter() - started
    started = time.perf_counter()
    demogym.collect(vectorized=False, **args)
    single_s = time.perf_counter() - started
    simulated = 16 * 2.0
    print(f"\ncollect(policy=callable): batch {simulated / batch_s:.0f} sim s / s, "
          f"one observation at a time {simulated / single_s:.0f} sim s / s")
    assert batch_s < single_s


# ---------------------------------------------------------------- printing

def test_datasets_and_episodes_print_a_summary(endpoint):
    d = demogym.collect(ENV, teacher="bangbang-pd", episodes=2, duration_s=3.0, seed=4,
                        sensor_noise_deg=1.0, endpoint=endpoint, progress=False)
    text = repr(d)
    assert text == str(d)
    assert "'demogym/cartpoleswingup-bangbang-pd-v0'" in text and ENV in text
    assert "2 episodes, 600 steps" in text and "(4,) [x, x_dot, theta, theta_dot]" in text
    assert "(1,) [force]" in text and "teacher bangbang-pd" in text
    assert "sensor_noise_deg=1.0" in text
    assert len(text.splitlines()) <= 5 and len(text) < 600
    episode = repr(d[1])
    assert episode.startswith("Episode(id=1, seed=5, steps=300, observations 301x4, "
                              "actions 300x1")
    assert len(episode) < 200 and "[[" not in episode and "array" not in episode


# ---------------------------------------------------------------- from_weights

@pytest.fixture(scope="module")
def sklearn_net():
    """A real MLPRegressor (two tanh layers) on standardised features, with
    standardised targets: the teacher's force against the features."""
    sklearn = pytest.importorskip("sklearn")
    from sklearn.neural_network import MLPRegressor
    from sklearn.preprocessing import StandardScaler
    assert sklearn
    rng = np.random.default_rng(0)
    X = np.column_stack([rng.normal(0, 1, 400), rng.normal(0, 2, 400),
                         np.sin(t := rng.uniform(0, 2 * np.pi, 400)), np.cos(t),
                         rng.normal(0, 3, 400)])
    y = 10 * np.tanh(X[:, 2] * 2 + X[:, 4]) + X[:, 0]
    xs, ys = StandardScaler().fit(X), StandardScaler().fit(y[:, None])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # ConvergenceWarning: any weights will do
        model = MLPRegressor(hidden_layer_sizes=(8, 5), activation="tanh", max_iter=300,
                             random_state=0).fit(xs.transform(X), ys.transform(y[:, None]).ravel())
    return model, xs, ys


def sklearn_policy(model, xs, ys):
    return demogym.MlpPolicy.from_weights(
        model.coefs_, model.intercepts_, activation=model.activation,
        output_activation=model.out_activation_, observation_layout=LAYOUT, env_id=ENV,
        action_layout=["force"], input_scaling=xs, output_scaling=ys)


def test_from_weights_equals_sklearn_predict(sklearn_net):
    model, xs, ys = sklearn_net
    policy = sklearn_policy(model, xs, ys)
    assert policy.layer_sizes == [5, 8, 5, 1]
    assert policy.activations == ["tansig", "tansig", "purelin"]
    rng = np.random.default_rng(1)
    features = rng.normal(0, 3, size=(5000, 5))
    expected = ys.inverse_transform(model.predict(xs.transform(features))[:, None])
    assert np.ptp(expected) > 5
    np.testing.assert_allclose(policy.forward(features), expected, rtol=0, atol=1e-12)
    # the weights round-trip through the policy file
    again = demogym.MlpPolicy.from_dict(json.loads(json.dumps(policy.to_dict())))
    np.testing.assert_array_equal(again.forward(features), policy.forward(features))


def test_from_weights_runs_server_side_as_sklearn_runs_client_side(sklearn_net, endpoint):
    model, xs, ys = sklearn_net
    policy = sklearn_policy(model, xs, ys)

    def predict(obs):  # the researcher's own net as a plain callable
        f = np.column_stack([obs[:, 0], obs[:, 1], np.sin(obs[:, 2]), np.cos(obs[:, 2]),
                             obs[:, 3]])
        return ys.inverse_transform(model.predict(xs.transform(f))[:, None])

    for protocol in ("grid36", "random:8,7"):
        kwargs = dict(protocol=protocol, duration_s=3.0, sensor_noise_deg=1.0, endpoint=endpoint)
        server = demogym.evaluate_remote(policy, ENV, **kwargs)
        client = demogym.evaluate(predict, ENV, **kwargs)
        assert_same_outcomes(server, client, tol=1e-9)
        assert len({round(e["total_reward"], 6) for e in server["per_episode"]}) > 1
    # without action names (the server needs one per output: output_0 by default)
    unnamed = demogym.MlpPolicy.from_weights(
        model.coefs_, model.intercepts_, activation="tanh", observation_layout=LAYOUT,
        env_id=ENV, input_scaling=xs, output_scaling=ys)
    assert unnamed.action_layout == ["output_0"]
    kwargs = dict(protocol="random:3,7", duration_s=1.0, endpoint=endpoint)
    assert_same_outcomes(demogym.evaluate_remote(unnamed, ENV, **kwargs),
                         demogym.evaluate_remote(policy, ENV, **kwargs), tol=0)


def test_from_weights_refuses_what_it_cannot_run():
    W = [np.zeros((5, 3)), np.zeros((3, 1))]
    b = [np.zeros(3), np.zeros(1)]
    with pytest.raises(ValueError, match="activation 'relu' is not supported"):
        demogym.MlpPolicy.from_weights(W, b, activation="relu", observation_layout=LAYOUT,
                                       env_id=ENV)
    with pytest.raises(ValueError, match=r"layer 1: weights of shape \(4, 1\)"):
        demogym.MlpPolicy.from_weights([W[0], np.zeros((4, 1))], b, observation_layout=LAYOUT,
                                       env_id=ENV)
    with pytest.raises(ValueError, match="2 weight matrices and 1 bias vectors"):
        demogym.MlpPolicy.from_weights(W, b[:1], observation_layout=LAYOUT, env_id=ENV)
    with pytest.raises(ValueError, match="'observation_layout' has 4 names"):
        demogym.MlpPolicy.from_weights(W, b, observation_layout=NAMES, env_id=ENV)
    with pytest.raises(TypeError, match="StandardScaler"):
        demogym.MlpPolicy.from_weights(W, b, observation_layout=LAYOUT, env_id=ENV,
                                       input_scaling="z")


# ---------------------------------------------------------------- collect(out=)

def small_collect(endpoint, out, **kwargs):
    return demogym.collect(ENV, teacher="bangbang-pd", episodes=kwargs.pop("episodes", 1),
                           duration_s=0.5, endpoint=endpoint, progress=False, out=out, **kwargs)


def test_collect_out_creates_missing_parents(endpoint, tmp_path):
    out = tmp_path / "a" / "b" / "data"
    small_collect(endpoint, out)
    assert demogym.load_dataset(out).total_episodes == 1


def test_collect_out_is_checked_before_collecting(tmp_path):
    # nothing listens at the endpoint: had the collect started, it would
    # fail to reach the server (after its timeout), not on the folder
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    started = time.monotonic()
    with pytest.raises(InvalidArgumentError, match=r"cannot write dataset .*file/sub/data"):
        small_collect("tcp://127.0.0.1:9", blocker / "sub" / "data", timeout_s=5)
    with pytest.raises(InvalidArgumentError, match="a file of that name exists"):
        small_collect("tcp://127.0.0.1:9", blocker, timeout_s=5)
    assert time.monotonic() - started < 2.0


def test_collect_out_refuses_an_existing_dataset_unless_forced(endpoint, tmp_path):
    out = tmp_path / "data"
    small_collect(endpoint, out, episodes=3)
    before = (out / "data" / "main_data.hdf5").read_bytes()
    with pytest.raises(InvalidArgumentError, match="already holds a dataset; pass force=True"):
        small_collect("tcp://127.0.0.1:9", out, timeout_s=5)  # refused before connecting
    assert (out / "data" / "main_data.hdf5").read_bytes() == before
    assert demogym.load_dataset(out).total_episodes == 3
    small_collect(endpoint, out, episodes=1, force=True)
    assert demogym.load_dataset(out).total_episodes == 1
    (tmp_path / "empty").mkdir()  # an empty folder is no dataset to lose
    small_collect(endpoint, tmp_path / "empty")
    assert demogym.load_dataset(tmp_path / "empty").total_episodes == 1
