"""`McapFile`: an MCAP file written a batch of messages at a time, in the layout mcap's Writer gives it.

The mcap library's Writer takes one message per call and builds each record field by field;
an episode has thousands of messages, so that call was the largest single cost of recording.
Here a batch of messages is packed into the open chunk at once: one struct pack per message
header, one join per batch. Every other record (header, schemas, channels, the chunks, their
message indexes, the data end, the summary section and the footer) is written with mcap's own
record classes, in the order and with the figures mcap's Writer (chunking, zstd, every index,
statistics, summary offsets, data and summary CRCs) writes them, so the file is byte for byte
the one that Writer would write for the same calls: schemas and channels go into the first
chunk, and a chunk is written only when it holds a message.
"""

import struct
import zlib
from collections import defaultdict
from typing import BinaryIO

import numpy as np
import zstandard
from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, ChunkIndex, DataEnd, Footer, Header, Schema, Statistics, SummaryOffset
from mcap.writer import MCAP0_MAGIC

# A message record's head: opcode, length, channel id, sequence, log time and publish time.
_HEAD = np.dtype([("opcode", "u1"), ("length", "<u8"), ("channel", "<u2"), ("sequence", "<u4"), ("log_time", "<u8"),
                  ("publish_time", "<u8")])
# The length counts the fields after opcode and length: the four, then the data.
_MESSAGE_FIELDS = _HEAD.itemsize - 1 - 8
# A message index record's head: opcode, length, channel id, the byte length of its (log time, offset) pairs.
_INDEX_HEAD = struct.Struct("<BQHI")
_COMPRESSION = "zstd"


def _in_order_of_appearance(values: np.ndarray) -> list[int]:
    """The distinct values, in the order of their first entry."""
    distinct, first = np.unique(values, return_index=True)
    return distinct[np.argsort(first)].tolist()


def _message_index(channel: int, times: np.ndarray, offsets: np.ndarray) -> bytes:
    """The message index record of a channel's messages in a chunk: each one's log time and offset."""
    pairs = np.column_stack([times, offsets]).astype("<u8").tobytes()
    return _INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(pairs), channel, len(pairs)) + pairs


class McapFile:
    """Writes MCAP to the open binary `file`: `schema`, `channel`, then `add` batches, `cut` chunks, `finish`."""

    def __init__(self, file: BinaryIO, profile: str, library: str):
        self._file = file
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._messages = 0
        self._start = self._end = 0
        self._counts: dict[int, int] = defaultdict(int)
        self._chunks = 0
        self._crc = 0
        # One compressor for every chunk: zstandard.compress, which mcap's Writer calls, makes one a call.
        self._zstd = zstandard.ZstdCompressor()
        self._write(MCAP0_MAGIC)
        builder = RecordBuilder()
        Header(profile, library).write(builder)
        self._write(builder.end())
        self._open_chunk()

    def _write(self, data: bytes) -> None:
        """Write part of the data section, counting it into the data section's CRC."""
        self._crc = zlib.crc32(data, self._crc)
        self._file.write(data)

    def _open_chunk(self) -> None:
        self._parts: list[bytes] = []
        self._size = 0
        # Per channel, in the order of its first message in the chunk: the messages' log times and offsets.
        self._index: dict[int, tuple[list, list]] = {}
        self._chunk_start = self._chunk_end = 0
        self._chunk_messages = 0

    def _record(self, record) -> None:
        """Put a schema or channel record into the open chunk."""
        builder = RecordBuilder()
        record.write(builder)
        data = builder.end()
        self._parts.append(data)
        self._size += len(data)

    def schema(self, name: str, encoding: str, data: bytes) -> int:
        """Register a schema; its id."""
        schema = Schema(id=len(self._schemas) + 1, data=data, encoding=encoding, name=name)
        self._schemas.append(schema)
        self._record(schema)
        return schema.id

    def channel(self, topic: str, message_encoding: str, schema_id: int) -> int:
        """Register a channel; its id."""
        channel = Channel(id=len(self._channels) + 1, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata={})
        self._channels.append(channel)
        self._record(channel)
        return channel.id

    def add(self, channels: np.ndarray, times: np.ndarray, datas: list[bytes]) -> None:
        """Add messages to the open chunk, in order: message k on channel `channels[k]` at log and publish
        time `times[k]` (ns, int64), holding `datas[k]`."""
        if not datas:
            return
        sizes = np.fromiter(map(len, datas), np.int64, len(datas))
        heads = np.zeros(len(datas), _HEAD)
        heads["opcode"], heads["length"], heads["channel"] = Opcode.MESSAGE, _MESSAGE_FIELDS + sizes, channels
        heads["log_time"] = heads["publish_time"] = times
        packed, width = heads.tobytes(), _HEAD.itemsize
        parts = [None] * (2 * len(datas))
        parts[0::2] = [packed[k:k + width] for k in range(0, len(packed), width)]
        parts[1::2] = datas
        self._parts += parts
        offsets = self._size + np.cumsum(width + sizes) - (width + sizes)
        self._size = int(offsets[-1] + width + sizes[-1])
        for channel in _in_order_of_appearance(channels):
            mine = channels == channel
            entries = self._index.setdefault(channel, ([], []))
            entries[0].append(times[mine])
            entries[1].append(offsets[mine])
            self._counts[channel] += int(np.count_nonzero(mine))
        low, high = int(times.min()), int(times.max())
        if self._messages == 0:
            self._start = low
        self._start, self._end = min(self._start, low), max(self._end, high)
        if self._chunk_messages == 0:
            self._chunk_start = low
        self._chunk_start, self._chunk_end = min(self._chunk_start, low), max(self._chunk_end, high)
        self._messages += len(datas)
        self._chunk_messages += len(datas)

    def cut(self) -> None:
        """Write the open chunk, if it holds a message, and its message indexes, and flush the file."""
        if self._chunk_messages:
            self._chunks += 1
            data = b"".join(self._parts)
            compressed = self._zstd.compress(data)
            chunk_start = self._file.tell()
            builder = RecordBuilder()
            Chunk(compression=_COMPRESSION, data=compressed, message_start_time=self._chunk_start,
                  message_end_time=self._chunk_end, uncompressed_crc=zlib.crc32(data),
                  uncompressed_size=len(data)).write(builder)
            chunk_length = builder.count
            self._write(builder.end())
            index_start = self._file.tell()
            offsets = {}
            indexes = []
            for channel, (times, positions) in self._index.items():
                offsets[channel] = index_start + sum(map(len, indexes))
                indexes.append(_message_index(channel, np.concatenate(times), np.concatenate(positions)))
            data_indexes = b"".join(indexes)
            index_length = len(data_indexes)
            self._write(data_indexes)
            self._chunk_indexes.append(ChunkIndex(
                message_start_time=self._chunk_start, message_end_time=self._chunk_end,
                chunk_start_offset=chunk_start, chunk_length=chunk_length, message_index_offsets=offsets,
                message_index_length=index_length, compression=_COMPRESSION, compressed_size=len(compressed),
                uncompressed_size=len(data)))
            self._open_chunk()
        self._file.flush()

    def finish(self) -> None:
        """Write the last chunk, the data end, the summary section (schemas, channels, statistics, chunk
        indexes, summary offsets), the footer and the closing magic."""
        self.cut()
        builder = RecordBuilder()
        DataEnd(self._crc).write(builder)
        self._write(builder.end())
        summary_start = self._file.tell()
        summary, offsets = RecordBuilder(), []
        statistics = Statistics(
            attachment_count=0, channel_count=len(self._channels), channel_message_counts=self._counts,
            chunk_count=self._chunks, message_count=self._messages, metadata_count=0,
            message_start_time=self._start, message_end_time=self._end, schema_count=len(self._schemas))
        groups = ((Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channels),
                  (Opcode.STATISTICS, [statistics]), (Opcode.CHUNK_INDEX, self._chunk_indexes),
                  (Opcode.ATTACHMENT_INDEX, []), (Opcode.METADATA_INDEX, []))
        for opcode, records in groups:
            group_start = summary.count
            for record in records:
                record.write(summary)
            offsets.append(SummaryOffset(group_opcode=opcode, group_start=summary_start + group_start,
                                         group_length=summary.count - group_start))
        offset_start = summary_start + summary.count
        for offset in offsets:
            offset.write(summary)
        data = summary.end()
        crc = zlib.crc32(struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, offset_start),
                         zlib.crc32(data))
        self._file.write(data)
        builder = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=offset_start, summary_crc=crc).write(builder)
        self._file.write(builder.end())
        self._file.write(MCAP0_MAGIC)
