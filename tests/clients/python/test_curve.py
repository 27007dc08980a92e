"""The Python client in remote mode (docs/design.md §2): CURVE keys from
`demogym keygen`, a demogym-server process with an allow-list."""
import subprocess

import pytest
import zmq

import demogym
from demogym.client import Client
from demogym.server import EmbeddedServer


@pytest.mark.skipif(not zmq.has("curve"), reason="libzmq without CURVE")
def test_allowed_key_is_served_and_others_get_nothing(tmp_path, bin_dir):
    for name in ("server", "alice", "mallory"):
        subprocess.run([str(bin_dir / "demogym"), "keygen", "--out", str(tmp_path / name)],
                       check=True, capture_output=True)
    assert oct((tmp_path / "server.key").stat().st_mode & 0o777) == "0o600"
    (tmp_path / "allowed").write_text((tmp_path / "alice.key.pub").read_text())
    server = EmbeddedServer(bin_dir / "demogym-server", extra_args=[
        "--curve-secret-key", str(tmp_path / "server.key"),
        "--allow-keys", str(tmp_path / "allowed")])
    try:
        with Client(server.endpoint, curve_server_key=str(tmp_path / "server.key.pub"),
                    curve_secret_key=str(tmp_path / "alice.key")) as client:
            assert client.ping().startswith("demogym-server")
        # the C++ CLI with the same keys, and without them
        cli = [str(bin_dir / "demogym"), "envs", "--json", "--endpoint", server.endpoint]
        keys = ["--curve-server-key", str(tmp_path / "server.key.pub"),
                "--curve-secret-key", str(tmp_path / "alice.key")]
        assert subprocess.run(cli + keys, capture_output=True, timeout=30).returncode == 0
        refused = subprocess.run(cli + ["--timeout", "0.3", "--tries", "1"], capture_output=True,
                                 text=True, timeout=30)
        assert refused.returncode == 1 and "no reply" in refused.stderr
        for keys in ({"curve_server_key": str(tmp_path / "server.key.pub"),
                      "curve_secret_key": str(tmp_path / "mallory.key")}, {}):
            with Client(server.endpoint, timeout_s=0.3, tries=1, **keys) as client:
                with pytest.raises(demogym.ServerUnavailableError):
                    client.ping()
    finally:
        server.stop()
    with pytest.raises(demogym.InvalidArgumentError, match="both"):
        Client("tcp://127.0.0.1:1", curve_server_key=str(tmp_path / "server.key.pub"))
