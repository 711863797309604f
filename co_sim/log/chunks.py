"""An MCAP writer that builds each chunk at once from blocks of fixed-size messages."""

from __future__ import annotations

import struct
import zlib
from collections.abc import Sequence
from typing import IO

import lz4.frame
import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

from co_sim.errors import LogError

__all__ = ["BlockChunkWriter"]

# Message record: opcode, length, channel id, sequence, log time, publish time, data.
_MESSAGE_HEADER = struct.Struct("<BQHIQQ")
_MESSAGE_FIXED = _MESSAGE_HEADER.size - 9  # the record length counts the fields after it
# Chunk record: opcode, length, start and end time, uncompressed size and CRC, the
# compression's name (length-prefixed), the records' length; the records follow.
_CHUNK_HEADER = struct.Struct("<BQQQQII3sQ")
_CHUNK_FIXED = _CHUNK_HEADER.size - 9
# Message index record: opcode, length, channel id, byte length of the entries.
_INDEX_HEADER = struct.Struct("<BQHI")


def _record_bytes(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


def _message_record(
    channel_id: int, log_time: int, data: bytes, sequence: int, publish_time: int | None = None
) -> bytes:
    publish = log_time if publish_time is None else publish_time
    header = _MESSAGE_HEADER.pack(
        Opcode.MESSAGE, _MESSAGE_FIXED + len(data), channel_id, sequence, log_time, publish
    )
    return header + data


def _block_dtype(size: int) -> np.dtype:
    """A packed message record with ``size`` bytes of data (opcode, length and
    channel id as the 11 bytes ``head``)."""
    return np.dtype(
        [
            ("head", "V11"),
            ("sequence", "<u4"),
            ("log_time", "<u8"),
            ("publish_time", "<u8"),
            ("data", f"V{size}"),
        ]
    )


class _Chunk:
    """The chunk being built: its bytes (as pieces) and its messages' index entries."""

    def __init__(self) -> None:
        self.pieces: list[bytes | memoryview] = []
        self.size = 0
        self.n_messages = 0
        self.start_time = 0
        self.end_time = 0
        # channel id -> [(log_times, offsets)] in the order they were added
        self.entries: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}

    def add_bytes(self, data: bytes | memoryview) -> None:
        self.pieces.append(data)
        self.size += len(data)


class BlockChunkWriter:
    """Writes an LZ4-chunked MCAP file, taking many fixed-size messages per call.

    ``mcap.writer.Writer`` serialises one message per Python call, which costs
    about 3.5 us a message; a co-simulation logs a fixed-layout message every
    step, so this writer takes a whole block of them as one numpy array and
    builds its records, message index and chunk with array operations. It uses
    the ``mcap`` package's record classes for every other record, and for the
    same sequence of calls writes exactly the bytes ``Writer(stream,
    compression=CompressionType.LZ4)`` writes when each chunk is ended by
    :meth:`flush` (every index, the statistics, summary offsets and CRCs
    included; a test checks the bytes). A chunk ends only at :meth:`flush` or
    :meth:`finish`.

    Parameters
    ----------
    stream : binary file
        Where to write; positions are counted from the first byte written.
    """

    def __init__(self, stream: IO[bytes]):
        self._stream = stream
        self._position = 0
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._chunk = _Chunk()
        self._message_counts: dict[int, int] = {}
        self._message_count = 0
        self._start_time = 0
        self._end_time = 0
        self._metadata_count = 0

    def _write(self, data: bytes) -> None:
        self._stream.write(data)
        self._position += len(data)

    def start(self, profile: str = "", library: str = "") -> None:
        """Write the magic and the header record."""
        self._write(MCAP0_MAGIC + _record_bytes(Header(profile, library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register a schema (recorded in the chunk in progress); returns its id."""
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._chunk.add_bytes(_record_bytes(schema))
        return schema.id

    def register_channel(
        self,
        topic: str,
        message_encoding: str,
        schema_id: int,
        metadata: dict[str, str] | None = None,
    ) -> int:
        """Register a channel (recorded in the chunk in progress); returns its id."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=dict(metadata or {}),
        )
        self._channels.append(channel)
        self._chunk.add_bytes(_record_bytes(channel))
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a metadata record (outside any chunk) and index it."""
        record = _record_bytes(Metadata(name=name, metadata=data))
        self._metadata_indexes.append(
            MetadataIndex(offset=self._position, length=len(record), name=name)
        )
        self._metadata_count += 1
        self._write(record)

    def add_message(
        self,
        channel_id: int,
        log_time: int,
        data: bytes,
        sequence: int = 0,
        publish_time: int | None = None,
    ) -> None:
        """Add one message to the chunk (times in ns; ``publish_time`` defaults to ``log_time``)."""
        offset = np.array([self._chunk.size], dtype=np.uint64)
        self._chunk.add_bytes(_message_record(channel_id, log_time, data, sequence, publish_time))
        self._note(channel_id, np.array([log_time], dtype=np.uint64), offset)

    def add_message_block(
        self,
        channel_id: int,
        log_times: np.ndarray,
        sequences: np.ndarray,
        payloads: np.ndarray,
        inserts: Sequence[tuple[int, int, int, bytes]] = (),
    ) -> None:
        """Add a block of equal-size messages of one channel, with others between them.

        Parameters
        ----------
        channel_id : int
            The block's channel.
        log_times : array of int, shape (n,)
            Log (and publish) time of each message (ns).
        sequences : array of int, shape (n,)
            Sequence number of each message.
        payloads : uint8 array, shape (n, size)
            The data of each message, one row each (rows may be strided).
        inserts : list of (position, channel_id, log_time, data)
            Single messages placed before block message ``position`` (``n``:
            after the last), in list order among equal positions; positions
            must not decrease.
        """
        n, size = payloads.shape
        stride = _MESSAGE_HEADER.size + size
        block = np.empty(n, dtype=_block_dtype(size))
        block["head"] = _MESSAGE_HEADER.pack(
            Opcode.MESSAGE, _MESSAGE_FIXED + size, channel_id, 0, 0, 0
        )[:11]
        block["sequence"] = sequences
        times = np.asarray(log_times, dtype=np.uint64)
        block["log_time"] = times
        block["publish_time"] = times
        block.view(np.uint8).reshape(n, stride)[:, _MESSAGE_HEADER.size :] = payloads
        data = memoryview(block.view(np.uint8))

        positions = [p for p, *_ in inserts]
        if positions != sorted(positions) or not all(0 <= p <= n for p in positions):
            msg = f"insert positions must be non-decreasing within 0..{n}, got {positions}"
            raise LogError(msg)
        chunk = self._chunk
        pieces, size = chunk.pieces, chunk.size
        base = size
        # walk the block placing the inserts: each insert's offset is known as it is
        # placed, and block message i moves by the bytes inserted at or before it
        shift_at = [0] * (n + 1)
        singles: dict[int, tuple[list[int], list[int]]] = {}
        done = 0
        for position, ch, t, payload in inserts:
            if position > done:
                pieces.append(data[done * stride : position * stride])
                size += (position - done) * stride
                done = position
            record = _message_record(ch, t, payload, 0)
            times_offsets = singles.setdefault(ch, ([], []))
            times_offsets[0].append(t)
            times_offsets[1].append(size)
            pieces.append(record)
            size += len(record)
            shift_at[position] += len(record)
        if done < n:
            pieces.append(data[done * stride :])
            size += (n - done) * stride
        chunk.size = size
        shift = np.cumsum(np.array(shift_at[:n], dtype=np.uint64))
        block_offsets = base + np.arange(n, dtype=np.uint64) * stride + shift
        # index entries in order of each channel's first message in the chunk
        groups = []
        if n:
            groups.append((int(block_offsets[0]), channel_id, times, block_offsets))
        for ch, (ts, offs) in singles.items():
            groups.append((offs[0], ch, ts, offs))
        for _, ch, ts, offs in sorted(groups, key=lambda g: g[0]):
            self._note(ch, np.asarray(ts, dtype=np.uint64), np.asarray(offs, dtype=np.uint64))

    def _note(self, channel_id: int, log_times: np.ndarray, offsets: np.ndarray) -> None:
        lo, hi = int(log_times.min()), int(log_times.max())
        self._start_time = lo if self._message_count == 0 else min(self._start_time, lo)
        self._end_time = max(self._end_time, hi)
        self._message_count += len(log_times)
        self._message_counts[channel_id] = self._message_counts.get(channel_id, 0) + len(log_times)
        chunk = self._chunk
        chunk.start_time = lo if chunk.n_messages == 0 else min(chunk.start_time, lo)
        chunk.end_time = max(chunk.end_time, hi)
        chunk.n_messages += len(log_times)
        chunk.entries.setdefault(channel_id, []).append((log_times, offsets))

    def flush(self) -> None:
        """End the chunk in progress (if it holds a message) and flush the stream."""
        self._finish_chunk()
        self._stream.flush()

    def _finish_chunk(self) -> None:
        chunk = self._chunk
        if chunk.n_messages == 0:
            return
        data = b"".join(chunk.pieces)
        compressed = lz4.frame.compress(data)
        # the Chunk record (what mcap.records.Chunk writes), without copying the data
        # through a RecordBuilder
        head = _CHUNK_HEADER.pack(
            Opcode.CHUNK,
            _CHUNK_FIXED + len(compressed),
            chunk.start_time,
            chunk.end_time,
            len(data),
            zlib.crc32(data),
            len(b"lz4"),
            b"lz4",
            len(compressed),
        )
        chunk_start = self._position
        chunk_length = len(head) + len(compressed)
        index_start = chunk_start + chunk_length
        offsets: dict[int, int] = {}
        records = [head, compressed]
        size = 0
        # channels in order of their first message in the chunk
        order = sorted(chunk.entries, key=lambda ch: int(chunk.entries[ch][0][1][0]))
        for ch in order:
            parts = chunk.entries[ch]
            times = np.concatenate([t for t, _ in parts])
            offs = np.concatenate([o for _, o in parts])
            in_order = all(
                int(later[1][0]) > int(earlier[1][-1])
                for earlier, later in zip(parts, parts[1:], strict=False)
            )
            if not in_order:  # a block's channel also among its inserts
                sort = np.argsort(offs, kind="stable")
                times, offs = times[sort], offs[sort]
            table = np.empty((len(times), 2), dtype="<u8")
            table[:, 0], table[:, 1] = times, offs
            entries = table.tobytes()
            index_head = _INDEX_HEADER.pack(
                Opcode.MESSAGE_INDEX, 6 + len(entries), ch, len(entries)
            )
            offsets[ch] = index_start + size
            records += (index_head, entries)
            size += len(index_head) + len(entries)
        self._write(b"".join(records))
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=chunk.start_time,
                message_end_time=chunk.end_time,
                chunk_start_offset=chunk_start,
                chunk_length=chunk_length,
                message_index_offsets=offsets,
                message_index_length=size,
                compression="lz4",
                compressed_size=len(compressed),
                uncompressed_size=len(data),
            )
        )
        self._chunk = _Chunk()

    def finish(self) -> None:
        """End the last chunk, write the summary (schemas, channels, statistics,
        chunk and metadata indexes, summary offsets), the footer and the magic."""
        self._finish_chunk()
        self._write(_record_bytes(DataEnd(0)))
        summary_start = self._position
        statistics = Statistics(
            attachment_count=0,
            channel_count=len(self._channels),
            channel_message_counts=self._message_counts,
            chunk_count=len(self._chunk_indexes),
            message_count=self._message_count,
            metadata_count=self._metadata_count,
            message_start_time=self._start_time,
            message_end_time=self._end_time,
            schema_count=len(self._schemas),
        )
        groups = [
            (Opcode.SCHEMA, self._schemas),
            (Opcode.CHANNEL, self._channels),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, self._chunk_indexes),
            (Opcode.ATTACHMENT_INDEX, []),
            (Opcode.METADATA_INDEX, self._metadata_indexes),
        ]
        summary = bytearray()
        offsets = []
        for opcode, records in groups:
            group = b"".join(_record_bytes(r) for r in records)
            offsets.append(SummaryOffset(opcode, summary_start + len(summary), len(group)))
            summary += group
        summary_offset_start = summary_start + len(summary)
        summary += b"".join(_record_bytes(o) for o in offsets)
        footer_fields = struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start, summary_offset_start)
        crc = zlib.crc32(footer_fields, zlib.crc32(summary))
        footer = Footer(
            summary_start=summary_start, summary_offset_start=summary_offset_start, summary_crc=crc
        )
        self._write(bytes(summary) + _record_bytes(footer) + MCAP0_MAGIC)
        self._stream.flush()
