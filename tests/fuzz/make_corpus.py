"""Writes tests/fuzz/corpus/: seeds for fuzz_dispatch.cc in its two formats.

raw-*: one serialized request each (first byte 0x00/0x01: client a/b),
  one per request kind, per env (Make) and per env and teacher (Demonstrate,
  Evaluate), plus invalid UTF-8 in a string field.
seq-*: structured inputs (first byte 0x80): the choices request_builder.cc
  reads, encoded as FuzzedDataProvider reads them (integers from the input's
  end, most significant byte first), one per request kind, per env option of
  every env, per teacher option of every teacher, and Make -> Reset -> Steps
  -> Close sequences (a long episode) per env.
A seed whose choices no longer match the builder is still a valid input.

Run again after a protocol or builder change (the env list comes from the
built CLI: DEMOGYM_BIN_DIR, default build/bin):
  /usr/bin/python3 tests/fuzz/make_corpus.py
"""
from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "clients" / "python"))
from demogym._proto import pb  # noqa: E402

ENV = "CartPoleSwingUp-v0"
# request kinds, in request_builder.h's order
PING, LIST_ENVS, MAKE, RESET, STEP, CLOSE, DEMONSTRATE, EVALUATE, RAW_FRAME, STEP_RUN = range(10)
N_KINDS = 10
# teachers/*.cc: options per teacher (an index past the end wraps around)
TEACHER_OPTIONS = {"bangbang-pd": 3, "energy-lqr": 8, "furuta-energy-lqr": 23, "muscle-pid": 5,
                   "muscle-mlprs": 4}


def load_envs() -> list[dict]:
    """The registry's envs, in registration order, from `demogym envs --json`."""
    bin_dir = pathlib.Path(os.environ.get("DEMOGYM_BIN_DIR", ROOT / "build" / "bin"))
    out = subprocess.run([str(bin_dir / "demogym"), "envs", "--json"], check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out)["envs"]


class Choices:
    """Integers as FuzzedDataProvider::ConsumeIntegralInRange reads them."""

    def __init__(self) -> None:
        self.tail: list[int] = []  # bytes in the order they are consumed
        self.front = b""  # what ConsumeRandomLengthString reads
        self.requests = 0

    def int(self, value: int, lo: int, hi: int) -> None:
        span, v = hi - lo, value - lo
        n = 0
        while n < 8 and (span >> (8 * n)) > 0:
            n += 1
        self.tail += [(v >> (8 * (n - 1 - i))) & 0xFF for i in range(n)]

    def bool(self, b: bool) -> None:
        self.int(1 if b else 0, 0, 255)

    def kind(self, kind: int) -> None:
        self.int(kind, 0, N_KINDS - 1)

    def request(self) -> None:
        """BuildRequest's retry choice (from the second request on): no retry."""
        if self.requests > 0:
            self.int(1, 0, 7)
        self.requests += 1

    def encode(self, client: int = 0) -> bytes:
        return bytes([0x80 | client]) + self.front + bytes(reversed(self.tail))


def seq_make(c: Choices, env: int, n_env_options: int, options=(), num_envs_index=1,
             teacher: int | None = None, n_own: int = 1, teacher_options=()) -> None:
    """Make of env index `env`; options: (index, value choices) pairs."""
    c.kind(MAKE)
    c.request()
    c.int(env, 0, 4)
    c.int(len(options), 0, 4)
    for k, value in options:
        c.int(k, 0, n_env_options)
        for v, lo, hi in value:
            c.int(v, lo, hi)
    c.int(num_envs_index, 0, 8)  # {0, 1, 1, 2, 3, 8, 9, 17, 2^32-1}
    c.bool(True)
    c.int(env, 0, 9)  # seed
    if teacher is None:
        c.int(0, 0, 3)
        return
    c.int(1, 0, 3)
    c.int(0, 0, 3)  # one of the env's own teachers
    if n_own > 1:
        c.int(teacher, 0, n_own - 1)
    c.int(len(teacher_options), 0, 4)
    for k, n in teacher_options:
        c.int(k, 0, n)  # the value: the declared default once the input ends


def seq_handle(c: Choices, index: int, n: int) -> None:
    c.int(1, 0, 7)  # a handle of this input
    if n > 1:
        c.int(index, 0, n - 1)


def seq_reset(c: Choices, index: int = 0, n: int = 1) -> None:
    c.kind(RESET)
    c.request()
    seq_handle(c, index, n)
    c.int(2, 0, 5)  # one seed
    c.bool(True)
    c.int(3, 0, 9)
    c.int(0, 0, 5)  # no start states
    c.int(1, 0, 7)  # no per-reset options


def seq_step(c: Choices, actions: int, index: int = 0, n: int = 1) -> None:
    c.kind(STEP)
    c.request()
    seq_handle(c, index, n)
    c.int(1, 0, 5)  # num_envs x act_dim actions
    for _ in range(actions):
        c.int(0, 0, 7)  # 0.0


def seq_step_run(c: Choices, steps: int, index: int = 0, n: int = 1) -> None:
    c.kind(STEP_RUN)
    if n > 1:
        c.int(index, 0, n - 1)
    c.int(steps, 1, 512)
    c.bool(True)  # Reset first
    # the actions: 0.0 once the input ends


def seq_close(c: Choices, index: int = 0, n: int = 1) -> None:
    c.kind(CLOSE)
    c.request()
    seq_handle(c, index, n)


def seq_teacher(c: Choices, teacher: int, n_own: int) -> None:
    c.int(0, 0, 3)
    if n_own > 1:
        c.int(teacher, 0, n_own - 1)


def seq_policy(c: Choices, hidden: int) -> None:
    """An MLP that fits the env: obs_dim -> hidden tansig -> act_dim purelin."""
    c.int(0, 0, 3)
    c.int(1 if hidden else 0, 0, 2)
    if hidden:
        c.int(hidden, 1, 8)
    c.int(0, 0, 4)  # one activation per layer
    for a in ([0] if hidden else []) + [1]:
        c.int(a, 0, 5)
    # the weights: 0.0 each (kSpecial[0]) until the input ends


def seq_demonstrate(c: Choices, env: int, teacher: int, n_own: int, init_mode: int = 1,
                    duration: int = 0, pupil: bool = False) -> None:
    c.kind(DEMONSTRATE)
    c.request()
    c.int(env, 0, 4)
    c.int(0, 0, 4)  # no env options
    c.int(1, 0, 7)  # a teacher
    seq_teacher(c, teacher, n_own)
    c.int(0, 0, 4)  # no teacher options
    c.int(0, 0, 5)  # one episode
    c.bool(True)
    c.int(1, 0, 9)
    c.int(0, 0, 4)  # no seeds
    c.int(init_mode, 0, 3)
    c.int(0, 0, 5)  # no start states
    c.int(1, 0, 7)
    c.int(duration, 0, 13)  # {0.05, 0.01, 0.2, 1, 5, 30, 0, -1, ...}
    c.int(0, 0, 4)  # first_episode 0
    c.int(0 if pupil else 1, 0, 2)
    if pupil:
        seq_policy(c, 3)


def seq_evaluate(c: Choices, env: int, teacher: int | None, n_own: int, protocol: int,
                 duration: int) -> None:
    c.kind(EVALUATE)
    c.request()
    c.int(env, 0, 4)
    c.int(0, 0, 4)
    if teacher is None:
        c.int(2, 0, 4)  # a policy
        seq_policy(c, 2)
        return
    c.int(0, 0, 4)
    seq_teacher(c, teacher, n_own)
    c.int(0, 0, 4)
    c.int(1, 0, 7)
    c.int(protocol, 0, 10)  # {grid36, random:2,5, random:1,0, ...}
    c.bool(True)
    c.int(2, 0, 9)
    c.int(1, 0, 7)
    c.int(duration, 0, 13)
    c.bool(False)


def request(rid, **body):
    r = pb.Request(request_id=rid)
    for name, message in body.items():
        getattr(r, name).CopyFrom(message)
    return r


def raw_seeds(envs: list[dict]) -> dict[str, bytes]:
    make = pb.Make(env_id=ENV, num_envs=2, seed=3)
    make.options["sensor_noise_deg"].number = 0.5
    labelled = pb.Make(env_id=ENV, num_envs=1, label_with_teacher="bangbang-pd")
    reset = pb.Reset(handle=1, seeds=[7])
    reset_state = pb.Reset(handle=1)
    reset_state.initial_states.add().values.extend([3.14, 0.0, 0.0, 0.0])
    policy = pb.Evaluate(env_id=ENV, protocol="grid36", duration_s=0.05)
    policy.policy.layer_sizes.extend([4, 2, 1])
    policy.policy.activations.extend(["tansig", "purelin"])
    policy.policy.weights.extend([0.1] * (4 * 2 + 2 + 2 * 1 + 1))
    policy.policy.env_id = ENV
    requests = {
        "ping": request(1, ping=pb.Ping()),
        "list_envs": request(2, list_envs=pb.ListEnvs()),
        "make": request(3, make=make),
        "make_labelled": request(4, make=labelled),
        "reset": request(5, reset=reset),
        "reset_state": request(6, reset=reset_state),
        "step": request(7, step=pb.Step(handle=1, actions=[1.0, -1.0])),
        "step_single": request(8, step=pb.Step(handle=2, actions=[0.5])),
        "close": request(9, close=pb.Close(handle=1)),
        "evaluate_policy": request(12, evaluate=policy),
    }
    for e in envs:
        name = e["id"].split("-")[0].lower()
        requests[f"make_{name}"] = request(20, make=pb.Make(env_id=e["id"]))
        for t in e["teachers"]:
            demo = pb.Demonstrate(env_id=e["id"], teacher_id=t, episodes=1, seed=1,
                                  init_mode=pb.Demonstrate.INIT_RANDOM, duration_s=0.05)
            requests[f"demonstrate_{t}"] = request(21, demonstrate=demo)
            evaluate = pb.Evaluate(env_id=e["id"], teacher_id=t, protocol="random:2,5",
                                   duration_s=0.05)
            requests[f"evaluate_{t}"] = request(22, evaluate=evaluate)
    out = {f"raw-{name}": b"\0" + r.SerializeToString() for name, r in requests.items()}
    # Request{request_id: 7, make: Make{env_id: b"\xff\xfe"}}: invalid UTF-8
    out["raw-make_invalid_utf8"] = b"\0" + bytes([0x08, 0x07, 0x62, 0x04, 0x0A, 0x02, 0xFF, 0xFE])
    return out


def seq_seeds(envs: list[dict]) -> dict[str, bytes]:
    out: dict[str, bytes] = {}

    def add(name: str, c: Choices) -> None:
        out[f"seq-{name}"] = c.encode()

    for kind, name in [(PING, "ping"), (LIST_ENVS, "list_envs")]:
        c = Choices()
        c.kind(kind)
        c.request()
        add(name, c)
    c = Choices()
    c.kind(RAW_FRAME)
    c.front = request(5, ping=pb.Ping()).SerializeToString().replace(b"\\", b"\\\\") + b"\\n"
    add("raw_frame", c)
    for e_index, e in enumerate(envs):
        short = e["id"].split("-")[0].lower()
        n_opt = len(e["options"])
        act_dim = len(e["action_space"]["low"]) if "action_space" in e else 1
        # Make -> Reset -> Step -> a run of Steps (a long episode) -> Close
        c = Choices()
        seq_make(c, e_index, n_opt)
        seq_reset(c)
        seq_step(c, act_dim)
        seq_close(c)
        add(f"{short}_make_reset_step_close", c)
        c = Choices()
        seq_make(c, e_index, n_opt, num_envs_index=3)
        seq_step_run(c, 300)
        add(f"{short}_vector_step_run", c)
        # every env option at its default (the builder's ConsumeValue: the
        # declared type; a number: itself; text: the default; a list: its
        # declared length of defaults)
        for k, option in enumerate(e["options"]):
            value = {"float": [(0, 0, 7), (0, 0, 7)], "str": [(0, 0, 7), (1, 0, 255)],
                     "list": [(0, 0, 7), (0, 0, 5), (0, 0, 255)], "bool": [(0, 0, 7), (1, 0, 255)]}
            kind = type(option.get("default")).__name__
            c = Choices()
            seq_make(c, e_index, n_opt, options=[(k, value.get(kind, value["float"]))])
            seq_step_run(c, 50)
            add(f"{short}_option_{option['name']}", c)
        for t_index, t in enumerate(e["teachers"]):
            n_own = len(e["teachers"])
            for k in range(TEACHER_OPTIONS.get(t, 1)):
                c = Choices()
                seq_make(c, e_index, n_opt, teacher=t_index, n_own=n_own,
                         teacher_options=[(k, TEACHER_OPTIONS.get(t, 1))])
                add(f"{t}_option_{k}", c)
            c = Choices()
            seq_demonstrate(c, e_index, t_index, n_own)
            add(f"{t}_demonstrate", c)
            c = Choices()
            seq_demonstrate(c, e_index, t_index, n_own, init_mode=0, duration=4, pupil=True)
            add(f"{t}_demonstrate_pupil", c)
            c = Choices()
            seq_evaluate(c, e_index, t_index, n_own, protocol=1, duration=0)
            add(f"{t}_evaluate_random", c)
            c = Choices()
            seq_evaluate(c, e_index, t_index, n_own, protocol=0, duration=6)
            add(f"{t}_evaluate_grid_long", c)
        c = Choices()
        seq_evaluate(c, e_index, None, 1, protocol=0, duration=0)
        add(f"{short}_evaluate_policy", c)
    return out


def main() -> None:
    out = HERE / "corpus"
    out.mkdir(exist_ok=True)
    for old in out.iterdir():
        if not old.name.startswith("regression-"):  # crashes found, kept by hand
            old.unlink()
    envs = load_envs()
    seeds = {**raw_seeds(envs), **seq_seeds(envs)}
    for name, data in seeds.items():
        (out / name).write_bytes(data)
    print(f"wrote {len(seeds)} inputs to {out}")


if __name__ == "__main__":
    main()
