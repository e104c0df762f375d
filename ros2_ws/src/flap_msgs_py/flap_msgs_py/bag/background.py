"""BackgroundBagWriter: a BagWriter in a child process, fed in batches (the bag off the hot path).

The MCAP library's per-message work (records, chunk indexes, zstd) is Python and holds the GIL, so a
writer thread would not take it off the caller's step. Here the caller only appends (topic, type,
CDR bytes, times) to a list and sends the list through a pipe every `batch` messages; a forked
child process owns the BagWriter and writes the messages in the order they were given, so the bag
decodes to the same messages as one written by BagWriter directly (its file bytes differ only where
BagWriter's chunk period, a wall-clock one, closes chunks elsewhere).

Errors: the child builds the BagWriter before the constructor returns (an existing bag, a bad
folder raise BagError here, as BagWriter's would); a failure while writing (disk full) is raised by
close(). The child ignores SIGINT and SIGTERM (the caller's close() ends it, so a signal to the
process group does not cut the bag short), and finishes the bag when the caller's end of the pipe
closes without close() (the caller died, even by SIGKILL).
"""
from __future__ import annotations

import multiprocessing
import signal
from typing import Any

from .qos import _qos_list
from .types import BagError, normalize_type, type_name_of

BATCH_MESSAGES = 256      # messages per pipe send (a few tens of kB)


def available() -> bool:
    """True where a child process can be forked (POSIX) and this process may have children (not a
    daemonic worker of a multiprocessing pool, e.g. a sweep's: there the pool already fills the cores)."""
    return 'fork' in multiprocessing.get_all_start_methods() and not multiprocessing.current_process().daemon


def _child(conn, args: tuple, kwargs: dict) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)      # it ends with the caller's close() or pipe
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    from .writer import BagWriter
    try:
        writer = BagWriter(*args, **kwargs)
    except Exception as exc:                       # noqa: BLE001  (reported to the caller)
        conn.send(('error', f'{exc}'))
        return
    conn.send(('ok', str(writer.path)))
    error = None
    try:
        while True:
            try:
                batch = conn.recv()
            except EOFError:                       # the caller is gone: finish what we have
                break
            if batch is None:
                break
            if error is not None:
                continue
            try:
                for topic, type_name, data, t_ns, qos, pub in batch:
                    writer.write_serialized(topic, type_name, data, t_ns, qos, pub)
            except Exception as exc:               # noqa: BLE001
                error = f'{exc}'
    finally:
        try:
            writer.close()
        except Exception as exc:                   # noqa: BLE001
            error = error or f'{exc}'
        try:
            conn.send(('closed', error))
        except (BrokenPipeError, OSError):
            pass


class BackgroundBagWriter:
    """BagWriter's writing interface (write, write_serialized, topic_counts, message_count, close,
    context manager) with the writing done in a child process. Arguments: BagWriter's, plus batch
    (messages per send)."""

    def __init__(self, *args, batch: int = BATCH_MESSAGES, **kwargs):
        ctx = multiprocessing.get_context('fork')
        self._conn, child = ctx.Pipe(duplex=True)
        self._proc = ctx.Process(target=_child, args=(child, args, kwargs), daemon=True, name='flap-bag-writer')
        self._proc.start()
        child.close()
        try:
            status, text = self._conn.recv()
        except EOFError:
            status, text = 'error', 'the bag writer process ended at its start'
        if status != 'ok':
            self._proc.join()
            self._conn.close()
            raise BagError(text)
        self.path = text
        self._batch: list = []
        self._n = max(1, int(batch))
        self._counts: dict[str, int] = {}
        self._types: dict[str, str] = {}
        self._count = 0
        self._closed = False
        self._serialize = None
        self._exact = None

    def write(self, topic: str, msg: Any, t_ns: int, qos: Any = None, publish_time_ns: int | None = None) -> None:
        """Serialize an rclpy message (here, as BagWriter.write does) and queue it at log time t_ns."""
        if self._serialize is None:
            from rclpy.serialization import serialize_message

            from ..cdr.size import exact_cdr
            self._serialize, self._exact = serialize_message, exact_cdr
        self.write_serialized(topic, type_name_of(msg), self._exact(msg, self._serialize(msg)), t_ns, qos,
                              publish_time_ns)

    def write_serialized(self, topic: str, type_name: str, data: bytes, t_ns: int, offered_qos: Any = None,
                         publish_time_ns: int | None = None) -> None:
        """Queue CDR bytes of type 'pkg/msg/Type' at log time t_ns (int ns)."""
        if self._closed:
            raise BagError(f'{self.path}: write after close')
        t = self._types.get(topic)
        if t is None:                              # first message of the topic: QoS as plain dicts
            self._types[topic] = t = normalize_type(type_name)
            offered_qos = _qos_list(offered_qos) if offered_qos is not None else None
            self._counts[topic] = 0
        elif t != type_name and t != normalize_type(type_name):
            raise BagError(f'{self.path}: topic {topic} already holds {t}, got {type_name}; fix: one type per topic')
        else:
            offered_qos = None
        self._batch.append((topic, type_name, bytes(data), int(t_ns), offered_qos, publish_time_ns))
        self._counts[topic] += 1
        self._count += 1
        if len(self._batch) >= self._n:
            self._send()

    def _send(self) -> None:
        batch, self._batch = self._batch, []
        try:
            self._conn.send(batch)
        except (BrokenPipeError, OSError) as exc:
            raise BagError(f'{self.path}: the bag writer process has ended ({exc})') from None

    def flush(self) -> None:
        """Hand the queued messages to the writer process now."""
        if self._batch and not self._closed:
            self._send()

    @property
    def message_count(self) -> int:
        return self._count

    def topic_counts(self) -> dict[str, int]:
        return dict(self._counts)

    def close(self) -> None:
        """Send what is queued, let the child finish the bag (summary, metadata.yaml), wait for it;
        raises BagError if writing failed."""
        if self._closed:
            return
        self._closed = True
        error = None
        try:
            if self._batch:
                self._send()
            self._conn.send(None)
            status, error = self._conn.recv()
        except (BrokenPipeError, EOFError, OSError) as exc:
            error = f'the bag writer process ended before the bag was closed ({exc})'
        finally:
            self._proc.join()
            self._conn.close()
        if error:
            raise BagError(f'{self.path}: {error}')

    @property
    def closed(self) -> bool:
        return self._closed

    def __enter__(self) -> 'BackgroundBagWriter':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            if not getattr(self, '_closed', True):
                self.close()
        except Exception:
            pass

