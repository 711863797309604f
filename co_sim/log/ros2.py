"""The log's ROS 2 messages as CDR: encoders from their schema text, decoding of any channel."""

from __future__ import annotations

import functools
import json
from collections.abc import Callable
from typing import Any

from co_sim.errors import LogError

__all__ = ["encoder", "encode", "decode_message", "plain"]


@functools.cache
def encoder(schema_name: str, schema_text: bytes) -> Callable[[Any], bytes]:
    """The CDR encoder of ROS 2 message ``schema_name`` defined by ``schema_text``.

    mcap-ros2-support's serialiser (the one its ``mcap_ros2.writer.Writer`` uses),
    built from the concatenated ``ros2msg`` text the log's schema record holds, so
    the bytes written are those that text describes. Fields a message leaves out
    take their default (0, ``""``, empty sequence, a constant's default value).
    """
    from mcap_ros2._dynamic import serialize_dynamic

    return serialize_dynamic(schema_name, schema_text.decode())[schema_name]


def encode(schema_name: str, schema_text: bytes, message: dict[str, Any]) -> bytes:
    """``message`` (nested dicts and lists) as CDR of ``schema_name`` (:func:`encoder`)."""
    return encoder(schema_name, schema_text)(message)


@functools.cache
def _decoder(schema_name: str, schema_text: bytes) -> Callable[[bytes], Any]:
    from mcap_ros2._dynamic import generate_dynamic

    return generate_dynamic(schema_name, schema_text.decode())[schema_name]


def plain(value: Any) -> Any:
    """A decoded ROS 2 message as plain Python: nested dicts (fields in definition
    order), lists, numbers, strings; ``uint8[]`` bytes as a list of ints."""
    slots = getattr(type(value), "__slots__", None)
    if slots is not None and not isinstance(value, (str, bytes)):
        return {name: plain(getattr(value, name)) for name in slots}
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def decode_message(schema, channel, data: bytes) -> dict[str, Any]:
    """One message of any channel of a run log, as plain Python (:func:`plain`).

    A ``cdr`` channel is decoded with its ``ros2msg`` schema (every channel of a log
    written as a ROS 2 bag); a ``json`` channel (the ``/tf``, ``/odin/scene`` and
    ``/odin/fdi`` of logs of format versions 1 and 2) is parsed as JSON.

    Raises
    ------
    LogError
        For another encoding, a channel without a schema, or bytes that do not decode.
    """
    encoding = channel.message_encoding
    try:
        if encoding == "json":
            return json.loads(data)
        if encoding == "cdr" and schema is not None and schema.encoding == "ros2msg":
            return plain(_decoder(schema.name, bytes(schema.data))(bytes(data)))
    except Exception as exc:  # noqa: BLE001 - any decoding failure is the message's damage
        msg = (
            f"a {channel.topic!r} message does not decode as {encoding} "
            f"({type(exc).__name__}: {exc})"
        )
        raise LogError(msg) from None
    kind = "no schema" if schema is None else f"schema encoding {schema.encoding!r}"
    msg = f"channel {channel.topic!r} has message encoding {encoding!r} with {kind}: not read"
    raise LogError(msg)
