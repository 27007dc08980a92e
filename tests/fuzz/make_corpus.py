"""Writes tests/fuzz/corpus/: a few valid serialized requests, each prefixed
by the client-selector byte of fuzz_dispatch.cc. Run again after a protocol
change: /usr/bin/python3 tests/fuzz/make_corpus.py"""
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "clients" / "python"))
from demogym._proto import pb  # noqa: E402

ENV = "CartPoleSwingUp-v0"


def request(rid, **body):
    r = pb.Request(request_id=rid)
    for name, message in body.items():
        getattr(r, name).CopyFrom(message)
    return r


def main():
    out = HERE / "corpus"
    out.mkdir(exist_ok=True)
    make = pb.Make(env_id=ENV, num_envs=2, seed=3)
    make.options["sensor_noise_deg"].number = 0.5
    labelled = pb.Make(env_id=ENV, num_envs=1, label_with_teacher="bangbang-pd")
    reset = pb.Reset(handle=1, seeds=[7])
    reset_state = pb.Reset(handle=1)
    reset_state.initial_states.add().values.extend([3.14, 0.0, 0.0, 0.0])
    demo = pb.Demonstrate(env_id=ENV, teacher_id="bangbang-pd", episodes=1, seed=1,
                          init_mode=pb.Demonstrate.INIT_RANDOM, duration_s=0.05)
    evaluate = pb.Evaluate(env_id=ENV, teacher_id="bangbang-pd", protocol="random:2,5",
                           duration_s=0.05)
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
        "demonstrate": request(10, demonstrate=demo),
        "evaluate": request(11, evaluate=evaluate),
        "evaluate_policy": request(12, evaluate=policy),
    }
    for name, r in requests.items():
        (out / name).write_bytes(b"\0" + r.SerializeToString())
    print(f"wrote {len(requests)} inputs to {out}")


if __name__ == "__main__":
    main()
