"""Read an episode's MCAP file, also one that a killed run left without its footer.

mcap's `make_reader` needs the footer, so this streams the records from the start instead
and treats a torn end as the end of the episode (SPEC section 7).
"""

import json
from collections.abc import Iterator
from dataclasses import dataclass

from mcap.exceptions import EndOfFile
from mcap.records import Channel, Footer
from mcap.records import Message as McapMessage
from mcap.stream_reader import StreamReader
from mcap.writer import MCAP0_MAGIC

from heural.errors import ConfigError
from heural.record import schema


@dataclass
class Message:
    """One decoded message: its topic, its log_time in ns (t x 1e9) and its JSON data."""

    topic: str
    log_time: int
    data: dict


@dataclass
class EpisodeRecord:
    """An episode's messages by topic, `complete` if footer and summary were read."""

    episode: dict
    robots: list[dict]
    tasks: list[dict]
    plans: list[dict]
    decisions: list[dict]
    summary: dict | None
    complete: bool


class _ExactReads:
    """A file whose short read raises EndOfFile, so a record cut by a torn end stops the
    stream there instead of reaching the decompressor or JSON decoder half-written."""

    def __init__(self, file):
        self._file = file

    def read(self, size: int) -> bytes:
        data = self._file.read(size)
        if len(data) < size:
            raise EndOfFile()
        return data


def _read(path) -> Iterator[Message | Footer]:
    """Yield the file's messages in order, then its footer if it has one."""
    with open(path, "rb") as file:
        if file.read(len(MCAP0_MAGIC)) != MCAP0_MAGIC:
            raise ConfigError(f"{path}: not an MCAP file (it does not start with the MCAP magic)")
        topics = {}
        try:
            for record in StreamReader(_ExactReads(file), skip_magic=True).records:
                if isinstance(record, McapMessage):
                    topic = topics[record.channel_id]
                    yield Message(topic, record.log_time, json.loads(record.data))
                elif isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Footer):
                    yield record
        except EndOfFile:
            return


def read_messages(path) -> Iterator[Message]:
    """Yield every message of the file in file order, stopping quietly at a torn end."""
    for item in _read(path):
        if isinstance(item, Message):
            yield item


def load_episode(path) -> EpisodeRecord:
    """Load a whole episode; a file torn before its `/episode` message is a ConfigError."""
    by_topic = {topic: [] for topic in schema.TOPICS}
    has_footer = False
    for item in _read(path):
        if isinstance(item, Footer):
            has_footer = True
        else:
            by_topic[item.topic].append(item.data)
    if not by_topic[schema.EPISODE]:
        raise ConfigError(f"{path}: no /episode message (the recording ends before it)")
    summary = by_topic[schema.SUMMARY][0] if by_topic[schema.SUMMARY] else None
    return EpisodeRecord(
        episode=by_topic[schema.EPISODE][0],
        robots=by_topic[schema.ROBOTS],
        tasks=by_topic[schema.TASKS],
        plans=by_topic[schema.PLANS],
        decisions=by_topic[schema.DECISIONS],
        summary=summary,
        complete=has_footer and summary is not None,
    )
