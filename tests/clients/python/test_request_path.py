"""The Python client's request path (docs/design.md §2, §11): Step requests
built from a byte template are the bytes Protobuf writes; a reply is awaited
by a blocking receive with ZMQ_RCVTIMEO that skips an empty delimiter frame
and replies to older request ids, keeps the deadline and the Lazy Pirate
tries; a Step goes to the server its handle names; a Client made before a
fork refuses to work in the child. A fake server (a ROUTER in a thread)
answers as each test needs."""
import os
import threading
import time
from typing import Callable, List

import numpy as np
import pytest
import zmq

import demogym
from demogym import _reply_reader, _step_request
from demogym._proto import pb
from demogym.client import Client

Answer = Callable[[pb.Request], List[List[bytes]]]  # request -> messages to send back


class FakeServer:
    """A ROUTER on a free loopback port; `answer` gives the messages (frames
    after the routing id) sent back for each request; `requests` keeps the
    raw request payloads."""

    def __init__(self, answer: Answer) -> None:
        self.answer = answer
        self.requests: List[bytes] = []
        self.socket = zmq.Context.instance().socket(zmq.ROUTER)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.setsockopt(zmq.ROUTER_HANDOVER, 1)  # a retry's new socket, same routing id
        self.socket.bind("tcp://127.0.0.1:*")
        self.endpoint = self.socket.getsockopt_string(zmq.LAST_ENDPOINT)
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self.stop.is_set():
            if not self.socket.poll(20):
                continue
            identity, payload = self.socket.recv_multipart()
            self.requests.append(payload)
            for frames in self.answer(pb.Request.FromString(payload)):
                self.socket.send_multipart([identity, *frames])

    def close(self) -> None:
        self.stop.set()
        self.thread.join()
        self.socket.close(0)


@pytest.fixture
def fake():
    made: List[FakeServer] = []

    def make(answer: Answer) -> FakeServer:
        made.append(FakeServer(answer))
        return made[-1]
    yield make
    for server in made:
        server.close()


def reply_bytes(request_id: int, **body) -> bytes:
    return pb.Reply(request_id=request_id, **body).SerializeToString()


def step_reply(request_id: int) -> bytes:
    return reply_bytes(request_id, step=pb.StepReply(
        obs=[1.0, 2.0, 3.0, 4.0], rewards=[0.5], terminated=[False], truncated=[True],
        infos=[pb.Info(episode_seed=9, elapsed_steps=3, state=[1.0, 2.0, 3.0, 4.0])]))


@pytest.mark.parametrize("request_id", [1, 127, 128, 300, 2 ** 32, 2 ** 64 - 1])
@pytest.mark.parametrize("handle", [0, 1, 37, 2 ** 40])
@pytest.mark.parametrize("count", [0, 1, 3, 256])
def test_step_template_writes_protobufs_bytes(request_id, handle, count):
    actions = np.linspace(-1.0, 1.0, count)
    expected = pb.Request(request_id=request_id,
                          step=pb.Step(handle=handle, actions=actions.tolist()))
    built = b"".join((_step_request.request_id_bytes(request_id),
                      _step_request.step_prefix(handle, actions.nbytes), actions))
    assert built == expected.SerializeToString()


def test_delimiter_frames_and_stale_replies_are_skipped(fake):
    """Each answer: a reply to an older id, then [empty delimiter, reply]."""
    def answer(request):
        body = reply_bytes(request.request_id, pong=pb.Pong(server="fake"))
        return [[reply_bytes(request.request_id - 1, pong=pb.Pong(server="stale"))],
                [b"", body]]
    server = fake(answer)
    with Client(server.endpoint, timeout_s=2.0, tries=1) as client:
        for _ in range(3):
            assert client.ping() == "fake"


def test_step_goes_to_its_handles_server_with_the_bits_stripped(fake):
    first = fake(lambda request: [])  # never asked
    second = fake(lambda request: [[step_reply(request.request_id)]])
    with Client([first.endpoint, second.endpoint], timeout_s=2.0, tries=1) as client:
        client.reply_type = _reply_reader.Reply
        actions = np.array([0.25])
        for _ in range(2):  # the second Step reuses the template
            batch = client.step((1 << 48) | 5, actions)
            np.testing.assert_array_equal(batch.obs, [1.0, 2.0, 3.0, 4.0])
            assert batch.rewards.tolist() == [0.5] and batch.truncated.tolist() == [True]
            assert batch.info(0)["elapsed_steps"] == 3
        with pytest.raises(demogym.NotFoundError, match="not made by this client"):
            client.step(2 << 48, actions)
    assert first.requests == []
    sent = [pb.Request.FromString(payload) for payload in second.requests]
    assert [r.step.handle for r in sent] == [5, 5]
    assert [list(r.step.actions) for r in sent] == [[0.25], [0.25]]
    assert len({r.request_id for r in sent}) == 2


def test_stale_replies_do_not_extend_the_deadline(fake):
    """Only replies to other ids: every try times out, the same request each time."""
    server = fake(lambda request: [[reply_bytes(request.request_id + 1, pong=pb.Pong())]])
    with Client(server.endpoint, timeout_s=0.2, tries=2) as client:
        start = time.monotonic()
        with pytest.raises(demogym.ServerUnavailableError, match="2 tries"):
            client.ping()
        assert 0.35 < time.monotonic() - start < 3.0
    assert len(server.requests) == 2 and len(set(server.requests)) == 1


def test_a_late_reply_then_the_retry_is_answered(fake):
    """The first try's reply is withheld; the retry (a new socket) gets the reply."""
    seen: List[int] = []

    def answer(request):
        seen.append(request.request_id)
        return [] if len(seen) == 1 else [[step_reply(request.request_id)]]
    server = fake(answer)
    with Client(server.endpoint, timeout_s=0.2, tries=3) as client:
        client.reply_type = _reply_reader.Reply
        batch = client.step(7, np.zeros(1))
        assert batch.rewards.tolist() == [0.5]
    assert seen[0] == seen[1] and len(server.requests) == 2


def test_a_client_refuses_to_work_after_fork(fake):
    server = fake(lambda request: [[reply_bytes(request.request_id, pong=pb.Pong(server="x"))]])
    with Client(server.endpoint, timeout_s=2.0, tries=1) as client:
        assert client.ping() == "x"
        pid = os.fork()
        if pid == 0:  # the child: no socket call may happen
            code = 1
            try:
                client.step(1, np.zeros(1))
            except demogym.InvalidArgumentError as e:
                code = 0 if "after fork" in str(e) else 2
            finally:
                os._exit(code)
        _, status = os.waitpid(pid, 0)
        assert os.waitstatus_to_exitcode(status) == 0
        assert client.ping() == "x"  # the parent's client still works


def test_receive_waits_are_bounded():
    from demogym.client import _wait_ms
    assert _wait_ms(2.5) == 2501 and _wait_ms(0.0004) == 1
    assert _wait_ms(-0.002) == 1 and _wait_ms(1e9) == 1 << 30
