"""Read an episode's MCAP file of any schema version, also one that a killed run left torn.

mcap's `make_reader` needs the footer, so this streams the records from the start instead
(docs/model.md, The MCAP record schema). A file is one of:

- whole: it ends with the MCAP magic. Every record must then parse, every CRC hold (each
  chunk's, the data section's, written from schema version 2 on, and the summary's), and
  the messages read be as many as the summary's statistics count.
- torn: it ends anywhere else, as a killed run leaves it. It is read up to the tear: a record
  cut by the end of the file ends the episode there; the chunks before it must still hold.

Every message must be JSON on one of our topics, the first one /episode, and conform to the
schema of the file's version. Anything else raises one ConfigError that names the file and
what is wrong in it, so that every caller (the replay, the figure, `check_recording`) reports
a bad file the same way, as one line.
"""

import json
import os
import struct
import zlib
from collections.abc import Iterator
from dataclasses import dataclass
from functools import cache

from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, DataEnd, Footer, Statistics
from mcap.records import Message as McapMessage
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC
from zstandard import ZstdError

from heural.errors import ConfigError
from heural.record import schema
from heural.record.check import checker
from heural.record.frames import RobotFrames, robot_frames

# What the mcap library raises on bytes that are not what a record says they are: bad magic,
# lengths, strings or CRCs (McapError, ValueError, struct.error), compressed data that does not
# decompress (ZstdError; lz4 raises RuntimeError), and sizes no buffer can hold.
_CORRUPT = (McapError, ValueError, struct.error, ZstdError, RuntimeError, OverflowError, MemoryError)
# The footer record: opcode, length, summary_start, summary_offset_start, then summary_crc.
_FOOTER_SIZE = 1 + 8 + 8 + 8 + 4


@dataclass
class Message:
    """One decoded message: its topic, its log_time in ns (t x 1e9) and its JSON data."""

    topic: str
    log_time: int
    data: dict


@dataclass
class EpisodeRecord:
    """An episode's messages by topic, the robots as columns; `complete` if footer and summary were read."""

    episode: dict
    robots: RobotFrames
    tasks: list[dict]
    plans: list[dict]
    decisions: list[dict]
    summary: dict | None
    complete: bool


class _Source:
    """The file for mcap's StreamReader: a read that would pass the end of the file raises
    EndOfFile before reading anything, so a record cut by a torn end (or a length no file
    holds) stops the stream there, never reaching the decompressor half-written."""

    def __init__(self, file, size: int):
        self._file = file
        self._size = size
        self.offset = 0

    def read(self, size: int) -> bytes:
        if size > self._size - self.offset:
            raise EndOfFile()
        data = self._file.read(size)
        self.offset += len(data)
        if len(data) < size:
            raise EndOfFile()
        return data


def _records(path) -> Iterator:
    """Yield the records of the file's data section in order (chunks opened), then its footer if it has one."""
    try:
        file = open(path, "rb")
    except OSError as err:
        raise ConfigError(f"{path}: cannot be read ({err.strerror})") from None
    with file:
        size = os.fstat(file.fileno()).st_size
        magic = len(MCAP0_MAGIC)
        if file.read(magic) != MCAP0_MAGIC:
            raise ConfigError(f"{path}: not an MCAP file (it {'is empty' if size == 0 else 'does not start with the MCAP magic'})")
        file.seek(size - magic)
        whole = size >= 2 * magic and file.read(magic) == MCAP0_MAGIC
        file.seek(0)
        source = _Source(file, size)
        footer, data_end, statistics, messages = None, False, None, 0
        try:
            for record in StreamReader(source, validate_crcs=True).records:
                if isinstance(record, Footer):
                    footer, footer_end = record, source.offset
                elif isinstance(record, DataEnd):
                    data_end = True
                elif isinstance(record, Statistics):
                    statistics = record
                elif not data_end:  # the summary section after it repeats the data as an index
                    messages += isinstance(record, McapMessage)
                    yield record
        except EndOfFile:
            if whole:
                raise ConfigError(f"{path}: corrupt MCAP: a record near byte {source.offset} runs past the end of "
                                  f"the file") from None
        except _CORRUPT as err:
            raise ConfigError(f"{path}: corrupt MCAP near byte {source.offset} ({str(err) or type(err).__name__})") from None
        if footer is not None:
            if not data_end:
                raise ConfigError(f"{path}: corrupt MCAP: it has a footer but no data end record (which holds the "
                                  f"data section's CRC)")
            _check_summary(path, file, footer, footer_end)
            if statistics is not None and statistics.message_count != messages:
                raise ConfigError(f"{path}: corrupt MCAP: {messages} messages read, but its summary counts "
                                  f"{statistics.message_count}")
            yield footer


def _check_summary(path, file, footer: Footer, footer_end: int) -> None:
    """The summary section's CRC: it covers the section and the footer up to the CRC itself."""
    if footer.summary_crc == 0:
        return
    footer_start = footer_end - _FOOTER_SIZE
    start = footer.summary_start or footer_start
    if not 0 < start <= footer_start:
        raise ConfigError(f"{path}: corrupt MCAP: the footer's summary start {start} is outside the file")
    file.seek(start)
    if zlib.crc32(file.read(footer_end - 4 - start)) != footer.summary_crc:
        raise ConfigError(f"{path}: corrupt MCAP: the summary section fails its CRC check")


def _messages(path) -> Iterator[Message | Footer]:
    """Yield the file's messages decoded, in file order, then its footer if it has one."""
    topics = {}
    for record in _records(path):
        if isinstance(record, McapMessage):
            topic = topics.get(record.channel_id)
            if topic is None:
                raise ConfigError(f"{path}: a message on channel {record.channel_id}, which no channel record declares")
            try:
                data = json.loads(record.data)
            except (ValueError, RecursionError) as err:
                raise ConfigError(f"{path}: a {topic} message at step {record.log_time // 10**9} is not JSON "
                                  f"({err})") from None
            yield Message(topic, record.log_time, data)
        elif isinstance(record, Channel):
            if record.topic not in schema.TOPICS or record.message_encoding != "json":
                raise ConfigError(f"{path}: not a heural recording: it has a channel {record.topic!r} of "
                                  f"{record.message_encoding!r} messages (ours: {', '.join(schema.TOPICS)}, json)")
            topics[record.id] = record.topic
        elif isinstance(record, Footer):
            yield record


@cache
def _checks(version: int) -> dict:
    """The check of every topic; integers exact, since the consumers index arrays with the ids and cells."""
    return {topic: checker(topic_schema, exact_integers=True)
            for topic, topic_schema in schema.schemas(version).items()}


def _version(path, episode) -> int:
    """The schema version the /episode message says its file is written in."""
    version = episode.get("schema_version") if isinstance(episode, dict) else None
    if type(version) is not int or version not in schema.VERSIONS:
        raise ConfigError(f"{path}: /episode says schema_version {json.dumps(version)}; this reader reads "
                          f"versions {', '.join(map(str, schema.VERSIONS))}")
    return version


def _check_map(path, episode: dict) -> None:
    """The floor has cells, and every obstacle, dock and station is one of them."""
    width, height = episode["width"], episode["height"]
    if width < 1 or height < 1:
        raise ConfigError(f"{path}: /episode gives a floor of {width} x {height} cells")
    named = [("obstacles", episode["obstacles"]), ("docks", episode["docks"])]
    if episode["stations"] is not None:
        named += [(name, episode["stations"][name]) for name in ("origins", "destinations")]
    for name, cells in named:
        for x, y in cells:
            if not (0 <= x < width and 0 <= y < height):
                raise ConfigError(f"{path}: /episode {name}: ({x}, {y}) is outside the {width} x {height} floor")


def _checked(path) -> Iterator[Message | Footer]:
    """Yield the file's messages, each held to the schema of the file's version, then its footer."""
    checks, once = None, set()
    for item in _messages(path):
        if isinstance(item, Message):
            step = item.log_time // 10**9
            if checks is None:
                if item.topic != schema.EPISODE:
                    raise ConfigError(f"{path}: the first message is on {item.topic}, not {schema.EPISODE}")
                checks = _checks(_version(path, item.data))
            if item.topic in (schema.EPISODE, schema.SUMMARY):
                if item.topic in once:
                    raise ConfigError(f"{path}: a second {item.topic} message, at step {step}")
                once.add(item.topic)
            problem = checks[item.topic](item.data)
            if problem is not None:
                where, what = problem
                raise ConfigError(f"{path}: {item.topic} message at step {step}: {f'{where} ' if where else ''}{what}")
            if item.topic == schema.EPISODE:
                _check_map(path, item.data)
        yield item


def read_messages(path) -> Iterator[Message]:
    """Yield every message of the file in file order, each held to its version's schema;
    stop quietly at a torn end."""
    for item in _checked(path):
        if isinstance(item, Message):
            yield item


def load_episode(path) -> EpisodeRecord:
    """Load a whole episode; a file torn before its `/episode` message is a ConfigError."""
    by_topic = {topic: [] for topic in schema.TOPICS}
    has_footer = False
    for item in _checked(path):
        if isinstance(item, Footer):
            has_footer = True
        else:
            by_topic[item.topic].append(item.data)
    if not by_topic[schema.EPISODE]:
        raise ConfigError(f"{path}: no /episode message (the recording ends before it)")
    episode = by_topic[schema.EPISODE][0]
    summary = by_topic[schema.SUMMARY][0] if by_topic[schema.SUMMARY] else None
    return EpisodeRecord(
        episode=episode,
        robots=robot_frames(episode["schema_version"], by_topic[schema.ROBOTS], path),
        tasks=by_topic[schema.TASKS],
        plans=by_topic[schema.PLANS],
        decisions=by_topic[schema.DECISIONS],
        summary=summary,
        complete=has_footer and summary is not None,
    )
