"""rosbag2-compatible bag directories: one MCAP file (profile ``ros2``, ``ros2msg`` schemas,
``cdr`` messages) and the ``metadata.yaml`` (rosbag2 version 9, storage ``mcap``) beside it.

ROS-free: messages arrive and leave serialized. The writer closes a chunk and flushes it to
disk at least every ``flush_period_ns`` of log time or ``chunk_size`` bytes, and rewrites
metadata.yaml atomically each time, so a recorder killed with SIGKILL leaves every completed
chunk readable. The reader reads such a truncated file up to the damage and says where.
"""
from __future__ import annotations

import io
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

METADATA = "metadata.yaml"
PROFILE = "ros2"


@dataclass
class TopicInfo:
    """A recorded topic: rosbag2's topic_metadata plus our count."""

    name: str
    type: str
    offered_qos_profiles: list = field(default_factory=list)  # rosbag2 v9 QoS dicts
    type_description_hash: str = ""
    message_count: int = 0


class BagWriter:
    """Writes one bag directory; ``close()`` finalises the MCAP summary and metadata.yaml."""

    def __init__(self, directory: str | os.PathLike, chunk_size: int = 1 << 20,
                 flush_period_ns: int = 1_000_000_000, compression: str = "zstd",
                 custom_data: dict[str, str] | None = None, file_name: str | None = None):
        self.dir = Path(directory)
        if self.dir.exists() and any(self.dir.iterdir()):
            raise FileExistsError(f"bag directory {self.dir} exists and is not empty")
        self.dir.mkdir(parents=True, exist_ok=True)
        self.file_name = file_name or f"{self.dir.name}_0.mcap"  # as rosbag2 names it
        self._file = open(self.dir / self.file_name, "wb")
        kinds = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
                 "none": CompressionType.NONE}
        if compression not in kinds:
            raise ValueError(f"compression must be one of {', '.join(kinds)}, not {compression!r}")
        # Chunks are closed by our own flushes (so they reach the disk); the writer's own
        # threshold only guards against a huge burst.
        self._writer = Writer(self._file, chunk_size=4 * chunk_size, compression=kinds[compression])
        self._writer.start(profile=PROFILE, library="ramp_bringup_scripts")
        self._chunk_size = chunk_size
        self._flush_period = flush_period_ns
        self._pending = 0
        self._last_flush: int | None = None
        self.topics: dict[str, TopicInfo] = {}
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self.start_ns: int | None = None
        self.end_ns: int | None = None
        self.closed = False
        self.complete = False  # finished: summary and footer written
        # rosbag2's custom_data: our run identity and wall times, plus "complete"
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._write_metadata()

    def add_topic(self, topic: TopicInfo, schema_text: str) -> None:
        """Declare a topic before its first message (``schema_text``: ros2msg)."""
        if topic.name in self._channels:
            return
        if topic.type not in self._schemas:
            self._schemas[topic.type] = self._writer.register_schema(
                name=topic.type, encoding="ros2msg", data=schema_text.encode())
        metadata = {"offered_qos_profiles": yaml.safe_dump(topic.offered_qos_profiles,
                                                           sort_keys=False)}
        if topic.type_description_hash:
            metadata["topic_type_hash"] = topic.type_description_hash
        self._channels[topic.name] = self._writer.register_channel(
            topic=topic.name, message_encoding="cdr", schema_id=self._schemas[topic.type],
            metadata=metadata)
        self.topics[topic.name] = topic

    def write(self, topic: str, log_time_ns: int, data: bytes,
              publish_time_ns: int | None = None) -> None:
        info = self.topics[topic]
        self._writer.add_message(channel_id=self._channels[topic], log_time=log_time_ns,
                                 data=data, publish_time=publish_time_ns or log_time_ns,
                                 sequence=info.message_count)
        info.message_count += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)
        self._pending += len(data)
        if self._last_flush is None:
            self._last_flush = log_time_ns
        if (self._pending >= self._chunk_size
                or log_time_ns - self._last_flush >= self._flush_period):
            self.flush(log_time_ns)

    def flush(self, now_ns: int | None = None) -> None:
        """Close the open chunk, push it to the disk and refresh metadata.yaml."""
        self._writer.flush()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._pending = 0
        self._last_flush = now_ns if now_ns is not None else self.end_ns
        self._write_metadata()

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True  # once: a finish that failed (a full disk) is not tried again
        try:
            self._writer.finish()
        finally:
            self._file.close()
        self.complete = True
        self._write_metadata()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    @property
    def message_count(self) -> int:
        return sum(t.message_count for t in self.topics.values())

    def _write_metadata(self) -> None:
        start = self.start_ns or 0
        duration = (self.end_ns - self.start_ns) if self.start_ns is not None else 0
        topics = [{"topic_metadata": {"name": t.name, "type": t.type,
                                      "serialization_format": "cdr",
                                      "offered_qos_profiles": t.offered_qos_profiles,
                                      "type_description_hash": t.type_description_hash},
                   "message_count": t.message_count} for t in self.topics.values()]
        info = {"rosbag2_bagfile_information": {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": self.message_count,
            "topics_with_message_count": topics,
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [{"path": self.file_name,
                       "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration},
                       "message_count": self.message_count}],
            "custom_data": {**self.custom_data, "complete": "true" if self.complete else "false"},
            "ros_distro": "jazzy",
        }}
        tmp = self.dir / (METADATA + ".tmp")
        tmp.write_text(yaml.safe_dump(info, sort_keys=False))
        os.replace(tmp, self.dir / METADATA)


@dataclass
class BagMessage:
    topic: str
    type: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


@dataclass
class BagContents:
    """What a bag holds: topics (with their QoS and schema) and the problems met reading it."""

    directory: Path
    topics: dict[str, TopicInfo]
    schemas: dict[str, str]
    errors: list[str]


def mcap_path(directory: str | os.PathLike) -> Path:
    directory = Path(directory)
    meta = directory / METADATA
    if meta.is_file():
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return directory / info["relative_file_paths"][0]
    found = sorted(directory.glob("*.mcap"))
    if not found:
        raise FileNotFoundError(f"{directory}: no {METADATA} and no .mcap file")
    return found[0]


def read_bag(directory: str | os.PathLike) -> tuple[BagContents, Iterator[BagMessage]]:
    """Open a bag directory: its contents description, and its messages in log-time order.

    A complete file is read through its summary; a truncated or corrupt one (a recorder
    killed, a disk full) is read record by record up to the damage, and ``errors`` says where.
    """
    path = mcap_path(directory)
    contents = BagContents(Path(directory), {}, {}, [])
    data = path.read_bytes()
    try:
        reader = make_reader(io.BytesIO(data))
        summary = reader.get_summary()
        if summary is None:
            raise McapError("no summary")
        messages = [(s, c, m) for s, c, m in reader.iter_messages(log_time_order=True)]
    except Exception as exc:  # noqa: BLE001  any damage: fall back to streaming
        contents.errors.append(f"{path.name}: {type(exc).__name__}: {exc}; "
                               "reading it record by record")
        messages = list(_stream_messages(data, contents, path.name))
        messages.sort(key=lambda scm: scm[2].log_time)
    for schema, channel, _ in messages:
        _note(contents, schema, channel)
    out = (BagMessage(c.topic, s.name, m.log_time, m.publish_time, m.data)
           for s, c, m in messages)
    return contents, out


def _note(contents: BagContents, schema: Schema, channel: Channel) -> None:
    if channel.topic not in contents.topics:
        qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "[]")) or []
        contents.topics[channel.topic] = TopicInfo(
            channel.topic, schema.name, qos, channel.metadata.get("topic_type_hash", ""))
        contents.schemas[schema.name] = schema.data.decode()
    contents.topics[channel.topic].message_count += 1


def _stream_messages(data: bytes, contents: BagContents, name: str):
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    stream = StreamReader(io.BytesIO(data), skip_magic=False, emit_chunks=False)
    try:
        for record in stream.records:
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels[record.channel_id]
                yield schemas[channel.schema_id], channel, record
    except Exception as exc:  # noqa: BLE001  the damage point: keep what came before it
        contents.errors.append(f"{name}: damaged after the last complete record "
                               f"({type(exc).__name__}: {exc})")


def declare_topics(writer: BagWriter, contents: BagContents) -> None:
    """Every topic of a bag read (its type, QoS, hash and schema) declared in a new one."""
    for name, topic in contents.topics.items():
        writer.add_topic(TopicInfo(name, topic.type, topic.offered_qos_profiles,
                                   topic.type_description_hash), contents.schemas[topic.type])


REINDEXED = "reindexed_from"  # custom_data key of a reindexed bag: its damaged original


def reindex(directory: str | os.PathLike) -> BagContents:
    """Make a bag whose writer died (no MCAP summary or footer, a torn last chunk) one that
    any rosbag2 reader opens, as ``ros2 bag reindex`` does for rosbag2's own: every message
    that reads, in log-time order, in a complete file with its summary, and metadata.yaml
    anew (custom_data kept, plus ``reindexed_from``). The damaged file stays beside it, renamed
    ``<file>.damaged``. Returns what the reading met."""
    directory = Path(directory)
    path = mcap_path(directory)
    custom = {}
    if (directory / METADATA).is_file():
        info = yaml.safe_load((directory / METADATA).read_text())["rosbag2_bagfile_information"]
        custom = dict(info.get("custom_data") or {})
    contents, messages = read_bag(directory)
    messages = list(messages)
    custom.pop("complete", None)  # the writer's own flag, written anew
    damaged = path.name + ".damaged"
    k = 1
    while (directory / damaged).exists():  # reindexed before: keep every original
        damaged, k = f"{path.name}.damaged.{k}", k + 1
    custom[REINDEXED] = damaged
    staging = directory / ".reindex"
    with BagWriter(staging, custom_data=custom, file_name=path.name) as writer:
        declare_topics(writer, contents)
        for m in messages:
            writer.write(m.topic, m.log_time_ns, m.data, m.publish_time_ns)
    os.replace(path, directory / custom[REINDEXED])
    os.replace(staging / writer.file_name, directory / writer.file_name)
    os.replace(staging / METADATA, directory / METADATA)
    staging.rmdir()
    return contents
