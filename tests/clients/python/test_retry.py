"""Lazy Pirate retries of the Python client (docs/design.md §11): a proxy between the
client and the server drops the first Step/Reset reply; the client times out,
reopens its socket, resends the same request and the server answers the
retry from its reply cache, so the env advances once."""
import threading
import time

import numpy as np
import pytest
import zmq

import demogym
from demogym._proto import pb
from demogym.client import Client

ENV = "CartPoleSwingUp-v0"


class DroppingProxy:
    """ROUTER in front, one DEALER to the server behind; drops the first
    reply whose body is one of `drop` (one client at a time)."""

    def __init__(self, server_endpoint: str, drop: set) -> None:
        self.context = zmq.Context()
        self.front = self.context.socket(zmq.ROUTER)
        self.front.setsockopt(zmq.LINGER, 0)
        self.front.setsockopt(zmq.ROUTER_HANDOVER, 1)
        self.front.bind("tcp://127.0.0.1:*")
        self.endpoint = self.front.getsockopt_string(zmq.LAST_ENDPOINT)
        self.back = self.context.socket(zmq.DEALER)
        self.back.setsockopt(zmq.LINGER, 0)
        self.back.connect(server_endpoint)
        self.drop = set(drop)
        self.dropped = []
        self.requests = 0
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        poller = zmq.Poller()
        poller.register(self.front, zmq.POLLIN)
        poller.register(self.back, zmq.POLLIN)
        identity = None
        while not self.stop.is_set():
            events = dict(poller.poll(50))
            if self.front in events:
                identity, payload = self.front.recv_multipart()
                self.requests += 1
                self.back.send(payload)
            if self.back in events:
                payload = self.back.recv()
                reply = pb.Reply()
                reply.ParseFromString(payload)
                kind = reply.WhichOneof("body")
                if kind in self.drop:
                    self.drop.discard(kind)
                    self.dropped.append(kind)
                    continue
                self.front.send_multipart([identity, payload])

    def close(self) -> None:
        self.stop.set()
        self.thread.join()
        self.front.close(0)
        self.back.close(0)
        self.context.term()


@pytest.fixture
def proxy_for(endpoint):
    made = []

    def make(*drop: str) -> DroppingProxy:
        made.append(DroppingProxy(endpoint, set(drop)))
        return made[-1]
    yield make
    for p in made:
        p.close()


def test_retried_step_advances_the_env_once(proxy_for, endpoint):
    proxy = proxy_for("step")
    env = demogym.make(ENV, endpoint=proxy.endpoint, timeout_s=0.3)
    reference = demogym.make(ENV, endpoint=endpoint)
    try:
        env.reset(seed=7)
        reference.reset(seed=7)
        start = time.monotonic()
        obs, reward, _, _, info = env.step(np.array([3.0]))
        assert time.monotonic() - start >= 0.29
        assert proxy.dropped == ["step"]
        assert info["elapsed_steps"] == 1, "the retry ran the Step again"
        ref_obs, ref_reward, _, _, _ = reference.step(np.array([3.0]))
        np.testing.assert_array_equal(obs, ref_obs)
        assert reward == ref_reward
        obs2, *_ = env.step(np.array([3.0]))
        np.testing.assert_array_equal(obs2, reference.step(np.array([3.0]))[0])
    finally:
        env.close()
        reference.close()


def test_resent_reset_is_answered_the_same(proxy_for, endpoint):
    proxy = proxy_for("reset")
    env = demogym.make(ENV, endpoint=proxy.endpoint, timeout_s=0.3, seed=3)
    reference = demogym.make(ENV, endpoint=endpoint, seed=3)
    try:
        obs, info = env.reset()
        assert proxy.dropped == ["reset"]
        ref_obs, ref_info = reference.reset()
        np.testing.assert_array_equal(obs, ref_obs)
        assert info["episode_seed"] == ref_info["episode_seed"]
        # the seed stream moved on once, not twice
        assert env.reset()[1]["episode_seed"] == reference.reset()[1]["episode_seed"]
    finally:
        env.close()
        reference.close()


def test_gives_up_after_the_tries_with_a_clear_error():
    context = zmq.Context.instance()
    silent = context.socket(zmq.ROUTER)
    silent.setsockopt(zmq.LINGER, 0)
    silent.bind("tcp://127.0.0.1:*")
    endpoint = silent.getsockopt_string(zmq.LAST_ENDPOINT)
    try:
        with Client(endpoint, timeout_s=0.2, tries=3) as client:
            start = time.monotonic()
            with pytest.raises(demogym.ServerUnavailableError, match="3 tries"):
                client.ping()
            assert 0.55 < time.monotonic() - start < 3.0
        # three tries arrived, all with the same request_id
        ids = set()
        while silent.poll(0):
            request = pb.Request()
            request.ParseFromString(silent.recv_multipart()[-1])
            ids.add(request.request_id)
        assert len(ids) == 1
    finally:
        silent.close(0)
