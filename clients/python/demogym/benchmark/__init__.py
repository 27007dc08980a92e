"""demogym.benchmark: the success-rate benchmark of imitation learners from
Python (docs/design.md §8.8). The suite (imitation-v1) is the one file the
demogym binary embeds; a Task bundles its env, options, teacher, init mode,
episode length, budgets, protocols and robustness axes:

    import demogym.benchmark as bench
    task = bench.task("cartpole-home")
    data = task.collect(labels=10000, seed=0)   # teacher demonstrations
    print(task.evaluate(policy)["successes"])   # grid36, client-side

Any learner: `fit(data, spec) -> policy` (offline) or `learn(labeler, spec)
-> policy` (interactive, the teacher labelling the pupil's episodes within
the budget), a policy being a callable on an (n, obs_dim) batch returning
(n, act_dim). bench.run(learner, tasks=[...], budgets=[0], seeds=2,
out=DIR, name="my-learner") writes run.json files in the C++ cells' layout
(demogym.benchmark.runner)."""
from demogym.benchmark.evaluation import run_protocol
from demogym.benchmark.runner import BudgetExceededError, CellSpec, Labeler, run, run_cell
from demogym.benchmark.tasks import (Axis, Robustness, Split, Suite, Task, load_suite_file,
                                     parse_suite, split_labels, suite, suite_files, task)

__all__ = ["Axis", "BudgetExceededError", "CellSpec", "Labeler", "Robustness", "Split", "Suite",
           "Task", "load_suite_file", "parse_suite", "run", "run_cell", "run_protocol",
           "split_labels", "suite", "suite_files", "task"]
