"""index.html of a benchmark run (`demogym benchmark run ... --out DIR`,
docs/design.md §8.8): one static, self-contained page (plain CSS, every
picture inline as a data: URI, no script, nothing fetched) from DIR's
summary.json, benchmark.json, provenance.json, reference/TASK.json and
runs/.../run.json:

- the suite's version, the commit and the command;
- the DAgger target (median ≥ 35/36 on grid36 at each task's largest
  budget): holds, misses or not run, per task;
- the across-task table (IQM, mean, median, optimality gap with their
  stratified bootstrap 95 % intervals, per learner and budget) and the
  per-task table (grid36 mean [CI], IQM, pooled count, Wilson, normalised);
- the probability-of-improvement matrix, performance profiles and
  success against labels per task;
- per-start-state outcome maps: the grid36 starts around a circle (the state
  component the grid sweeps: the pole angle, the reach target), one ring a
  seed, green success, red failure;
- robustness bars when summary.json has "robustness";
- a GIF per task and learner: the policy of run.json (largest budget, first
  seed) rolled out through the server on GIF_EPISODES grid36 starts
  (demogym.report.video draws them), labelled with the benchmark's outcome.
"""
from __future__ import annotations

import base64
import html
import io
import itertools
import json
import pathlib
from typing import Any, Callable, Dict, List, Mapping, Optional, Sequence, Tuple

import numpy as np

from demogym.report.common import DPI, Execution, ReportError, plt

PAGE = "index.html"
MANIFEST = "benchmark.json"
GIF_EPISODES = 3
GIF_SECONDS = 6.0
GIF_FPS = 6.0
GIF_MAX_BYTES = 200_000
TARGET_SUCCESSES = 35  # DAgger's grid36 median at the largest budget (of 36)
COLORS = plt.get_cmap("tab10").colors
OK, FAIL = "#2ca02c", "#d62728"


def is_benchmark(run_dir: pathlib.Path) -> bool:
    return (pathlib.Path(run_dir) / MANIFEST).exists()


def _read(path: pathlib.Path, what: str) -> Dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise ReportError(f"{path} is missing ({what}); run `demogym benchmark run ... --out "
                          f"{path.parent}` to the end (or `demogym merge --benchmark`)") from None
    except json.JSONDecodeError as e:
        raise ReportError(f"{path}: not JSON ({e}); rerun the benchmark into a new --out")


def _uri(data: bytes, mime: str) -> str:
    return f"data:{mime};base64," + base64.b64encode(data).decode("ascii")


def _png(fig: Any) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI)
    plt.close(fig)
    return _uri(buf.getvalue(), "image/png")


def _ci(point: float, ci: Sequence[float]) -> str:
    return f"{point:.2f} [{ci[0]:.2f}, {ci[1]:.2f}]"


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>"
                   for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _img(uri: str, alt: str) -> str:
    return f'<img src="{uri}" alt="{html.escape(alt)}">'


# ------------------------------------------------------------------ the files

def load_runs(run_dir: pathlib.Path) -> List[Dict[str, Any]]:
    """Every run.json of DIR/runs, in task, learner, budget, seed order."""
    runs = [_read(p, "a cell") for p in sorted((run_dir / "runs").glob("*/*/b*/seed_*/run.json"))]
    return sorted(runs, key=lambda r: (r["task"], r["learner"], r["budget"], r["seed"]))


def learners_of(summary: Mapping[str, Any]) -> List[str]:
    return list(summary["selection"]["learners"])


# ------------------------------------------------------------------ tables

def aggregate_table(summary: Mapping[str, Any]) -> str:
    rows = [(a["learner"], a["budget_index"], a["score"].replace("_", " "),
             *(_ci(a[k]["point"], a[k]["ci"]) for k in ("iqm", "mean", "median", "optimality_gap")))
            for a in summary["aggregates"]]
    return _table(["learner", "budget index", "score", "IQM", "mean", "median",
                   "optimality gap"], rows)


def task_table(summary: Mapping[str, Any]) -> str:
    primary = summary["primary_protocol"]
    rows = []
    for c in summary["cells"]:
        p = c["protocols"][primary]
        rows.append((c["task"], c["learner"], c["budget"], f"≤ {max(c['labels_used'])}",
                     _ci(p["mean"], p["mean_ci"]), f"{p['iqm']:.2f}",
                     f"{p['pooled_successes']}/{p['pooled_episodes']}",
                     f"[{p['wilson95'][0]:.2f}, {p['wilson95'][1]:.2f}]",
                     f"{p['normalised_mean']:.2f}"))
    return _table(["task", "learner", "budget", "labels used", f"{primary} mean [95 %]", "IQM",
                   "pooled", "Wilson 95 %", "normalised"], rows)


def reference_table(summary: Mapping[str, Any]) -> str:
    rows = [(task, protocol, *(f"{r[k]['successes']}/{r[k]['episodes']}"
                               for k in ("teacher", "zero", "random")))
            for task, protocols in summary["reference"].items()
            for protocol, r in protocols.items()]
    return _table(["task", "protocol", "teacher", "zero action", "uniform random"], rows)


def target_table(summary: Mapping[str, Any], suite: Mapping[str, Any]) -> str:
    """The suite's DAgger target: median grid36 successes over the seeds at
    least 35/36 at each task's largest budget; says where it misses."""
    rows = []
    for task in suite["tasks"]:
        top = max(task["budgets"])
        cell = next((c for c in summary["cells"] if c["task"] == task["name"] and
                     c["learner"] == "dagger" and c["budget"] == top), None)
        if cell is None or "grid36" not in cell["protocols"]:
            rows.append((task["name"], top, "–", "not in this run"))
            continue
        median = float(np.median(cell["protocols"]["grid36"]["successes"]))
        rows.append((task["name"], top, f"{median:g}/36",
                     "holds" if median >= TARGET_SUCCESSES else "MISSES"))
    return _table(["task", "largest budget", "dagger median", "≥ 35/36"], rows)


# ------------------------------------------------------------------ figures

def improvement_figure(summary: Mapping[str, Any]) -> str:
    """P(row learner better than column learner) per budget index, with values."""
    learners = learners_of(summary)
    budgets = sorted({p["budget_index"] for p in summary["probability_of_improvement"]})
    n = len(learners)
    fig, axes = plt.subplots(1, len(budgets), figsize=(1.6 + 0.9 * n * len(budgets), 1.2 + 0.8 * n),
                             dpi=DPI, squeeze=False)
    index = {name: i for i, name in enumerate(learners)}
    for ax, b in zip(axes[0], budgets):
        m = np.full((n, n), np.nan)
        for p in summary["probability_of_improvement"]:
            if p["budget_index"] == b:
                m[index[p["x"]], index[p["y"]]] = p["point"]
        ax.imshow(m, cmap="RdBu", vmin=0, vmax=1)
        for (i, j), v in np.ndenumerate(m):
            ax.text(j, i, "–" if np.isnan(v) else f"{v:.2f}", ha="center", va="center",
                    color="white" if abs(v - 0.5) > 0.3 else "black", fontsize=9)
        ax.set_xticks(range(n), learners, rotation=30, ha="right")
        ax.set_yticks(range(n), learners)
        ax.set_title(f"budget index {b}", fontsize=10)
    fig.suptitle("P(row better than column)", fontsize=10)
    fig.tight_layout()
    return _png(fig)


def profile_figure(summary: Mapping[str, Any]) -> str:
    """Performance profiles: fraction of runs with success > tau, 95 % band."""
    prof = summary["performance_profiles"]
    taus = np.asarray(prof["taus"])
    budgets = sorted({c["budget_index"] for c in prof["curves"]})
    fig, axes = plt.subplots(1, len(budgets), figsize=(4.2 * len(budgets), 3.2), dpi=DPI,
                             squeeze=False, sharey=True)
    learners = learners_of(summary)
    for ax, b in zip(axes[0], budgets):
        for c in (c for c in prof["curves"] if c["budget_index"] == b):
            color = COLORS[learners.index(c["learner"]) % len(COLORS)]
            ax.step(taus, c["values"], where="post", color=color, label=c["learner"])
            ax.fill_between(taus, c["low"], c["high"], step="post", color=color, alpha=0.2)
        ax.set_xlabel("success rate τ")
        ax.set_title(f"budget index {b}", fontsize=10)
        ax.set_ylim(-0.05, 1.05)
    axes[0][0].set_ylabel("fraction of runs > τ")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    return _png(fig)


def efficiency_figure(summary: Mapping[str, Any]) -> str:
    """Success against teacher labels per task, with the reference rows."""
    points = summary["sample_efficiency"]["points"]
    tasks = list(summary["selection"]["tasks"])
    learners = learners_of(summary)
    primary = summary["primary_protocol"]
    fig, axes = plt.subplots(1, len(tasks), figsize=(3.6 * len(tasks), 3.2), dpi=DPI,
                             squeeze=False, sharey=True)
    for ax, task in zip(axes[0], tasks):
        for k, learner in enumerate(learners):
            mine = [p for p in points if p["task"] == task and p["learner"] == learner]
            x = np.array([p["labels_used_mean"] for p in mine])
            y = np.array([p["success_mean"] for p in mine])
            ci = np.array([p["success_mean_ci"] for p in mine]).reshape(-1, 2)
            ax.errorbar(x, y, yerr=np.abs(ci.T - y), marker="o", capsize=3, label=learner,
                        color=COLORS[k % len(COLORS)])
        ref = summary["reference"][task][primary]
        for name, style in (("teacher", "--"), ("zero", ":")):
            ax.axhline(ref[name]["success_rate"], color="k", ls=style, lw=0.8,
                       label=f"{name} ({ref[name]['successes']}/{ref[name]['episodes']})")
        ax.set_xlabel("teacher labels")
        ax.set_title(task, fontsize=10)
        ax.set_ylim(-0.05, 1.05)
    axes[0][0].set_ylabel(f"{primary} success rate")
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1))
    fig.tight_layout()
    return _png(fig)


def start_angles(starts: np.ndarray) -> Tuple[np.ndarray, str]:
    """The grid's sweep as angles in radians and its name: the state component
    that varies over the starts (the pole angle k · 10°, the muscle arm's
    reach target from -50° to 50°: envs' ExecutionGrid). A grid over two
    components (FlexArm's 6 x 6 targets), where that component repeats, is
    drawn in its own order instead: start k at k · 360° / n."""
    k = int(np.argmax(np.ptp(starts, axis=0)))
    if np.unique(starts[:, k]).size == len(starts):
        return starts[:, k], f"state component {k} of the start"
    return (np.arange(len(starts)) * 2 * np.pi / len(starts),
            f"the start's place in the grid, {360 / len(starts):g}° each")


def grid36_starts(runs: Sequence[Mapping[str, Any]]) -> Optional[np.ndarray]:
    """grid36's start states, from the first run that records them (a run
    unpacked from an archive keeps outcomes, not starts; grid36's starts
    are the same for every cell of a task); None if none does."""
    for r in runs:
        episodes = r["evaluations"].get("grid36", {}).get("per_episode", [])
        if episodes and all("initial_state" in e for e in episodes):
            return np.array([e["initial_state"] for e in episodes])
    return None


def task_grid36_starts(suite: Mapping[str, Any], task: str) -> Optional[np.ndarray]:
    """grid36's starts of `task` from its env as the suite makes it (the
    execution options give the grid), through the (embedded) server: for a
    run unpacked from an archive, whose cells keep outcomes, not starts.
    None where the env has no 36-start grid."""
    from demogym.benchmark.tasks import parse_suite

    with parse_suite(suite).task(task).make_vec(1) as env:
        grid = env.demogym_spec.execution_grid
    return np.stack(grid) if len(grid) == 36 else None


def outcome_figure(task: str, runs: Sequence[Mapping[str, Any]], learners: Sequence[str],
                   starts: Optional[np.ndarray] = None) -> str:
    """grid36 outcomes as polar maps: one panel per learner (rows: budgets),
    one ring per seed, a wedge per start at its angle (start_angles); the
    starts from the runs where `starts` is None."""
    budgets = sorted({r["budget"] for r in runs})
    starts = grid36_starts(runs) if starts is None else starts
    fig, axes = plt.subplots(len(budgets), len(learners), dpi=DPI, squeeze=False,
                             figsize=(2.4 * len(learners), 2.6 * len(budgets)),
                             subplot_kw={"projection": "polar"})
    label = "the start's angle"
    for (i, budget), (j, learner) in itertools.product(enumerate(budgets), enumerate(learners)):
        ax = axes[i][j]
        ax.set_title(f"{learner}, {budget} labels", fontsize=8)
        ax.set_theta_zero_location("N")
        ax.set_xticks(np.deg2rad(np.arange(0, 360, 90)))
        ax.tick_params(labelsize=6)
        ax.set_yticks([])
        mine = [r["evaluations"]["grid36"]["per_episode"] for r in runs
                if r["budget"] == budget and r["learner"] == learner
                and "grid36" in r["evaluations"]]
        if not mine or starts is None:
            continue
        angle, label = start_angles(starts)
        success = np.array([[e["success"] for e in seed] for seed in mine])  # (seeds, starts)
        width = np.min(np.diff(np.sort(angle))) if angle.size > 1 else 0.2
        ax.bar(np.tile(angle, len(mine)), 0.9, width=0.9 * width,
               bottom=np.repeat(np.arange(len(mine)) + 1.0, angle.size),
               color=np.where(success.ravel(), OK, FAIL))
        ax.set_ylim(0, len(mine) + 1)
        if np.ptp(angle) < 1.5 * np.pi:  # a sector (the reach targets): show only it
            ax.set_thetalim(angle.min() - width, angle.max() + width)
            ax.set_xticks(np.deg2rad([-45, 0, 45]))
    fig.suptitle(f"{task} ({label}, 0 at the top)", fontsize=9)
    fig.tight_layout()
    return _png(fig)


def robustness_figure(robustness: Mapping[str, Any], learners: Sequence[str]) -> str:
    """Per task: each axis's mean success and the robustness score per learner
    (bars, the score's bootstrap 95 % interval), the teacher as a black tick."""
    tasks = list(robustness["tasks"])
    fig, axes = plt.subplots(1, len(tasks), figsize=(4.8 * len(tasks), 3.4), dpi=DPI,
                             squeeze=False, sharey=True)
    for ax, task in zip(axes[0], tasks):
        t = robustness["tasks"][task]
        names = [n for n in learners if n in t["learners"]]
        axis_names = list(t["learners"][names[0]]["axes"]) if names else []
        groups = axis_names + ["score"]
        x = np.arange(len(groups))
        width = 0.8 / max(1, len(names))
        for k, name in enumerate(names):
            row = t["learners"][name]
            y = np.array([row["axes"][a]["score"] for a in axis_names] + [row["score"]])
            err = np.zeros((2, len(groups)))
            err[:, -1] = np.abs(np.asarray(row["score_ci"]) - row["score"])
            ax.bar(x + (k - (len(names) - 1) / 2) * width, y, width, yerr=err, capsize=2,
                   label=name, color=COLORS[learners.index(name) % len(COLORS)])
        teacher = t.get("reference", {}).get("teacher")
        if teacher:
            ty = [float(np.mean(teacher["axes"][a]["success"])) for a in axis_names]
            ax.scatter(x, ty + [teacher["score"]], marker="_", s=400, color="k", label="teacher")
        ax.set_xticks(x, groups, rotation=20, fontsize=8)
        ax.set_title(f"{task} ({t['protocol']}, {t['budget']} labels)", fontsize=10)
        ax.set_ylim(0, 1.05)
    axes[0][0].set_ylabel("mean success over the steps")
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1))
    fig.tight_layout()
    return _png(fig)


def robustness_section(summary: Mapping[str, Any]) -> str:
    rob = summary.get("robustness")
    if not rob or not rob.get("tasks"):
        return "<p>No robustness axes in this run.</p>"
    rows = [(name, _ci(v["score"], v["score_ci"])) for name, v in rob["across_tasks"].items()]
    return (_img(robustness_figure(rob, learners_of(summary)), "robustness bars") +
            "<p>Robustness score across tasks (mean over axes of the mean success over each "
            "axis's steps):</p>" + _table(["learner", "score [95 %]"], rows))


# ------------------------------------------------------------------ GIFs

RolloutFn = Callable[[Mapping[str, Any], Mapping[str, Any], Sequence[Mapping[str, Any]]],
                     Tuple[str, np.ndarray, float]]


def rollout(run: Mapping[str, Any], execution_options: Mapping[str, Any],
            episodes: Sequence[Mapping[str, Any]]) -> Tuple[str, np.ndarray, float]:
    """The run's policy from the episodes' starts and seeds through the
    (embedded) server, all at once in one vector handle, for GIF_SECONDS:
    (env_id, states (n, T + 1, state_dim), dt)."""
    from demogym.envs import RemoteVectorEnv
    from demogym.job_options import with_observation_convention
    from demogym.learning.policies import MlpPolicy

    policy = MlpPolicy.from_dict(run["policy"], source=f"{run['task']}/{run['learner']}")
    options = with_observation_convention(policy.observation_options, execution_options,
                                          policy.source)
    env_id = run["env_id"]
    with RemoteVectorEnv(env_id, len(episodes), **options) as env:
        spec = env.demogym_spec
        policy.bind(spec)
        obs, info = env.reset(seed=[int(e["seed"]) for e in episodes],
                              options={"initial_states": np.array([e["initial_state"]
                                                                   for e in episodes])})
        states = [info["state"]]
        for _ in range(int(round(GIF_SECONDS / spec.dt))):
            obs, _, term, trunc, info = env.step(policy.act(obs))
            states.append(info["state"])
            if np.any(term | trunc):
                break
    return env_id, np.stack(states, axis=1), spec.dt


def gif_episodes(per_episode: Sequence[Mapping[str, Any]]) -> List[Mapping[str, Any]]:
    """GIF_EPISODES grid36 episodes: failures first where there are any, then
    successes, spread over the grid."""
    from demogym.report.video import pick

    marks = [Execution(np.asarray(e["initial_state"]), bool(e["success"]), np.zeros(0),
                       np.zeros(0), np.zeros(0)) for e in per_episode]
    chosen = pick(marks, GIF_EPISODES)
    return [per_episode[next(i for i, m in enumerate(marks) if m is c)] for c in chosen]


def gif(run: Mapping[str, Any], execution_options: Mapping[str, Any],
        do_rollout: RolloutFn = rollout) -> str:
    """The GIF of a run as a data: URI (≤ GIF_MAX_BYTES: halved until it fits)."""
    from PIL import Image

    from demogym.report import video

    episodes = gif_episodes(run["evaluations"]["grid36"]["per_episode"])
    env_id, states, dt = do_rollout(run, execution_options, episodes)
    executions = [Execution(np.asarray(e["initial_state"]), bool(e["success"]), np.zeros(0),
                            s, np.zeros(0)) for e, s in zip(episodes, states)]
    images = video.frames(env_id, executions, dt, fps=GIF_FPS, seconds=GIF_SECONDS)
    scale = 1
    while True:
        frames = images if scale == 1 else [
            i.resize((i.width // scale, i.height // scale), Image.NEAREST) for i in images]
        buf = io.BytesIO()
        frames[0].save(buf, format="GIF", save_all=True, append_images=frames[1:],
                       duration=int(1000 / GIF_FPS), loop=0)
        if buf.tell() <= GIF_MAX_BYTES or scale >= 4:
            return _uri(buf.getvalue(), "image/gif")
        scale *= 2


def gif_section(run_dir: pathlib.Path, summary: Mapping[str, Any],
                runs: Sequence[Mapping[str, Any]], do_rollout: RolloutFn = rollout) -> str:
    from demogym.report import video

    parts = []
    for task in summary["selection"]["tasks"]:
        mine = [r for r in runs if r["task"] == task]
        if not mine:
            continue
        reference = _read(run_dir / "reference" / f"{task}.json", "the reference rows")
        options = reference.get("execution_options", {})
        budget = max(r["budget"] for r in mine)
        cells = []
        for learner in learners_of(summary):
            run = next((r for r in mine if r["learner"] == learner and r["budget"] == budget),
                       None)
            # a cell unpacked from an archive has outcomes only: no policy to replay
            if run is None or "policy" not in run or not video.supported(run["env_id"]) or \
                    "grid36" not in run["evaluations"]:
                continue
            caption = f"{learner}, {budget} labels, seed {run['seed']}"
            try:
                uri = gif(run, options, do_rollout)
            except Exception as e:  # the page stands without its GIFs (no server, ...)
                return f"<p class='note'>No GIFs: {html.escape(str(e)[:400])}</p>"
            cells.append(f"<figure>{_img(uri, f'{task} {caption}')}<figcaption>"
                         f"{html.escape(caption)}</figcaption></figure>")
        parts.append(f"<h3>{html.escape(task)}</h3><div class='row'>{''.join(cells)}</div>")
    return (f"<p>The policy of each learner's first seed at the largest budget on "
            f"{GIF_EPISODES} grid36 starts, their first {GIF_SECONDS:g} s, rolled out again "
            "through the server; the label is the outcome the benchmark scored.</p>" +
            "".join(parts))


# ------------------------------------------------------------------ the page

CSS = """body{font-family:sans-serif;max-width:1400px;margin:1em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:13px}
th,td{border:1px solid #ccc;padding:3px 8px;text-align:left}th{background:#f0f0f0}
img{max-width:100%}figure{display:inline-block;margin:0 1em 1em 0}
figcaption{font-size:12px;text-align:center}.row{display:flex;flex-wrap:wrap}
code{background:#f4f4f4;padding:1px 4px}.note{color:#a00}"""


def outcome_maps(suite: Mapping[str, Any], selection: Mapping[str, Any],
                 runs: Sequence[Mapping[str, Any]]) -> str:
    """The tasks' outcome maps; a task whose runs record no starts (all
    unpacked from an archive) takes them from its env, or says why not."""
    parts = []
    for task in selection["tasks"]:
        mine = [r for r in runs if r["task"] == task and "grid36" in r["evaluations"]]
        if not mine:
            continue
        starts = grid36_starts(mine)
        if starts is None:
            try:
                starts = task_grid36_starts(suite, task)
            except Exception as e:  # the page stands without this map (no server, ...)
                parts.append(f"<p class='note'>No outcome map of {html.escape(task)}: its runs "
                             "record no start states and its env could not be asked for them ("
                             f"{html.escape(str(e)[:300])}).</p>")
                continue
        if starts is not None:
            parts.append(_img(outcome_figure(task, mine, selection["learners"], starts),
                              f"{task} outcome map"))
    return "".join(parts)


def page(run_dir: pathlib.Path, do_rollout: RolloutFn = rollout) -> str:
    """The whole page's HTML."""
    summary = _read(run_dir / "summary.json", "the summary")
    manifest = _read(run_dir / MANIFEST, "the manifest")
    provenance_path = run_dir / "provenance.json"
    provenance = json.loads(provenance_path.read_text()) if provenance_path.exists() else {}
    runs = load_runs(run_dir)
    suite = manifest["suite"]
    sel = summary["selection"]
    boot = summary["bootstrap"]
    title = f"Benchmark {summary['suite']} (version {summary['suite_version']})"
    esc = html.escape
    maps = outcome_maps(suite, sel, runs)
    body = [
        f"<h1>{esc(title)}</h1>",
        f"<p>{esc(suite.get('description', ''))}</p>",
        "<ul>",
        f"<li>commit: <code>{esc(provenance.get('commit', 'unknown'))}</code></li>",
        f"<li>command: <code>{esc(provenance.get('command', 'unknown'))}</code></li>",
        f"<li>tasks: {esc(', '.join(sel['tasks']))}; learners: {esc(', '.join(sel['learners']))};"
        f" budget indices: {esc(', '.join(map(str, sel['budget_indices'])))}; seeds: "
        f"{sel['seeds']}{' (quick)' if sel.get('quick') else ''}</li>",
        f"<li>intervals: {boot['method']} stratified bootstrap, {boot['reps']} replicates, "
        f"{boot['confidence'] * 100:g} %, generator seed {boot['seed']}</li>",
        "</ul>",
        "<h2>Across tasks</h2>", aggregate_table(summary),
        "<h2>Per task</h2>", task_table(summary),
        "<h2>Reference rows</h2>", reference_table(summary),
        "<h2>Target: DAgger ≥ 35/36 at the largest budget</h2>",
        target_table(summary, suite) if any(l["name"] == "dagger" for l in suite["learners"])
        else "<p>The suite has no dagger learner.</p>",
        "<h2>Probability of improvement</h2>", _img(improvement_figure(summary), "P(improvement)"),
        "<h2>Performance profiles</h2>", _img(profile_figure(summary), "performance profiles"),
        "<h2>Success against labels</h2>", _img(efficiency_figure(summary), "sample efficiency"),
        "<h2>Outcome by start state</h2>",
        "<p>Every grid36 start at its angle around the circle, one ring a seed (the first "
        f"inside), <span style='color:{OK}'>green</span> a success, "
        f"<span style='color:{FAIL}'>red</span> a failure.</p>",
        maps or "<p>No grid36 runs.</p>",
        "<h2>Robustness</h2>", robustness_section(summary),
        "<h2>Episodes</h2>", gif_section(run_dir, summary, runs, do_rollout),
    ]
    return (f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{esc(title)}"
            f"</title><style>{CSS}</style></head><body>{''.join(body)}</body></html>\n")


def render(run_dir: pathlib.Path, do_rollout: RolloutFn = rollout) -> List[pathlib.Path]:
    """Writes DIR/index.html; returns its path."""
    run_dir = pathlib.Path(run_dir)
    path = run_dir / PAGE
    text = page(run_dir, do_rollout)
    tmp = path.with_suffix(".html.tmp")
    tmp.write_text(text, encoding="utf-8")
    tmp.replace(path)
    return [path]
