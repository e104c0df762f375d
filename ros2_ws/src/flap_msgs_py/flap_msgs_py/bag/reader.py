"""BagReader / open_bag: reads a bag folder or .mcap, complete or cut short by a killed writer."""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator

import yaml

from .qos import _parse_qos
from .types import _MCAP_MAGIC, MESSAGE_ENCODING, METADATA_FILE, BagError, message_class


@dataclass(frozen=True)
class TopicInfo:
    """A recorded topic: name, type, offered QoS (rosbag2 dicts), message count (None if unknown)."""

    name: str
    type: str
    offered_qos_profiles: list
    message_count: int | None


def _resolve_mcap(path: Path) -> tuple[Path, dict | None]:
    if path.is_dir():
        meta = None
        mfile = path / METADATA_FILE
        if mfile.is_file():
            try:
                meta = (yaml.safe_load(mfile.read_text(encoding='utf-8')) or {}).get('rosbag2_bagfile_information')
            except yaml.YAMLError as exc:
                raise BagError(f'{mfile}: not valid YAML ({exc}); fix: delete it to read the .mcap alone') from None
            if not isinstance(meta, dict):
                raise BagError(f'{mfile}: no rosbag2_bagfile_information mapping; fix: delete it to read the .mcap alone')
            files = meta.get('relative_file_paths') or []
            if files:
                target = path / files[0]
                if not target.is_file():
                    raise BagError(f'{mfile} names {files[0]!r}, which is not in {path}')
                return target, meta
        found = sorted(path.glob('*.mcap'))
        if len(found) != 1:
            raise BagError(f'{path}: expected one .mcap file in the bag folder, found {len(found)}')
        return found[0], meta
    if path.is_file():
        meta_file = path.parent / METADATA_FILE
        meta = None
        if meta_file.is_file():
            try:
                m = (yaml.safe_load(meta_file.read_text(encoding='utf-8')) or {}).get('rosbag2_bagfile_information')
                if isinstance(m, dict) and path.name in (m.get('relative_file_paths') or []):
                    meta = m
            except (yaml.YAMLError, AttributeError):
                meta = None
        return path, meta
    raise BagError(f'{path}: no such bag folder or .mcap file')


class BagReader:
    """Reads a bag folder or .mcap file. Use `open_bag(path)`.

    Attributes: path (the .mcap), metadata (metadata.yaml's rosbag2_bagfile_information or None),
    complete (the file has its footer), truncated (a read stopped at an incomplete tail),
    skipped (the damaged stretches the last read skipped: scan.Skipped), lost_messages (messages
    that last read could not attribute because their channel's definition was in a skipped chunk).
    """

    def __init__(self, path: str | os.PathLike):
        self.path, self.metadata = _resolve_mcap(Path(path))
        size = self.path.stat().st_size
        with open(self.path, 'rb') as f:
            head = f.read(len(_MCAP_MAGIC))
            if size >= 2 * len(_MCAP_MAGIC):
                f.seek(-len(_MCAP_MAGIC), os.SEEK_END)
                tail = f.read(len(_MCAP_MAGIC))
            else:
                tail = b''
        if size == 0:
            raise BagError(f'{self.path}: empty file (the writer was killed before it wrote anything)')
        if head != _MCAP_MAGIC:
            raise BagError(f'{self.path}: not an MCAP file (starts with {head!r}, expected {_MCAP_MAGIC!r})')
        self.complete = tail == _MCAP_MAGIC
        self.truncated = False
        self.skipped: list = []
        self.lost_messages = 0
        self._topics: dict[str, TopicInfo] | None = None
        self.profile: str | None = None
        self._classes: dict[str, Any] = {}      # type name -> installed message class

    # -- low level: records in file order (scan.RecordScan: a complete file must be undamaged; an
    # incomplete one is read past damaged chunks, up to its incomplete tail)
    def _records(self):
        from .scan import RecordScan
        scan = RecordScan(self.path, strict=self.complete)
        self.skipped = scan.skipped        # filled as the scan goes
        self.lost_messages = 0
        yield from scan
        self.truncated = self.truncated or scan.truncated

    def _scan(self) -> None:
        from mcap.records import Channel, Header, Schema
        types: dict[int, str] = {}
        topics: dict[str, TopicInfo] = {}
        for rec in self._records():
            if isinstance(rec, Header):
                self.profile = rec.profile
            elif isinstance(rec, Schema):
                types[rec.id] = rec.name
            elif isinstance(rec, Channel):
                if rec.topic not in topics:
                    topics[rec.topic] = TopicInfo(rec.topic, types.get(rec.schema_id, ''),
                                                  _parse_qos(rec.metadata.get('offered_qos_profiles', '')), None)
        self._topics = topics

    def topics(self) -> dict[str, str]:
        """{topic name: 'pkg/msg/Type'} of every channel in the file."""
        return {n: t.type for n, t in self.topic_info().items()}

    def topic_info(self) -> dict[str, TopicInfo]:
        """{topic name: TopicInfo} (message counts from the summary when the file is complete)."""
        if self._topics is None:
            if self.complete:
                self._topics = self._from_summary()
            if self._topics is None:
                self._scan()
        return dict(self._topics)

    def _from_summary(self) -> dict[str, TopicInfo] | None:
        from mcap.reader import make_reader
        try:
            with open(self.path, 'rb') as f:
                reader = make_reader(f)
                self.profile = reader.get_header().profile
                summary = reader.get_summary()
        except Exception as exc:
            raise BagError(f'{self.path}: unreadable MCAP summary: {type(exc).__name__}: {exc}') from None
        if summary is None:
            return None
        counts = summary.statistics.channel_message_counts if summary.statistics else {}
        return {ch.topic: TopicInfo(ch.topic, summary.schemas[ch.schema_id].name if ch.schema_id in summary.schemas else '',
                                    _parse_qos(ch.metadata.get('offered_qos_profiles', '')), counts.get(cid, 0))
                for cid, ch in summary.channels.items()}

    def raw_messages(self, topics: Iterable[str] | str | None = None) -> Iterator[tuple[str, str, int, bytes]]:
        """(topic, 'pkg/msg/Type', log time ns, CDR bytes) in file order (the writer's order)."""
        from mcap.records import Channel, Message, Schema
        if isinstance(topics, str):
            topics = [topics]
        wanted = None if topics is None else set(topics)
        types: dict[int, str] = {}
        channels: dict[int, tuple[str, str]] = {}
        for rec in self._records():
            if isinstance(rec, Message):
                ch = channels.get(rec.channel_id)
                if ch is None and self.skipped:
                    self.lost_messages += 1
                    continue
                if ch is None:
                    raise BagError(f'{self.path}: message on unknown channel id {rec.channel_id}')
                if wanted is None or ch[0] in wanted:
                    yield ch[0], ch[1], rec.log_time, rec.data
            elif isinstance(rec, Channel):
                if rec.message_encoding != MESSAGE_ENCODING:
                    raise BagError(f'{self.path}: topic {rec.topic} has message encoding {rec.message_encoding!r}; '
                                   f'only {MESSAGE_ENCODING!r} (ROS 2) bags are supported')
                channels[rec.id] = (rec.topic, types.get(rec.schema_id, ''))
            elif isinstance(rec, Schema):
                types[rec.id] = rec.name

    def decode(self, topic: str, type_name: str, t_ns: int, data: bytes) -> Any:
        """One raw message (as raw_messages yields it) decoded into its installed rclpy class; a
        message that does not decode is a BagError naming the file, topic and time."""
        from rclpy.serialization import deserialize_message
        cls = self._classes.get(type_name)
        if cls is None:
            cls = self._classes[type_name] = message_class(type_name)
        try:
            return deserialize_message(data, cls)
        except Exception as exc:
            raise BagError(f'{self.path}: topic {topic} at {t_ns} ns: cannot decode as {type_name}: {exc}') from None

    def messages(self, topics: Iterable[str] | str | None = None) -> Iterator[tuple[str, int, Any]]:
        """(topic, log time ns, message) with the message decoded into its installed rclpy class."""
        for topic, type_name, t_ns, data in self.raw_messages(topics):
            yield topic, t_ns, self.decode(topic, type_name, t_ns, data)

    def run_metadata(self) -> dict:
        """What flew (flap_msgs_py.run_metadata, decoded): the MCAP metadata record 'flap_run', else
        the same keys in metadata.yaml's custom_data; {} for a bag without either."""
        from ..run_metadata import RECORD_NAME, STRUCTURED_KEYS, decode
        if self.complete:
            from mcap.reader import make_reader
            try:
                with open(self.path, 'rb') as f:
                    for rec in make_reader(f).iter_metadata():
                        if rec.name == RECORD_NAME:
                            return decode(rec.metadata)
            except Exception as exc:  # noqa: BLE001 - the mcap library has no common error base
                raise BagError(f'{self.path}: unreadable MCAP metadata: {type(exc).__name__}: {exc}') from None
        else:
            from mcap.records import Message, Metadata
            for rec in self._records():      # the writer puts the record before the first message
                if isinstance(rec, Metadata) and rec.name == RECORD_NAME:
                    return decode(rec.metadata)
                if isinstance(rec, Message):
                    break
        custom = (self.metadata or {}).get('custom_data') or {}
        if 'runner' in custom or any(k in custom for k in STRUCTURED_KEYS):
            return decode({str(k): str(v) for k, v in custom.items()})
        return {}

    def count(self, topics: Iterable[str] | str | None = None) -> dict[str, int]:
        """{topic: number of readable messages} by reading the file."""
        out: dict[str, int] = {}
        for topic, _, _, _ in self.raw_messages(topics):
            out[topic] = out.get(topic, 0) + 1
        return out


def open_bag(path: str | os.PathLike) -> BagReader:
    """Open a bag folder (with or without metadata.yaml) or a .mcap file for reading."""
    return BagReader(path)
