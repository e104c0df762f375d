"""ROS 2 bags as MCAP: the one writer and reader of the project.

A bag is a folder `<folder>/<name>.mcap` + `<folder>/metadata.yaml` in the ros2 bag layout
(rosbag2 metadata version 9, storage `mcap`), readable by `ros2 bag`, Foxglove, PlotJuggler,
mcap-ros2-support and rosbags:

- MCAP profile `ros2`; one schema per type, encoding `ros2msg`, whose text is the full concatenated
  definition taken from the installed interface files (`share/<pkg>/msg/<Type>.msg`): the main
  definition, then for every nested type a line of 80 `=`, a line `MSG: pkg/Type` and its text,
  the way rosbag2 writes it;
- one channel per topic, message encoding `cdr` (rclpy serialization), channel metadata
  `offered_qos_profiles` (YAML, rosbag2's format) and `topic_type_hash` (RIHS01 hash from the
  installed type description);
- a metadata record `rosbag2` with `serialized_metadata` (the bag metadata as YAML) and `ROS_DISTRO`;
- zstd-compressed chunks, closed when they reach `chunk_size_bytes` or when `chunk_period_s` of
  wall time has passed since the chunk's first message, so a process killed with SIGKILL loses at
  most about `chunk_period_s` of data; statistics, chunk and message indexes in the summary.

    with BagWriter('runs/hover') as bag:                       # runs/hover/hover.mcap
        bag.write('/flap/pose', pose_msg, t_ns)                 # QoS class from the contract
        bag.write_serialized('/chatter', 'std_msgs/msg/String', cdr_bytes, t_ns)

    reader = open_bag('runs/hover')                             # folder or .mcap
    reader.topics()                                             # {'/flap/pose': 'geometry_msgs/msg/PoseStamped'}
    for topic, t_ns, msg in reader.messages(['/flap/pose']):    # msg: the installed rclpy class
        ...

Times are integer nanoseconds (the log time of each message; for the recorder, the node clock at
receipt, i.e. simulation time under use_sim_time; for the embedded runner, simulation time).
A file without its summary (writer killed) reads up to its last complete chunk; `reader.truncated`
then says so. Anything that is not an MCAP file raises `BagError` naming the file.
"""
from __future__ import annotations

import importlib
import json
import os
import re
import sys
import time
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Iterator

import yaml

ROS_DISTRO = 'jazzy'
METADATA_VERSION = 9
METADATA_FILE = 'metadata.yaml'
PROFILE = 'ros2'
SCHEMA_ENCODING = 'ros2msg'
MESSAGE_ENCODING = 'cdr'
LIBRARY = 'flap_msgs_py.bag'
# Writer defaults (keyword arguments of BagWriter; the recorder reads its own from config/recorder.yaml).
CHUNK_SIZE_BYTES = 1 << 20      # close a chunk at this uncompressed size (bytes)
CHUNK_PERIOD_S = 0.5            # ... or this long (wall-clock s) after its first message
DEFINITION_SEPARATOR = '=' * 80
_MCAP_MAGIC = b'\x89MCAP0\r\n'
# rmw's "infinite" duration, as rosbag2 writes it in offered_qos_profiles.
_INFINITE_NS = 0x7FFFFFFFFFFFFFFF
_PRIMITIVES = frozenset(('bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16',
                         'uint16', 'int32', 'uint32', 'int64', 'uint64', 'string', 'wstring'))


class BagError(RuntimeError):
    """A bag cannot be written or read: names the file and what is wrong."""


# ------------------------------------------------------------------ type names and definitions

def normalize_type(type_name: str) -> str:
    """'pkg/Type' or 'pkg/msg/Type' -> 'pkg/msg/Type'."""
    parts = type_name.strip().split('/')
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    if len(parts) == 3 and all(parts):
        return type_name.strip()
    raise BagError(f'message type {type_name!r}: expected "pkg/msg/Type" (e.g. std_msgs/msg/String)')


def type_name_of(msg_or_cls: Any) -> str:
    """'pkg/msg/Type' of an rclpy message instance or class."""
    cls = msg_or_cls if isinstance(msg_or_cls, type) else type(msg_or_cls)
    parts = cls.__module__.split('.')
    if len(parts) < 2 or not hasattr(cls, '_TYPE_SUPPORT') and not hasattr(cls, 'get_fields_and_field_types'):
        raise BagError(f'{cls.__module__}.{cls.__name__} is not a ROS 2 message class')
    return f'{parts[0]}/{parts[1]}/{cls.__name__}'


@lru_cache(maxsize=None)
def message_class(type_name: str):
    """The installed rclpy message class of 'pkg/msg/Type'."""
    pkg, sub, name = normalize_type(type_name).split('/')
    try:
        return getattr(importlib.import_module(f'{pkg}.{sub}'), name)
    except (ImportError, AttributeError) as exc:
        raise BagError(f'message type {type_name!r} is not installed ({exc}); '
                       f'fix: install its interface package (e.g. pip install ros-{ROS_DISTRO}-{pkg.replace("_", "-")})') from None


def _share_dirs() -> list[Path]:
    """Install prefixes' share/ folders: AMENT_PREFIX_PATH entries, then this interpreter's prefix."""
    prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    prefixes += [sys.prefix, sys.base_prefix]
    seen, out = set(), []
    for p in prefixes:
        share = Path(p) / 'share'
        if share not in seen and share.is_dir():
            seen.add(share)
            out.append(share)
    return out


@lru_cache(maxsize=None)
def _interface_file(type_name: str, suffix: str) -> Path:
    pkg, sub, name = normalize_type(type_name).split('/')
    for share in _share_dirs():
        path = share / pkg / sub / f'{name}{suffix}'
        if path.is_file():
            return path
    # Beside the Python package (some installs keep share/ next to site-packages' prefix).
    try:
        mod = importlib.import_module(pkg)
        for base in Path(mod.__file__).resolve().parents:
            path = base / 'share' / pkg / sub / f'{name}{suffix}'
            if path.is_file():
                return path
    except (ImportError, TypeError):
        pass
    raise BagError(f'interface file {pkg}/{sub}/{name}{suffix} not found under '
                   f'{", ".join(str(s) for s in _share_dirs()) or "(no share folder)"}; '
                   f'fix: install the interface package or add its prefix to AMENT_PREFIX_PATH')


def _nested_types(text: str, pkg: str) -> list[str]:
    """Nested message types ('pkg/msg/Type') named by the fields of a .msg text, in order."""
    out = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        ftype = line.split()[0]
        if '=' in ftype:
            continue
        base = re.sub(r'\[.*\]$', '', ftype)
        base = re.sub(r'<=\d+$', '', base)
        if base in _PRIMITIVES:
            continue
        if base == 'Header':
            full = 'std_msgs/msg/Header'
        elif '/' in base:
            full = normalize_type(base)
        else:
            full = f'{pkg}/msg/{base}'
        if full not in out:
            out.append(full)
    return out


@lru_cache(maxsize=None)
def message_definition(type_name: str) -> str:
    """Full concatenated ros2msg definition of a type, as rosbag2 writes it into MCAP schemas.

    The main .msg text, then for every nested type (depth first, each once) a line of 80 '=',
    'MSG: pkg/Type' and that type's .msg text.
    """
    root = normalize_type(type_name)

    def text_of(t: str) -> str:
        return _interface_file(t, '.msg').read_text(encoding='utf-8')

    parts, seen = [text_of(root).rstrip('\n') + '\n'], {root}
    stack = list(reversed(_nested_types(parts[0], root.split('/')[0])))
    while stack:
        t = stack.pop()
        if t in seen:
            continue
        seen.add(t)
        text = text_of(t).rstrip('\n') + '\n'
        pkg, _, name = t.split('/')
        parts.append(f'{DEFINITION_SEPARATOR}\nMSG: {pkg}/{name}\n{text}')
        stack.extend(reversed([n for n in _nested_types(text, pkg) if n not in seen]))
    return ''.join(parts)


@lru_cache(maxsize=None)
def type_hash(type_name: str) -> str:
    """RIHS01 type description hash from the installed <Type>.json ('' if none is installed)."""
    t = normalize_type(type_name)
    try:
        data = json.loads(_interface_file(t, '.json').read_text(encoding='utf-8'))
    except (BagError, ValueError):
        return ''
    for entry in data.get('type_hashes', []):
        if entry.get('type_name') == t:
            return entry.get('hash_string', '')
    return ''


# ------------------------------------------------------------------ QoS in rosbag2's format

def _duration_dict(ns: int) -> dict:
    ns = _INFINITE_NS if ns <= 0 or ns >= _INFINITE_NS else int(ns)
    return {'sec': ns // 1_000_000_000, 'nsec': ns % 1_000_000_000}


def _policy_name(value: Any) -> str:
    name = getattr(value, 'name', None)
    return (name if name is not None else str(value)).lower()


def qos_dict(profile: Any) -> dict:
    """One offered QoS profile as rosbag2 (metadata version 9) writes it.

    profile: an rclpy QoSProfile, a contract QoS class name ('sensor', 'reliable', 'clock') or a dict
    already in that form. Zero ("default") durations are written as rmw's infinite duration.
    """
    if isinstance(profile, dict):
        return profile
    if isinstance(profile, str):
        from .contract import qos_profile
        profile = qos_profile(profile)

    def ns(d):
        return int(getattr(d, 'nanoseconds', d) or 0)

    return {
        'history': _policy_name(profile.history),
        'depth': int(profile.depth),
        'reliability': _policy_name(profile.reliability),
        'durability': _policy_name(profile.durability),
        'deadline': _duration_dict(ns(profile.deadline)),
        'lifespan': _duration_dict(ns(profile.lifespan)),
        'liveliness': _policy_name(profile.liveliness),
        'liveliness_lease_duration': _duration_dict(ns(profile.liveliness_lease_duration)),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def _qos_list(offered: Any) -> list[dict]:
    if offered is None:
        return []
    if isinstance(offered, (str, dict)) or hasattr(offered, 'reliability'):
        offered = [offered]
    return [qos_dict(p) for p in offered]


def default_qos_class(topic: str) -> str:
    """The contract's QoS class of a topic ('reliable' for topics outside the contract)."""
    from .contract import TOPICS_BY_NAME
    t = TOPICS_BY_NAME.get(topic)
    return t.qos if t is not None else 'reliable'


# ------------------------------------------------------------------ writer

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
    Use as a context manager, or call close(); close() is idempotent.
    """

    def __init__(self, folder: str | os.PathLike, name: str | None = None, *, overwrite: bool = False,
                 chunk_size_bytes: int = CHUNK_SIZE_BYTES, chunk_period_s: float | None = CHUNK_PERIOD_S,
                 custom_data: dict | None = None):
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

            from .cdr.size import exact_cdr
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


PROFILE_METADATA_NAME = 'rosbag2'


def _mcap_version() -> str:
    try:
        from importlib.metadata import version
        return version('mcap')
    except Exception:
        return 'unknown'


# ------------------------------------------------------------------ reader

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
    complete (the file has its footer), truncated (a read stopped at an incomplete tail).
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
        self._topics: dict[str, TopicInfo] | None = None
        self.profile: str | None = None
        self._classes: dict[str, Any] = {}      # type name -> installed message class

    # -- low level: records in file order, stopping at an incomplete tail
    def _records(self):
        from mcap.stream_reader import StreamReader
        with open(self.path, 'rb') as f:
            reader = StreamReader(f, skip_magic=False, validate_crcs=True)
            it = reader.records
            while True:
                try:
                    record = next(it)
                except StopIteration:
                    return
                except Exception as exc:  # McapError, struct.error, zstd errors: no common base class
                    if self.complete:
                        raise BagError(f'{self.path}: corrupt MCAP at byte {f.tell()}: '
                                       f'{type(exc).__name__}: {exc}') from None
                    self.truncated = True
                    return
                yield record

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

    def count(self, topics: Iterable[str] | str | None = None) -> dict[str, int]:
        """{topic: number of readable messages} by reading the file."""
        out: dict[str, int] = {}
        for topic, _, _, _ in self.raw_messages(topics):
            out[topic] = out.get(topic, 0) + 1
        return out


def _parse_qos(text: str) -> list:
    if not text:
        return []
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return []
    return value if isinstance(value, list) else []


def open_bag(path: str | os.PathLike) -> BagReader:
    """Open a bag folder (with or without metadata.yaml) or a .mcap file for reading."""
    return BagReader(path)


def recover_bag(path: str | os.PathLike) -> Path:
    """Make a bag whose writer was killed complete again; returns the bag folder.

    The readable part of the .mcap (every complete chunk) is rewritten into a complete <name>.mcap
    (summary, statistics, metadata record) plus metadata.yaml; the original file is kept beside it as
    <name>.mcap.incomplete, so nothing is lost. A complete bag is left as it is.
    """
    from mcap.records import Channel, Message, Schema
    reader = open_bag(path)
    if reader.complete and (reader.path.parent / METADATA_FILE).is_file():
        return reader.path.parent
    src = reader.path.with_name(reader.path.name + '.incomplete')
    if src.exists():
        raise BagError(f'{src} already exists; fix: move it away before recovering {reader.path} again')
    reader.path.replace(src)
    reader.path, folder = src, src.parent
    types: dict[int, str] = {}
    channels: dict[int, tuple[str, str, list]] = {}
    with BagWriter(folder, src.name[:-len('.mcap.incomplete')], overwrite=True,
                   custom_data={'recovered_from': src.name}) as out:
        for rec in reader._records():
            if isinstance(rec, Message):
                topic, type_name, qos = channels[rec.channel_id]
                out.write_serialized(topic, type_name, rec.data, rec.log_time, offered_qos=qos,
                                     publish_time_ns=rec.publish_time)
            elif isinstance(rec, Channel):
                channels[rec.id] = (rec.topic, types.get(rec.schema_id, ''),
                                    _parse_qos(rec.metadata.get('offered_qos_profiles', '')))
            elif isinstance(rec, Schema):
                types[rec.id] = rec.name
        out.custom_data['recovered_messages'] = str(out.message_count)
    return folder


def info_text(path: str | os.PathLike) -> str:
    """A `ros2 bag info`-like summary of a bag (reads the file when it has no summary)."""
    reader = open_bag(path)
    topics = reader.topic_info()
    counts = {n: t.message_count for n, t in topics.items()}
    if reader.complete:
        from mcap.reader import make_reader
        with open(reader.path, 'rb') as f:
            stats = make_reader(f).get_summary().statistics
        start, end, total = stats.message_start_time, stats.message_end_time, stats.message_count
    else:
        counts, start, end = {}, None, None
        for topic, _, t_ns, _ in reader.raw_messages():
            counts[topic] = counts.get(topic, 0) + 1
            start = t_ns if start is None else min(start, t_ns)
            end = t_ns if end is None else max(end, t_ns)
        total = sum(counts.values())
    state = 'complete' if reader.complete else 'INCOMPLETE (writer killed; readable up to its last chunk; flap bag recover)'
    lines = [f'Files:        {reader.path}', f'State:        {state}',
             f'Messages:     {total}',
             f'Duration:     {((end - start) / 1e9) if total else 0.0:.3f} s',
             f'Start:        {start if total else 0} ns',
             f'Metadata:     {"metadata.yaml" if reader.metadata else "none"}', 'Topics:']
    width = max((len(n) for n in topics), default=0)
    for name, t in topics.items():
        rel = ','.join(sorted({q.get('reliability', '?') for q in t.offered_qos_profiles})) or '?'
        lines.append(f'  {name:<{width}}  {t.type}  {counts.get(name, 0)} msgs  ({rel})')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    """`flap bag info PATH` / `flap bag recover PATH`."""
    import argparse
    parser = argparse.ArgumentParser(prog='flap bag', description='inspect or repair a bag folder / .mcap')
    parser.add_argument('action', choices=('info', 'recover'))
    parser.add_argument('path')
    ns = parser.parse_args(sys.argv[1:] if argv is None else argv)
    try:
        if ns.action == 'info':
            print(info_text(ns.path))
        else:
            folder = recover_bag(ns.path)
            print(info_text(folder))
    except BagError as exc:
        print(f'flap bag: {exc}', file=sys.stderr)
        return 2
    return 0


__all__ = ['BagError', 'BagReader', 'BagWriter', 'TopicInfo', 'message_class', 'message_definition', 'normalize_type',
           'info_text', 'open_bag', 'qos_dict', 'recover_bag', 'type_hash', 'type_name_of']
