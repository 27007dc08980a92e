"""demogym._field_layout's rows are the schema's fields as protobuf's own
serializer writes them (number, wire type, the tag byte, in number order),
and the reply readers read every row: a reply whose Infos set every field
gives every field, on each path (env by env, the layout template, the
field-by-field cursors), equal to the Protobuf runtime's reading."""
from __future__ import annotations

from typing import Any, Callable, Dict, List

import numpy as np
import pytest
from google.protobuf.descriptor import FieldDescriptor

from demogym import _field_layout as layout
from demogym import _info_readers, _reply_reader
from demogym._proto import pb

MESSAGES = {"Info": (pb.Info, layout.INFO), "StepReply": (pb.StepReply, layout.STEP_REPLY),
            "ResetReply": (pb.ResetReply, layout.RESET_REPLY),
            "Episode": (pb.Episode, layout.EPISODE)}


def _set(message: Any, name: str, k: int = 1) -> None:
    """Sets field `name` away from its default, by the schema's type."""
    f = message.DESCRIPTOR.fields_by_name[name]
    repeated = f.label == FieldDescriptor.LABEL_REPEATED
    if f.type == FieldDescriptor.TYPE_MESSAGE:
        getattr(message, name).add()
    elif f.type == FieldDescriptor.TYPE_BOOL:
        getattr(message, name).extend([True, False]) if repeated else \
            setattr(message, name, True)
    elif f.type == FieldDescriptor.TYPE_DOUBLE:
        getattr(message, name).extend([0.5 * k, -1.0])
    else:
        setattr(message, name, 300 + k)


@pytest.mark.parametrize("name", list(MESSAGES))
def test_rows_are_the_schemas_fields(name: str) -> None:
    message_type, rows = MESSAGES[name]
    fields = message_type.DESCRIPTOR.fields
    assert sorted((f.number, f.name) for f in fields) == [(r.number, r.name) for r in rows]
    for row in rows:
        message = message_type()
        _set(message, row.name)
        buf = message.SerializeToString()
        assert buf[0] == row.tag == row.number << 3 | row.wire_type, row.name


def _every_field_reply(n: int, kind: str, vary: Callable[[Any, int], None]) -> bytes:
    reply = pb.Reply(request_id=7)
    body = getattr(reply, kind)
    body.obs.extend(np.arange(2.0 * n).tolist())
    if kind == "step":
        body.rewards.extend(np.ones(n).tolist())
        body.terminated.extend([True] * n)
        body.truncated.extend([False] * n)
    for i in range(n):
        info = body.infos.add()
        for k, f in enumerate(pb.Info.DESCRIPTOR.fields):  # the schema's, not the rows
            _set(info, f.name, k)
        vary(info, i)
    return reply.SerializeToString()


def _same(info: Any, i: int) -> None:
    pass


def _ragged_flags(info: Any, i: int) -> None:
    """Env 7 without the first bool: the template gives way to the cursors."""
    if i == 7:
        info.ClearField(pb.Info.DESCRIPTOR.fields[0].name)


PATHS: Dict[str, Any] = {"env by env": (1, _same), "template": (100, _same),
                         "cursors": (100, _ragged_flags)}


@pytest.mark.parametrize("path", list(PATHS))
@pytest.mark.parametrize("kind", ["step", "reset"])
def test_readers_read_every_info_field(path: str, kind: str,
                                       monkeypatch: pytest.MonkeyPatch) -> None:
    n, vary = PATHS[path]
    used: List[bool] = []
    real = _info_readers.template_columns
    monkeypatch.setattr(_info_readers, "template_columns",
                        lambda *a: used.append((r := real(*a)) is not None) or r)
    raws: List[Any] = []
    for name in ("row_columns", "vector_columns"):
        reader = getattr(_info_readers, name)
        monkeypatch.setattr(_reply_reader, name,
                            lambda *a, reader=reader: raws.append(reader(*a)) or raws[-1])
    buf = _every_field_reply(n, kind, vary)
    fast = _reply_reader.Reply()
    fast.ParseFromString(buf)
    ours = getattr(fast, kind)
    slow = _reply_reader._slow_batch(getattr(pb.Reply.FromString(buf), kind), kind)
    assert fast.batch(kind) is ours  # read by the fast path
    columns = ours.columns
    assert used == ([] if n == 1 else [path == "template"])
    # every field of the schema read, set in every env (but the one the path varies)
    names = [f.name for f in pb.Info.DESCRIPTOR.fields]
    assert len(raws) == 1 and set(raws[0]) == set(names)
    for name in names:
        values = raws[0][name][0]
        assert np.count_nonzero(values.reshape(n, -1).any(axis=1)) >= n - 1, name
    assert list(columns) == list(slow.columns)
    for key, (values, mask) in columns.items():
        assert values.dtype == slow.columns[key][0].dtype, key
        assert np.array_equal(values, slow.columns[key][0]), key
    a, b = ours.info(0), slow.info(0)
    assert list(a) == list(b) and all(np.array_equal(a[k], b[k]) for k in a)
