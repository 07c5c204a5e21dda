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


class McapFile:
    """Writes MCAP to the open binary `file`: `schema`, `channel`, then `add` batches, `cut` chunks, `finish`."""

    def __init__(self, file: BinaryIO, profile: str, library: str):
        self._file = file
        self._schemas: list[Schema] = []
        self._channel_records: list[Channel] = []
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
        # The chunk's messages: channel ids, log times and offsets in the chunk, a batch an entry.
        self._ids: list[np.ndarray] = []
        self._times: list[np.ndarray] = []
        self._offsets: list[np.ndarray] = []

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
        channel = Channel(id=len(self._channel_records) + 1, topic=topic, message_encoding=message_encoding,
                          schema_id=schema_id, metadata={})
        self._channel_records.append(channel)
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
        ends = self._size + np.cumsum(width + sizes)
        self._offsets.append(ends - (width + sizes))
        self._size = int(ends[-1])
        self._ids.append(channels)
        self._times.append(times)

    def cut(self) -> None:
        """Write the open chunk, if it holds a message, and its message indexes, and flush the file."""
        if self._ids:
            channels, times, offsets = map(np.concatenate, (self._ids, self._times, self._offsets))
            low, high = int(times.min()), int(times.max())
            self._start = low if self._messages == 0 else min(self._start, low)
            self._end = max(self._end, high)
            self._messages += len(channels)
            self._chunks += 1
            data = b"".join(self._parts)
            compressed = self._zstd.compress(data)
            chunk_start = self._file.tell()
            builder = RecordBuilder()
            Chunk(compression=_COMPRESSION, data=compressed, message_start_time=low, message_end_time=high,
                  uncompressed_crc=zlib.crc32(data), uncompressed_size=len(data)).write(builder)
            chunk_length = builder.count
            self._write(builder.end())
            offsets_of, indexes = self._message_indexes(channels, times, offsets, self._file.tell())
            self._write(indexes)
            self._chunk_indexes.append(ChunkIndex(
                message_start_time=low, message_end_time=high, chunk_start_offset=chunk_start,
                chunk_length=chunk_length, message_index_offsets=offsets_of, message_index_length=len(indexes),
                compression=_COMPRESSION, compressed_size=len(compressed), uncompressed_size=len(data)))
            self._open_chunk()
        self._file.flush()

    def _message_indexes(self, channels: np.ndarray, times: np.ndarray, offsets: np.ndarray,
                         start: int) -> tuple[dict, bytes]:
        """The chunk's message index records, one per channel in the order of its first message, to be
        written at file offset `start`: where each one starts, and their bytes. The statistics count the messages."""
        order = np.argsort(channels, kind="stable")
        pairs = np.column_stack([times[order], offsets[order]]).astype("<u8").tobytes()
        counts = np.bincount(channels, minlength=len(self._channel_records) + 1)
        first = np.cumsum(counts) - counts
        # The stable sort puts each channel's first message first among its own: order by where those are.
        present = np.flatnonzero(counts)
        where, records = {}, []
        for channel in present[np.argsort(order[first[present]])].tolist():
            self._counts[channel] += int(counts[channel])
            where[channel] = start + sum(map(len, records))
            body = pairs[16 * first[channel]:16 * (first[channel] + counts[channel])]
            records.append(_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + len(body), channel, len(body)) + body)
        return where, b"".join(records)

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
            attachment_count=0, channel_count=len(self._channel_records), channel_message_counts=self._counts,
            chunk_count=self._chunks, message_count=self._messages, metadata_count=0,
            message_start_time=self._start, message_end_time=self._end, schema_count=len(self._schemas))
        groups = ((Opcode.SCHEMA, self._schemas), (Opcode.CHANNEL, self._channel_records),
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
