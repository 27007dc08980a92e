"""demogym.benchmark from Python against the C++ benchmark: a one-task suite
run by `demogym benchmark run --suite-file` and by demogym.benchmark.run
gives the same label splits, reference rows and (for the C++-trained
MlpPolicy) the same per-episode grid36 outcomes client-side as server-side;
the budget is enforced; the C++ summary reads the Python runs."""
import json
import pathlib
import shutil

import numpy as np
import pytest

import demogym
import demogym.benchmark as bench
from demogym.benchmark import runner
from outcomes import EXACT

REPO = pathlib.Path(__file__).resolve().parents[3]

# one task, one budget, one seed, grid36 only, a small robustness axis
TINY = {
    "format": "demogym-benchmark-suite", "name": "tiny-v0", "version": "0.0.1",
    "seeds": 1, "seed_stride": 1000, "primary_protocol": "grid36",
    "bootstrap": {"reps": 200, "profile_reps": 20, "seed": 0},
    "quick": {"budget_index": 0, "seeds": 1, "epochs": 20},
    "learners": [{"name": "bc", "kind": "bc"}],
    "tasks": [{
        "name": "swingup", "env_id": "CartPoleSwingUp-v0", "teacher": "bangbang-pd",
        "env_options": {"sensor_noise_deg": 1.0, "actuator_noise_power": 0.1,
                        "actuator_noise_hold_s": 1.0},
        "init": "fixed", "episode_duration_s": 50,
        "train": {"inputs": ["theta", "theta_dot"], "hidden": [5], "target": "applied",
                  "goal": 0.1, "epochs": 150, "restarts": 1},
        "budgets": [10001], "protocols": ["grid36"],
        "robustness": {"budget_index": 0, "protocol": "grid36",
                       "axes": [{"name": "sensor-noise", "option": "sensor_noise_deg",
                                 "values": [0, 3]}]}}]}


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    path = tmp_path_factory.mktemp("suite") / "tiny.json"
    path.write_text(json.dumps(TINY))
    return path


@pytest.fixture(scope="module")
def cpp_run(tiny, cli, endpoint, tmp_path_factory):
    """The C++ bc cell of the tiny suite: its OUT folder."""
    out = tmp_path_factory.mktemp("cpp") / "out"
    cli("benchmark", "run", "--suite-file", tiny, "--out", out, "--endpoint", endpoint,
        timeout=600)
    return out


def cpp_cell(out):
    return json.loads((out / "runs/swingup/bc/b10001/seed_0/run.json").read_text())


def test_task_bundles_its_suite_entry():
    doc = json.loads((REPO / "experiments/benchmark/imitation_v1.json").read_text())
    entry = next(t for t in doc["tasks"] if t["name"] == "cartpole-home")
    task = bench.task("cartpole-home")
    assert (task.env_id, task.teacher, task.init) == (entry["env_id"], entry["teacher"],
                                                      entry["init"])
    assert task.env_options == entry["env_options"] and task.budgets == entry["budgets"]
    assert task.execution_options == {"sensor_noise_deg": 0.1, "angle_wrap": "pi"}
    assert task.episode_duration_s == 50 and task.protocols == ["grid36", "random:100,7"]
    s = bench.suite("imitation-v1")
    assert s.version == doc["version"] and [t.name for t in s.tasks] == \
        [t["name"] for t in doc["tasks"]]
    assert [s.seed(i) for i in range(3)] == [0, 1000, 2000]
    with pytest.raises(ValueError, match="no task 'nope'; its tasks: cartpole-swingup"):
        bench.task("nope")
    with pytest.raises(ValueError, match="unknown suite 'imitation-v9'; built-in suites: "
                                         "imitation-v1"):
        bench.suite("imitation-v9")
    with pytest.raises(ValueError, match="format"):
        bench.parse_suite({"format": "x"})
    # n = ceil(L / M) episodes of floor(L / n) steps, never more than L labels
    for labels, m, n, steps in [(10000, 5000, 2, 5000), (10001, 5000, 3, 3333),
                                (400, 1333, 1, 400), (6667, 3333, 3, 2222)]:
        split = bench.split_labels(labels, m)
        assert (split.episodes, split.steps) == (n, steps) and split.labels <= labels
    with pytest.raises(ValueError, match="leaves none"):
        bench.split_labels(0, 100)


def test_robustness_axes_are_read(tiny):
    task = bench.task("swingup", suite_file=tiny)
    assert task.robustness.budget_index == 0 and task.robustness.protocol == "grid36"
    assert task.axis_options("sensor-noise", 3) == {"sensor_noise_deg": 3}
    with pytest.raises(ValueError, match="no robustness axis 'delay'; its axes: sensor-noise"):
        task.axis("delay")
    with pytest.raises(ValueError, match="axis=NAME and value=V"):
        task.evaluate(None, axis="sensor-noise")


def test_make_uses_the_task_options(endpoint):
    task = bench.task("cartpole-home")
    with task.make(endpoint=endpoint) as env:
        assert env.options == {"sensor_noise_deg": 0.1, "angle_wrap": "pi"}
        obs, _ = env.reset(seed=3)
        assert obs.shape == (task.spec(endpoint).obs_dim,)
    with task.make_vec(3, endpoint=endpoint, collection=True) as env:
        assert env.options == task.env_options and env.reset(seed=3)[0].shape[0] == 3


def test_collection_is_split_as_the_cpp_cell(tiny, cpp_run, endpoint):
    task = bench.task("swingup", suite_file=tiny)
    labeler = bench.Labeler(task, 10001, 0, endpoint)
    data = labeler.demonstrations(10001)
    assert [e.steps for e in data] == [3333, 3333, 3333] and labeler.used == 9999
    assert labeler.collections == cpp_cell(cpp_run)["labels"]["collections"]
    # the demonstrations are the teacher's under the collection options
    assert data.metadata is not None and np.ptp(data[0].actions) > 0


def test_client_grid36_equals_server_for_the_cpp_policy(tiny, cpp_run, endpoint):
    """The C++ cell's MlpPolicy scored client-side (one vector handle) gives
    the C++ cell's server-side per-episode outcomes; so does the zero-action
    policy (1 success of 36: outcomes of both kinds) against the C++
    reference row, and the policy on a robustness step against
    evaluate_remote with the step's options."""
    task = bench.task("swingup", suite_file=tiny)
    run = cpp_cell(cpp_run)
    policy = demogym.MlpPolicy.from_dict(run["policy"])
    ours = task.evaluate(policy, "grid36", endpoint=endpoint)
    assert_same(ours, run["evaluations"]["grid36"])
    reference = json.loads((cpp_run / "reference/swingup.json").read_text())
    zero = task.evaluate(runner._zero_policy(task.spec(endpoint)), endpoint=endpoint)
    assert_same(zero, reference["protocols"]["grid36"]["zero"])
    assert 0 < zero["successes"] < 36
    # the reference rows from Python are the C++ ones
    rows = runner._reference_rows(task, task.spec(endpoint), endpoint, task.execution_options,
                                  ["grid36"])
    assert rows == reference["protocols"]
    step = task.evaluate(policy, axis="sensor-noise", value=3, endpoint=endpoint)
    server = demogym.evaluate_remote(policy, task.env_id, endpoint=endpoint,
                                     **task.axis_options("sensor-noise", 3))
    assert_same(step, server)


def assert_same(a, b):
    assert (a["episodes"], a["successes"]) == (b["episodes"], b["successes"])
    assert a["success_rate"] == b["success_rate"]
    for x, y in zip(a["per_episode"], b["per_episode"], strict=True):
        assert list(x) == list(runner.PER_EPISODE_FIELDS)
        for key in EXACT:
            assert x[key] == y[key], (x["index"], key)
        assert np.allclose(x["final_window_mean"], y["final_window_mean"], rtol=1e-9, atol=1e-9)


def test_the_budget_is_enforced(tiny, endpoint):
    task = bench.task("swingup", suite_file=tiny)
    labeler = bench.Labeler(task, 600, 0, endpoint)
    labeler.demonstrations(400)
    pupil = lambda obs: np.zeros((obs.shape[0], 1))  # noqa: E731
    data = labeler.label(pupil, episodes=1, beta=0.5, duration_s=1.0)  # 100 steps
    assert labeler.used == 500 and labeler.remaining == 100 and data[0].steps == 100
    assert labeler.collections[1]["what"] == "pupil in the loop"
    assert labeler.collections[1]["first_episode"] == 1
    with pytest.raises(bench.BudgetExceededError, match="up to 200 teacher labels but only "
                                                        "100 of the budget of 600 are left"):
        labeler.label(pupil, episodes=2, duration_s=1.0)
    with pytest.raises(bench.BudgetExceededError, match="only 100 of the budget"):
        labeler.demonstrations(101)
    assert labeler.used == 500  # nothing was collected by the refused requests


class LeastSquaresDagger:
    """An interactive learner: a least-squares linear policy on (sin θ,
    cos θ, θ̇, 1) from half the budget of demonstrations, then one round of
    the pupil in the loop (beta 0.5) labelled by the teacher."""
    name = "py-lsq-dagger"
    parameters = {"rounds": 1}

    def learn(self, labeler, spec):
        data = list(labeler.demonstrations(labeler.budget // 2))
        policy = self.fit(data, spec)
        data += list(labeler.label(policy, episodes=2, beta=0.5, duration_s=20))
        return self.fit(data, spec)  # on the demonstrations and the labelled round

    def fit(self, data, spec):
        theta = spec.observation_names.index("theta")
        dot = spec.observation_names.index("theta_dot")

        def features(obs):
            return np.column_stack([np.sin(obs[:, theta]), np.cos(obs[:, theta]),
                                    obs[:, dot], np.ones(len(obs))])
        obs = np.concatenate([e.observations[:e.steps] for e in data])
        act = np.concatenate([e.teacher_actions[:e.steps] for e in data])
        w = np.linalg.lstsq(features(obs), act, rcond=None)[0]
        self.policy = lambda o: features(o) @ w
        return self.policy


def test_summary_reads_cpp_and_python_runs(tiny, cpp_run, cli, endpoint, tmp_path):
    both = tmp_path / "both"
    shutil.copytree(cpp_run, both)
    learner = LeastSquaresDagger()
    result = bench.run(learner, suite_file=tiny, out=both, endpoint=endpoint, progress=False)
    cell = both / "runs/swingup/py-lsq-dagger/b10001/seed_0"
    run = json.loads((cell / "run.json").read_text())
    assert run["learner_kind"] == "python-interactive" and run["labels"]["budget"] == 10001
    assert run["labels"]["used"] == 5000 + 2 * 2000 == result["cells"][0]["labels_used"]
    assert set(run) == set(cpp_cell(cpp_run))  # the C++ cell's document shape
    rob = json.loads((cell / "robustness.json").read_text())
    assert [s["value"] for s in rob["axes"][0]["steps"]] == [0, 3]
    for s in rob["axes"][0]["steps"]:
        assert s["episodes"] == 36 and s["success_rate"] == s["successes"] / 36
    # the step is the policy scored with that one option replaced
    again = bench.task("swingup", suite_file=tiny).evaluate(
        learner.policy, axis="sensor-noise", value=3, endpoint=endpoint)
    assert again["successes"] == rob["axes"][0]["steps"][1]["successes"]
    # a rerun keeps the complete cell
    assert bench.run(learner, suite_file=tiny, out=both, endpoint=endpoint,
                     progress=False)["cells"] == result["cells"]
    cli("merge", "--benchmark", "--out", tmp_path / "summary", both)
    summary = json.loads((tmp_path / "summary/summary.json").read_text())
    cells = {c["learner"]: c for c in summary["cells"]}
    assert set(cells) == {"bc", "py-lsq-dagger"}
    assert cells["py-lsq-dagger"]["protocols"]["grid36"]["successes"] == \
        [run["evaluations"]["grid36"]["successes"]]
    assert cells["py-lsq-dagger"]["labels_used"] == [run["labels"]["used"]]
    assert cells["bc"]["protocols"]["grid36"]["successes"] == \
        [cpp_cell(cpp_run)["evaluations"]["grid36"]["successes"]]
    assert "py-lsq-dagger" in (tmp_path / "summary/summary.md").read_text()
    with pytest.raises(ValueError, match="another benchmark run"):
        bench.run(learner, out=both, endpoint=endpoint, tasks=["cartpole-home"])


# The README's example learner, word for word (its fit function).
README_LEARNER = '''
from sklearn.neural_network import MLPRegressor

import demogym.benchmark as bench
from demogym.data.features import compute_features, parse_features

INPUTS = ["sin(theta)", "cos(theta)", "theta_dot"]


def fit(data, spec):
    """Behavioural cloning: (sin θ, cos θ, θ̇) -> the teacher's force."""
    x, y = data.to_transitions(inputs=INPUTS, target="teacher")
    net = MLPRegressor((16,), solver="lbfgs", max_iter=500, random_state=spec.seed)
    net.fit(x, y.ravel())
    features = parse_features(INPUTS, spec.observation_names)
    return lambda obs: net.predict(compute_features(obs, features)).reshape(-1, 1)
'''


def test_the_readme_learner(tiny, cpp_run, endpoint, tmp_path):
    """The README's scikit-learn learner on the one-task suite (10,001
    labels of cart-pole swing-up): at least half of grid36 (23 of 36
    measured), above the zero-action reference row's 1."""
    pytest.importorskip("sklearn")
    import warnings
    namespace = {}
    exec(compile(README_LEARNER, "README", "exec"), namespace)
    out = tmp_path / "readme"
    shutil.copytree(cpp_run / "reference", out / "reference")  # the same rows; not rerun
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # sklearn's ConvergenceWarning at max_iter
        result = bench.run(namespace["fit"], suite_file=tiny, out=out, name="sklearn-mlp",
                           endpoint=endpoint, robustness=False, progress=False)
    zero = json.loads((out / "reference/swingup.json").read_text())["protocols"]["grid36"]["zero"]
    [cell] = result["cells"]
    assert cell["labels_used"] <= 10001 and cell["grid36"] >= 18 > zero["successes"]
    run = json.loads((out / "runs/swingup/sklearn-mlp/b10001/seed_0/run.json").read_text())
    assert run["policy"] == {"callable": "fit.<locals>.<lambda>", "run": "client-side"}
    assert run["learner_kind"] == "python-offline"
