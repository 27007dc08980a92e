"""Resumable DAgger (docs/design.md §6.4): `demogym dagger` SIGKILLed in the
middle of a round's collection and started again with the same arguments keeps
the complete rounds, resumes the round's collection by episode, and ends with
the files of an uninterrupted run (datasets byte for byte, policies and
rounds.json but for their timings: every number of the nets and the training
equal)."""
import filecmp
import json
import pathlib
import signal
import subprocess
import time
from typing import List

ENV = "CartPoleSwingUp-v0"
ROUNDS = 2
EPISODES_PER_ROUND = 6


def dagger_args(bin_dir: pathlib.Path, endpoint: str, out: pathlib.Path) -> List[str]:
    return [str(bin_dir / "demogym"), "dagger", ENV, "--teacher", "bangbang-pd",
            "--out", str(out), "--init-episodes", "1", "--init-duration", "0.5",
            "--rounds", str(ROUNDS), "--episodes-per-round", str(EPISODES_PER_ROUND),
            "--duration", "30", "--beta", "0.5", "--inputs", "theta,theta_dot",
            "--epochs", "30", "--restarts", "1", "--validation-episodes", "4", "--no-grid36",
            "--seed", "3", "--sensor-noise-deg", "1", "--actuator-noise-power", "0.1",
            "--endpoint", endpoint]


def policy_without_timing(path: pathlib.Path) -> dict:
    document = json.loads(path.read_text())
    del document["training"]["train_seconds"]
    return document


def without_seconds(path: pathlib.Path) -> dict:
    document = json.loads(path.read_text())
    for r in document["rounds"]:
        del r["seconds"]
    return document


def test_a_killed_dagger_continues_to_the_same_files(tmp_path, bin_dir, endpoint):
    reference = tmp_path / "reference"
    subprocess.run(dagger_args(bin_dir, endpoint, reference), check=True, capture_output=True,
                   timeout=300)

    # killed once round 1's collection has journalled an episode
    out = tmp_path / "resumed"
    journal = out / "round_1" / "dataset.journal"
    process = subprocess.Popen(dagger_args(bin_dir, endpoint, out), stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not list(journal.glob("episode-*.pb")):
            assert process.poll() is None, "dagger passed round 1's collection before the kill"
            assert time.monotonic() < deadline, "round 1 journalled no episode"
            time.sleep(0.002)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait(timeout=30)
    done = len(list(journal.glob("episode-*.pb")))
    assert 1 <= done < EPISODES_PER_ROUND  # requests of the server's threads episodes
    assert (out / "round_0" / "round.json").exists()
    assert not (out / "round_1" / "round.json").exists()
    assert not (out / "rounds.json").exists()

    again = subprocess.run(dagger_args(bin_dir, endpoint, out), capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert "dagger: round 0 complete" in again.stderr, again.stderr
    resumed = int(again.stderr.split("round 1 resumed its collection after ")[1].split("/")[0])
    assert resumed >= done
    assert not journal.exists()

    for r in range(ROUNDS + 1):
        for name in ("dataset/data/main_data.hdf5", "dataset/data/metadata.json"):
            a, b = reference / f"round_{r}" / name, out / f"round_{r}" / name
            assert filecmp.cmp(a, b, shallow=False), f"round_{r}/{name}"
        assert policy_without_timing(reference / f"round_{r}" / "policy.json") == \
            policy_without_timing(out / f"round_{r}" / "policy.json"), f"round_{r}"
    assert policy_without_timing(reference / "policy.json") == \
        policy_without_timing(out / "policy.json")
    assert without_seconds(reference / "rounds.json") == without_seconds(out / "rounds.json")

    # started again when complete: every round kept, the same rounds.json
    # (the kept rounds' seconds included)
    before = json.loads((out / "rounds.json").read_text())
    third = subprocess.run(dagger_args(bin_dir, endpoint, out), capture_output=True, text=True,
                           timeout=300)
    assert third.returncode == 0, third.stderr
    assert f"dagger: round {ROUNDS} complete" in third.stderr
    assert json.loads((out / "rounds.json").read_text()) == before
