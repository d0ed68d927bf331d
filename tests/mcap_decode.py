"""An independent decoder of MCAP messages for the tests: JSON channels with ``json``, protobuf
channels with the ``protobuf`` package's descriptor pool built from the schema stored in the
file (its serialized ``FileDescriptorSet``), so nothing of exo's reader is used."""

from __future__ import annotations

import json
from typing import Any, Callable

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from google.protobuf.descriptor import FieldDescriptor

#: The per-step topics of a run without hardware (docs/recording.md, "Layout"), typed here rather
#: than read from exo.
STEP_TOPICS = [
    "/exo/joint_state",
    "/exo/reference",
    "/exo/torque",
    "/exo/observer",
    "/exo/rbf",
    "/exo/tracking",
]


def _repeated(f: FieldDescriptor) -> bool:
    rep = getattr(f, "is_repeated", None)
    return bool(rep) if rep is not None else f.label == FieldDescriptor.LABEL_REPEATED


def to_dict(m: Any) -> dict[str, Any]:
    """Every field of a protobuf message (defaults included), messages as dicts."""
    out: dict[str, Any] = {}
    for f in m.DESCRIPTOR.fields:
        v = getattr(m, f.name)
        if f.type == FieldDescriptor.TYPE_MESSAGE:
            v = [to_dict(x) for x in v] if _repeated(f) else to_dict(v)
        elif _repeated(f):
            v = list(v)
        out[f.name] = v
    return out


def protobuf_class(schema: Any) -> Any:
    """The message class of an MCAP protobuf schema record."""
    pool = descriptor_pool.DescriptorPool()
    for f in descriptor_pb2.FileDescriptorSet.FromString(schema.data).file:
        pool.AddSerializedFile(f.SerializeToString())
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema.name))


def decoder(schema: Any, channel: Any) -> Callable[[bytes], dict[str, Any]]:
    """bytes → dict for the messages of ``channel`` (JSON or protobuf)."""
    if channel.message_encoding == "json":
        assert schema.encoding == "jsonschema"
        return json.loads
    assert channel.message_encoding == "protobuf" and schema.encoding == "protobuf"
    cls = protobuf_class(schema)
    return lambda data: to_dict(cls.FromString(data))


class Decoders:
    """Decodes messages of any channel, one decoder per channel id."""

    def __init__(self) -> None:
        self._by_channel: dict[int, Callable[[bytes], dict[str, Any]]] = {}

    def __call__(self, schema: Any, channel: Any, msg: Any) -> dict[str, Any]:
        if channel.id not in self._by_channel:
            self._by_channel[channel.id] = decoder(schema, channel)
        return self._by_channel[channel.id](msg.data)
