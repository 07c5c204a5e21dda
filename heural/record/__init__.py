"""The MCAP record of an episode (docs/model.md, The MCAP record schema): the one writer, with a size guard, and a
reader of every schema version that also reads files a killed run left without their footer,
and refuses any other file with one ConfigError."""

from heural.record.frames import RobotFrames
from heural.record.reader import EpisodeRecord, Message, load_episode, read_messages
from heural.record.recorder import Recorder
from heural.record.schema import ROBOT_STATES, SCHEMA_VERSION, SCHEMAS, TOPICS
from heural.record.writer import EpisodeWriter, RecordingTooLarge

__all__ = [
    "ROBOT_STATES",
    "SCHEMA_VERSION",
    "SCHEMAS",
    "TOPICS",
    "EpisodeRecord",
    "EpisodeWriter",
    "Message",
    "Recorder",
    "RecordingTooLarge",
    "RobotFrames",
    "load_episode",
    "read_messages",
]
