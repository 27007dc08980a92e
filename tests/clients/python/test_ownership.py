"""Handles and cached replies belong to the authenticated key
(docs/design.md §11.8): with CURVE, a second allowed key that forges the
first client's routing id gets none of its cached replies and NOT_FOUND on
its handle, while the first client is connected and after it left, and the
first client's env is untouched. Without CURVE the routing id is the owner,
as before (loopback trusts whoever reaches it)."""
import pytest
import zmq

from demogym._proto import pb
from demogym.server import EmbeddedServer
from raw_client import ENV, RawClient, error_code, keygen, step

ROUTE = b"dg-victim-route"


def untouched_observations(client: RawClient, actions: list) -> list:
    """The observations of an env made and reset like the victim's, then
    stepped with `actions`."""
    handle = client.call(1, "make", pb.Make(env_id=ENV, seed=7)).make.handle
    observations = [list(client.call(2, "reset", pb.Reset(handle=handle)).reset.obs)]
    for k, action in enumerate(actions):
        observations.append(list(client.call(3 + k, "step", step(handle, action)).step.obs))
    return observations


def forge(forger: RawClient, handle: int, first_id: int) -> None:
    """The forger's requests, numbered from `first_id`: its own Ping (not the
    victim's cached reply of that id), then Step/Reset/Close on the victim's
    handle, each refused NOT_FOUND (never the victim's cached Step/Reset)."""
    pong = forger.call(first_id, "ping", pb.Ping())
    assert pong is not None and pong.WhichOneof("body") == "pong", pong
    for k, (body, message) in enumerate([("step", step(handle, -1.0)),
                                         ("reset", pb.Reset(handle=handle)),
                                         ("close", pb.Close(handle=handle))]):
        reply = forger.call(first_id + 1 + k, body, message)
        assert error_code(reply) == "NOT_FOUND", (body, reply)
        assert "not one of yours" in reply.error.message


@pytest.mark.skipif(not zmq.has("curve"), reason="libzmq without CURVE")
def test_a_forged_routing_id_owns_nothing_under_curve(tmp_path, bin_dir):
    server_keys = keygen(bin_dir, tmp_path / "server")
    alice, bob = keygen(bin_dir, tmp_path / "alice"), keygen(bin_dir, tmp_path / "bob")
    (tmp_path / "allowed").write_text(f"{alice[0]}\n{bob[0]}\n")
    server = EmbeddedServer(bin_dir / "demogym-server", extra_args=[
        "--curve-secret-key", str(tmp_path / "server.key"),
        "--allow-keys", str(tmp_path / "allowed")])
    clients = []
    try:
        def connect(route: bytes, keys: tuple) -> RawClient:
            clients.append(RawClient(server.endpoint, route, (server_keys[0],) + keys))
            return clients[-1]
        reference = untouched_observations(connect(b"dg-reference", alice), [0.5, 0.25])

        victim = connect(ROUTE, alice)
        made = victim.call(1, "make", pb.Make(env_id=ENV, seed=7))
        handle = made.make.handle
        assert list(victim.call(2, "reset", pb.Reset(handle=handle)).reset.obs) == reference[0]
        # Bob with Alice's routing id while she is connected: request_id 1 and 2
        # are hers (Make, then Reset on the handle)
        forger = connect(ROUTE, bob)
        forge(forger, handle, 1)
        forger.close()
        # her retry reopens the socket (Bob took the routing id over)
        victim.reopen()
        assert list(victim.call(3, "step", step(handle, 0.5)).step.obs) == reference[1]
        # Alice leaves; Bob comes with her routing id again (her last Step was 3)
        victim.close()
        forger.reopen()
        forge(forger, handle, 3)
        forger.close()
        # Alice comes back (same key, same routing id): her env is where she left it
        victim.reopen()
        assert list(victim.call(4, "step", step(handle, 0.25)).step.obs) == reference[2]
        assert error_code(victim.call(5, "close", pb.Close(handle=handle))) == "OK"
    finally:
        for client in clients:
            client.close()
        server.stop()


def test_without_curve_the_routing_id_is_the_owner(bin_dir):
    server = EmbeddedServer(bin_dir / "demogym-server")
    first, second = RawClient(server.endpoint, ROUTE), None
    try:
        handle = first.call(1, "make", pb.Make(env_id=ENV, seed=7)).make.handle
        assert error_code(first.call(2, "reset", pb.Reset(handle=handle))) == "OK"
        first.close()
        # anyone who reaches the loopback endpoint with that routing id is its owner
        second = RawClient(server.endpoint, ROUTE)
        retried = second.call(2, "reset", pb.Reset(handle=handle))
        assert retried is not None and retried.WhichOneof("body") == "reset", retried
        assert error_code(second.call(3, "step", step(handle))) == "OK"
        assert error_code(second.call(4, "close", pb.Close(handle=handle))) == "OK"
        other = RawClient(server.endpoint, b"dg-someone-else")
        assert error_code(other.call(1, "step", step(handle))) == "NOT_FOUND"
        other.close()
    finally:
        first.close()
        if second is not None:
            second.close()
        server.stop()
