"""Resumable collection (docs/design.md §11): `demogym collect` killed part-way and
started again with the same arguments resumes from its journal of complete
episodes and ends with the same dataset as an uninterrupted run."""
import filecmp
import pathlib
import signal
import subprocess
import time

import h5py
import numpy as np

ENV = "CartPoleSwingUp-v0"


def collect_args(bin_dir, endpoint, out):
    return [str(bin_dir / "demogym"), "collect", ENV, "--teacher", "bangbang-pd",
            "--episodes", "24", "--episodes-per-request", "1", "--duration", "20",
            "--seed", "11", "--init", "random", "--sensor-noise-deg", "0.5",
            "--endpoint", endpoint, "--out", str(out)]


def arrays(path):
    """Every dataset of an HDF5 file, by name, as raw bytes plus dtype/shape,
    and every attribute."""
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            for key, value in obj.attrs.items():
                out[f"{name}@{key}"] = np.asarray(value).tobytes()
            if isinstance(obj, h5py.Dataset):
                data = obj[()]
                out[name] = (str(data.dtype), data.shape, np.asarray(data).tobytes())
        f.visititems(visit)
    return out


def test_interrupted_collect_resumes_to_the_same_dataset(tmp_path, bin_dir, endpoint):
    reference = tmp_path / "reference"
    subprocess.run(collect_args(bin_dir, endpoint, reference), check=True, capture_output=True,
                   timeout=300)

    out = tmp_path / "resumed"
    journal = pathlib.Path(str(out) + ".journal")
    process = subprocess.Popen(collect_args(bin_dir, endpoint, out), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if journal.is_dir() and len(list(journal.glob("episode-*.pb"))) >= 3:
            break
        time.sleep(0.005)
    assert process.poll() is None, "collect finished before it could be interrupted"
    process.send_signal(signal.SIGKILL)
    process.communicate(timeout=30)
    assert process.returncode == -signal.SIGKILL
    done = len(list(journal.glob("episode-*.pb")))
    assert 3 <= done < 24
    assert not (out / "data" / "main_data.hdf5").exists()

    again = subprocess.run(collect_args(bin_dir, endpoint, out), capture_output=True, text=True,
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert "resuming after" in again.stderr, again.stderr
    resumed_from = int(again.stderr.split("resuming after ")[1].split("/")[0])
    assert resumed_from >= done - 1  # an episode being renamed at the kill may be missing
    assert not journal.exists(), "the journal outlived the dataset"

    # the same data, array for array, byte for byte
    a = arrays(reference / "data" / "main_data.hdf5")
    b = arrays(out / "data" / "main_data.hdf5")
    assert a.keys() == b.keys()
    for name in a:
        assert a[name] == b[name], name
    assert len([k for k in a if k.endswith("/observations")]) == 24
    # the files, byte for byte (learners/dataset.cc writes no HDF5 object
    # timestamps)
    assert filecmp.cmp(reference / "data" / "main_data.hdf5", out / "data" / "main_data.hdf5",
                       shallow=False)
    assert filecmp.cmp(reference / "data" / "metadata.json", out / "data" / "metadata.json",
                       shallow=False)


def test_a_different_job_does_not_reuse_the_journal(tmp_path, bin_dir, endpoint):
    out = tmp_path / "ds"
    journal = pathlib.Path(str(out) + ".journal")
    journal.mkdir()
    (journal / "job.pb").write_bytes(b"another job")
    (journal / "episode-00000000.pb").write_bytes(b"junk")
    args = collect_args(bin_dir, endpoint, out)
    args[args.index("--episodes") + 1] = "2"
    result = subprocess.run(args, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "journal of another job" in result.stderr
    assert "resuming" not in result.stderr
    assert not journal.exists()
    with h5py.File(out / "data" / "main_data.hdf5", "r") as f:
        assert len(f.keys()) == 2
