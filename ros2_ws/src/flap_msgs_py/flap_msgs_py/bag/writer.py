"""BagWriter: one ROS 2 bag folder (<name>.mcap + metadata.yaml) written through the mcap library."""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .qos import _qos_list, default_qos_class
from .types import (CHUNK_PERIOD_S, CHUNK_SIZE_BYTES, LIBRARY, MESSAGE_ENCODING, METADATA_FILE, METADATA_VERSION,
                    PROFILE, PROFILE_METADATA_NAME, ROS_DISTRO, SCHEMA_ENCODING, BagError, message_definition,
                    normalize_type, type_hash, type_name_of)


@dataclass
class _Channel:
    id: int
    topic: str
    type_name: str
    cls: Any = None
    qos: list = field(default_factory=list)
    count: int = 0
    sequence: int = 0


class BagWriter:
    """Writes one ROS 2 bag folder: folder/<name>.mcap and, on close, folder/metadata.yaml.

    folder: bag folder (created if missing). name: file stem (default: the folder's name).
    An existing <name>.mcap is never overwritten unless overwrite=True (BagError otherwise).
    chunk_size_bytes / chunk_period_s bound how much a killed writer can lose (see module doc).
    chunk_period_s=None closes chunks by size only: the file's bytes then depend on the messages alone
    (identical runs give identical files), not on wall-clock timing.
    custom_data: str -> str written into metadata.yaml's custom_data.
    run_metadata: what flew (flap_msgs_py.run_metadata): written at once as the MCAP metadata record
    'flap_run' (so a killed writer's file still has it) and into custom_data.
    Use as a context manager, or call close(); close() is idempotent.
    """

    def __init__(self, folder: str | os.PathLike, name: str | None = None, *, overwrite: bool = False,
                 chunk_size_bytes: int = CHUNK_SIZE_BYTES, chunk_period_s: float | None = CHUNK_PERIOD_S,
                 custom_data: dict | None = None, run_metadata: dict | None = None):
        from mcap.writer import CompressionType, Writer
        self.folder = Path(folder)
        self.name = name or self.folder.resolve().name
        if not self.name or '/' in self.name:
            raise BagError(f'bag name {self.name!r}: expected a plain file stem (no "/")')
        self.folder.mkdir(parents=True, exist_ok=True)
        self.path = self.folder / f'{self.name}.mcap'
        self.metadata_path = self.folder / METADATA_FILE
        if not overwrite and (self.path.exists() or self.metadata_path.exists()):
            raise BagError(f'{self.path if self.path.exists() else self.metadata_path} already exists: '
                           f'a bag folder holds one recording; fix: choose a new folder/name or pass overwrite=True')
        if chunk_size_bytes <= 0 or (chunk_period_s is not None and chunk_period_s <= 0):
            raise BagError(f'chunk_size_bytes ({chunk_size_bytes}) and chunk_period_s ({chunk_period_s}) must be > 0')
        self.custom_data = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._file = open(self.path, 'wb')
        self._writer = Writer(self._file, chunk_size=int(chunk_size_bytes), compression=CompressionType.ZSTD)
        self._writer.start(profile=PROFILE, library=f'{LIBRARY}; mcap {_mcap_version()}')
        if run_metadata:
            from ..run_metadata import RECORD_NAME, encode
            self.add_metadata(RECORD_NAME, encode(run_metadata))
        self._file.flush()
        self._chunk_period_s = float('inf') if chunk_period_s is None else float(chunk_period_s)
        self._chunk_started = None        # monotonic time of the open chunk's first message
        self._channels: dict[str, _Channel] = {}
        self._schemas: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns: int | None = None
        self._count = 0
        self._closed = False
        self._serialize = None
        self._exact = None

    def add_metadata(self, name: str, record: dict) -> None:
        """An MCAP metadata record (str -> str), also copied into metadata.yaml's custom_data."""
        self._writer.add_metadata(name, {str(k): str(v) for k, v in record.items()})
        self.custom_data.update({str(k): str(v) for k, v in record.items()})

    # -- registration (once per topic)

    def _schema_id(self, type_name: str) -> int:
        sid = self._schemas.get(type_name)
        if sid is None:
            sid = self._writer.register_schema(name=type_name, encoding=SCHEMA_ENCODING,
                                               data=message_definition(type_name).encode('utf-8'))
            self._schemas[type_name] = sid
        return sid

    def _register(self, topic: str, type_name: str, offered_qos: Any) -> _Channel:
        if not topic.startswith('/'):
            raise BagError(f'topic {topic!r}: expected an absolute name starting with "/"')
        qos = _qos_list(offered_qos if offered_qos is not None else default_qos_class(topic))
        meta = {'offered_qos_profiles': yaml.safe_dump(qos, sort_keys=False, default_flow_style=False).strip()
                if qos else ''}
        digest = type_hash(type_name)
        if digest:
            meta['topic_type_hash'] = digest
        cid = self._writer.register_channel(topic=topic, message_encoding=MESSAGE_ENCODING,
                                            schema_id=self._schema_id(type_name), metadata=meta)
        ch = _Channel(cid, topic, type_name, qos=qos)
        self._channels[topic] = ch
        return ch

    def _channel(self, topic: str, type_name: str, offered_qos: Any) -> _Channel:
        ch = self._channels.get(topic)
        if ch is None:
            return self._register(topic, type_name, offered_qos)
        if ch.type_name != type_name:
            raise BagError(f'{self.path}: topic {topic} already holds {ch.type_name}, got {type_name}; '
                           f'fix: one type per topic')
        return ch

    # -- writing
    def write(self, topic: str, msg: Any, t_ns: int, qos: Any = None, publish_time_ns: int | None = None) -> None:
        """Serialize an rclpy message and write it at log time t_ns (int ns).

        qos: QoS class ('sensor' | 'reliable' | 'clock'), rclpy QoSProfile(s) or rosbag2 dicts; used when
        the topic is first written (default: the contract's class of the topic, else 'reliable').
        """
        ch = self._channels.get(topic)
        if ch is None or ch.cls is not type(msg):
            ch = self._channel(topic, type_name_of(msg), qos)
            ch.cls = type(msg)
        if self._serialize is None:
            from rclpy.serialization import serialize_message

            from ..cdr.size import exact_cdr
            self._serialize, self._exact = serialize_message, exact_cdr
        # rclpy's buffer has the estimated size and uninitialised padding; exact_cdr gives the bytes a
        # DDS subscriber would receive (strict decoders such as rosbags reject the tail).
        self._add(ch, self._exact(msg, self._serialize(msg)), t_ns, publish_time_ns)

    def write_serialized(self, topic: str, type_name: str, data: bytes, t_ns: int, offered_qos: Any = None,
                         publish_time_ns: int | None = None) -> None:
        """Write already CDR-serialized bytes of type 'pkg/msg/Type' at log time t_ns (int ns).

        offered_qos: the publishers' QoS profiles (rclpy QoSProfile list, class name or dicts), used when
        the topic is first written.
        """
        ch = self._channels.get(topic)
        if ch is None or (ch.type_name != type_name and ch.type_name != normalize_type(type_name)):
            ch = self._channel(topic, normalize_type(type_name), offered_qos)
        self._add(ch, bytes(data), t_ns, publish_time_ns)

    def _add(self, ch: _Channel, data: bytes, t_ns: int, publish_time_ns: int | None) -> None:
        if self._closed:
            raise BagError(f'{self.path}: write after close')
        t_ns = int(t_ns)
        if t_ns < 0:
            raise BagError(f'{self.path}: topic {ch.topic}: negative time {t_ns} ns; fix: log times are ns >= 0')
        ch.sequence += 1
        self._writer.add_message(channel_id=ch.id, log_time=t_ns, data=data,
                                 publish_time=t_ns if publish_time_ns is None else int(publish_time_ns),
                                 sequence=ch.sequence & 0xFFFFFFFF)
        ch.count += 1
        self._count += 1
        if self._start_ns is None or t_ns < self._start_ns:
            self._start_ns = t_ns
        if self._end_ns is None or t_ns > self._end_ns:
            self._end_ns = t_ns
        now = time.monotonic()
        if self._chunk_started is None:
            self._chunk_started = now
        elif now - self._chunk_started >= self._chunk_period_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk (if it holds messages) and push it to the OS."""
        if self._closed:
            return
        self._writer.flush()
        self._chunk_started = None

    def flush_if_due(self) -> None:
        """flush() if the open chunk is older than chunk_period_s (call it from a timer when idle)."""
        if self._chunk_started is not None and time.monotonic() - self._chunk_started >= self._chunk_period_s:
            self.flush()

    # -- summary
    @property
    def message_count(self) -> int:
        return self._count

    def topic_counts(self) -> dict[str, int]:
        return {t: c.count for t, c in self._channels.items()}

    def metadata(self) -> dict:
        """The rosbag2_bagfile_information dict (version 9) of what has been written so far."""
        start = self._start_ns or 0
        duration = (self._end_ns - self._start_ns) if self._count else 0
        fname = self.path.name
        return {
            'version': METADATA_VERSION,
            'storage_identifier': 'mcap',
            'duration': {'nanoseconds': duration},
            'starting_time': {'nanoseconds_since_epoch': start},
            'message_count': self._count,
            'topics_with_message_count': [
                {'topic_metadata': {'name': c.topic, 'type': c.type_name, 'serialization_format': MESSAGE_ENCODING,
                                    'offered_qos_profiles': c.qos, 'type_description_hash': type_hash(c.type_name)},
                 'message_count': c.count}
                for c in self._channels.values()],
            'compression_format': '',
            'compression_mode': '',
            'relative_file_paths': [fname],
            'files': [{'path': fname, 'starting_time': {'nanoseconds_since_epoch': start},
                       'duration': {'nanoseconds': duration}, 'message_count': self._count}],
            'custom_data': dict(self.custom_data) or None,
            'ros_distro': ROS_DISTRO,
        }

    def close(self) -> None:
        """Finish the MCAP (metadata record, summary, statistics) and write metadata.yaml."""
        if self._closed:
            return
        meta = self.metadata()
        self._writer.add_metadata(PROFILE_METADATA_NAME, {
            'serialized_metadata': yaml.safe_dump(meta, sort_keys=False, default_flow_style=False),
            'ROS_DISTRO': ROS_DISTRO})
        self._writer.finish()
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        self._closed = True
        tmp = self.metadata_path.with_suffix('.yaml.tmp')
        tmp.write_text(yaml.safe_dump({'rosbag2_bagfile_information': meta}, sort_keys=False,
                                      default_flow_style=False), encoding='utf-8')
        tmp.replace(self.metadata_path)

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):  # best effort: a writer dropped without close() still leaves a complete file
        try:
            if not getattr(self, '_closed', True):
                self.close()
        except Exception:
            pass


def _mcap_version() -> str:
    try:
        from importlib.metadata import version
        return version('mcap')
    except Exception:
        return 'unknown'
